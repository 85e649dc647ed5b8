"""The result of a run: every stage's native output and the report built from them
(``report.json``; its keys are documented in docs/pipeline.md)."""

from __future__ import annotations

import statistics
from dataclasses import dataclass, field
from typing import Any

from .. import __version__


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
    # Solid model: the bond solid's surface, (vertices, triangles, bridge id, grain id
    # or -1 where it meets pore or the box), native.solid_bond_surface.
    bond_surface: Any = None

    def randomness(self) -> dict:
        """report.json's ``randomness`` (randomness.packing_measures), computed
        once: of the grains' centroids in the box and of the created grains' orientations."""
        if "_randomness" not in self.__dict__:
            import numpy as np

            from .randomness import packing_measures

            lo, hi = self.element.box
            # Orientations of the grains created (an image's is its grain's).
            created = list(self.grains)[: len(self.grains) - len(self.packing.image_of)]
            self.__dict__["_randomness"] = packing_measures(
                np.asarray(self.packing.translations), lo, hi, statistics.fmean(g.size for g in created),
                [np.asarray(g.vertices) for g in created], list(self.packing.rotations)[: len(created)])
        return self.__dict__["_randomness"]

    def periodic_partners(self) -> dict:
        """A periodic element's node pairs (io.element_arrays.periodic_partners), cached."""
        if getattr(self, "_partners", None) is None:
            from ..io.element_arrays import periodic_partners

            self._partners = periodic_partners(self.mesh.points, self.element.box)
        return self._partners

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

    def bridges_per_grain(self) -> dict[str, int]:
        """How many grains in the box have 0, 1, 2, ... bridges (keys as strings)."""
        per_grain = {g.id: 0 for g in self.element.grains}
        for b in self.bond.bridges:
            per_grain[b.grain_i] += 1
            per_grain[b.grain_j] += 1
        histogram: dict[str, int] = {}
        for n in sorted(per_grain.values()):
            histogram[str(n)] = histogram.get(str(n), 0) + 1
        return histogram

    def bond_fraction(self) -> float:
        """The bond volume fraction as report.json gives it: the solid's exact volume
        (solid model) or the bond cells' volume (paper model), over the box."""
        lo, hi = self.element.box
        vbox = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2])
        if self.spec["bond"]["model"] == "solid":
            return self.bond.bond_volume / vbox
        return self.region_volumes()["bond"] / vbox

    def report(self, after_timings: dict | None = None) -> dict:
        """report.json; ``after_timings`` adds the times of steps after the run."""
        st = self.packing.stats
        octants = st.octant_grain_fractions
        in_box = self.element.grains
        sizes = [g.size for g in self.grains]
        lo, hi = self.element.box
        vbox = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2])
        volumes = self.region_volumes()
        histogram = self.bridges_per_grain()
        report = {
            "version": __version__,
            "spec": self.spec,
            "seed": self.spec["seed"],
            "grains_created": len(self.grains) - len(self.packing.image_of),
            "grains_in_box": len(in_box),
            "grains_cut_by_box": sum(1 for g in in_box if g.cut),
            "grain_volume_fraction": self.element.grain_fraction,
            "octant_grain_fractions": octants,
            "octant_index": "ix + 2*iy + 4*iz, where i = 0 for the lower and 1 for the upper half",
            "octant_spread": max(octants) - min(octants),
            "octant_grain_fractions_before_relaxation": st.octant_grain_fractions_before_relaxation,
            "core_grain_fraction": st.core_grain_fraction,
            "core_grain_fraction_before_relaxation": st.core_grain_fraction_before_relaxation,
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
            "packing": {k: getattr(st, k) for k in _PACKING_REPORT},
            "randomness": self.randomness(),
            "tetrahedra": self.mesh.num_tets,
            "mesh_grain_region_error": self.mesh.grain_region_error,
            "bond_volume_fraction": volumes["bond"] / vbox,
            "pore_volume_fraction": volumes["pore"] / vbox,
            "bridges": len(self.bond.bridges),
            "bridges_per_grain": histogram,
            "bond_iterations": [{k: getattr(it, k) for k in ("factor", "bond_volume_fraction")}
                                for it in self.bond.iterations],
            "bond_converged": self.bond.converged,
            "bond": {
                "cells_in_several_bridges": self.bond.cells_in_several_bridges,
                "mean_end_circle_radius_um": (statistics.fmean([(b.ri + b.rj) / 2 for b in self.bond.bridges])
                                              if len(self.bond.bridges) else 0.0),
            },
            "timings_s": _with_total(self.timings_s, after_timings or {}),
        }
        if self.element.periodic:
            report["periodic"] = {
                "grains": report["grains_created"],
                "grain_scale": self.grain_source.get("periodic_grain_scale", 1.0),
                "node_pairs": {axis: int((p >= 0).sum()) for axis, p in
                               ((k[-1], v) for k, v in self.periodic_partners().items())},
                "definition": "the element is the packing's periodic cell: a grain crossing a face comes in "
                              "again across the opposite one (its images are further grains, image_of in "
                              "grains.json), opposite mesh faces match node for node (element.vtu point data "
                              "periodic_x/y/z: the copy on the low face of a node on the high face), and a "
                              "bridge across a face is listed once per face it lies at",
            }
        if self.spec["packing"]["method"] == "monte_carlo":
            report["packing"].update({"method": "monte_carlo",
                                      **{k: getattr(st, k) for k in _MONTE_CARLO_REPORT}})
        if self.spec["bond"]["model"] == "solid":
            # The solid's exact volume is the bond fraction; the cells only label the mesh.
            report["bond_volume_fraction"] = self.bond.bond_volume / vbox
            report["mesh_bond_volume_fraction"] = volumes["bond"] / vbox
            report["pore_volume_fraction"] = 1.0 - self.element.grain_fraction - self.bond.bond_volume / vbox
            report["bond"].update(solid_report(self.bond))
        return report


