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
