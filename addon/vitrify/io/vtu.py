"""VTK XML unstructured grids (.vtu) of tetrahedra with integer cell data, written
with raw appended binary data (little-endian, UInt64 block headers): compact, fast to
write, and read by ParaView, VTK and meshio.
"""

from __future__ import annotations

import io

import numpy as np

from ..errors import InputError

_VTK_TETRA = 10


def _data_block(name: str, values, n: int, where: str) -> tuple[str, str, int, np.ndarray]:
    """One data array: integers as Int32, floating point as Float64; (n,) or (n, k)
    for k components (a vector, or a symmetric tensor in VTK's order xx, yy, zz, xy,
    yz, xz)."""
    values = np.asarray(values)
    floating = np.issubdtype(values.dtype, np.floating)
    values = np.ascontiguousarray(values, dtype="<f8" if floating else "<i4")
    if values.shape[:1] != (n,) or values.ndim not in (1, 2):
        raise ValueError(f"{where} data {name} has shape {values.shape} for {n} {where}s")
    return name, "Float64" if floating else "Int32", 1 if values.ndim == 1 else values.shape[1], values.ravel()


def vtu_bytes(points: np.ndarray, tets: np.ndarray, cell_data: dict[str, np.ndarray],
              point_data: dict[str, np.ndarray] | None = None) -> bytes:
    points = np.ascontiguousarray(points, dtype="<f8")
    tets = np.ascontiguousarray(tets, dtype="<i8")
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError("points must be (N, 3)")
    if tets.ndim != 2 or tets.shape[1] != 4:
        raise ValueError("tets must be (M, 4)")
    m = len(tets)
    blocks: list[tuple[str, str, int, np.ndarray]] = [
        ("Points", "Float64", 3, points),
        ("connectivity", "Int64", 1, tets.ravel()),
        ("offsets", "Int64", 1, np.arange(4, 4 * m + 1, 4, dtype="<i8")),
        ("types", "UInt8", 1, np.full(m, _VTK_TETRA, dtype="u1")),
    ]
    for name, values in cell_data.items():
        blocks.append(_data_block(name, values, m, "cell"))
    n_cell_arrays = len(blocks) - 4
    for name, values in (point_data or {}).items():
        blocks.append(_data_block(name, values, len(points), "point"))

    offsets, payload, pos = {}, io.BytesIO(), 0
    for name, _, _, data in blocks:
        raw = data.tobytes()
        offsets[name] = pos
        payload.write(np.uint64(len(raw)).tobytes())
        payload.write(raw)
        pos += 8 + len(raw)

    def array(name, vtype, ncomp, attr_name=None):
        comps = f' NumberOfComponents="{ncomp}"' if ncomp > 1 else ""
        label = f' Name="{attr_name or name}"' if (attr_name or name) != "Points" else ""
        return f'<DataArray type="{vtype}"{label}{comps} format="appended" offset="{offsets[name]}"/>'

    cell_arrays = "\n".join("        " + array(n, t, c) for n, t, c, _ in blocks[4:4 + n_cell_arrays])
    point_arrays = "\n".join("        " + array(n, t, c) for n, t, c, _ in blocks[4 + n_cell_arrays:])
    point_block = f"\n      <PointData>\n{point_arrays}\n      </PointData>" if point_data else ""
    first = next(iter(cell_data), None)
    header = f"""<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <UnstructuredGrid>
    <Piece NumberOfPoints="{len(points)}" NumberOfCells="{m}">{point_block}
      <Points>
        {array("Points", "Float64", 3)}
      </Points>
      <Cells>
        {array("connectivity", "Int64", 1)}
        {array("offsets", "Int64", 1)}
        {array("types", "UInt8", 1)}
      </Cells>
      <CellData{f' Scalars="{first}"' if first else ''}>
{cell_arrays}
      </CellData>
    </Piece>
  </UnstructuredGrid>
  <AppendedData encoding="raw">
_"""
    return header.encode("ascii") + payload.getvalue() + b"\n  </AppendedData>\n</VTKFile>\n"


