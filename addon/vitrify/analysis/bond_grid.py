"""Which compositions the solid bond model reaches: cells of grain shape, grain
fraction and bond fraction, each the bond stage of ``vitrify generate`` with
``bond.model = "solid"`` (no mesh is needed). A cell is either met within the
tolerance or refused; a refusal's message names the reason and the nearest fraction
the bridges reach, which the cell records (``nearest``, and whether it lies above the
target, ``floor``, or below, ``ceiling``). A grain fraction the packing cannot reach
marks its whole row. Used by scripts/bond_grid.py (the picture in docs/bond.md) and
the tests. No ``bpy``."""

from __future__ import annotations

import re
import time

from .. import spec as specs
from ..pipeline.run import build_element, solid_bond

NEAREST = re.compile(r"the bond fraction is ([0-9.eE+-]+)")


def cell_spec(base: dict, shape: str, grain: float, bond: float, ct: dict | None = None) -> dict:
    """``base`` with the cell's shape (a convex shape, 'mixed' or 'ct'), grain and bond
    fractions and the solid bond model, validated."""
    import copy

    s = copy.deepcopy(base)
    s["grains"]["volume_fraction"] = grain
    s["bond"]["volume_fraction"] = bond
    s["bond"]["model"] = "solid"
    if shape == "ct":
        s["grains"]["source"] = "ct"
        s["grains"]["ct"].update(ct or {})
    else:
        s["grains"]["source"] = "convex"
        s["grains"]["shape"] = shape
    return specs.validate(s)


def refusal(target: float, message: str) -> dict:
    """A refused cell: the nearest reachable fraction from the message, and its side."""
    m = NEAREST.search(message)
    nearest = float(m.group(1).rstrip(".")) if m else None
    side = None if nearest is None else ("floor" if nearest > target else "ceiling")
    return {"outcome": "refused", "nearest": nearest, "side": side, "message": message}


def row(base: dict, shape: str, grain: float, bonds: list[float], ct: dict | None = None, threads: int = 0,
        log=None) -> list[dict]:
    """The cells of one shape and grain fraction: the element is built once."""
    try:
        g, p, e, _ = build_element(cell_spec(base, shape, grain, bonds[0], ct), threads=threads)
    except specs.SpecError as exc:
        cells = [{"shape": shape, "grain": grain, "bond": b, "outcome": "packing", "message": str(exc)} for b in bonds]
        for c in cells if log else ():
            log(c)
        return cells
    cells = []
    for b in bonds:
        s = cell_spec(base, shape, grain, b, ct)
        t = time.perf_counter()
        cell = {"shape": shape, "grain": grain, "bond": b, "grain_in_box": e.grain_fraction}
        try:
            r = solid_bond(s, g, p, e, threads=threads)
            cell.update({"outcome": "reached" if r.converged else "not converged", "reached": r.bond_fraction,
                         "factor": r.iterations[-1].factor, "iterations": len(r.iterations),
                         "bridges": len(r.bridges)})
        except specs.SpecError as exc:
            cell.update(refusal(b, str(exc)))
        cell["seconds"] = time.perf_counter() - t
        cells.append(cell)
        if log:
            log(cell)
    return cells
