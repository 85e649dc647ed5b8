"""The section cut (vitrify.analysis.plane_cut) against analytic references: closed, consistently
oriented surfaces; enclosed volumes and cap areas of box-shaped regions."""

import numpy as np
import pytest

from vitrify import native
from vitrify.analysis import plane_cut
from vitrify.io.regions import REGION_BOND, REGION_GRAIN, REGION_PORE, tet_regions


def grid_mesh(n=6, size=6.0):
    """A cube of n^3 cells, each split into 6 tetrahedra (Kuhn), with face neighbours."""
    h = size / n
    idx = np.arange((n + 1) ** 3).reshape(n + 1, n + 1, n + 1)
    g = np.stack(np.meshgrid(*(np.arange(n + 1) * h,) * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    tets = []
    # The six tetrahedra around the main diagonal of each cube.
    perms = [(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)]
    for i in range(n):
        for j in range(n):
            for k in range(n):
                base = np.array([i, j, k])
                for p in perms:
                    v = [base.copy()]
                    cur = base.copy()
                    for ax in p:
                        cur = cur.copy()
                        cur[ax] += 1
                        v.append(cur)
                    tets.append([idx[tuple(x)] for x in v])
    tets = np.array(tets)
    # Face neighbours by matching sorted faces.
    faces = {}
    nb = -np.ones((len(tets), 4), dtype=np.int64)
    for t, tet in enumerate(tets):
        for k in range(4):
            f = tuple(sorted(np.delete(tet, k)))
            if f in faces:
                t2, k2 = faces.pop(f)
                nb[t, k], nb[t2, k2] = t2, t
            else:
                faces[f] = (t, k)
    return g.astype(float), tets, nb


def closed_and_oriented(surface, manifold=True):
    """Every directed edge a->b is matched by as many b->a: closed and consistently
    oriented. A union of tetrahedra (bond, pores) may touch itself along an edge, so
    its surface can be non-manifold there (four faces on one edge); grains cannot."""
    t = surface.triangles
    if len(t) == 0:
        return
    directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    n = int(directed.max()) + 1
    fwd, cf = np.unique(directed[:, 0] * n + directed[:, 1], return_counts=True)
    bwd, cb = np.unique(directed[:, 1] * n + directed[:, 0], return_counts=True)
    assert np.array_equal(fwd, bwd) and np.array_equal(cf, cb), "not closed, or inconsistently oriented"
    if manifold:
        assert cf.max() == 1, "an edge is used twice in the same direction"


def enclosed_volume(surface):
    v, t = surface.vertices, surface.triangles
    return np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum() / 6


def cap_area(surface):
    v, t = surface.vertices, surface.triangles[surface.cap]
    return 0.5 * np.linalg.norm(np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]), axis=1).sum()


@pytest.mark.parametrize("axis,position,keep_positive", [(0, 2.3, False), (1, 3.77, True), (2, 0.61, False)])
def test_box_region_cut_matches_closed_forms(axis, position, keep_positive):
    pts, tets, nb = grid_mesh()
    c = pts[tets].mean(axis=1)
    inner = np.all((c > 1.0) & (c < 5.0), axis=1)  # region 1 is the box [1, 5]^3
    region = np.where(inner, 1, 0)
    sec = plane_cut.cut(pts, tets, nb, region, np.zeros(len(tets)), axis, position, keep_positive, regions=(0, 1))
    for r, lo, hi in ((1, 1.0, 5.0), (0, 0.0, 6.0)):
        s = sec.surface.select(sec.surface.region == r)
        closed_and_oriented(s)
        kept = (hi - max(lo, position)) if keep_positive else (min(hi, position) - lo)
        kept = max(kept, 0.0)
        full = (hi - lo) ** 3 - (64.0 if r == 0 else 0.0)  # the pore region is the shell around [1, 5]^3
        if r == 1:
            assert enclosed_volume(s) == pytest.approx((hi - lo) ** 2 * kept, rel=1e-12)
            inside = lo < position < hi
            assert cap_area(s) == pytest.approx((hi - lo) ** 2 if inside else 0.0, abs=1e-12)
        else:
            box_kept = 36.0 * ((6.0 - position) if keep_positive else position)
            inner_kept = 16.0 * max(0.0, ((5.0 - max(1.0, position)) if keep_positive else (min(5.0, position) - 1.0)))
            assert enclosed_volume(s) == pytest.approx(box_kept - inner_kept, rel=1e-12)
            assert cap_area(s) == pytest.approx(36.0 - (16.0 if 1.0 < position < 5.0 else 0.0), rel=1e-12)
        del full


