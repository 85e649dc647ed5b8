"""VTK XML unstructured grids (.vtu) of tetrahedra with integer cell data, written
with raw appended binary data (little-endian, UInt64 block headers): compact, fast to
write, and read by ParaView, VTK and meshio.
"""

from __future__ import annotations

import io

import numpy as np

_VTK_TETRA = 10


def vtu_bytes(points: np.ndarray, tets: np.ndarray, cell_data: dict[str, np.ndarray]) -> bytes:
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
        values = np.ascontiguousarray(values, dtype="<i4")
        if values.shape != (m,):
            raise ValueError(f"cell data {name} has shape {values.shape} for {m} cells")
        blocks.append((name, "Int32", 1, values))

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

    cell_arrays = "\n".join("        " + array(n, t, c) for n, t, c, _ in blocks[4:])
    first = next(iter(cell_data), None)
    header = f"""<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
  <UnstructuredGrid>
    <Piece NumberOfPoints="{len(points)}" NumberOfCells="{m}">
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
