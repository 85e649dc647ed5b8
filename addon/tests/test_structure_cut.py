"""Structure cuts (the modelled side of Fig. 17): label images from the tetrahedral mesh,
exact on a known grain, Delesse on a generated element, and the `vitrify section`
command."""

import json

import numpy as np
import pytest
from PIL import Image

from conftest import run_cli
from vitrify.analysis import sections as sc
from vitrify.analysis.plane_cut import SectionError
from vitrify.io.regions import tet_regions
from vitrify.io.vtu import read_vtu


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
    # Delesse: the mean area fraction estimates the volume fraction, within three
    # standard errors of the 20 sections' mean (and 0.02 at most).
    for name, r in (("grain", 1), ("bond", 2)):
        f = np.array([x[name] for x in fr])
        se = f.std(ddof=1) / np.sqrt(len(f))
        assert abs(f.mean() - vol[region == r].sum() / vol.sum()) < min(3 * se, 0.02), (name, f.mean(), se)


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
    na = [s["statistics"]["grains_per_mm2"] for s in doc["sections"]]
    assert doc["grains_per_mm2"]["mean"] == pytest.approx(np.mean(na))
    pooled = np.concatenate([s["statistics"]["equivalent_diameter_um"]["values"] for s in doc["sections"]])
    d = doc["equivalent_diameter_um"]
    assert d["mean"] == pytest.approx(pooled.mean(), rel=1e-12) and d["n"] == len(pooled)
    assert d["ci95"][0] < d["mean"] < d["ci95"][1]
    assert all(s["statistics"]["sections"] > 0 for s in doc["sections"])
    assert all(s["statistics"]["bond_contacts"]["n"] == s["statistics"]["sections"] for s in doc["sections"])
    bad = run_cli("section", str(paper_run), "--axis", "x", "--at", "500")
    assert bad.returncode == 2 and "section.position" in bad.stderr


def test_statistics_of_disks_on_a_square_lattice():
    # Spheres of radius 3 um on a cubic lattice of spacing 10 um, cut through their
    # centres: disks of radius 3 on a square lattice. N_A = 1/a^2, nearest neighbours
    # at a, gaps a - 2r (less half a pixel's sampling on each side), areas pi r^2.
    a, r, p, n = 10.0, 3.0, 0.1, 6
    size = int(round(n * a / p))
    c = (np.arange(size) + 0.5) * p
    x, y = np.meshgrid(c, c)
    gid = np.full((size, size), -1, np.int32)
    for i in range(n):
        for j in range(n):
            gid[(x - (i + 0.5) * a) ** 2 + (y - (j + 0.5) * a) ** 2 <= r * r] = i * n + j
    im = sc.SectionImage(2, 0.0, p, (0.0, 0.0), np.where(gid >= 0, 1, 0).astype(np.uint8), gid)
    s = sc.section_statistics(im)
    assert s["sections"] == n * n
    assert s["grains_per_mm2"] == pytest.approx(1 / (a * a) * 1e6)
    assert s["section_area_um2"]["mean"] == pytest.approx(np.pi * r * r, rel=0.01)
    assert s["equivalent_diameter_um"]["mean"] == pytest.approx(2 * r, rel=0.005)
    assert s["nearest_neighbour_um"]["n"] == (n - 0) ** 2  # no disk touches the border
    assert s["nearest_neighbour_um"]["mean"] == pytest.approx(a, abs=1e-9)
    assert s["gap_um"]["mean"] == pytest.approx(a - 2 * r, abs=2 * p)
    assert s["area_fractions"]["grain"] == pytest.approx(np.pi * r * r / (a * a), rel=0.01)
    # Specks of a few pixels between the disks (noise in a real image) are sections
    # too; a detection limit between their area and the disks' leaves them out of the
    # statistics, and only of those.
    specked = gid.copy()
    for k, (i, j) in enumerate([(99, 99), (199, 299), (399, 499), (499, 99)]):
        specked[i:i + 2, j:j + 2] = n * n + k
    im2 = sc.SectionImage(2, 0.0, p, (0.0, 0.0), np.where(specked >= 0, 1, 0).astype(np.uint8), specked)
    raw = sc.section_statistics(im2)
    assert raw["sections"] == n * n + 4 and raw["nearest_neighbour_um"]["mean"] < a
    assert raw["grains_per_mm2"] > s["grains_per_mm2"] and raw["gap_um"]["mean"] < s["gap_um"]["mean"]
    assert raw["section_area_um2"]["mean"] < s["section_area_um2"]["mean"]
    lim = sc.section_statistics(im2, min_area_um2=1.0)  # specks 0.04 um^2, disks 28 um^2
    assert lim["area_fractions"] == raw["area_fractions"] and lim["min_section_area_um2"] == 1.0
    for key in ("sections", "grains_per_mm2", "section_area_um2", "nearest_neighbour_um", "gap_um"):
        assert lim[key] == s[key], key