def test_caps_face_the_removed_side():
    pts, tets, nb = grid_mesh(4, 4.0)
    sec = plane_cut.cut(pts, tets, nb, np.ones(len(tets)), np.zeros(len(tets)), "z", 1.5, keep_positive=True,
                      regions=(1,))
    s = sec.surface
    v, t = s.vertices, s.triangles[s.cap]
    n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    assert np.all(n[:, 2] < 0) and np.allclose(v[t][..., 2], sec.position)


def test_plane_through_mesh_points_is_moved_off_them():
    pts, tets, nb = grid_mesh(4, 4.0)
    sec = plane_cut.cut(pts, tets, nb, np.ones(len(tets)), np.zeros(len(tets)), "x", 2.0, regions=(1,))
    assert sec.position != 2.0 and abs(sec.position - 2.0) < 1e-6 * 4.0
    closed_and_oriented(sec.surface)
    assert enclosed_volume(sec.surface) == pytest.approx(16.0 * sec.position, rel=1e-12)


@pytest.mark.parametrize("axis,position,message", [("w", 1.0, "section.axis"), ("x", 7.0, "section.position"),
                                                   ("y", -1.0, "section.position")])
def test_bad_plane_is_a_clear_error(axis, position, message):
    pts, tets, nb = grid_mesh(2, 6.0)
    with pytest.raises(plane_cut.SectionError, match=message):
        plane_cut.cut(pts, tets, nb, np.ones(len(tets)), np.zeros(len(tets)), axis, position)


def test_real_element_cut_is_closed_and_adds_up(small_result):
    r = small_result
    m = r.mesh
    region = tet_regions(np.asarray(m.grain), np.asarray(r.bond.cell_bridge))
    lo, hi = r.element.box
    mid = 0.5 * (lo[1] + hi[1]) + 0.123
    sec = plane_cut.cut(m.points, m.tets, m.neighbours, region, np.asarray(m.grain), "y", mid, regions=(0, 1, 2))
    total = 0.0
    for reg in (0, 1, 2):
        s = sec.surface.select(sec.surface.region == reg)
        closed_and_oriented(s, manifold=reg == REGION_GRAIN)
        total += enclosed_volume(s)
    area = (hi[0] - lo[0]) * (hi[2] - lo[2])
    assert cap_area(sec.surface) == pytest.approx(area, rel=1e-9)
    assert total == pytest.approx(area * (sec.position - lo[1]), rel=1e-9)


def test_region_boundary_matches_the_native_bond_surface(small_result):
    r = small_result
    m = r.mesh
    region = tet_regions(np.asarray(m.grain), np.asarray(r.bond.cell_bridge))
    b = plane_cut.boundary(m.points, m.tets, m.neighbours, region, np.asarray(r.bond.cell_bridge), REGION_BOND)
    closed_and_oriented(b, manifold=False)
    v, t, ids = native.load().bond_surface(m, r.bond.cell_bridge)
    v, t = np.asarray(v), np.asarray(t)

    def area(vv, tt):
        return 0.5 * np.linalg.norm(np.cross(vv[tt[:, 1]] - vv[tt[:, 0]], vv[tt[:, 2]] - vv[tt[:, 0]]), axis=1).sum()

    assert len(b.triangles) == len(t)
    assert area(b.vertices, b.triangles) == pytest.approx(area(v, t), rel=1e-12)
    p = np.asarray(m.points)[np.asarray(m.tets)]
    vol = np.abs(np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])) / 6
    assert enclosed_volume(b) == pytest.approx(vol[np.asarray(r.bond.cell_bridge) >= 0].sum(), rel=1e-9)
    assert set(np.unique(b.other)) <= {-1, REGION_PORE, REGION_GRAIN}
