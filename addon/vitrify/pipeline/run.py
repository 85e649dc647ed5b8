"""Runs the pipeline stages in order: spec -> grains -> packing -> element (box cut)
-> tetrahedral mesh -> bond (the paper's model grows the bond in the mesh's cells);
with the solid bond model the bond comes before the mesh, which it then labels.

Pure Python over the native core; no ``bpy``. Each stage takes only the outputs of
the stages before it. Progress goes to an optional callback
``progress(stage: str, fraction: float) -> bool``; returning False cancels the run
(the native stage raises ``Cancelled`` at its next safe point).
"""

from __future__ import annotations

import math
import os
import threading
import time
from typing import Callable

from ..faults import pause_point
from ..native import load as _load_native
from ..spec import SpecError
from .result import Result
from .params import bond_params, box_size, grain_params, mesh_options, packing_params

ProgressFn = Callable[[str, float], bool]


def _callback(progress: ProgressFn | None):
    if progress is None:
        def cb(stage, fraction):
            return True
    else:
        # Only an explicit False cancels: a callback that returns nothing (None) must
        # not stop the run.
        def cb(stage, fraction):
            return progress(stage, fraction) is not False

    def with_pauses(stage, fraction):
        if fraction > 0:  # under way (the mesh stage: its worker process running)
            pause_point(stage)
        return cb(stage, fraction)
    return with_pauses


def build_element(spec: dict, progress: ProgressFn | None = None, threads: int = 0, timings: dict | None = None):
    """The stages before the mesh and the bond: grains, packing and the box cut.
    Returns (grains, packing, element, grain source); stage times go into ``timings``."""
    native = _load_native()
    cb = _callback(progress)
    seed = spec["seed"]
    timings = {} if timings is None else timings

    t = time.perf_counter()
    if spec["grains"]["source"] == "convex":
        grains = native.make_grains(grain_params(spec, native), seed, threads, cb)
        source = {"source": "convex"}
    else:
        from .grain_sources import library_grains

        grains, source = library_grains(spec, native, threads, cb)
    params = packing_params(spec, native)
    if params.periodic:
        grains, scale = _periodic_grains(spec, native, grains, params)
        source = {**source, "periodic_grain_scale": scale}
    timings["grains"] = time.perf_counter() - t

    t = time.perf_counter()
    try:
        packing = native.pack_grains(grains, params, seed, cb)
    except native.UnreachableTarget as exc:
        # Not a crash: the spec asks for more than the grains can give.
        raise SpecError("grains.volume_fraction", str(exc)) from None
    timings["packing"] = time.perf_counter() - t
    if len(packing.image_of):
        # Monte Carlo: a grain that reaches into the box across the periodic cell's
        # faces more than once is one more grain per image from here on.
        grains = native.with_images(grains, packing)
    st = packing.stats
    timings["packing.lattice"] = st.lattice_seconds
    timings["packing.compaction"] = st.compaction_seconds
    timings["packing.relaxation"] = st.relaxation_seconds

    if not cb("cut", 0.0):
        raise native.Cancelled("cancelled by the caller")
    pause_point("cut")  # the box cut reports no progress of its own
    t = time.perf_counter()
    element = native.cut_element(grains, packing, params.box, threads, params.periodic)
    timings["cut"] = time.perf_counter() - t
    return grains, packing, element, source


def _periodic_grains(spec: dict, native, grains, params):
    """A periodic element holds the first grains that fill it at the grain fraction,
    scaled by one factor (native.grains_filling): (grains, factor). SpecError naming
    grains.count when the spec makes too few, element.size_um when the cell is narrower
    than a grain."""
    size = box_size(spec)
    volume = params.volume_fraction * size[0] * size[1] * size[2]
    if native.grains_filling_count(grains, volume) == 0:
        mean = sum(g.volume for g in grains) / len(grains)
        raise SpecError("grains.count", f"a periodic element of {size[0]:g} x {size[1]:g} x {size[2]:g} um at "
                        f"grains.volume_fraction = {params.volume_fraction:g} holds about {math.ceil(volume / mean)} "
                        f"grains; grains.count = {len(grains)} makes too few")
    before = native.grains_filling_count(grains, volume)
    created = sum(g.volume for g in list(grains)[:before])
    grains = native.grains_filling(grains, volume)
    r_max = max(g.bounding_sphere[1] for g in grains)
    # Wider than a grain plus the gap (the packing), and than the longest bridge (eq. 1:
    # centres closer than R r_bs,max), so that no grain bridges to its own image.
    widest = max(2.0 * r_max + params.min_gap_um, spec["bond"]["adjacency_factor"][1] * r_max)
    if min(size) <= widest:
        raise SpecError("element.size_um", f"a periodic element must be wider than the largest grain plus the "
                        f"gap and than the longest bridge ({widest:.1f} um), got {min(size):g} um")
    return grains, (volume / created) ** (1.0 / 3.0)


def solid_bond(spec: dict, grains, packing, element, progress: ProgressFn | None = None, threads: int = 0):
    """The solid bond model for a built element, without a mesh (``bond.model`` must
    be ``solid``). Raises SpecError naming bond.volume_fraction if it is unreachable."""
    native = _load_native()
    cb = _callback(progress)
    return _bond_stage(native, {}, lambda: native.make_solid_bond(element, grains, packing, bond_params(spec, native),
                                                                  spec["seed"], threads, cb))


