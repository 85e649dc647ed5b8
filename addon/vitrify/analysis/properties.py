"""The properties of an element that 'vitrify properties' computes, as one document:
effective elasticity (kinematic and static uniform boundary conditions), the stresses
in the bond bridges under a uniaxial load, and transport (pore percolation,
formation factor, tortuosity, thermal conductivity). Collective under MPI: every rank
calls it with the same arguments; the cell stresses come back on rank 0."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..io.regions import REGION_BOND, REGION_GRAIN, REGION_PORE
from . import bridge_stress as bs
from . import elasticity as el
from . import permeability as pm
from . import spin
from . import transport as tr

FLOW_RTOL = pm.RTOL

AXES = "xyz"


def _round(x: float, digits: int = 9) -> float:
    """Numbers in the document to a fixed number of significant digits, so that the
    last bits of the solver (which vary with the number of MPI ranks) do not show."""
    return float(f"{x:.{digits}g}") if np.isfinite(x) else x


@dataclass
class Result:
    """What ``compute`` returns: the document (properties.json's numbers), the cell
    stresses (M, 6) under the uniaxial load and under the spin (None off rank 0, or
    without a wheel), the kind of conditions they come from, and seconds per stage."""

    doc: dict
    stress: np.ndarray | None
    stress_from: str | None
    timings: dict = field(default_factory=dict)
    spin_stress: np.ndarray | None = None


def compute(points, tets, region, bridge_id, moduli, conductivities, kinds=("kinematic", "static"),
            stress_axis: int = 2, rtol: float = 1e-8, transport: bool = True, degree: int = 1, progress=None,
            comm=None, permeability: bool = False, flow_rtol: float = FLOW_RTOL, flow_refine: int = 0,
            wheel: spin.Wheel | None = None, depth_um: float | None = None) -> Result:
    """The properties of the element (``Result``). ``region`` per tetrahedron (0 pore, 1 grain, 2 bond);
    ``moduli`` [(E, nu) grain, (E, nu) bond]; ``conductivities`` grain,
    bond, pore (W/(m K)); ``progress(message)``; ``permeability``: the Stokes flow
    too (``flow_rtol``: its MINRES tolerance; ``flow_refine``: uniform refinements of
    the pore mesh for it). ``wheel``: the bridge stresses under the wheel's spin too,
    for an element whose centre is ``depth_um`` below the wheel's surface (default:
    half the element's height along z): the document's ``bridge_stress_spin``, and
    ``Result.spin_stress`` in MPa."""
    say = progress or (lambda message: None)
    phase = np.full(len(tets), -1, dtype=np.int64)
    phase[region == REGION_GRAIN] = 0
    phase[region == REGION_BOND] = 1
    box = (points.min(axis=0), points.max(axis=0))
    fractions = phase_fractions(points, tets, region, box)
    doc = {"elasticity": {}, "phase_fractions": {name: _round(f) for name, f in zip(("grain", "bond", "pore"),
                                                                                   fractions)}}
    stress, stress_from, spin_stress = None, None, None
    loads = None
    if wheel is not None:
        rho = spin.density(fractions)
        if depth_um is None:
            depth_um = 0.5 * float(box[1][2] - box[0][2])  # the element's top face at the surface
        loads = {"spin": lambda C: spin.mean_stress(wheel, depth_um, rho, el.isotropic_estimates(C)["nu"])}

    timings = {}
    for kind in kinds:
        t0 = time.perf_counter()
        # The bridge stresses from the periodic solution when there is one (no box
        # faces at all), else the static (its faces are free to deform, as a loaded
        # wheel's section is), else the kinematic.
        want_stress = kind == next(k for k in ("periodic", "static", "kinematic") if k in kinds)
        s = el.effective_stiffness(points, tets, phase, moduli, box, kind, rtol=rtol,
                                   progress=lambda c, of, kind=kind: say(f"{kind} load case {c}/{of}"),
                                   stress_axis=stress_axis if want_stress else None, comm=comm, degree=degree,
                                   loads=loads if want_stress else None)
        doc["elasticity"][kind] = {"C": [[_round(x) for x in row] for row in s.C],
                                   "isotropic": {k: _round(v) for k, v in s.isotropic().items()},
                                   "solid_cells": s.solid_cells, "dropped_cells": s.dropped_cells,
                                   "cg_iterations": s.iterations}
        if want_stress:
            stress, stress_from = s.cell_stress, kind
            if wheel is not None:
                spin_mean, spin_stress = s.load_stress["spin"]
                spin_nu = el.isotropic_estimates(s.C)["nu"]
        timings[kind] = time.perf_counter() - t0
    # The bounds of the meshed structure (its bond fraction differs from the bond
    # model's by the cells the bond's surface cuts).
    doc["hashin_shtrikman"] = {k: _round(v) for k, v in el.hashin_shtrikman(fractions, moduli + [(0.0, 0.0)]).items()}
    if stress is not None:
        doc["bridge_stress"] = {
            "load": f"uniaxial mean stress of 1 along {AXES[stress_axis]} (stresses per unit applied stress)",
            "axis": AXES[stress_axis], "boundary": stress_from, **_bridges(points, tets, region, bridge_id, stress)}
    if spin_stress is not None:
        doc["bridge_stress_spin"] = {
            "load": "the wheel's spin: the rotating disc's hoop stress along x and radial stress along z at the "
                    "element's depth (stresses in MPa)",
            "boundary": stress_from,
            "wheel": {"speed_m_s": wheel.speed_m_s, "diameter_mm": wheel.diameter_mm, "bore_mm": wheel.bore_mm},
            "depth_um": _round(depth_um), "density_kg_m3": _round(rho), "nu": _round(spin_nu),
            "mean_stress_mpa": [_round(x) for x in spin_mean],
            **_bridges(points, tets, region, bridge_id, spin_stress)}
    if transport:
        t0 = time.perf_counter()
        doc["transport"] = _transport(points, tets, region, fractions, conductivities, box, rtol, say, comm)
        timings["transport"] = time.perf_counter() - t0
        if permeability:
            t0 = time.perf_counter()
            doc["transport"].update(_permeability(points, tets, region, box, flow_rtol, flow_refine, say, comm))
            timings["permeability"] = time.perf_counter() - t0
    return Result(doc, stress, stress_from, timings, spin_stress)


def _bridges(points, tets, region, bridge_id, stress) -> dict:
    """Per-bridge stresses and their distribution (``bridge_stress``), rounded."""
    bridges = bs.per_bridge(stress, bridge_id, region == REGION_BOND, bs.tet_volumes(points, tets))
    rounded = {"bridge_id": bridges["bridge_id"], "volume_um3": [_round(v, 6) for v in bridges["volume_um3"]]}
    for side in ("tension", "compression"):
        rounded[side] = {k: [_round(v, 6) for v in vals] for k, vals in bridges[side].items()}
    return {"percentile": bs.PERCENTILE, "bridges": len(bridges["bridge_id"]),
            "summary": {side: {k: (None if v is None else {q: _round(x, 6) for q, x in v.items()})
                               for k, v in d.items()} for side, d in bs.summary(bridges).items()},
            "per_bridge": rounded}


def phase_fractions(points, tets, region, box) -> list[float]:
    """The grain, bond and pore fractions of the box's volume, from the mesh's cells."""
    volumes = bs.tet_volumes(points, tets)
    total = float(np.prod(box[1] - box[0]))
    return [float(volumes[region == r].sum() / total) for r in (REGION_GRAIN, REGION_BOND, REGION_PORE)]


def _transport(points, tets, region, fractions, conductivities, box, rtol, say, comm) -> dict:
    lo, hi = box
    tol = 1e-9 * float(np.max(hi - lo))
    volumes = bs.tet_volumes(points, tets)
    pore = np.flatnonzero(region == REGION_PORE)
    porosity = float(volumes[pore].sum() / np.prod(hi - lo))
    out = {"porosity": _round(porosity), "pores_percolate": [], "spanning_pore_fraction": [],
           "formation_factor": [], "tortuosity": [], "thermal_conductivity_w_mk": [], "cg_iterations": {}}
    k_cell = np.asarray(conductivities, dtype=float)[np.select([region == REGION_GRAIN, region == REGION_BOND],
                                                               [0, 1], 2)]
    for axis in range(3):
        span = tr.spanning_pieces(points, tets, pore, box, axis, tol)
        out["pores_percolate"].append(bool(len(span)))
        out["spanning_pore_fraction"].append(_round(float(volumes[span].sum() / max(volumes[pore].sum(), 1e-300))))
    say("formation factor")
    its_f = []
    for c in tr.conductivities(points, tets, (region == REGION_PORE).astype(float), box, (0, 1, 2), rtol, comm):
        # None where the pores do not conduct along the axis.
        out["formation_factor"].append(_round(1 / c.k) if c.k > 0 else None)
        out["tortuosity"].append(_round(porosity / c.k) if c.k > 0 else None)
        its_f.append(c.iterations)
    say("thermal conductivity")
    its_k = []
    for c in tr.conductivities(points, tets, k_cell, box, (0, 1, 2), rtol, comm):
        out["thermal_conductivity_w_mk"].append(_round(c.k))
        its_k.append(c.iterations)
    out["cg_iterations"] = {"formation_factor": its_f, "thermal_conductivity": its_k}
    lower, upper = tr.conductivity_bounds(fractions, conductivities)
    out["thermal_conductivity_bounds_w_mk"] = {"hashin_shtrikman_lower": _round(lower),
                                               "hashin_shtrikman_upper": _round(upper)}
    return out


def _permeability(points, tets, region, box, rtol, refine, say, comm) -> dict:
    """The Darcy permeability tensor (um^2): column j from the flow under a pressure
    drop along j, null where the pores do not span the element along j."""
    columns, unknowns, iterations = [], [], []
    flows = pm.permeability(points, tets, region == REGION_PORE, box, (0, 1, 2), rtol, comm, refine,
                            progress=lambda axis: say(f"Stokes flow along {AXES[axis]}"))
    for f in flows:
        columns.append([_round(k) for k in f.k] if f.cells else None)
        unknowns.append(f.unknowns)
        iterations.append(f.iterations)
    tensor = [[None if c is None else c[i] for c in columns] for i in range(3)]
    return {"permeability_um2": tensor,
            "permeability_diagonal_um2": [None if c is None else c[i] for i, c in enumerate(columns)],
            "stokes": {"elements": "Taylor-Hood P2-P1", "refinements": refine, "rtol": rtol,
                       "unknowns": unknowns, "minres_iterations": iterations,
                       "boundary": "pressure drop between the faces normal to the axis, free slip on the "
                                   "other four, no slip on grain and bond"}}
