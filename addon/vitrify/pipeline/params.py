"""The spec-to-native parameter builders: each stage's native parameter object from
the validated spec (``spec.validate``). The native fields carry the spec's key names,
so a builder copies keys by name (``_copy``); only what is not a plain copy is
written out (the shape list, the box and the grain fraction the packing aims at,
element.periodic, packing.contacts as contacts_by_removal, the worker's path)."""

from __future__ import annotations

import os
from typing import Any

ALL_SHAPES = ["tetrahedron", "octahedron", "hexahedron", "icosahedron"]


def _copy(target, table: dict, keys: tuple[str, ...]):
    """Set each of ``keys`` of ``target`` to the spec table's value of that key."""
    for key in keys:
        setattr(target, key, table[key])
    return target


def box_size(spec: dict) -> list[float]:
    s = spec["element"]["size_um"]
    return list(s) if isinstance(s, list) else [s, s, s]


def grain_params(spec: dict, native) -> Any:
    g = spec["grains"]
    p = _copy(native.GrainParams(), g, ("count", "size_um", "size_spread"))
    p.shapes = ALL_SHAPES if g["shape"] == "mixed" else [g["shape"]]
    p.randomization = _copy(native.GrainRandomization(), g["randomization"], (
        "stretch", "vertex_jitter", "corner_cut_probability", "corner_cut_depth", "edge_cut_probability",
        "edge_cut_depth", "cut_tilt_deg"))
    return p


# packing.max_sweeps = 0: the paper's compaction projects its rate onto the sweeps left
# and stops early, within some thousand; the Monte Carlo compression slows down near
# jamming and stops where it gains less than 1e-4 over 1000 sweeps (docs/packing.md).
AUTOMATIC_MAX_SWEEPS = {"paper": 4000, "monte_carlo": 500000}


def packing_params(spec: dict, native) -> Any:
    p = _copy(native.PackingParams(), spec["packing"], (
        "method", "compact_toward", "plane_axis", "rotations", "relax", "relax_sweeps", "min_gap_um", "stickiness",
        "contact_range_um"))
    sweeps = spec["packing"]["max_sweeps"]
    p.max_sweeps = sweeps if sweeps > 0 else AUTOMATIC_MAX_SWEEPS[spec["packing"]["method"]]
    p.box = ((0.0, 0.0, 0.0), tuple(box_size(spec)))
    p.volume_fraction = spec["grains"]["volume_fraction"]
    p.periodic = spec["element"]["periodic"]
    p.contacts_by_removal = spec["packing"]["contacts"] == "jammed"
    return p


def mesh_options(spec: dict, native) -> Any:
    o = _copy(native.MeshOptions(), spec["mesh"], ("max_tet_volume_um3", "max_grain_face_area_um2"))
    o.worker = tetgen_worker(native)
    return o


def tetgen_worker(native) -> str:
    """The vitrify-tetgen executable, built beside the native module."""
    return os.path.join(os.path.dirname(os.path.abspath(native.__file__)), "vitrify-tetgen")


def bond_params(spec: dict, native) -> Any:
    b = spec["bond"]
    p = _copy(native.BondParams(), b, ("model", "volume_fraction", "tolerance", "max_iterations",
                                       "adjacency_factor", "circle_positions", "skip_occluded",
                                       "skip_unspannable"))
    _copy(p, b["attachment"], ("width", "thickness"))
    return _copy(p, b["growth"], ("alpha1_deg", "alpha2_deg"))