def test_counting_frame_drops_sections_on_the_right_and_bottom_borders():
    gid = np.full((10, 10), -1, np.int32)
    gid[0:2, 4:6] = 0    # top border: counted
    gid[4:6, 8:10] = 1   # right border: not counted
    gid[8:10, 4:6] = 2   # bottom border: not counted
    gid[4:6, 0:2] = 3    # left border: counted
    gid[4:6, 4:6] = 4    # inside: counted
    im = sc.SectionImage(2, 0.0, 1.0, (0.0, 0.0), np.where(gid >= 0, 1, 0).astype(np.uint8), gid)
    s = sc.section_statistics(im)
    assert s["sections"] == 5
    assert s["grains_per_mm2"] == pytest.approx(3 / 100 * 1e6)
    assert s["nearest_neighbour_um"]["n"] == 1  # only the inner square


def test_bond_contacts_count_the_bridges_touching_each_section():
    gid = np.full((10, 20), -1, np.int32)
    gid[3:7, 2:6] = 0
    gid[3:7, 12:16] = 1
    bridge = np.full_like(gid, -1)
    bridge[4:6, 6:12] = 5     # joins the two grains
    bridge[7:9, 13:15] = 8    # below grain 1 only
    bridge[0:2, 0:2] = 9      # touches nothing
    region = np.where(gid >= 0, 1, np.where(bridge >= 0, 2, 0)).astype(np.uint8)
    im = sc.SectionImage(2, 0.0, 1.0, (0.0, 0.0), region, gid, bridge)
    s = sc.section_statistics(im)
    assert s["bond_contacts"]["values"] == [1.0, 2.0]
    assert sc.section_statistics(sc.SectionImage(2, 0.0, 1.0, (0.0, 0.0), region, gid))["bond_contacts"] is None


def test_pooled_mean_over_sections_by_hand():
    rows = [{"gap_um": {"values": [1.0, 2.0, 3.0]}}, {"gap_um": {"values": [5.0]}},
            {"gap_um": {"values": [4.0, 4.0]}}, {"gap_um": None}, {"gap_um": {"values": []}}]
    s = sc.pooled_mean_ci(rows, "gap_um")
    mean = 19.0 / 6.0  # (1 + 2 + 3 + 5 + 4 + 4) / 6
    # Section means 2, 5, 4 with weights n_i / n_bar = 1.5, 0.5, 1.
    se = np.sqrt((1.5**2 * (2 - mean) ** 2 + 0.5**2 * (5 - mean) ** 2 + 1.0 * (4 - mean) ** 2) / (3 * 2))
    assert s["n"] == 6 and s["sections"] == 3
    assert s["mean"] == pytest.approx(mean, rel=1e-14)
    assert s["ci95"] == pytest.approx([mean - 1.96 * se, mean + 1.96 * se], rel=1e-14)
    assert sc.pooled_mean_ci([{"gap_um": None}], "gap_um") is None


