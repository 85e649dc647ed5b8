"""Runs the pipeline stages in order: spec -> grains -> packing -> element (box cut)
-> tetrahedral mesh -> bond (the paper's model grows the bond in the mesh's cells);
with the solid bond model the bond comes before the mesh, which it then labels.

Pure Python over the native core; no ``bpy``. Each stage takes only the outputs of
the stages before it. Progress goes to an optional callback
``progress(stage: str, fraction: float) -> bool``; returning False cancels the run
(the native stage raises ``Cancelled`` at its next safe point).
"""

from __future__ import annotations

import time
from typing import Callable

from ..native import load as _load_native
from ..spec import SpecError
from .result import Result
from .params import bond_params, grain_params, mesh_options, packing_params

ProgressFn = Callable[[str, float], bool]


def run(spec: dict, progress: ProgressFn | None = None, threads: int = 0) -> Result:
    """Run all stages for a validated spec (see ``spec.validate``)."""
    native = _load_native()
    if progress is None:
        def cb(stage, fraction):
            return True
    else:
        # Only an explicit False cancels: a callback that returns nothing (None) must
        # not stop the run.
        def cb(stage, fraction):
            return progress(stage, fraction) is not False
    seed = spec["seed"]
    timings: dict[str, float] = {}

    t = time.perf_counter()
    if spec["grains"]["source"] == "convex":
        grains = native.make_grains(grain_params(spec, native), seed, threads, cb)
        source = {"source": "convex"}
    else:
        from .grain_sources import library_grains

        grains, source = library_grains(spec, native, threads, cb)
    timings["grains"] = time.perf_counter() - t

    t = time.perf_counter()
    params = packing_params(spec, native)
    try:
        packing = native.pack_grains(grains, params, seed, cb)
    except native.UnreachableTarget as exc:
        # Not a crash: the spec asks for more than the grains can give.
        raise SpecError("grains.volume_fraction", str(exc)) from None
    timings["packing"] = time.perf_counter() - t
    st = packing.stats
    timings["packing.lattice"] = st.lattice_seconds
    timings["packing.compaction"] = st.compaction_seconds
    timings["packing.relaxation"] = st.relaxation_seconds

    if not cb("cut", 0.0):
        raise native.Cancelled("cancelled by the caller")
    t = time.perf_counter()
    element = native.cut_element(grains, packing, params.box, threads)
    timings["cut"] = time.perf_counter() - t
    bp = bond_params(spec, native)
    solid = spec["bond"]["model"] == "solid"
    if solid:
        # The solid bond is defined without the mesh: bridges and iteration first,
        # then the mesh, whose cells it labels.
        bond = _bond_stage(native, timings, lambda: native.make_solid_bond(element, grains, packing, bp, seed,
                                                                           threads, cb))
    if not cb("mesh", 0.0):
        raise native.Cancelled("cancelled by the caller")
    t = time.perf_counter()
    mesh = native.mesh_element(element, mesh_options(spec, native), cb)
    timings["mesh"] = time.perf_counter() - t
    if not cb("mesh", 1.0):
        raise native.Cancelled("cancelled by the caller")
    if solid:
        t = time.perf_counter()
        native.label_bond_cells(bond, mesh)
        # Part of the bond stage, though it runs after the mesh.
        timings["bond.labels"] = time.perf_counter() - t
        timings["bond"] += timings["bond.labels"]
    else:
        bond = _bond_stage(native, timings, lambda: native.make_bond(mesh, element, grains, packing, bp, seed,
                                                                     threads, cb))
    return Result(spec, grains, packing, element, mesh, bond, timings, source)


def _bond_stage(native, timings: dict, make):
    t = time.perf_counter()
    try:
        bond = make()
    except native.UnreachableTarget as exc:
        raise SpecError("bond.volume_fraction", str(exc)) from None
    timings["bond"] = time.perf_counter() - t
    timings["bond.init"] = bond.init_seconds
    timings["bond.cells"] = bond.cells_seconds
    timings["bond.queries"] = bond.queries_seconds
    return bond
