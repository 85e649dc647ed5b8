"""Grain meshes from files: STL (binary and ASCII), OBJ and PLY (ASCII and binary
little-endian), read with NumPy, then repaired and checked by the native core
(``repair_grain_mesh``: duplicate vertices merged, degenerate and duplicate
triangles removed, orientation made consistent and outward, holes of up to 8 edges
closed; docs/grains.md). Anything else is a ``GrainFileError`` naming the file and
every reason, never a crash: a grain must be one closed, 2-manifold piece without
self-intersections.
"""

from __future__ import annotations

import os
import re
import struct
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

SUFFIXES = (".stl", ".obj", ".ply")


class GrainFileError(InputError):
    """A grain file that cannot be read or is not a valid grain; ``reasons`` lists why."""

    def __init__(self, path: str, reasons: list[str]):
        super().__init__(f"{path}: " + "; ".join(reasons))
        self.path, self.reasons = path, reasons


@dataclass
class GrainMesh:
    path: str
    vertices: np.ndarray
    triangles: np.ndarray
    repairs: list[str] = field(default_factory=list)  # what the repair did, in words


# A grain's mesh is a few thousand triangles; 128 MiB (2.7 million binary STL
# triangles) bounds what a wrong file makes the readers decode (they hold it whole).
MAX_MESH_BYTES = 128 * 1024 * 1024
# A polygon of a grain mesh is a triangle or a small polygon; a face of thousands of
# vertices is a hole's rim, and its fan makes the checks quadratic.
MAX_FACE_VERTICES = 256


def _fail(path, *reasons):
    raise GrainFileError(path, list(reasons))


def read_stl(path: str) -> tuple[np.ndarray, np.ndarray]:
    with open(path, "rb") as fh:
        data = fh.read()
    ascii_like = data[:5].lower() == b"solid" and b"facet" in data[:1024]
    if len(data) >= 84:
        (n,) = struct.unpack_from("<I", data, 80)
        # Binary when the size says so (some writers pad the end), whatever the header
        # text, unless the file reads as ASCII STL.
        if n > 0 and (len(data) == 84 + 50 * n or (len(data) > 84 + 50 * n and not ascii_like)):
            rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]),
                                count=n, offset=84)
            v = rec["v"].reshape(-1, 3).astype(np.float64)
            return v, np.arange(3 * n, dtype=np.int64).reshape(-1, 3)
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        _fail(path, "neither binary STL (size does not match the triangle count) nor ASCII STL")
    if not text.lstrip().lower().startswith("solid"):
        _fail(path, "not an STL file (no 'solid' header, and not binary)")
    num = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
    coords = re.findall(rf"vertex\s+({num})\s+({num})\s+({num})", text)
    facets = len(re.findall(r"\bendfacet\b", text))
    if not coords or len(coords) != 3 * facets:
        _fail(path, f"ASCII STL with {len(coords)} vertices for {facets} facets (three per facet expected)")
    v = np.array(coords, dtype=np.float64)
    return v, np.arange(len(v), dtype=np.int64).reshape(-1, 3)


def read_obj(path: str) -> tuple[np.ndarray, np.ndarray]:
    verts, faces = [], []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, 1):
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                try:
                    verts.append([float(x) for x in parts[1:4]])
                except ValueError:
                    _fail(path, f"line {lineno}: bad vertex {line.strip()!r}")
            elif parts[0] == "f":
                try:
                    idx = [int(p.split("/")[0]) for p in parts[1:]]
                except ValueError:
                    _fail(path, f"line {lineno}: bad face {line.strip()!r}")
                if not 3 <= len(idx) <= MAX_FACE_VERTICES:
                    _fail(path, f"line {lineno}: a face of {len(idx)} vertices (3 to {MAX_FACE_VERTICES})")
                n = len(verts)
                idx = [i - 1 if i > 0 else n + i for i in idx]  # 1-based; negative counts back
                for k in range(1, len(idx) - 1):  # polygons as fans
                    faces.append([idx[0], idx[k], idx[k + 1]])
    if not faces:
        _fail(path, "no faces")
    return np.array(verts, dtype=np.float64).reshape(-1, 3), np.array(faces, dtype=np.int64)


