"""The stages in order (``run``), what they produce (``result``: the native outputs
and the report), the spec-to-native parameters (``params``), where grains come from
(``grain_sources``), a run in a worker thread (``jobs``) and what a Blender scene is
built from (``scene_data``). No ``bpy``."""

from .params import bond_params, box_size, grain_params, mesh_options, packing_params, tetgen_worker
from .result import Result
from .run import build_element, run, solid_bond

__all__ = ["Result", "bond_params", "box_size", "build_element", "grain_params", "mesh_options", "packing_params",
           "run", "solid_bond", "tetgen_worker"]
