"""Spec presets offered by the Blender panel, the ``vitrify generate --preset`` option
and scripts: partial specs, completed by the defaults.

The paper's second element (Fig. 16 right) comes twice: with grains extracted from
the shared CT stack of angular sand grains (``paper_right_ct``, as in the paper) and
with randomized convex grains of mixed shapes (``paper_right``, no data needed).
Relative paths in a preset are relative to the shared data folder: $VITRIFY_SHARED_DATA,
or ``../shared/data`` next to the project folder."""

from __future__ import annotations

import os

PRESETS: dict[str, tuple[str, dict]] = {
    # The paper's two elements with the paper's procedure throughout (its packing and
    # bond model), so that they stay comparable with the publication; the built-in
    # default is paper_left's composition with the default (random) packing and
    # (mesh-independent) bond.
    "paper_left": ("Paper, Fig. 16 left",
                   {"packing": {"method": "paper"}, "bond": {"model": "paper"}}),  # 125 tetrahedra of 46 um, 40 % grain, 20 % bond, 160 um
    "paper_right": ("Paper, Fig. 16 right (convex grains)",
                    {"element": {"size_um": 320.0},
                     "grains": {"shape": "mixed", "count": 125, "size_um": 91.0, "volume_fraction": 0.35},
                     "packing": {"method": "paper"},
                     # Two growth steps: with the default three, the growth alone exceeds 15 %
                     # at this mesh (docs/bond.md, resolution study).
                     "bond": {"model": "paper", "volume_fraction": 0.15, "growth": {"alpha1_deg": [30.0, 60.0]}},
                     # (91/46)^3 times the default, the same cells per grain.
                     "mesh": {"max_tet_volume_um3": 155.0}}),
    "paper_right_ct": ("Paper, Fig. 16 right (CT grains)",
                       {"element": {"size_um": 320.0},
                        "grains": {"source": "ct", "count": 125, "size_um": 91.0, "volume_fraction": 0.35,
                                   # The stack's voxel size is not stated (its README: ~10-20 um);
                                   # grains are rescaled to size_um, so it only sets the um of the
                                   # library's index.
                                   "ct": {"volume": "ct-bonded-sand/slices", "voxel_size_um": 15.0}},
                        "packing": {"method": "paper"},
                        "bond": {"model": "paper", "volume_fraction": 0.15,
                                 "growth": {"alpha1_deg": [30.0, 60.0]}},
                        "mesh": {"max_tet_volume_um3": 155.0}}),
    "quick": ("Small and quick",
              {"seed": 3, "element": {"size_um": 100.0},
               "grains": {"shape": "octahedron", "count": 40, "size_um": 40.0, "volume_fraction": 0.30},
               "packing": {"relax_sweeps": 10}}),
}


def shared_data() -> str:
    """The shared data folder presets read from: $VITRIFY_SHARED_DATA, or
    ``../shared/data`` relative to the project folder (the one holding ``addon/``)."""
    given = os.environ.get("VITRIFY_SHARED_DATA")
    if given:
        return os.path.abspath(os.path.expanduser(given))
    project = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__)))))
    return os.path.normpath(os.path.join(project, "..", "shared", "data"))


def preset(name: str, data_dir: str | None = None) -> dict:
    """The complete, validated spec of a preset, its paths made absolute against
    ``data_dir`` (the add-on's preference), else ``shared_data()``."""
    from . import resolve_paths, validate

    if name not in PRESETS:
        raise KeyError(f"preset: must be one of {', '.join(PRESETS)}, got {name!r}")
    base = os.path.abspath(os.path.expanduser(data_dir)) if data_dir else shared_data()
    return validate(resolve_paths(validate(PRESETS[name][1]), base))