def read_vtu(path: str, required: tuple[str, ...] = ("grain_id", "bridge_id")
             ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Read back a file written by ``vtu_bytes`` (tetrahedra, raw appended data):
    points (N, 3), tets (M, 4) and the cell data. Other VTU flavours are refused with
    a message that names the file (use meshio for those), as is one without the cell
    data ``required``."""
    from ..files import MEMORY_SHARE, check_regular, machine_memory

    # An element's mesh is read whole: at most the share of the machine a run may use.
    memory = machine_memory()
    check_regular(path, "element mesh", int(MEMORY_SHARE * memory) if memory < float("inf") else None)
    with open(path, "rb") as fh:
        data = fh.read()
    try:
        return _parse_vtu(path, data, required)
    except InputError:
        raise
    except (ValueError, IndexError, KeyError, OverflowError, MemoryError) as exc:
        raise InputError(f"{path}: not a readable element.vtu ({type(exc).__name__}: {exc})") from None


def _parse_vtu(path: str, data: bytes, required: tuple[str, ...]):
    import re

    start = data.find(b'<AppendedData encoding="raw">')
    if start < 0 or b'header_type="UInt64"' not in data[:start] or b"compressor=" in data[:start]:
        raise InputError(f"{path}: not a Vitrify element.vtu (raw appended data with UInt64 headers expected)")
    xml = data[:start].decode("ascii", errors="replace")
    payload = data.index(b"_", start) + 1
    arrays = {}
    for m in re.finditer(r'<DataArray type="(\w+)"(?: Name="(\w+)")?(?: NumberOfComponents="(\d+)")? '
                         r'format="appended" offset="(\d+)"/>', xml):
        vtype, name, off = m.group(1), m.group(2) or "Points", int(m.group(4))
        components = int(m.group(3) or 1)
        dtype = {"Float64": "<f8", "Int64": "<i8", "Int32": "<i4", "UInt8": "u1"}.get(vtype)
        if dtype is None:
            raise InputError(f"{path}: unsupported data type {vtype} of {name}")
        at = payload + off
        try:
            size = int(np.frombuffer(data, "<u8", 1, at)[0])
            values = np.frombuffer(data, dtype, size // np.dtype(dtype).itemsize, at + 8).copy()
            # Multi-component cell data (a stress tensor) as rows; Points and
            # connectivity are shaped below.
            arrays[name] = values.reshape(-1, components) if components > 1 and m.group(2) else values
        except ValueError:
            raise InputError(f"{path}: array {name} runs past the end of the file (truncated?)") from None
    try:
        points = arrays.pop("Points").reshape(-1, 3)
        tets = arrays.pop("connectivity").reshape(-1, 4)
        types = arrays.pop("types")
        arrays.pop("offsets")
    except KeyError as exc:
        raise InputError(f"{path}: missing array {exc}") from None
    if not np.all(types == _VTK_TETRA):
        raise InputError(f"{path}: only tetrahedra are supported")
    if len(tets) and (tets.min() < 0 or tets.max() >= len(points)):
        raise InputError(f"{path}: a tetrahedron refers to a point beyond the {len(points)} points")
    # Point data (a periodic element's node partners) is checked and left out.
    block = re.search(r"<PointData>(.*?)</PointData>", xml, re.S)
    for name in re.findall(r'Name="(\w+)"', block.group(1)) if block else []:
        values = arrays.pop(name, None)
        if values is not None and len(values) != len(points):
            raise InputError(f"{path}: point data {name} has {len(values)} values for {len(points)} points")
    for name, values in arrays.items():
        if len(values) != len(tets):
            raise InputError(f"{path}: cell data {name} has {len(values)} values for {len(tets)} cells")
    if len(tets) == 0 or len(points) < 4:
        raise InputError(f"{path}: {len(tets)} tetrahedra on {len(points)} points: not an element")
    p = points[tets]
    six_v = np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])
    if not np.isfinite(points).all() or not (six_v != 0).all():
        raise InputError(f"{path}: {int(np.sum(~(six_v != 0)))} tetrahedra without volume or points not "
                         "finite: not an element")
    missing = [name for name in required if name not in arrays]
    if missing:
        raise InputError(f"{path}: no cell data {', '.join(missing)} (not an element.vtu of 'vitrify generate')")
    return points, tets, arrays