def run(spec: dict, progress: ProgressFn | None = None, threads: int = 0,
        max_memory_bytes: float | None = None) -> Result:
    """Run all stages for a validated spec (see ``spec.validate``). A spec whose
    estimated memory (``sizing``) exceeds ``max_memory_bytes`` (default: three
    quarters of this machine's) is refused before any work."""
    from . import sizing

    sizing.check(spec, max_memory_bytes)
    native = _load_native()
    cb = _callback(progress)
    seed = spec["seed"]
    timings: dict[str, float] = {}
    start = time.perf_counter()
    grains, packing, element, source = build_element(spec, progress, threads, timings)
    bp = bond_params(spec, native)
    options = mesh_options(spec, native)
    if not cb("mesh", 0.0):
        raise native.Cancelled("cancelled by the caller")
    if spec["bond"]["model"] == "solid":
        # The solid bond is defined without the mesh, so the two run side by side: the
        # mesh in its TetGen worker process (one core), the bond here; the mesh's
        # cells are labelled once both are done. Neither result depends on the other
        # or on the timing.
        # One core fewer for the bond while the worker meshes (all but one when threads is 0).
        bond_threads = threads if threads > 0 else max(1, (os.cpu_count() or 1) - 1)
        def bond_and_surface(bond_cb):
            bond = _bond_stage(native, timings, lambda: native.make_solid_bond(element, grains, packing, bp, seed,
                                                                               bond_threads, bond_cb))
            # A stop asked for meanwhile (the mesh failed or a cancel) is seen before the
            # surface, which takes no progress callback.
            if not bond_cb("bond", 1.0):
                raise native.Cancelled("cancelled by the caller")
            t = time.perf_counter()
            surface = native.solid_bond_surface(bond, bond_threads)
            timings["bond.surface"] = time.perf_counter() - t
            timings["bond"] += timings["bond.surface"]
            return bond, surface

        mesh, (bond, surface) = _mesh_beside_bond(native, timings, element, options, cb, bond_and_surface)
        t = time.perf_counter()
        native.label_bond_cells(bond, mesh)
        # Part of the bond stage, though it runs after the mesh.
        timings["bond.labels"] = time.perf_counter() - t
        timings["bond"] += timings["bond.labels"]
    else:
        t = time.perf_counter()
        mesh = native.mesh_element(element, options, cb)
        timings["mesh"] = time.perf_counter() - t
        if not cb("mesh", 1.0):
            raise native.Cancelled("cancelled by the caller")
        bond = _bond_stage(native, timings, lambda: native.make_bond(mesh, element, grains, packing, bp, seed,
                                                                     threads, cb))
        surface = None
    # The stages' wall time: with the solid model mesh and bond overlap, so it is less
    # than their sum.
    timings["run"] = time.perf_counter() - start
    return Result(spec, grains, packing, element, mesh, bond, timings, source, surface)


def _mesh_beside_bond(native, timings: dict, element, options, cb, bond_stage):
    """The mesh in a thread (its native call releases the GIL and waits for the TetGen
    worker) while ``bond_stage(progress)`` runs in the caller's thread. Progress calls
    from the two are serialised; when either stage fails or is cancelled, the other
    is cancelled at its next progress call (the mesh stops its worker process) and
    joined before the error goes on, so nothing is left running."""
    lock, stop = threading.Lock(), threading.Event()
    out: dict = {}

    def progress(stage, fraction):
        if stop.is_set():
            return False
        with lock:
            ok = cb(stage, fraction)
        if not ok:
            stop.set()
        return ok

    def mesh_job():
        t = time.perf_counter()
        try:
            out["mesh"] = native.mesh_element(element, options, progress)
            timings["mesh"] = time.perf_counter() - t
        except BaseException as exc:  # handed to the caller's thread
            out["error"] = exc
            stop.set()

    worker = threading.Thread(target=mesh_job, name="vitrify-mesh")
    worker.start()
    try:
        bond = bond_stage(progress)
    except native.Cancelled:
        stop.set()
        _join(worker, stop)
        # Cancelled because the mesh failed: the mesh's error is the cause.
        if "error" in out and not isinstance(out["error"], native.Cancelled):
            raise out["error"] from None
        raise
    except BaseException:
        stop.set()
        _join(worker, stop)
        raise
    _join(worker, stop)
    if "error" in out:
        raise out["error"]
    if not progress("mesh", 1.0):
        raise native.Cancelled("cancelled by the caller")
    return out["mesh"], bond


def _join(thread, stop) -> None:
    """Wait for the thread. A Ctrl-C meanwhile cancels it (it stops at its next
    progress call, the mesh killing its worker), is waited out, then goes on. Polls with
    a timeout: an interrupted join() can mark a running thread finished (CPython 3.11)."""
    interrupted = None
    while thread.is_alive():
        try:
            thread.join(0.1)
        except BaseException as exc:  # KeyboardInterrupt
            stop.set()
            interrupted = interrupted or exc
    if interrupted is not None:
        raise interrupted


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
