"""Cutting the element open: the tetrahedral mesh cut by an axis-aligned plane.

For every region (grain, bond) this gives the closed surface of the part of the region
on the kept side of the plane: the region's boundary faces clipped by the plane, plus
the caps, the polygons in which the region's tetrahedra meet the plane. Cut points are
computed once per mesh edge and shared, so each surface is watertight by construction
(tested: every edge on exactly two faces, and the enclosed volume equals the volume of
the clipped tetrahedra). Pure NumPy: no ``bpy``; the Blender layer only turns the
arrays into meshes.

A plane through mesh points would make zero-volume slivers; the plane is moved by a
tiny, reported amount (at most 1e-6 of the box) off every mesh point instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..io.regions import REGION_BOND, REGION_GRAIN

AXES = {"x": 0, "y": 1, "z": 2}


class SectionError(InputError):
    """An invalid section plane (names the field and what is allowed)."""


@dataclass
class Surface:
    """Triangles with per-face data: ``region``, ``label`` (grain or bridge id),
    ``cap`` (True on the section plane) and ``other``, the region on the other side
    (-1 outside the box, -2 on a cap); ``tet``, the tetrahedron each face comes from
    (a cap's, or the one inside a boundary face), for colouring by a cell field."""

    vertices: np.ndarray   # (N, 3) float64
    triangles: np.ndarray  # (M, 3) int64
    region: np.ndarray     # (M,) int32
    label: np.ndarray      # (M,) int32
    cap: np.ndarray        # (M,) bool
    other: np.ndarray      # (M,) int32
    tet: np.ndarray        # (M,) int64

    def select(self, mask: np.ndarray) -> "Surface":
        """The faces where mask holds, with only the vertices they use."""
        tri = self.triangles[mask]
        used, inverse = np.unique(tri.ravel(), return_inverse=True)
        return Surface(self.vertices[used], inverse.reshape(-1, 3).astype(np.int64), self.region[mask],
                       self.label[mask], self.cap[mask], self.other[mask], self.tet[mask])


@dataclass
class Section:
    surface: Surface
    axis: int
    position: float        # the plane actually used (see the module docstring)
    requested: float
    keep_positive: bool


def plane_off_vertices(points: np.ndarray, axis: int, position: float) -> float:
    """The plane position to cut at: ``position`` (inside the element, else
    SectionError), moved by at most a few 1e-9 of the element's span until no mesh
    point lies on it, so every tetrahedron is on one side or properly crossed."""
    lo, hi = points[:, axis].min(), points[:, axis].max()
    if not lo < position < hi:
        raise SectionError(f"section.position: must lie inside the element along {'xyz'[axis]} "
                           f"({lo:g} < position < {hi:g} um), got {position:g}")
    span = float(points.max(axis=0).max() - points.min(axis=0).min())
    eps = 1e-9 * span
    coord = np.sort(points[:, axis])
    for k in range(1000):
        c = position + (k + 1) // 2 * (1 if k % 2 else -1) * 1e-9 * span if k else position
        i = np.searchsorted(coord, c)
        near = coord[max(i - 1, 0):i + 1]
        if not np.any(np.abs(near - c) < eps):
            return float(c)
    raise SectionError("section.position: no plane free of mesh points found near it; move it slightly")


def _boundary_faces(points, tets, neighbours, region, t_idx):
    """The faces of tets t_idx whose other side is another region (or outside the
    box), oriented out of their tet: (triangles, owning tet, region across)."""
    faces = []
    for k in range(4):
        nb = neighbours[t_idx, k]
        other = np.where(nb >= 0, region[np.clip(nb, 0, None)], -1)
        on_boundary = other != region[t_idx]
        tt = t_idx[on_boundary]
        a, b, c = (tets[tt, (k + j) % 4] for j in (1, 2, 3))
        n = np.cross(points[b] - points[a], points[c] - points[a])
        flip = np.einsum("ij,ij->i", n, points[tets[tt, k]] - points[a]) > 0
        b, c = np.where(flip, c, b), np.where(flip, b, c)
        faces.append((np.stack([a, b, c], axis=1), tt, other[on_boundary]))
    return (np.concatenate([f[0] for f in faces]), np.concatenate([f[1] for f in faces]),
            np.concatenate([f[2] for f in faces]))


def cut(points: np.ndarray, tets: np.ndarray, neighbours: np.ndarray, region: np.ndarray, label: np.ndarray,
        axis: int | str, position: float, keep_positive: bool = False,
        regions: tuple[int, ...] = (REGION_GRAIN, REGION_BOND)) -> Section:
    """Cut the mesh by the plane x[axis] = position, keeping the side where x[axis] is
    above the plane (``keep_positive``) or below it, and return the closed surfaces of
    ``regions`` on that side, caps included. ``label`` is a per-tet id kept per face
    (grain id for grains, bridge id for bond)."""
    if isinstance(axis, str):
        if axis not in AXES:
            raise SectionError(f"section.axis: must be one of x, y, z, got {axis!r}")
        axis = AXES[axis]
    if axis not in (0, 1, 2):
        raise SectionError(f"section.axis: must be 0, 1 or 2, got {axis!r}")
    points = np.asarray(points, dtype=np.float64)
    tets = np.asarray(tets, dtype=np.int64)
    neighbours = np.asarray(neighbours, dtype=np.int64)
    region = np.asarray(region, dtype=np.int32)
    label = np.asarray(label, dtype=np.int32)
    c = plane_off_vertices(points, axis, float(position))
    f = points[:, axis] - c
    if not keep_positive:
        f = -f
    pos = f > 0  # kept side; no point lies on the plane (plane_off_vertices)

    in_regions = np.isin(region, regions)
    n_pos = pos[tets].sum(axis=1)
    live = in_regions & (n_pos > 0)  # tets with something on the kept side

    # Shared cut points, one per crossing mesh edge.
    edge_keys: list[np.ndarray] = []

    def key(a, b):
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        return lo * len(points) + hi

    tri, tri_tet, tri_other = _boundary_faces(points, tets, neighbours, region, np.nonzero(live)[0])

    # Clip the boundary triangles (Sutherland-Hodgman per case, orientation kept).
    tp = pos[tri]
    npos = tp.sum(axis=1)
    out_polys: list = []  # (vertex refs per corner, tet, cap, region on the other side)
    whole = npos == 3
    out_polys.append(([("p", tri[whole, i]) for i in range(3)], tri_tet[whole], False, tri_other[whole]))
    for case in (1, 2):
        sel = npos == case
        if not sel.any():
            continue
        t3, tt, oth = tri[sel], tri_tet[sel], tri_other[sel]
        p3 = tp[sel]
        # Roll so that the lone vertex (positive for case 1, negative for case 2) is first.
        lone = np.argmax(p3 if case == 1 else ~p3, axis=1)
        r = np.stack([t3[np.arange(len(t3)), (lone + j) % 3] for j in range(3)], axis=1)
        u, v, w = r[:, 0], r[:, 1], r[:, 2]
        if case == 1:  # (u, E(u, v), E(w, u))
            corners = [("p", u), ("e", u, v), ("e", w, u)]
        else:  # u negative: (E(u, v), v, w, E(w, u))
            corners = [("e", u, v), ("p", v), ("p", w), ("e", w, u)]
        out_polys.append((corners, tt, False, oth))

    # Caps: each clipped tet meets the plane in a triangle or a quad, oriented out of
    # the kept side (normal toward the removed side).
    cut_t = np.nonzero(live & (n_pos < 4))[0]
    tpos = pos[tets[cut_t]]
    npc = tpos.sum(axis=1)
    for case in (1, 3):
        sel = npc == case
        if not sel.any():
            continue
        tt = cut_t[sel]
        lone = np.argmax(tpos[sel] if case == 1 else ~tpos[sel], axis=1)
        T = tets[tt]
        ar = np.arange(len(tt))
        l_ = T[ar, lone]
        o = [T[ar, (lone + j) % 4] for j in (1, 2, 3)]
        corners = [("e", l_, o[0]), ("e", l_, o[1]), ("e", l_, o[2])]
        out_polys.append((corners, tt, True, np.full(len(tt), -2)))
    sel = npc == 2
    if sel.any():
        tt = cut_t[sel]
        T = tets[tt]
        P = tpos[sel]
        order = np.argsort(~P, axis=1, kind="stable")  # two positive first, then two negative
        ar = np.arange(len(tt))
        a, b = T[ar, order[:, 0]], T[ar, order[:, 1]]
        cneg, d = T[ar, order[:, 2]], T[ar, order[:, 3]]
        corners = [("e", a, cneg), ("e", a, d), ("e", b, d), ("e", b, cneg)]
        out_polys.append((corners, tt, True, np.full(len(tt), -2)))

    # Resolve corners to output vertices: kept mesh points and shared edge points.
    for corners, _, _, _ in out_polys:
        for cr in corners:
            if cr[0] == "e":
                edge_keys.append(key(cr[1], cr[2]))
    ekeys = np.unique(np.concatenate(edge_keys)) if edge_keys else np.zeros(0, np.int64)
    ea, eb = ekeys // len(points), ekeys % len(points)
    s = f[ea] / (f[ea] - f[eb])
    epts = points[ea] + s[:, None] * (points[eb] - points[ea])
    epts[:, axis] = c  # exactly on the plane
    npts = len(points)

    def ref(cr):
        if cr[0] == "p":
            return cr[1]
        return npts + np.searchsorted(ekeys, key(cr[1], cr[2]))

    tris, ttet, tcap, toth = [], [], [], []
    for corners, tt, is_cap, oth in out_polys:
        if len(tt) == 0:
            continue
        refs = [ref(cr) for cr in corners]
        for j in range(1, len(refs) - 1):
            tris.append(np.stack([refs[0], refs[j], refs[j + 1]], axis=1))
            ttet.append(tt)
            tcap.append(np.full(len(tt), is_cap))
            toth.append(oth)
    allv = np.concatenate([points, epts])
    tri_all = np.concatenate(tris) if tris else np.zeros((0, 3), np.int64)
    tet_all = np.concatenate(ttet) if ttet else np.zeros(0, np.int64)
    cap_all = np.concatenate(tcap) if tcap else np.zeros(0, bool)
    other_all = (np.concatenate(toth) if toth else np.zeros(0, np.int64)).astype(np.int32)
    # Caps point to the removed side: -axis when keeping the positive side.
    if cap_all.any():
        ci = np.nonzero(cap_all)[0]
        t = tri_all[ci]
        n = np.cross(allv[t[:, 1]] - allv[t[:, 0]], allv[t[:, 2]] - allv[t[:, 0]])[:, axis]
        want = -1.0 if keep_positive else 1.0
        flip = n * want < 0
        tri_all[ci[flip]] = tri_all[ci[flip]][:, [0, 2, 1]]
    used, inverse = np.unique(tri_all.ravel(), return_inverse=True)
    surface = Surface(allv[used], inverse.reshape(-1, 3).astype(np.int64), region[tet_all], label[tet_all], cap_all,
                      other_all, tet_all.astype(np.int64))
    return Section(surface, axis, c, float(position), keep_positive)


def boundary(points: np.ndarray, tets: np.ndarray, neighbours: np.ndarray, region: np.ndarray, label: np.ndarray,
             of_region: int) -> Surface:
    """The closed boundary of one region's tetrahedra (no plane), oriented out of it,
    with the region on the other side of each face."""
    points = np.asarray(points, dtype=np.float64)
    tets = np.asarray(tets, dtype=np.int64)
    neighbours = np.asarray(neighbours, dtype=np.int64)
    region = np.asarray(region, dtype=np.int32)
    label = np.asarray(label, dtype=np.int32)
    tri, tt, other = _boundary_faces(points, tets, neighbours, region, np.nonzero(region == of_region)[0])
    used, inverse = np.unique(tri.ravel(), return_inverse=True)
    return Surface(points[used], inverse.reshape(-1, 3).astype(np.int64), region[tt], label[tt],
                   np.zeros(len(tt), bool), other.astype(np.int32), np.asarray(tt, dtype=np.int64))
