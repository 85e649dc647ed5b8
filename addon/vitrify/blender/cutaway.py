"""The cutaway: the element cut open by an axis-aligned plane, with closed caps from
the tetrahedral mesh (vitrify.analysis.plane_cut), coloured by region. A real cut of the geometry,
not a camera clip: the cut objects replace the uncut ones in viewport and renders."""

from __future__ import annotations

import json

import bpy
import numpy as np

from ..analysis import plane_cut
from ..io.regions import REGION_BOND, REGION_GRAIN
from . import materials
from .scene import mesh_object, remove_data
from .units import um_per_unit

CUTAWAY = "vitrify_cutaway"
FIELD = "vitrify_field"  # on a cutaway coloured by a field (colour_by_cells)
# The uncut objects the cut replaces. Bond bridges are in the element's own objects only
# in elements built before they had a sub-collection of their own (whose visibility the
# user sets, so the cut leaves it alone).
UNCUT = ("Grains", "Bond", "Bond bridges")


def _uncut(coll):
    return [o for o in coll.objects if o.name.split(".")[0] in UNCUT]


def remove_cutaway(coll: bpy.types.Collection) -> None:
    """Remove the element's cutaway, if any, and show the uncut objects again."""
    for child in list(coll.children):
        if CUTAWAY in child:
            remove_data(list(child.objects) + [child])
    for obj in _uncut(coll):
        obj.hide_viewport = obj.hide_render = False


def make_cutaway(coll: bpy.types.Collection, data, axis: str, position: float, keep: str = "below"):
    """Cut the element by the plane x[axis] = position (um), keeping the part below or
    above it. Returns the cutaway collection (a child of the element's collection)."""
    if keep not in ("below", "above"):
        raise plane_cut.SectionError(f"section.keep: must be 'below' or 'above', got {keep!r}")
    t = data.tets
    region = t.region
    label = np.where(t.grain_id >= 0, t.grain_id, t.bridge_id).astype(np.int32)
    sec = plane_cut.cut(t.points, t.tets, t.neighbours, region, label, axis, position, keep == "above",
                      regions=(REGION_GRAIN, REGION_BOND))
    s = sec.surface
    mats = materials.ensure()
    scale = 1.0 / um_per_unit(coll)  # the cut in the element's own unit
    created = []
    try:
        objs = []
        for reg, name, attr, surface_mat, cap_mat in (
                (REGION_GRAIN, "Grains (cut)", "grain_id", mats.grain, mats.grain_cap),
                (REGION_BOND, "Bond (cut)", "bridge_id", mats.bond, mats.bond_cap)):
            # The bond's faces against grains coincide with the grains' own: shown once.
            shown = (s.region == reg) & ~((s.region == REGION_BOND) & (s.other == REGION_GRAIN))
            part = s.select(shown)
            obj = mesh_object(name, part.vertices, part.triangles, {attr: part.label, "cap": part.cap.astype(np.int32),
                                                                    "tet": part.tet},
                              material_index=part.cap.astype(np.int32), units_per_um=scale)
            created.append(obj)
            obj.data.materials.append(surface_mat)
            obj.data.materials.append(cap_mat)
            objs.append(obj)
        # The 2D section: the caps alone, grains grey and bond black (pores stay empty).
        caps = s.select(s.cap)
        flat = mesh_object("Section", caps.vertices, caps.triangles, {"region": caps.region, "tet": caps.tet},
                           material_index=(caps.region == REGION_BOND).astype(np.int32), units_per_um=scale)
        created.append(flat)
        flat.data.materials.append(mats.section_grain)
        flat.data.materials.append(mats.section_bond)
        flat.hide_viewport = flat.hide_render = True
        objs.append(flat)
        sub = bpy.data.collections.new("Cutaway")
        created.append(sub)
    except Exception:
        remove_data(created)
        raise
    remove_cutaway(coll)
    sub[CUTAWAY] = json.dumps({"axis": "xyz"[sec.axis], "position_um": sec.requested, "plane_um": sec.position,
                               "keep": keep})
    for obj in objs:
        sub.objects.link(obj)
    coll.children.link(sub)
    for obj in _uncut(coll):
        obj.hide_viewport = obj.hide_render = True
    return sub


def colour_by_cells(coll: bpy.types.Collection, values: np.ndarray, scale) -> None:
    """Colour the element's cutaway by a field per tetrahedron (``values``, in the
    element's cell order) on the colour scale ``scale`` (io.colour_scale): each face
    takes the colour of the tetrahedron it comes from (its face attribute "tet"), the
    surfaces shaded, the cut faces flat."""
    sub = cutaway_of(coll)
    if sub is None:
        raise RuntimeError("no cutaway: cut the element first (vitrify.cut)")
    values = np.asarray(values, dtype=float)
    surface, flat = materials.field_materials()
    sub[FIELD] = 1  # the renders want this field's colour bar, not the regions' legend
    for obj in sub.objects:
        mesh = obj.data
        if "tet" not in mesh.attributes:
            raise RuntimeError(f"{obj.name}: a cutaway made before faces kept their tetrahedron; cut again")
        tet = np.empty(len(mesh.polygons), dtype=np.int32)
        mesh.attributes["tet"].data.foreach_get("value", tet)
        rgba = scale.linear_rgba(values[tet]).astype(np.float32)
        attr = mesh.color_attributes.get(materials.FIELD_ATTRIBUTE) or mesh.color_attributes.new(
            materials.FIELD_ATTRIBUTE, "FLOAT_COLOR", "CORNER")
        attr.data.foreach_set("color", np.repeat(rgba, 3, axis=0).ravel())  # three corners per triangle
        mesh.color_attributes.active_color = attr
        # Material slot 0 holds the surfaces, 1 the cut faces (the section: both flat).
        section = obj.name.startswith("Section")
        mesh.materials.clear()
        mesh.materials.append(flat if section else surface)
        mesh.materials.append(flat)


def colour_by_stress(coll: bpy.types.Collection, folder: str):
    """Colour the element's cutaway by the largest principal stress per tetrahedron of
    ``folder``'s stress.vtu (written by 'vitrify properties'; the tetrahedra must be
    the element's own, which the command checks by its element_sha256). Returns the
    colour scale (io.colour_scale: -L to +L, L the 95th percentile of |sigma_1| by
    volume), for the figures' colour bar."""
    import os

    from ..analysis.bridge_stress import tet_volumes
    from ..io import colour_scale, stress_field
    from ..io.vtu import read_vtu

    load = stress_field.check(folder, option="colour_by_stress")["bridge_stress"]
    points, tets, cells = read_vtu(os.path.join(folder, stress_field.STRESS_VTU))
    sigma1 = cells["max_principal"]
    scale = colour_scale.symmetric(sigma1, ["largest principal", "stress per unit", f"stress along {load['axis']}",
                                            f"({load['boundary']} boundary)"], weights=tet_volumes(points, tets))
    colour_by_cells(coll, sigma1, scale)
    return scale


def cutaway_of(coll: bpy.types.Collection):
    for child in coll.children:
        if CUTAWAY in child:
            return child
    return None
