"""Model against reality: the KS distance, and the report end to end from the command
line with its numbers equal to those of the inputs."""

import json

import numpy as np
import pytest
from PIL import Image

from conftest import run_cli
from vitrify.analysis.compare import ks_distance


def test_ks_distance_against_hand_computed_values():
    assert ks_distance([1, 2, 3], [1, 2, 3]) == 0.0
    assert ks_distance([1, 2], [5, 6]) == 1.0
    # The largest gap is at 3, where F_a = 1 and F_b = 1/3.
    assert ks_distance([1, 3], [2, 4, 5]) == pytest.approx(2 / 3)


def test_compare_report_end_to_end(paper_run, tmp_path):
    assert run_cli("section", str(paper_run), "--random", "3", "--pixel-um", "1.0").returncode == 0
    rng = np.random.default_rng(1)
    r, c = np.indices((160, 160))
    for k in range(2):
        g = np.full((160, 160), 120.0)
        for _ in range(12):
            cr, cc, rad = rng.uniform(15, 145), rng.uniform(15, 145), rng.uniform(6, 12)
            g[(r - cr) ** 2 + (c - cc) ** 2 <= rad * rad] = 220
        g[(r % 40 < 6) & (c % 40 < 6)] = 20
        Image.fromarray(np.clip(g + rng.normal(0, 4, g.shape), 0, 255).astype(np.uint8)).save(tmp_path / f"i{k}.png")
    real = tmp_path / "real.json"
    assert run_cli("analyze-image", str(tmp_path), "--pixel-um", "1", "--mask", "none", "-o", str(real)).returncode == 0
    proc = run_cli("compare", str(paper_run), str(real), "-o", str(tmp_path / "out" / "report.html"))
    assert proc.returncode == 0, proc.stderr
    page = (tmp_path / "out" / "report.html").read_text()
    numbers = json.loads((tmp_path / "out" / "report_numbers.json").read_text())
    model = json.loads((paper_run / "sections" / "sections.json").read_text())
    measured = json.loads(real.read_text())
    grain = numbers["table"][0]
    assert grain["model"] == pytest.approx(model["area_fractions"]["grain"]["mean"])
    assert grain["real"] == pytest.approx(measured["area_fractions"]["grain"]["mean"])
    assert f"{grain['real']:.4g}" in page
    keys = [d["quantity"] for d in numbers["distributions"]]
    assert "equivalent_diameter_um" in keys and "gap_um" in keys
    for d in numbers["distributions"]:
        assert 0 <= d["ks_distance"] <= 1
        assert (tmp_path / "out" / f"report_{d['quantity']}.png").exists()
    assert all(m["same"] for m in numbers["measured"].values()) and "differ in" not in page
    assert numbers["measured"]["pixel_um"]["model"] == [1.0] == numbers["measured"]["pixel_um"]["real"]
    # A detection limit on one side only is flagged in the report.
    limited = tmp_path / "real_limited.json"
    assert run_cli("analyze-image", str(tmp_path), "--pixel-um", "1", "--mask", "none", "--min-area-um2", "20",
                   "-o", str(limited)).returncode == 0
    proc = run_cli("compare", str(paper_run), str(limited), "-o", str(tmp_path / "out2" / "report.html"))
    assert proc.returncode == 0, proc.stderr
    assert "differ in smallest section counted" in (tmp_path / "out2" / "report.html").read_text()
    bad = run_cli("compare", str(tmp_path), str(real), "-o", str(tmp_path / "r.html"))
    assert bad.returncode == 2 and "sections.json: no such file" in bad.stderr
