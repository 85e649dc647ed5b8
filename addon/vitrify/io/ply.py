"""PLY (ASCII) writing and reading for triangle meshes with per-face integer
attributes, e.g. ``grain_id``.

ASCII, not binary: Debian's meshio (5.0) misreads binary PLY faces that carry extra
properties, and every tool reads ASCII PLY. Coordinates are written with 17
significant digits, so micrometre positions survive exactly, and the bytes depend
only on the data.
"""

from __future__ import annotations

from typing import TextIO

import numpy as np


def _rows(values: np.ndarray, fmt: str) -> str:
    """The rows as np.savetxt(fmt, delimiter=" ") writes them, byte for byte, but
    formatted in one operation (savetxt formats row by row in Python: seconds for the
    solid bond's surface)."""
    if len(values) == 0:
        return ""
    values = np.asarray(values)
    row = " ".join([fmt] * values.shape[1]) + "\n"
    # In blocks: one formatting call holds Python's lock throughout (0.4 s for the
    # solid bond's surface), which stalls Blender's interface while a run writes its
    # files in a worker thread; between blocks other threads get their turn.
    block = 8192
    return "".join((row * len(part)) % tuple(part.ravel().tolist())
                   for part in (values[i:i + block] for i in range(0, len(values), block)))


def ply_bytes(vertices: np.ndarray, triangles: np.ndarray, face_attributes: dict[str, np.ndarray],
              comment: str = "") -> bytes:
    vertices = np.asarray(vertices, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError("vertices must be (N, 3)")
    if triangles.ndim != 2 or triangles.shape[1] != 3:
        raise ValueError("triangles must be (M, 3)")
    m = len(triangles)
    header = ["ply", "format ascii 1.0"]
    if comment:
        header += [f"comment {line}" for line in comment.splitlines()]
    header += [f"element vertex {len(vertices)}", "property double x", "property double y",
               "property double z", f"element face {m}", "property list uchar int vertex_indices"]
    columns = [np.full((m, 1), 3, dtype=np.int64), triangles]
    for name, values in face_attributes.items():
        values = np.asarray(values, dtype=np.int64)
        if values.shape != (m,):
            raise ValueError(f"face attribute {name} has shape {values.shape} for {m} faces")
        header.append(f"property int {name}")
        columns.append(values.reshape(m, 1))
    header.append("end_header")
    faces = np.hstack(columns) if m else np.zeros((0, 4 + len(face_attributes)), dtype=np.int64)
    text = "\n".join(header) + "\n" + _rows(vertices, "%.17g") + _rows(faces, "%d")
    return text.encode("ascii")


def read_ply(f: TextIO | str) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Read what ``ply_bytes`` writes (ASCII, triangles, int face properties).
    Returns (vertices, triangles, face_attributes)."""
    if isinstance(f, str):
        with open(f, encoding="ascii") as fh:
            return read_ply(fh)
    if f.readline().strip() != "ply":
        raise ValueError("not a PLY file")
    nv = nf = 0
    face_props: list[str] = []
    element = None
    while True:
        line = f.readline()
        if not line:
            raise ValueError("PLY header not terminated")
        words = line.split()
        if not words or words[0] == "comment":
            continue
        if words[0] == "format" and words[1] != "ascii":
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
    body = f.read().split()
    vertices = np.array(body[: 3 * nv], dtype=np.float64).reshape(nv, 3)
    faces = np.array(body[3 * nv:], dtype=np.int64).reshape(nf, 4 + len(face_props))
    if nf and not np.all(faces[:, 0] == 3):
        raise ValueError("only triangle faces are supported")
    return vertices, faces[:, 1:4].copy(), {p: faces[:, 4 + k].copy() for k, p in enumerate(face_props)}