_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
              "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def read_ply(path: str) -> tuple[np.ndarray, np.ndarray]:
    with open(path, "rb") as fh:
        data = fh.read()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        _fail(path, "not a PLY file")
    header = data[:end].decode("ascii", errors="replace").splitlines()
    body = data[data.index(b"\n", end) + 1:]
    fmt = next((ln.split()[1] for ln in header if ln.startswith("format")), "")
    elements = []  # (name, count, [(prop, type or (count type, item type))])
    for ln in header:
        p = ln.split()
        if p[:1] == ["element"]:
            elements.append((p[1], int(p[2]), []))
        elif p[:1] == ["property"] and elements:
            if p[1] == "list":
                elements[-1][2].append((p[4], (_PLY_TYPES[p[2]], _PLY_TYPES[p[3]])))
            else:
                elements[-1][2].append((p[2], _PLY_TYPES[p[1]]))
    if fmt == "ascii":
        tokens = body.split()
        pos = 0
        out = {}
        for name, count, props in elements:
            rows = []
            for _ in range(count):
                row = {}
                for prop, t in props:
                    if isinstance(t, tuple):
                        n = int(tokens[pos])
                        if name == "face" and not 3 <= n <= MAX_FACE_VERTICES:
                            _fail(path, f"a face of {n} vertices (3 to {MAX_FACE_VERTICES})")
                        row[prop] = [int(x) for x in tokens[pos + 1:pos + 1 + n]]
                        pos += 1 + n
                    else:
                        row[prop] = float(tokens[pos])
                        pos += 1
                rows.append(row)
            out[name] = rows
        verts = np.array([[r["x"], r["y"], r["z"]] for r in out.get("vertex", [])], dtype=np.float64)
        polys = [r.get("vertex_indices", r.get("vertex_index", [])) for r in out.get("face", [])]
    elif fmt == "binary_little_endian":
        pos = 0
        verts, polys = np.zeros((0, 3)), []
        for name, count, props in elements:
            if all(not isinstance(t, tuple) for _, t in props):
                dt = np.dtype([(prop, "<" + t) for prop, t in props])
                arr = np.frombuffer(body, dtype=dt, count=count, offset=pos)
                pos += dt.itemsize * count
                if name == "vertex":
                    verts = np.stack([arr["x"], arr["y"], arr["z"]], axis=1).astype(np.float64)
            else:
                least = sum(np.dtype("<" + (t[0] if isinstance(t, tuple) else t)).itemsize for _, t in props)
                if count * least > len(body) - pos:  # each row holds at least its counts
                    _fail(path, f"{count} {name} rows need at least {count * least} bytes, the file has "
                                f"{len(body) - pos} left (truncated?)")
                for _ in range(count):
                    row = {}
                    for prop, t in props:
                        if isinstance(t, tuple):
                            ct, it = np.dtype("<" + t[0]), np.dtype("<" + t[1])
                            n = int(np.frombuffer(body, ct, 1, pos)[0])
                            if name == "face" and not 3 <= n <= MAX_FACE_VERTICES:
                                _fail(path, f"a face of {n} vertices (3 to {MAX_FACE_VERTICES})")
                            pos += ct.itemsize
                            row[prop] = np.frombuffer(body, it, n, pos).astype(np.int64).tolist()
                            pos += it.itemsize * n
                        else:
                            pos += np.dtype(t).itemsize
                    if name == "face":
                        polys.append(row.get("vertex_indices", row.get("vertex_index", [])))
    else:
        _fail(path, f"PLY format {fmt!r} is not supported (ascii or binary_little_endian)")
    tris = [[p[0], p[k], p[k + 1]] for p in polys for k in range(1, len(p) - 1)]
    if not tris:
        _fail(path, "no faces")
    return verts, np.array(tris, dtype=np.int64)


READERS = {".stl": read_stl, ".obj": read_obj, ".ply": read_ply}


def _summarised(errors: list[str]) -> list[str]:
    """One line per kind of problem: the native check lists self-intersecting pairs
    one by one, and says 'non-manifold' twice in other words."""
    pairs, more, out = [], 0, []
    for e in errors:
        m = re.match(r"self-intersection between triangles (\d+) and (\d+)", e)
        if m:
            pairs.append(f"{m.group(1)}/{m.group(2)}")
            continue
        m = re.match(r"\.\.\. (\d+) more self-intersecting", e)
        if m:
            more += int(m.group(1))
            continue
        if "more than two incident triangles" in e and any("non-manifold" in x for x in errors):
            continue
        out.append(e)
    if pairs:
        out.append(f"self-intersecting: {len(pairs) + more} triangle pairs (e.g. {', '.join(pairs[:3])})")
    return out


def load_grain_mesh(path: str, max_hole_edges: int = 8) -> GrainMesh:
    """Read, repair and check one grain file; GrainFileError if it is not a grain."""
    from ..native import load

    from ..errors import InputError
    from ..files import check_regular

    try:
        check_regular(path, "grain mesh", MAX_MESH_BYTES)
    except InputError as exc:
        _fail(path, str(exc).split(": ", 1)[-1])
    ext = os.path.splitext(path)[1].lower()
    if ext not in READERS:
        _fail(path, f"unknown file type {ext!r} (one of {', '.join(SUFFIXES)})")
    try:
        v, t = READERS[ext](path)
    except GrainFileError:
        raise
    except (ValueError, KeyError, IndexError, OverflowError, struct.error) as exc:  # malformed content
        _fail(path, f"cannot read it: {type(exc).__name__}: {exc}")
    except OSError as exc:  # permissions, a directory, I/O errors
        _fail(path, f"cannot read it: {exc.strerror or exc}")
    if len(t) and (t.min() < 0 or t.max() >= len(v)):
        _fail(path, f"a face refers to vertex {int(t.max() if t.max() >= len(v) else t.min())} of {len(v)}")
    vv, tt, report = load().repair_grain_mesh(v, t, max_hole_edges=max_hole_edges)
    if report["errors"]:
        raise GrainFileError(path, _summarised(report["errors"]))
    return GrainMesh(path, np.asarray(vv), np.asarray(tt, dtype=np.int64), list(report["actions"]))
