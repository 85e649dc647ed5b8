"""The spec-to-native parameter builders: each stage's native parameter object from
the validated spec (``spec.validate``). The only place where spec keys meet native
field names."""

from __future__ import annotations

import os
from typing import Any

ALL_SHAPES = ["tetrahedron", "octahedron", "hexahedron", "icosahedron"]

def box_size(spec: dict) -> list[float]:
    s = spec["element"]["size_um"]
    return list(s) if isinstance(s, list) else [s, s, s]


def grain_params(spec: dict, native) -> Any:
    g = spec["grains"]
    r = g["randomization"]
    p = native.GrainParams()
    p.shapes = ALL_SHAPES if g["shape"] == "mixed" else [g["shape"]]
    p.count = g["count"]
    p.size_um = g["size_um"]
    p.size_spread = g["size_spread"]
    rz = native.GrainRandomization()
    rz.stretch = r["stretch"]
    rz.vertex_jitter = r["vertex_jitter"]
    rz.corner_cut_probability = r["corner_cut_probability"]
    rz.corner_cut_depth = r["corner_cut_depth"]
    rz.edge_cut_probability = r["edge_cut_probability"]
    rz.edge_cut_depth = r["edge_cut_depth"]
    rz.cut_tilt_deg = r["cut_tilt_deg"]
    p.randomization = rz
    return p


def packing_params(spec: dict, native) -> Any:
    k = spec["packing"]
    p = native.PackingParams()
    p.box = ((0.0, 0.0, 0.0), tuple(box_size(spec)))
    p.volume_fraction = spec["grains"]["volume_fraction"]
    p.compact_toward = k["compact_toward"]
    p.plane_axis = k["plane_axis"]
    p.rotations = k["rotations"]
    p.relax = k["relax"]
    p.relax_sweeps = k["relax_sweeps"]
    p.min_gap_um = k["min_gap_um"]
    p.max_sweeps = k["max_sweeps"]
    return p


def mesh_options(spec: dict, native) -> Any:
    o = native.MeshOptions()
    o.max_tet_volume_um3 = spec["mesh"]["max_tet_volume_um3"]
    o.max_grain_face_area_um2 = spec["mesh"]["max_grain_face_area_um2"]
    o.worker = tetgen_worker(native)
    return o


def tetgen_worker(native) -> str:
    """The vitrify-tetgen executable, built beside the native module."""
    return os.path.join(os.path.dirname(os.path.abspath(native.__file__)), "vitrify-tetgen")


def bond_params(spec: dict, native) -> Any:
    b = spec["bond"]
    p = native.BondParams()
    p.volume_fraction = b["volume_fraction"]
    p.tolerance = b["tolerance"]
    p.max_iterations = b["max_iterations"]
    p.adjacency_factor = b["adjacency_factor"]
    p.circle_positions = b["circle_positions"]
    p.skip_occluded = b["skip_occluded"]
    p.skip_unspannable = b["skip_unspannable"]
    p.alpha1_deg = list(b["growth"]["alpha1_deg"])
    p.alpha2_deg = b["growth"]["alpha2_deg"]
    return p
