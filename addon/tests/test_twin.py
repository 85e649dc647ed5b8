"""The digital twin's estimate on synthetic volumes with known answers, its
Miles-Lantuejoul minus-sampling weights, and the spec it derives."""

import json

import numpy as np
import pytest

from conftest import run_cli
from vitrify.analysis import twin
from vitrify.native import load
from vitrify.analysis.sections import over_sections

R = 5          # sphere radius, voxels
PITCH = 16     # lattice spacing, voxels
SHAPE = (40, 64, 64)


def _ball(r):
    z, y, x = np.mgrid[-r - 2:r + 3, -r - 2:r + 3, -r - 2:r + 3]
    return x * x + y * y + z * z <= r * r


def _synthetic(seed=0, pitch=PITCH, shell=2, bond_share=1.0):
    """Spheres of radius R (grey 200) with bond shells 2 voxels thick (120) on a
    lattice in pores (60), with noise of +-10; the lattice is shifted so that the
    first layer is cut by the z = 0 face. Returns the volume, the phase masks and the
    centres of the wholly inside spheres."""
    grain = np.zeros(SHAPE, bool)
    bond = np.zeros(SHAPE, bool)
    inside = []
    zc = [-3 + pitch * k for k in range(SHAPE[0] // pitch + 2)]
    for z in zc:
        for y in range(8, 64, pitch):
            for x in range(8, 64, pitch):
                for mask, r in ((bond, R + shell), (grain, R)):
                    z0, z1 = max(z - r, 0), min(z + r + 1, SHAPE[0])
                    if z1 <= z0:
                        continue
                    zz, yy, xx = np.mgrid[z0:z1, max(y - r, 0):min(y + r + 1, 64), max(x - r, 0):min(x + r + 1, 64)]
                    mask[zz, yy, xx] |= (zz - z) ** 2 + (yy - y) ** 2 + (xx - x) ** 2 <= r * r
                if R <= z < SHAPE[0] - R:
                    inside.append((z, y, x))
    bond &= ~grain
    rng = np.random.default_rng(seed)
    if bond_share < 1.0:
        bond &= rng.random(SHAPE) < bond_share
    vol = np.where(grain, 200, np.where(bond, 120, 60)) + rng.integers(-10, 11, SHAPE)
    return vol.astype(np.uint8), grain, bond, inside


def test_fractions_grains_and_weights_of_a_known_volume():
    vol, grain, bond, inside = _synthetic()
    e = twin.estimate(vol, 2.0, specimen_mask="none", min_voxels=27)
    # Multi-level Otsu finds the gaps between the three noisy classes: exact fractions.
    assert 70 <= e["thresholds"][0] < 110 and 130 <= e["thresholds"][1] < 190
    assert e["volume_fractions"]["grain"] == pytest.approx(grain.mean(), abs=1e-15)
    assert e["volume_fractions"]["bond"] == pytest.approx(bond.mean(), abs=1e-12)
    g = e["grains"]
    # The cut first layer (centres at z = -3) and the specks it leaves are dropped.
    assert g["count"] == len(inside) == 32
    v = _ball(R).sum() * 2.0**3
    assert g["mean_volume_um3"] == pytest.approx(v, rel=1e-12)
    assert g["mean_equivalent_diameter_um"] == pytest.approx(np.cbrt(6 * v / np.pi), rel=1e-12)
    assert g["equivalent_diameter_relative_sd"] == pytest.approx(0.0, abs=1e-12)
    # Without a specimen mask only the faces' voxels exclude a grain: W = L - 2.
    h = 2 * R + 1
    expected_w = (38 / (38 - h + 1)) * (62 / (62 - h + 1)) ** 2
    assert g["weights"] == pytest.approx([expected_w] * 32, rel=1e-12)


def test_weights_count_the_placements_at_which_segment_keeps_a_grain():
    # The weights' denominators against the exclusion rule itself: one ball slid
    # across a box-shaped specimen (air around it in x and y, none in z), counting the
    # positions at which the segmentation keeps it. Along every axis the count must
    # be the W - h + 1 of the weight, W the specimen's extent less the margin.
    from vitrify.ct import segment

    shape, lo, hi, r = (30, 40, 40), 5, 35, 3  # the ball's extent is 2r + 1 = 7
    kept = []
    for axis in range(3):
        n = 0
        span = shape[axis] if axis == 0 else hi - lo
        for c in range(-r, span + r):
            vol = np.full(shape, 10, np.uint8)
            vol[:, lo:hi, lo:hi] = 60
            centre = [15, 20, 20]
            centre[axis] = c if axis == 0 else lo + c
            z, y, x = (np.indices(shape) - np.array(centre)[:, None, None, None])
            vol[(z * z + y * y + x * x <= r * r)] = 200
            vol[:, :lo, :] = vol[:, hi:, :] = 10  # air stays air
            vol[:, :, :lo] = vol[:, :, hi:] = 10
            seg = segment.segment(vol, segment.SegmentOptions(threshold=100, min_voxels=1))
            n += seg.n
        kept.append(n)
    e_vol = np.full(shape, 10, np.uint8)
    e_vol[:, lo:hi, lo:hi] = 60
    e_vol[((np.indices(shape) - np.array([15, 20, 20])[:, None, None, None]) ** 2).sum(axis=0) <= r * r] = 200
    e = twin.estimate(e_vol, 1.0, thresholds=(30, 100), min_voxels=1)
    (w,) = e["grains"]["weights"]
    windows = [shape[0] - 4, hi - lo - 4, hi - lo - 4]  # margin 2 on both sides
    assert kept == [W - 7 + 1 for W in windows]
    assert w == pytest.approx(np.prod([W / k for W, k in zip(windows, kept)]), rel=1e-12)


def test_minus_sampling_weights_undo_the_loss_of_large_grains():
    # Grains of two sizes, equally many, placed at random in and around a window:
    # those wholly inside under-represent the large ones; the weights restore 50 %.
    rng = np.random.default_rng(3)
    L = np.array([60.0, 60.0, 60.0])
    n = 200_000
    h = np.where(rng.random(n) < 0.5, 4.0, 24.0)[:, None] * np.ones(3)
    lo = rng.uniform(-30.0, 60.0, (n, 3))  # lower corners over a region larger than the window
    whole = ((lo >= 0) & (lo + h <= L)).all(axis=1)
    big = h[whole, 0] > 10
    w = twin.minus_sampling_weights(h[whole], L)
    assert big.mean() < 0.25                                   # without weights: badly biased
    assert (w * big).sum() / w.sum() == pytest.approx(0.5, abs=0.01)
    assert twin.minus_sampling_weights(np.array([[60.0, 1.0, 1.0]]), L)[0] == np.inf


def test_real_slices_measured_with_the_3d_labels():
    vol, grain, bond, inside = _synthetic()
    e = twin.estimate(vol, 2.0, specimen_mask="none", keep_labels=True)
    rows = twin.volume_sections(vol, e)
    assert len(rows) == SHAPE[0]
    for z, r in enumerate(rows):
        assert r["area_fractions"]["grain"] == pytest.approx(grain[z].mean(), abs=1e-15)
        assert r["area_fractions"]["bond"] == pytest.approx(bond[z].mean(), abs=1e-12)
    s = over_sections(rows)
    assert s["area_fractions"]["grain"]["mean"] == pytest.approx(grain.mean(), abs=1e-15)
    # Slice z = 13 passes through the centres of the second layer: 16 disks of radius R
    # on a 16-voxel square lattice (each one section, 32 um apart at 2 um voxels).
    r8 = rows[13]
    assert r8["sections"] == 16
    assert r8["nearest_neighbour_um"]["mean"] == pytest.approx(PITCH * 2.0, rel=1e-9)
    with pytest.raises(twin.TwinError, match="keep_labels"):
        twin.volume_sections(vol, twin.estimate(vol, 2.0, specimen_mask="none"))


def test_twin_spec_matches_fractions_and_mean_grain_volume():
    vol, *_ = _synthetic()
    e = twin.estimate(vol, 2.0, specimen_mask="none")
    e["grains"]["equivalent_diameter_relative_sd"] = 0.2  # spheres have none; grains need some
    native = load()
    spec = twin.twin_spec(e, "convex", native, in_box=60, seed=4)
    assert spec["grains"]["volume_fraction"] == pytest.approx(e["volume_fractions"]["grain"], abs=1e-4)
    assert spec["bond"]["volume_fraction"] == pytest.approx(e["volume_fractions"]["bond"], abs=1e-4)
    assert spec["grains"]["size_spread"] == 0.2 and spec["grains"]["count"] == 120
    from vitrify.pipeline.params import grain_params

    grains = native.make_grains(grain_params(spec, native), spec["seed"])
    # size_um is written to 6 digits: the mean volume matches to 3 x 5e-6.
    v = np.mean([g.volume for g in grains])
    assert v == pytest.approx(e["grains"]["mean_volume_um3"], rel=1.5e-5)
    box = spec["element"]["size_um"]
    assert box**3 * e["volume_fractions"]["grain"] / v == pytest.approx(60, rel=3e-5)
    with pytest.raises(twin.TwinError, match="source"):
        twin.twin_spec(e, "sand", native)


def test_twin_command_writes_estimate_specs_and_real_sections(tmp_path):
    from PIL import Image

    vol, grain, *_ = _synthetic()
    slices = tmp_path / "slices"
    slices.mkdir()
    for z in range(SHAPE[0]):
        Image.fromarray(vol[z]).save(slices / f"s{z:03d}.png")
    out = tmp_path / "twin"
    out.mkdir()
    (out / "ct.toml").write_text("# from an earlier run with --grains both\n")
    (out / "estimate.json").write_text('{"volume_fractions": {}, "grains": {}, "voxel_size_um": 2}\n')  # its marker
    proc = run_cli("twin", str(slices), "--voxel-um", "2", "--mask", "none", "--grains", "convex",
                   "--in-box", "40", "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    est = json.loads((out / "estimate.json").read_text())
    assert est["volume_fractions"]["grain"] == pytest.approx(grain.mean(), abs=1e-15)
    real = json.loads((out / "real_3d_labels.json").read_text())
    assert len(real["images"]) == SHAPE[0]
    assert real["area_fractions"]["grain"]["mean"] == pytest.approx(grain.mean(), abs=1e-15)
    assert (out / "convex.toml").is_file() and (out / "sizes.png").is_file()
    assert not (out / "ct.toml").exists()
    check = run_cli("spec", str(out / "convex.toml"))
    assert check.returncode == 0, check.stderr
    nan = run_cli("twin", str(slices), "--voxel-um", "2", "--min-area-um2", "nan", "-o", str(tmp_path / "bad"))
    assert nan.returncode == 2 and "--min-area-um2" in nan.stderr
    bad = run_cli("twin", str(slices), "--voxel-um", "0", "-o", str(tmp_path / "bad"))
    assert bad.returncode == 2 and "voxel" in bad.stderr and not (tmp_path / "bad" / "estimate.json").exists()


def test_digital_twin_script_end_to_end(tmp_path):
    # The whole chain on the synthetic volume: estimate, a convex twin, its cuts, and
    # both reports; the summary's numbers are those of the files it summarises.
    import os
    import subprocess
    import sys

    from PIL import Image

    vol, grain, *_ = _synthetic(pitch=12, shell=1, bond_share=0.4)  # denser, less bond: bridges reach it
    slices = tmp_path / "slices"
    slices.mkdir()
    for z in range(SHAPE[0]):
        Image.fromarray(vol[z]).save(slices / f"s{z:03d}.png")
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, os.path.join(root, "scripts", "digital_twin.py"), "--volume", str(slices),
                           "--voxel-um", "2", "--mask", "none", "--grains", "convex", "--in-box", "12",
                           "--sections", "3", "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    model = json.loads((out / "convex" / "sections" / "sections.json").read_text())
    real = json.loads((out / "twin" / "real_3d_labels.json").read_text())
    assert summary["means"]["convex twin"]["grain"]["mean"] == model["area_fractions"]["grain"]["mean"]
    assert summary["means"]["real (3D labels)"]["grain"]["mean"] == pytest.approx(grain.mean(), abs=1e-15)
    assert summary["min_section_area_um2"] == 36.0 and model["sections"][0]["statistics"]["min_section_area_um2"] == 36.0
    assert real["images"][0]["min_section_area_um2"] == 36.0
    for side in ("real_3d", "real_2d"):
        page = (out / f"convex_vs_{side}.html").read_text()
        assert "differ in" not in page  # same pixel size and detection limit on both sides
        assert set(summary["ks_distance"][f"convex vs {side}"]) >= {"equivalent_diameter_um", "gap_um"}
    assert (out / "cuts.png").is_file() and (out / "diameters.png").is_file()
    # The 2D analysis ran at the volume's thresholds.
    est = json.loads((out / "twin" / "estimate.json").read_text())
    real_2d = json.loads((out / "real_2d.json").read_text())
    assert all(r["thresholds"] == est["thresholds"] for r in real_2d["images"])
    # --reuse redoes only the comparison, to the same numbers.
    again = subprocess.run([sys.executable, os.path.join(root, "scripts", "digital_twin.py"), "--volume", str(slices),
                            "--voxel-um", "2", "--mask", "none", "--grains", "convex", "--in-box", "12",
                            "--sections", "3", "--out", str(out), "--reuse"], capture_output=True, text=True)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "$ vitrify generate" not in again.stdout and "$ vitrify compare" in again.stdout
    assert json.loads((out / "summary.json").read_text())["means"] == summary["means"]
    # A failing step: a clear message, and no summary left that would look current.
    bad = subprocess.run([sys.executable, os.path.join(root, "scripts", "digital_twin.py"), "--volume",
                          str(tmp_path / "missing"), "--voxel-um", "2", "--out", str(out)], capture_output=True, text=True)
    assert bad.returncode == 1 and "no summary written" in bad.stderr and "Traceback" not in bad.stderr
    assert not (out / "summary.json").exists()
    report = json.loads((out / "convex" / "report.json").read_text())
    assert report["grain_volume_fraction"] == pytest.approx(grain.mean(), abs=2e-4)