def test_intervals_across_sections_cover_the_true_mean_95_percent_of_the_time():
    # 400 repeated studies of 20 sections each. Every section has its own random
    # level (sections differ, as planes through a structure do) and a random number
    # of values; the intervals must cover the true mean about 95 % of the time (the
    # binomial 99.9 % range for 400 trials is 0.93-0.97; the normal approximation
    # with 20 sections runs slightly low). Intervals that took the values as
    # independent would cover only about 71 %.
    rng = np.random.default_rng(7)
    covered_pooled = covered_mean = covered_naive = 0
    for _ in range(400):
        rows = []
        for _ in range(20):
            level = 10.0 + rng.normal(0.0, 1.0)
            n = int(rng.integers(5, 40))
            rows.append({"gap_um": {"values": (level + rng.normal(0.0, 3.0, n)).tolist()},
                         "area_fractions": {"grain": 0.4 + rng.normal(0, 0.02), "bond": 0.2, "pore": 0.4},
                         "grains_per_mm2": 100.0})
        s = sc.over_sections(rows)
        lo, hi = s["gap_um"]["ci95"]
        covered_pooled += lo <= 10.0 <= hi
        v = np.concatenate([r["gap_um"]["values"] for r in rows])
        half = 1.96 * v.std(ddof=1) / np.sqrt(len(v))
        covered_naive += v.mean() - half <= 10.0 <= v.mean() + half
        lo, hi = s["area_fractions"]["grain"]["ci95"]
        covered_mean += lo <= 0.4 <= hi
    assert 0.91 <= covered_pooled / 400 <= 0.975
    assert 0.91 <= covered_mean / 400 <= 0.975
    assert covered_naive / 400 < 0.8


def test_gaps_equal_the_direct_nearest_foreign_pixel_search():
    # Random disks and squares, plus one small section far from all others (its 24
    # nearest outline pixels are all its own: the fallback path). The fast gaps must
    # equal a brute-force search over every pair of outline pixels.
    rng = np.random.default_rng(5)
    gid = np.full((300, 300), -1, np.int32)
    r, c = np.indices(gid.shape)
    for k in range(40):
        cr, cc, rad = rng.uniform(10, 140), rng.uniform(10, 290), rng.uniform(2, 9)
        gid[(r - cr) ** 2 + (c - cc) ** 2 <= rad * rad] = k
    gid[250:262, 140:152] = 40  # alone in the lower half
    im = sc.SectionImage(2, 0.0, 1.0, (0.0, 0.0), np.where(gid >= 0, 1, 0).astype(np.uint8), gid)
    s = sc.section_statistics(im)
    secs, piece = sc.grain_sections(gid, 1.0)
    pad = np.pad(piece, 1, constant_values=-1)
    core = pad[1:-1, 1:-1]
    edge = (core >= 0) & ((pad[:-2, 1:-1] != core) | (pad[2:, 1:-1] != core) |
                          (pad[1:-1, :-2] != core) | (pad[1:-1, 2:] != core))
    rr, cc = np.nonzero(edge)
    xy = np.stack([cc + 0.5, rr + 0.5], axis=1)
    owner = core[rr, cc]
    dist = np.sqrt(((xy[:, None, :] - xy[None, :, :]) ** 2).sum(axis=2))
    expected = [float(dist[owner == i][:, owner != i].min()) for i, sec in enumerate(secs) if not sec["touches"]]
    assert s["gap_um"]["values"] == expected
    # Both paths run: most sections are settled by the shared tree, the lone square
    # (and a few isolated small disks) by the fallback's tree without their pixels.
    from scipy.spatial import cKDTree

    built = []

    class Counting(cKDTree):
        def __init__(self, data):
            built.append(len(data))
            super().__init__(data)

    inner = [i for i, sec in enumerate(secs) if not sec["touches"]]
    assert sc._gaps(xy, owner, inner, Counting) == expected
    alone = next(i for i, sec in enumerate(secs) if sec["grain"] == 40)
    assert built[0] == len(xy) and 2 <= len(built) <= len(inner) // 2
    assert len(xy) - int((owner == alone).sum()) in built[1:]
