"""Spec presets offered by the Blender panel (and usable from scripts): partial specs,
completed by the defaults. The paper's second element uses CT-scanned grains, which
are not yet supported; its preset keeps the element's sizes and fractions with
randomized convex grains of mixed shapes, and a mesh scaled with the grain size."""

from __future__ import annotations

PRESETS: dict[str, tuple[str, dict]] = {
    "paper_left": ("Paper, Fig. 16 left",
                   {}),  # the built-in default: 125 tetrahedra of 46 um, 40 % grain, 20 % bond, 160 um
    "paper_right": ("Paper, Fig. 16 right (convex grains)",
                    {"element": {"size_um": 320.0},
                     "grains": {"shape": "mixed", "count": 125, "size_um": 91.0, "volume_fraction": 0.35},
                     # Two growth steps: with the default three, the growth alone exceeds 15 %
                     # at this mesh (docs/bond.md, resolution study).
                     "bond": {"volume_fraction": 0.15, "growth": {"alpha1_deg": [30.0, 60.0]}},
                     # (91/46)^3 times the default, the same cells per grain.
                     "mesh": {"max_tet_volume_um3": 155.0}}),
    "quick": ("Small and quick",
              {"seed": 3, "element": {"size_um": 100.0},
               "grains": {"shape": "octahedron", "count": 40, "size_um": 40.0, "volume_fraction": 0.30},
               "packing": {"relax_sweeps": 10}}),
}


def preset(name: str) -> dict:
    """The complete, validated spec of a preset."""
    from .spec import validate

    if name not in PRESETS:
        raise KeyError(f"preset: must be one of {', '.join(PRESETS)}, got {name!r}")
    return validate(PRESETS[name][1])
