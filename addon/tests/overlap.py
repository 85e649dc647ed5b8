"""An independent check that posed grains do not overlap, in plain NumPy: it shares no
code with the packer's collision tests (GJK, sphere trees, exact triangle distances).

Two closed surfaces overlap when an edge of one crosses a triangle of the other, or
when one lies wholly inside the other (then no edge crosses, and a vertex of the inner
one has winding number 1 with respect to the outer one)."""

from __future__ import annotations

import numpy as np


def posed(grain, rotation, translation) -> np.ndarray:
    """World vertices of a grain: rotation @ local + translation."""
    return np.asarray(grain.vertices) @ np.asarray(rotation).T + np.asarray(translation)


def posed_meshes(grains, packing, ids=None) -> list[tuple[np.ndarray, np.ndarray]]:
    """(world vertices, triangles) of every posed grain, or of those whose id is in
    ``ids`` (e.g. the grains of an element), for overlapping_pairs."""
    return [(posed(g, r, t), np.asarray(g.triangles))
            for g, r, t in zip(grains, packing.rotations, packing.translations) if ids is None or g.id in ids]


def _edges(tris: np.ndarray) -> np.ndarray:
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def _edges_cross_triangles(v_e, edges, v_t, tris, chunk=256) -> bool:
    """Whether any segment crosses any triangle (Moller-Trumbore, both ends inclusive)."""
    a, b, c = v_t[tris[:, 0]], v_t[tris[:, 1]], v_t[tris[:, 2]]
    e1, e2 = b - a, c - a
    for s in range(0, len(edges), chunk):
        p0 = v_e[edges[s:s + chunk, 0]][:, None, :]
        d = v_e[edges[s:s + chunk, 1]][:, None, :] - p0
        h = np.cross(d, e2[None])
        det = np.einsum("ijk,jk->ij", h, e1)
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        sv = p0 - a[None]
        u = np.einsum("ijk,ijk->ij", sv, h) * inv
        q = np.cross(sv, e1[None])
        v = np.einsum("ijk,ijk->ij", np.broadcast_to(d, q.shape), q) * inv
        t = np.einsum("ijk,jk->ij", q, e2) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)
        if hit.any():
            return True
    return False


def winding_number(point: np.ndarray, verts: np.ndarray, tris: np.ndarray) -> float:
    """Generalized winding number of a closed, outward-oriented surface at a point
    (van Oosterom-Strackee solid angles): 1 inside, 0 outside."""
    a, b, c = (verts[tris[:, k]] - point for k in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    num = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = la * lb * lc + np.einsum("ij,ij->i", a, b) * lc + np.einsum("ij,ij->i", b, c) * la \
        + np.einsum("ij,ij->i", c, a) * lb
    return float(np.arctan2(num, den).sum() / (2 * np.pi))


def overlapping_pairs(meshes: list[tuple[np.ndarray, np.ndarray]]) -> list[tuple[int, int]]:
    """Pairs (i, j) of posed closed meshes (world vertices, triangles) that overlap."""
    lo = np.array([v.min(axis=0) for v, _ in meshes])
    hi = np.array([v.max(axis=0) for v, _ in meshes])
    edges = [_edges(np.asarray(t)) for _, t in meshes]
    bad = []
    for i in range(len(meshes)):
        for j in range(i + 1, len(meshes)):
            blo, bhi = np.maximum(lo[i], lo[j]), np.minimum(hi[i], hi[j])
            if np.any(blo > bhi):
                continue  # bounding boxes apart
            (vi, ti), (vj, tj) = meshes[i], meshes[j]
            ti, tj = np.asarray(ti), np.asarray(tj)

            def near(v, t):  # triangles that reach into the common box
                tv = v[t]
                return t[np.all(tv.max(axis=1) >= blo, axis=1) & np.all(tv.min(axis=1) <= bhi, axis=1)]

            def near_edges(v, e):
                ev = v[e]
                return e[np.all(ev.max(axis=1) >= blo, axis=1) & np.all(ev.min(axis=1) <= bhi, axis=1)]

            if (_edges_cross_triangles(vi, near_edges(vi, edges[i]), vj, near(vj, tj))
                    or _edges_cross_triangles(vj, near_edges(vj, edges[j]), vi, near(vi, ti))
                    or abs(winding_number(vi[0], vj, tj)) > 0.5
                    or abs(winding_number(vj[0], vi, ti)) > 0.5):
                bad.append((i, j))
    return bad
