"""PLY (binary little-endian) writing and reading for triangle meshes with per-face
integer attributes, e.g. ``grain_id``. Coordinates are float64 so that micrometre
positions survive exactly; ParaView, Blender and meshio read these files.
"""

from __future__ import annotations

import io
from typing import BinaryIO

import numpy as np


def ply_bytes(vertices: np.ndarray, triangles: np.ndarray, face_attributes: dict[str, np.ndarray],
              comment: str = "") -> bytes:
    vertices = np.ascontiguousarray(vertices, dtype="<f8")
    triangles = np.ascontiguousarray(triangles, dtype="<i4")
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError("vertices must be (N, 3)")
    if triangles.ndim != 2 or triangles.shape[1] != 3:
        raise ValueError("triangles must be (M, 3)")
    m = len(triangles)
    header = ["ply", "format binary_little_endian 1.0"]
    if comment:
        header += [f"comment {line}" for line in comment.splitlines()]
    header += [f"element vertex {len(vertices)}", "property double x", "property double y",
               "property double z", f"element face {m}", "property list uchar int vertex_indices"]
    fields = [("n", "u1"), ("v", "<i4", (3,))]
    for name, values in face_attributes.items():
        if len(values) != m:
            raise ValueError(f"face attribute {name} has {len(values)} values for {m} faces")
        header.append(f"property int {name}")
        fields.append((name, "<i4"))
    header.append("end_header")
    faces = np.empty(m, dtype=np.dtype(fields))
    faces["n"] = 3
    faces["v"] = triangles
    for name, values in face_attributes.items():
        faces[name] = np.asarray(values, dtype="<i4")
    buf = io.BytesIO()
    buf.write(("\n".join(header) + "\n").encode("ascii"))
    buf.write(vertices.tobytes())
    buf.write(faces.tobytes())
    return buf.getvalue()


def read_ply(f: BinaryIO | str) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Read what ``ply_bytes`` writes (binary little-endian, triangles, int face
    properties). Returns (vertices, triangles, face_attributes)."""
    if isinstance(f, str):
        with open(f, "rb") as fh:
            return read_ply(fh)
    if f.readline().strip() != b"ply":
        raise ValueError("not a PLY file")
    nv = nf = 0
    face_props: list[str] = []
    element = None
    while True:
        line = f.readline()
        if not line:
            raise ValueError("PLY header not terminated")
        words = line.decode("ascii").split()
        if not words or words[0] == "comment":
            continue
        if words[0] == "format" and words[1] != "binary_little_endian":
            raise ValueError(f"unsupported PLY format {words[1]}")
        if words[0] == "element":
            element = words[1]
            if element == "vertex":
                nv = int(words[2])
            elif element == "face":
                nf = int(words[2])
        elif words[0] == "property" and element == "face" and words[1] != "list":
            face_props.append(words[-1])
        elif words[0] == "end_header":
            break
    vertices = np.frombuffer(f.read(nv * 24), dtype="<f8").reshape(nv, 3)
    fields = [("n", "u1"), ("v", "<i4", (3,))] + [(p, "<i4") for p in face_props]
    faces = np.frombuffer(f.read(nf * np.dtype(fields).itemsize), dtype=np.dtype(fields))
    if nf and not np.all(faces["n"] == 3):
        raise ValueError("only triangle faces are supported")
    return vertices.copy(), faces["v"].copy(), {p: faces[p].copy() for p in face_props}
