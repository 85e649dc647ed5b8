"""Real structure cuts: segmentation of grey images into grain, bond and pore, the
touching pair split, and the statistics on a synthetic image with known answers."""

import numpy as np
import pytest

from vitrify.analysis import images as ia

DISKS = [((40, 40), 15), ((40, 150), 15), ((150, 40), 15), ((110, 110), 12),
         ((160, 130), 16), ((160, 160), 16)]  # the last two overlap: a touching pair


@pytest.fixture(scope="module")
def synthetic():
    rng = np.random.default_rng(3)
    h = w = 200
    r, c = np.indices((h, w))
    grain = np.zeros((h, w), bool)
    for (cr, cc), rad in DISKS:
        grain |= (r - cr) ** 2 + (c - cc) ** 2 <= rad * rad
    bond = ~grain & (np.abs(r - c) < 8)  # a diagonal band of bond
    grey = np.where(grain, 210, np.where(bond, 120, 40)).astype(float) + rng.normal(0, 6, (h, w))
    return np.clip(grey, 0, 255).astype(np.uint8), grain, bond


def test_three_phases_and_the_touching_pair_split(synthetic):
    grey, grain, bond = synthetic
    a = ia.analyze(grey, 2.0, specimen_mask="none")
    t1, t2 = a.thresholds
    assert 40 < t1 < 120 < t2 < 210
    f = a.statistics["area_fractions"]
    assert f["grain"] == pytest.approx(grain.mean(), abs=1e-3)
    assert f["bond"] == pytest.approx(bond.mean(), abs=1e-3)
    assert a.statistics["sections"] == len(DISKS)  # five components, the pair split in two
    ids = a.image.grain
    pair = ids[160, 120], ids[160, 170]
    assert pair[0] != pair[1] and min(pair) >= 0
    sizes = [np.sum(ids == p) for p in pair]
    assert sizes[0] == pytest.approx(sizes[1], rel=0.05)
    # Areas in um^2 (2 um pixels): the separate disks have pi r^2 (r in pixels).
    areas = sorted(a.statistics["section_area_um2"]["values"])
    assert areas[0] == pytest.approx(np.pi * 12 ** 2 * 4, rel=0.03)


def test_given_thresholds_and_bad_input(synthetic, tmp_path):
    grey, grain, _ = synthetic
    a = ia.analyze(grey, 1.0, thresholds=(80, 165), specimen_mask="none")
    assert a.thresholds == (80.0, 165.0)
    assert a.statistics["area_fractions"]["grain"] == pytest.approx(grain.mean(), abs=1e-3)
    with pytest.raises(ia.ImageError, match="--thresholds"):
        ia.analyze(grey, 1.0, thresholds=(165, 80), specimen_mask="none")
    with pytest.raises(ia.ImageError, match="--pixel-um"):
        ia.analyze(grey, 0.0)
    (tmp_path / "x.png").write_text("not an image")
    with pytest.raises(ia.ImageError, match="x.png: not an image"):
        ia.read_grey(str(tmp_path / "x.png"))


def test_round_specimen_is_measured_in_a_square_inside_it():
    # As in the CT slices: a round specimen of grains in a bond matrix, with pores as
    # dark as the air around it.
    h = w = 300
    r, c = np.indices((h, w))
    inside = (r - 150) ** 2 + (c - 150) ** 2 <= 120 ** 2
    grain = np.zeros((h, w), bool)
    pore = np.zeros((h, w), bool)
    for i in range(6):
        for j in range(6):
            cr, cc = 40 + 44 * i, 40 + 44 * j
            grain |= (r - cr) ** 2 + (c - cc) ** 2 <= 12 ** 2
            pore |= (r - cr - 22) ** 2 + (c - cc - 22) ** 2 <= 6 ** 2
    grey = np.where(inside, np.where(grain, 220, np.where(pore, 10, 130)), 10).astype(np.uint8)
    a = ia.analyze(grey, 1.0)
    r0, r1, c0, c1 = a.window
    assert inside[r0:r1, c0:c1].all()
    assert (r1 - r0) == (c1 - c0) and (r1 - r0) >= 2 * 120 / np.sqrt(2) - 4
    f = a.statistics["area_fractions"]
    win = (grain & inside)[r0:r1, c0:c1], (pore & inside)[r0:r1, c0:c1]
    assert f["grain"] == pytest.approx(win[0].mean()) and f["pore"] == pytest.approx(win[1].mean())


def test_analyze_image_command_writes_what_analyze_finds(synthetic, tmp_path):
    import json

    from PIL import Image

    from conftest import run_cli

    grey, _, _ = synthetic
    for k in range(2):
        Image.fromarray(np.roll(grey, 17 * k, axis=1)).save(tmp_path / f"s{k}.png")
    out = tmp_path / "real.json"
    proc = run_cli("analyze-image", str(tmp_path), "--pixel-um", "2", "--mask", "none", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(out.read_text())
    assert len(doc["images"]) == 2
    a = ia.analyze(grey, 2.0, specimen_mask="none")
    assert doc["images"][0]["area_fractions"] == a.statistics["area_fractions"]
    assert doc["images"][0]["sections"] == a.statistics["sections"]
    assert doc["area_fractions"]["grain"]["mean"] == pytest.approx(
        np.mean([r["area_fractions"]["grain"] for r in doc["images"]]))
    bad = run_cli("analyze-image", str(tmp_path / "none.png"), "--pixel-um", "2", "-o", str(tmp_path / "x.json"))
    assert bad.returncode == 2 and "none.png: no such file" in bad.stderr
    assert not (tmp_path / "x.json").exists()
