"""Turning a native Element into flat arrays (shared by the file writers and the
Blender layer)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class ElementArrays:
    vertices: np.ndarray   # (N, 3) float64, micrometres
    triangles: np.ndarray  # (M, 3) int32, indices into vertices
    grain_id: np.ndarray   # (M,) int32, the grain each triangle belongs to
    box_face: np.ndarray   # (M,) int32, box face of a cap triangle, -1 on a grain's own surface


def element_arrays(element) -> ElementArrays:
    """All box-cut grains as one mesh: one closed component per grain."""
    verts, tris, ids, faces = [], [], [], []
    offset = 0
    for g in element.grains:
        v, t = g.vertices, g.triangles
        verts.append(v)
        tris.append(t + offset)
        ids.append(np.full(len(t), g.id, dtype=np.int32))
        faces.append(g.face_tags)
        offset += len(v)
    if not verts:
        return ElementArrays(np.zeros((0, 3)), np.zeros((0, 3), np.int32), np.zeros(0, np.int32),
                             np.zeros(0, np.int32))
    return ElementArrays(np.concatenate(verts), np.concatenate(tris).astype(np.int32),
                         np.concatenate(ids), np.concatenate(faces).astype(np.int32))


def periodic_partners(points: np.ndarray, box) -> dict[str, np.ndarray]:
    """For a periodic element's mesh: per axis, ``periodic_x`` etc., the index of the
    node on the low face that each node on the high face is the copy of (the same
    in-plane coordinates, exactly), -1 for the other nodes. A node on a high edge or
    corner has a partner per axis; following them leads to its copy at the low corner.
    Raises ValueError if a node on a face has no copy (the faces do not match)."""
    lo, hi = (np.asarray(b, dtype=float) for b in box)
    out = {}
    for k, axis in enumerate("xyz"):
        others = [a for a in range(3) if a != k]
        low = np.flatnonzero(points[:, k] == lo[k])
        high = np.flatnonzero(points[:, k] == hi[k])
        if len(low) != len(high):
            raise ValueError(f"the mesh's faces {axis} = min and {axis} = max have {len(low)} and {len(high)} nodes")
        partner = np.full(len(points), -1, dtype=np.int32)
        if len(low):
            kl = points[np.ix_(low, others)]
            kh = points[np.ix_(high, others)]
            ol = np.lexsort(kl.T[::-1])
            oh = np.lexsort(kh.T[::-1])
            if not np.array_equal(kl[ol], kh[oh]):
                raise ValueError(f"the mesh's faces {axis} = min and {axis} = max do not match node for node")
            partner[high[oh]] = low[ol]
        out[f"periodic_{axis}"] = partner
    return out
