"""Structure cuts (issue 6, first part): label images from the tetrahedral mesh,
exact on a known grain, Delesse on a generated element, and the `vitrify section`
command."""

import json

import numpy as np
import pytest
from PIL import Image

from conftest import run_cli
from vitrify import structure_cut as sc
from vitrify.section import SectionError, tet_regions
from vitrify.vtu import read_vtu


def kuhn_grid(n):
    """A box [0, n]^3 of unit cubes, each split into 6 tetrahedra (Kuhn)."""
    g = np.arange(n + 1)
    pts = np.array(np.meshgrid(g, g, g, indexing="ij"), float).reshape(3, -1).T
    vid = lambda i, j, k: (i * (n + 1) + j) * (n + 1) + k  # noqa: E731
    tets = []
    paths = [(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)]
    for i in range(n):
        for j in range(n):
            for k in range(n):
                for p in paths:
                    c = [i, j, k]
                    corner = [vid(*c)]
                    for ax in p:
                        c[ax] += 1
                        corner.append(vid(*c))
                    tets.append(corner)
    return pts, np.array(tets)


def test_a_cube_grain_and_a_bond_slab_come_out_exactly():
    pts, tets = kuhn_grid(10)
    cen = pts[tets].mean(axis=1)
    grain = np.all((cen > 2) & (cen < 6), axis=1)            # a 4-cube grain
    bond = ~grain & (cen[:, 0] > 6) & (cen[:, 0] < 7) & np.all((cen[:, 1:] > 2) & (cen[:, 1:] < 6), axis=1)
    region = np.where(grain, 1, np.where(bond, 2, 0))
    gid = np.where(grain, 7, -1)
    im = sc.section_image(pts, tets, region, gid, "z", 4.3, 0.5)
    assert im.region.shape == (20, 20)
    f = im.area_fractions()
    assert f["grain"] == 16 / 100 and f["bond"] == 4 / 100 and f["pore"] == 80 / 100
    assert set(np.unique(im.grain)) == {-1, 7}
    assert np.array_equal(im.grain == 7, im.region == 1)
    # Row 0 is the top (largest y): the grain spans rows for y in (2, 6).
    rows = np.nonzero((im.region == 1).any(axis=1))[0]
    assert rows.min() == 8 and rows.max() == 15
    # Not through the grain: all pore.
    assert sc.section_image(pts, tets, region, gid, "x", 8.5, 0.5).area_fractions()["pore"] == 1.0


def test_bad_planes_and_pixels_are_clear_errors():
    pts, tets = kuhn_grid(2)
    r = np.zeros(len(tets), int)
    with pytest.raises(SectionError, match="section.axis"):
        sc.section_image(pts, tets, r, r - 1, "w", 1.0, 0.5)
    with pytest.raises(SectionError, match="section.position: must lie inside"):
        sc.section_image(pts, tets, r, r - 1, "x", 2.0, 0.5)
    with pytest.raises(SectionError, match="section.pixel_um"):
        sc.section_image(pts, tets, r, r - 1, "x", 1.0, 5.0)
    with pytest.raises(SectionError, match="section.random"):
        sc.random_planes(0, (0, 0, 0), (1, 1, 1), 1)


def test_delesse_20_random_sections_estimate_the_volume_fractions(paper_run):
    pts, tets, cells = read_vtu(str(paper_run / "element.vtu"))
    region = tet_regions(cells["grain_id"], cells["bridge_id"])
    a = pts[tets[:, 0]]
    vol = np.abs(np.einsum("ij,ij->i", pts[tets[:, 1]] - a, np.cross(pts[tets[:, 2]] - a, pts[tets[:, 3]] - a))) / 6
    planes = sc.random_planes(20, pts.min(axis=0), pts.max(axis=0), 1)
    assert planes == sc.random_planes(20, pts.min(axis=0), pts.max(axis=0), 1)  # seeded
    fr = [sc.section_image(pts, tets, region, cells["grain_id"], ax, pos, 1.0).area_fractions() for ax, pos in planes]
    for name, r in (("grain", 1), ("bond", 2)):
        assert abs(np.mean([f[name] for f in fr]) - vol[region == r].sum() / vol.sum()) < 0.01, name


def test_section_command_writes_images_and_json_that_agree(paper_run):
    proc = run_cli("section", str(paper_run), "--random", "3", "--pixel-um", "1.0")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((paper_run / "sections" / "sections.json").read_text())
    assert len(doc["sections"]) == 3
    for s in doc["sections"]:
        grey = np.asarray(Image.open(paper_run / "sections" / s["image"]))
        ids = np.asarray(Image.open(paper_run / "sections" / s["ids"]))
        assert grey.shape == tuple(s["pixels"]) == ids.shape
        assert np.mean(grey == 160) == pytest.approx(s["area_fractions"]["grain"], abs=1e-12)
        assert np.mean(grey == 0) == pytest.approx(s["area_fractions"]["bond"], abs=1e-12)
        assert np.array_equal(ids > 0, grey == 160)
    means = [np.mean([s["area_fractions"][k] for s in doc["sections"]]) for k in ("grain", "bond", "pore")]
    assert [doc["area_fractions"][k]["mean"] for k in ("grain", "bond", "pore")] == pytest.approx(means)
    bad = run_cli("section", str(paper_run), "--axis", "x", "--at", "500")
    assert bad.returncode == 2 and "section.position" in bad.stderr