def solid_report(bond) -> dict:
    """The solid model's per-bridge numbers and their distributions."""
    m = bond.measures
    total = bond.bond_volume
    bridges = [{"grain_i": b.grain_i, "grain_j": b.grain_j, "length_um": x.length_um,
                "neck_radius_um": x.neck_radius_um, "volume_um3": x.volume_um3,
                "body_volume_um3": x.body_volume_um3, "contact_area_i_um2": x.contact_area_i_um2,
                "contact_area_j_um2": x.contact_area_j_um2, "angle_i_deg": x.angle_i_deg,
                "angle_j_deg": x.angle_j_deg} for b, x in zip(bond.bridges, m)]

    def dist(key):
        vals = sorted(v[key] for v in bridges)
        if not vals:
            return {}
        return {"min": vals[0], "median": statistics.median(vals), "max": vals[-1],
                "mean": statistics.fmean(vals)}

    return {
        "model": "solid",
        "volume_um3": total,
        "share_in_bodies": bond.body_volume / total if total > 0 else 0.0,
        "share_in_attachments": 1.0 - bond.body_volume / total if total > 0 else 0.0,
        "distributions": {k: dist(k) for k in ("length_um", "neck_radius_um", "volume_um3",
                                                "contact_area_i_um2", "contact_area_j_um2")},
        "per_bridge": bridges,
    }


# With the Monte Carlo method also these (docs/packing.md).
_MONTE_CARLO_REPORT = ("cell_size_um", "start_fraction", "shrinks_tried", "shrinks_accepted", "pressure_sweeps",
                       "volume_moves_accepted", "final_pressure", "box_offset_um",
                       "images", "cut_moves_tried", "cut_moves_accepted", "mean_contacts", "jammed_fraction",
                       "removed_grains")

# report.json's "packing" section: native PackingStats fields of the same names.
_PACKING_REPORT = ("initial_fraction", "lattice_radius_um", "lattice_scale", "fraction_before_cut",
                   "compaction_sweeps", "compaction_moves_accepted", "compaction_moves_tried", "relaxed_grains",
                   "relax_sweeps", "relax_moves_accepted", "relax_moves_tried", "face_clearance_violations")


_STAGE_ORDER = ("grains", "packing", "cut", "mesh", "bond")


def _stage_rank(key: str) -> tuple:
    """Pipeline order of a stage time: the stage, its whole time before its parts
    (``bond`` before ``bond.cells``); the sort is stable, so the parts keep the order
    in which the stage timed them."""
    stage, _, part = key.partition(".")
    rank = _STAGE_ORDER.index(stage) if stage in _STAGE_ORDER else len(_STAGE_ORDER)
    return (rank, stage, part != "")


def _with_total(timings: dict, after: dict) -> dict:
    """Stage times, the total, then the times of steps after the run (``after``, e.g.
    writing the files). The total is the run's wall time (``run``; stages can overlap)
    plus the steps after it; sub-stage keys, with a dot, are parts of a stage."""
    # The mesh runs beside the bond, so the order in which their times arrive varies
    # from run to run; the report lists them in the pipeline's order, the same bytes
    # every run.
    stages = sorted((k for k in timings if k != "run"), key=_stage_rank)
    out = {k: timings[k] for k in stages}
    if "run" in timings:
        out["total"] = timings["run"] + sum(after.values())
    else:
        both = {**timings, **after}
        out["total"] = sum(v for k, v in both.items() if "." not in k and k != "total")
    out.update(after)
    return out
