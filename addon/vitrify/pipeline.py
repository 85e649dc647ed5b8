"""Runs the pipeline stages in order: spec -> grains -> packing -> element (box cut)
-> tetrahedral mesh -> bond.

Pure Python over the native core; no ``bpy``. Each stage takes only the outputs of
the stages before it. Progress goes to an optional callback
``progress(stage: str, fraction: float) -> bool``; returning False cancels the run
(the native stage raises ``Cancelled`` at its next safe point).
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from . import __version__
from .native import load as _load_native
from .spec import SpecError

ProgressFn = Callable[[str, float], bool]

ALL_SHAPES = ["tetrahedron", "octahedron", "hexahedron", "icosahedron"]
AXES = {"x": 0, "y": 1, "z": 2}



def box_size(spec: dict) -> list[float]:
    s = spec["element"]["size_um"]
    return list(s) if isinstance(s, list) else [s, s, s]


def grain_params(spec: dict, native) -> Any:
    g = spec["grains"]
    r = g["randomization"]
    p = native.GrainParams()
    p.shapes = ALL_SHAPES if g["shape"] == "mixed" else [g["shape"]]
    p.count = g["count"]
    p.size = g["size_um"]
    p.size_spread = g["size_spread"]
    rz = native.GrainRandomization()
    rz.stretch = r["stretch"]
    rz.vertex_jitter = r["vertex_jitter"]
    rz.corner_cut_probability = r["corner_cut_probability"]
    rz.corner_cut_depth_min, rz.corner_cut_depth_max = r["corner_cut_depth"]
    rz.edge_cut_probability = r["edge_cut_probability"]
    rz.edge_cut_depth_min, rz.edge_cut_depth_max = r["edge_cut_depth"]
    rz.cut_tilt_deg = r["cut_tilt_deg"]
    p.randomization = rz
    return p


def packing_params(spec: dict, native) -> Any:
    k = spec["packing"]
    p = native.PackingParams()
    p.box = ((0.0, 0.0, 0.0), tuple(box_size(spec)))
    p.target_fraction = spec["grains"]["volume_fraction"]
    p.toward = k["compact_toward"]
    p.plane_axis = AXES[k["plane_axis"]]
    p.rotations = k["rotations"]
    p.relax = k["relax"]
    p.relax_sweeps = k["relax_sweeps"]
    p.min_gap = k["min_gap_um"]
    p.max_compaction_sweeps = k["max_sweeps"]
    return p


def mesh_options(spec: dict, native) -> Any:
    o = native.MeshOptions()
    o.max_tet_volume = spec["mesh"]["max_tet_volume_um3"]
    o.max_grain_face_area = spec["mesh"]["max_grain_face_area_um2"]
    o.worker = tetgen_worker(native)
    return o


def tetgen_worker(native) -> str:
    """The vitrify-tetgen executable, built beside the native module."""
    import os

    return os.path.join(os.path.dirname(os.path.abspath(native.__file__)), "vitrify-tetgen")


def bond_params(spec: dict, native) -> Any:
    b = spec["bond"]
    p = native.BondParams()
    p.target_fraction = b["volume_fraction"]
    p.tolerance = b["tolerance"]
    p.max_iterations = b["max_iterations"]
    p.adjacency_min, p.adjacency_max = b["adjacency_factor"]
    p.circle_positions = b["circle_positions"]
    p.skip_occluded = b["skip_occluded"]
    p.skip_unspannable = b["skip_unspannable"]
    p.alpha1_deg = list(b["growth"]["alpha1_deg"])
    p.alpha2_deg = b["growth"]["alpha2_deg"]
    return p


@dataclass
class Result:
    spec: dict
    grains: Any          # native GrainList, all grains created
    packing: Any         # native Packing (poses and statistics)
    element: Any         # native Element (box-cut grains)
    mesh: Any            # native TetMesh of the element
    bond: Any            # native BondResult
    timings_s: dict = field(default_factory=dict)
    grain_source: dict = field(default_factory=lambda: {"source": "convex"})  # library, files drawn

    def region_volumes(self) -> dict:
        """Volumes of pore, grain and bond cells (um^3) from the tetrahedra."""
        import numpy as np

        p, t = self.mesh.points, self.mesh.tets
        a = p[t[:, 0]]
        vol = np.abs(np.einsum("ij,ij->i", p[t[:, 1]] - a, np.cross(p[t[:, 2]] - a, p[t[:, 3]] - a))) / 6.0
        grain = self.mesh.grain >= 0
        bond = self.bond.cell_bridge >= 0
        return {"grain": float(vol[grain].sum()), "bond": float(vol[bond].sum()),
                "pore": float(vol[~grain & ~bond].sum()), "total": float(vol.sum())}

    def report(self) -> dict:
        st = self.packing.stats
        octants = list(st["octants"])
        in_box = self.element.grains
        sizes = [g.size for g in self.grains]
        lo, hi = self.element.box
        vbox = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2])
        volumes = self.region_volumes()
        per_grain = {g.id: 0 for g in in_box}
        for b in self.bond.bridges:
            per_grain[b.grain_i] += 1
            per_grain[b.grain_j] += 1
        histogram: dict[str, int] = {}
        for n in sorted(per_grain.values()):
            histogram[str(n)] = histogram.get(str(n), 0) + 1
        return {
            "version": __version__,
            "spec": self.spec,
            "seed": self.spec["seed"],
            "grains_created": len(self.grains),
            "grains_in_box": len(in_box),
            "grains_cut_by_box": sum(1 for g in in_box if g.cut),
            "grain_volume_fraction": self.element.grain_fraction,
            "octant_grain_fractions": octants,
            "octant_index": "ix + 2*iy + 4*iz, where i = 0 for the lower and 1 for the upper half",
            "octant_spread": max(octants) - min(octants),
            "octant_grain_fractions_before_relaxation": list(st["octants_before_relax"]),
            "core_grain_fraction": st["core_fraction"],
            "core_grain_fraction_before_relaxation": st["core_fraction_before_relax"],
            "core_definition": "central box of half the element's edges (1/8 of its volume)",
            "grains": {
                "nominal_size_um": self.spec["grains"]["size_um"],
                "mean_sieve_size_um": statistics.fmean(sizes),
                "sieve_size_spread": statistics.pstdev(sizes) / statistics.fmean(sizes),
                "mean_volume_um3": statistics.fmean(g.volume for g in self.grains),
                "max_bounding_radius_um": max(g.bounding_sphere[1] for g in self.grains),
                "size_definition": "nominal size = upper sieve aperture of the FEPA / ISO 6106 grit "
                                   "class; a grain's sieve size is the side of the smallest square "
                                   "opening it passes through",
                "non_convex": sum(1 for g in self.grains if not g.convex),
                **self.grain_source,
            },
            "packing": {
                "initial_fraction": st["initial_fraction"],
                "lattice_radius_um": st["lattice_radius_um"],
                "lattice_scale": st["lattice_scale"],
                "fraction_before_cut": st["fraction"],
                "compaction_sweeps": st["compaction_sweeps"],
                "compaction_moves_accepted": st["compaction_moves_accepted"],
                "compaction_moves_tried": st["compaction_moves_tried"],
                "relaxed_grains": st["relaxed_grains"],
                "relax_sweeps": st["relax_sweeps"],
                "relax_moves_accepted": st["relax_moves_accepted"],
                "relax_moves_tried": st["relax_moves_tried"],
                "face_clearance_violations": st["face_clearance_violations"],
            },
            "tetrahedra": self.mesh.num_tets,
            "mesh_grain_region_error": self.mesh.grain_region_error,
            "bond_volume_fraction": volumes["bond"] / vbox,
            "pore_volume_fraction": volumes["pore"] / vbox,
            "bridges": len(self.bond.bridges),
            "bridges_per_grain": histogram,
            "bond_iterations": [{"factor": f, "bond_volume_fraction": v} for f, v in self.bond.iterations],
            "bond_converged": self.bond.converged,
            "bond": {
                "cells_in_several_bridges": self.bond.cells_in_several_bridges,
                "mean_end_circle_radius_um": (statistics.fmean([(b.ri + b.rj) / 2 for b in self.bond.bridges])
                                              if len(self.bond.bridges) else 0.0),
            },
            "timings_s": _with_total(self.timings_s),
        }


def _with_total(timings: dict) -> dict:
    """Stage times and their sum (sub-stage keys, with a dot, are parts of a stage)."""
    out = dict(timings)
    out["total"] = sum(v for k, v in timings.items() if "." not in k and k != "total")
    return out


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
    except native.UnreachableFraction as exc:
        # Not a crash: the spec asks for more than the grains can give.
        raise SpecError("grains.volume_fraction", str(exc)) from None
    timings["packing"] = time.perf_counter() - t
    st = packing.stats
    timings["packing.lattice"] = st["lattice_seconds"]
    timings["packing.compaction"] = st["compaction_seconds"]
    timings["packing.relaxation"] = st["relaxation_seconds"]

    if not cb("cut", 0.0):
        raise native.Cancelled("cancelled by the caller")
    t = time.perf_counter()
    element = native.cut_element(grains, packing, params.box, threads)
    timings["cut"] = time.perf_counter() - t
    if not cb("mesh", 0.0):
        raise native.Cancelled("cancelled by the caller")

    t = time.perf_counter()
    mesh = native.mesh_element(element, mesh_options(spec, native), cb)
    timings["mesh"] = time.perf_counter() - t
    if not cb("mesh", 1.0):
        raise native.Cancelled("cancelled by the caller")

    t = time.perf_counter()
    try:
        bond = native.make_bond(mesh, element, grains, packing, bond_params(spec, native), seed, threads, cb)
    except native.UnreachableBond as exc:
        raise SpecError("bond.volume_fraction", str(exc)) from None
    timings["bond"] = time.perf_counter() - t
    timings["bond.init"] = bond.init_seconds
    timings["bond.cells"] = bond.cells_seconds
    timings["bond.queries"] = bond.query_seconds
    return Result(spec, grains, packing, element, mesh, bond, timings, source)
