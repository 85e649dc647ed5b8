"""Lengths in the scene: 1 Blender unit is 1 mm; the element's coordinates are in
millimetres (the pipeline's micrometres times 1e-3).

Why millimetres: Blender 3.4's interface ignores a unit scale below about 1e-4, so
1 unit = 1 um (scale 1e-6) showed every length 10^6 too large; at 1 mm per unit
(scale 1e-3) the Item panel and Dimensions read true micrometres, an element of a
few hundred micrometres is a fraction of a unit (Blender's default clipping and
float precision suit it), and a scene already set up in millimetres shows it right
without any change.

The scene's unit settings are the user's: Generate leaves them alone unless the
add-on preference says otherwise. The panel says when the scene does not show
millimetre units truly and offers to set them (``use_micrometres``).
"""

from __future__ import annotations

import numpy as np

BU_PER_UM = 1e-3  # Blender units per micrometre
UM_PER_BU = 1e3
SCALE_LENGTH = 1e-3  # the unit scale that makes 1 unit read as 1 mm
UNIT_TAG = "vitrify_um_per_unit"  # on an element's collection: its coordinates' unit


def to_bu(um):
    """Micrometres (numbers or arrays) to Blender units."""
    return np.asarray(um, dtype=float) * BU_PER_UM


def um_per_unit(coll) -> float:
    """The micrometres per Blender unit of an element's objects: 1000, or 1 for an
    element built before the scene used millimetres (its coordinates were micrometres)."""
    return float(coll.get(UNIT_TAG, 1.0))


def shows_true_lengths(scene) -> bool:
    """Whether the scene's unit settings show 1 Blender unit as 1 mm (any metric length
    unit then reads true values)."""
    us = scene.unit_settings
    return us.system == "METRIC" and abs(us.scale_length - SCALE_LENGTH) <= 1e-9


def use_micrometres(scene) -> None:
    """Metric units, 1 unit = 1 mm, lengths shown in micrometres."""
    us = scene.unit_settings
    us.system = "METRIC"
    us.scale_length = SCALE_LENGTH
    us.length_unit = "MICROMETERS"


def length_text(scene, value_bu: float) -> str:
    """A length in Blender units as the scene's interface shows it (Item panel,
    Dimensions): its unit system, scale and length unit."""
    import bpy

    us = scene.unit_settings
    if us.system == "NONE":
        return f"{value_bu:g}"
    return bpy.utils.units.to_string(us.system, "LENGTH", value_bu * us.scale_length, precision=5,
                                     split_unit=us.use_separate, compatible_unit=False)
