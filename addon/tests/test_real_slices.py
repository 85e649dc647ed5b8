"""The shared CT stack's real slices through the command line (Fig. 17, real side): the 2D
analysis of `vitrify analyze-image` against the slices measured with the 3D grain
labels of `vitrify twin`, two independent ways of finding the grain sections."""

import json
import os

import numpy as np
import pytest

from conftest import run_cli
from vitrify.spec import presets

SLICES = os.path.join(presets.shared_data(), "ct-bonded-sand", "slices")
pytestmark = pytest.mark.skipif(not os.path.isdir(SLICES), reason=f"shared data not found at {SLICES} "
                                "(set VITRIFY_SHARED_DATA)")


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """Slices 91-120 (links): the twin's estimate and 3D-labelled sections, and the
    2D analysis at the twin's thresholds, both with a 9-pixel detection limit."""
    root = tmp_path_factory.mktemp("real30")
    folder = root / "slices"
    folder.mkdir()
    for i in range(91, 121):
        os.symlink(os.path.join(SLICES, f"CT{i:03d}.png"), folder / f"CT{i:03d}.png")
    tw = run_cli("twin", str(folder), "--voxel-um", "15", "--min-area-um2", "2025", "--grains", "convex",
                 "-o", str(root / "twin"))
    assert tw.returncode == 0, tw.stderr
    est = json.loads((root / "twin" / "estimate.json").read_text())
    t1, t2 = est["thresholds"]
    ai = run_cli("analyze-image", str(folder), "--pixel-um", "15", "--thresholds", str(t1), str(t2),
                 "--min-area-um2", "2025", "-o", str(root / "real_2d.json"))
    assert ai.returncode == 0, ai.stderr
    return (est, json.loads((root / "twin" / "real_3d_labels.json").read_text()),
            json.loads((root / "real_2d.json").read_text()))


def test_2d_and_3d_measurements_of_the_real_slices_agree(measured):
    est, by3d, by2d = measured
    assert len(by3d["images"]) == len(by2d["images"]) == 30
    # Same thresholds and, on these slices, the same square window (the specimen is
    # the same in every slice): the fractions of each slice are the same.
    for a, b in zip(by3d["images"], by2d["images"]):
        assert a["window_rows_cols"] == b["window_rows_cols"]
        for k in ("grain", "bond", "pore"):
            assert a["area_fractions"][k] == pytest.approx(b["area_fractions"][k], abs=1e-12)
    # Grain sections split by a 2D watershed of each slice, or taken from the 3D
    # watershed: the same number per mm^2 and the same sizes, to a few per cent
    # (measured: N_A 8.73 against 8.63, diameters 233 against 234 um, neighbours 217
    # against 223 um; without the detection limit N_A is 40 % higher).
    assert by2d["grains_per_mm2"]["mean"] == pytest.approx(by3d["grains_per_mm2"]["mean"], rel=0.05)
    for key in ("equivalent_diameter_um", "nearest_neighbour_um"):
        assert by2d[key]["mean"] == pytest.approx(by3d[key]["mean"], rel=0.05), key
    # And the real stack is what docs/sections.md describes: about half grain.
    assert 0.49 < est["volume_fractions"]["grain"] < 0.54

