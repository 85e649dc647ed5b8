"""Sidebar panel: 3D View > Sidebar > Vitrify. The preset button (Blender's preset
popover: the built-in presets, the user's own, add and remove), spec load/save through
the file browser, every spec field that applies (generated from the schema), Generate
with stage and percent, the last report, the cutaway and the figures.

Fields are drawn as Blender's property-split layouts: a right-aligned label in the
first 40 % of the row, then the value, then its unit (µm, µm³, °) in a column of its
own, so that labels stay short enough for the sidebar at its default width.
"""

from __future__ import annotations

import bpy

from .. import __version__
from ..spec import SCHEMA, fields

SPLIT = 0.4  # Blender's property split: the label column's share of the row
UNIT_UNITS = 1.6  # the unit column's width, in Blender's UI units
NUMERIC = ("int", "float", "size", "range", "floats")
_FIELDS = dict(fields())


def _wrap(text: str, width: int) -> list[str]:
    lines, cur = [], ""
    for word in text.split():
        if cur and len(cur) + 1 + len(word) > width:
            lines.append(cur)
            cur = word
        else:
            cur = f"{cur} {word}".strip()
    return lines + ([cur] if cur else [])


def applies(key: str, s) -> bool:
    """Whether the panel shows a spec field: when it takes part in a run with the
    other fields' values, or when it holds a value other than its default (a field set
    and then made moot can still be what the spec check refuses, so it stays in
    sight). The spec file keeps them all."""
    from .props import prop_name

    if _takes_part(key, s):
        return True
    f = _FIELDS[key]
    if f.kind not in ("bool", "int", "float", "str"):
        return False
    value = getattr(s, prop_name(key))
    if f.kind == "float":  # Blender's single precision: the decimal the field holds
        value = float(f"{value:.7g}")
    return value != f.default


def _takes_part(key: str, s) -> bool:
    from .props import prop_name

    source = getattr(s, prop_name("grains.source"))
    method = getattr(s, prop_name("packing.method"))
    if key == "grains.meshes":
        return source == "meshes"
    if key.startswith("grains.ct."):
        return source == "ct"
    if key == "grains.shape" or key.startswith("grains.randomization."):
        return source == "convex"
    if key in ("packing.compact_toward", "packing.plane_axis"):
        # monte_carlo has no compaction target (packing.method's documentation).
        if method != "paper":
            return False
        return key != "packing.plane_axis" or getattr(s, prop_name("packing.compact_toward")) == "plane"
    if key in ("packing.contacts", "packing.stickiness", "packing.contact_range_um"):
        return method == "monte_carlo"
    if key.startswith("bond.attachment."):
        return getattr(s, prop_name("bond.model")) == "solid"
    return True


def rows(key: str) -> list[tuple[str, int | None, str]]:
    """The rows a field is drawn as: (label, vector index or None, unit symbol)."""
    from .props import short_label, unit_symbol

    f = _FIELDS[key]
    label, unit = short_label(key), unit_symbol(f.unit) if f.unit else ""
    if f.kind == "size":
        return [(f"{label} X", 0, unit), ("Y", 1, unit), ("Z", 2, unit)]
    if f.kind == "range":
        return [(f"{label} min", 0, unit), ("Max", 1, unit)]
    return [(label, None, unit)]


def draw_field(layout, s, key: str) -> None:
    from .props import prop_name

    f = _FIELDS[key]
    name = prop_name(key)
    fraction = f.kind == "float" and f.minimum == 0.0 and f.maximum == 1.0
    col = layout.column(align=True)
    for label, index, unit in rows(key):
        split = col.split(factor=SPLIT, align=True)
        left = split.row()
        left.alignment = "RIGHT"
        right = split.row(align=True)
        if f.kind == "bool":
            # Blender's convention for booleans in a split layout: the checkbox with its
            # text in the value column.
            left.label(text="")
            right.prop(s, name, text=label)
            continue
        left.label(text=label)
        if index is None:
            right.prop(s, name, text="", slider=fraction)
        else:
            right.prop(s, name, index=index, text="")
        if f.kind in NUMERIC:  # numbers get their unit (or a blank) in a column of their own
            unit_col = right.row()
            unit_col.ui_units_x = UNIT_UNITS
            unit_col.label(text=unit)


def drawn_labels(s) -> dict[str, list[str]]:
    """The texts the spec fields are drawn with for the present values, by where they
    sit: 'label' (the label column) or 'checkbox' (a boolean's text beside its box in
    the value column). For the test that they fit."""
    out: dict[str, list[str]] = {"label": [], "checkbox": []}
    for key in _FIELDS:
        if applies(key, s):
            where = "checkbox" if _FIELDS[key].kind == "bool" else "label"
            out[where] += [label for label, _, _ in rows(key)]
    return out


class _Sidebar:
    """Where every Vitrify panel sits: the 3D view's sidebar, tab Vitrify."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Vitrify"


class _SubPanel(_Sidebar):
    bl_parent_id = "VITRIFY_PT_main"


class VITRIFY_PT_presets(bpy.types.Panel):
    """Blender's preset popover: the built-in presets, then the user's own (saved with
    +, removed with -, as files in Blender's user presets folder 'vitrify')."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "HEADER"
    bl_label = "Presets"
    preset_subdir = "vitrify"
    preset_operator = "script.execute_preset"
    preset_add_operator = "vitrify.preset_add"

    def draw(self, context):
        from ..spec import presets
        from .props import PRESET_DEFAULTS

        layout = self.layout
        layout.emboss = "PULLDOWN_MENU"
        layout.operator_context = "EXEC_DEFAULT"
        col = layout.column(align=True)
        col.label(text="Built in")
        col.operator("vitrify.apply_preset", text=PRESET_DEFAULTS[1]).name = PRESET_DEFAULTS[0]
        for key, (label, _) in presets.PRESETS.items():
            col.operator("vitrify.apply_preset", text=label).name = key
        layout.separator()
        layout.label(text="Your presets")
        bpy.types.Menu.path_menu(self, bpy.utils.preset_paths(self.preset_subdir), self.preset_operator,
                                 props_default={"menu_idname": self.bl_idname},
                                 add_operator=self.preset_add_operator)

    @staticmethod
    def reset_cb(context):
        """Before a preset file runs (script.execute_preset): its values are not an
        edit."""
        from . import props

        props._applying = True

    @classmethod
    def post_cb(cls, context):
        from . import props

        props._applying = False
        context.scene.vitrify.preset_name = cls.bl_label


class VITRIFY_PT_main(_Sidebar, bpy.types.Panel):
    bl_label = f"Vitrify {__version__}"
    bl_idname = "VITRIFY_PT_main"

    def draw(self, context):
        from . import session, units
        from .scene import elements

        layout = self.layout
        if session.native_status:
            box = layout.box()
            box.alert = True
            for line in _wrap(session.native_status, 40):
                box.label(text=line)
            return
        s = context.scene.vitrify
        in_mm = [c for c in elements(context.scene) if units.um_per_unit(c) == units.UM_PER_BU]
        if in_mm and not units.shows_true_lengths(context.scene):
            # The element is in millimetres (units.py); this scene's units show other
            # numbers, so say so rather than change the user's settings unasked.
            box = layout.box()
            box.label(text="Scene unit is not 1 mm:", icon="INFO")
            box.label(text="lengths read wrong here")
            box.operator("vitrify.use_micrometres")
        split = layout.split(factor=SPLIT, align=True)
        left = split.row()
        left.alignment = "RIGHT"
        left.label(text="Preset")
        split.popover(panel="VITRIFY_PT_presets", text=s.preset_name, icon="PRESET")
        row = layout.row(align=True)
        row.operator("vitrify.load_spec", text="Load", icon="FILE_FOLDER")
        row.operator("vitrify.save_spec", text="Save", icon="FILE_TICK")
        draw_field(layout, s, "seed")
        layout.operator("vitrify.preview_grains", icon="MESH_ICOSPHERE")
        col = layout.column()
        col.use_property_split = True
        col.use_property_decorate = False
        col.prop(s, "output_dir")
        job = session.running_job()
        if job is not None and not job.done:
            col = layout.column()
            col.label(text=f"{job.stage}: {100 * job.fraction:.0f} %", icon="TIME")
            col.operator("vitrify.cancel", icon="CANCEL")
        else:
            layout.operator("vitrify.generate", icon="PLAY")


def _section_panel(table: str, schema: dict):
    keys = [k for k in _FIELDS if k.startswith(table + ".")]

    def draw(self, context):
        s = context.scene.vitrify
        col = self.layout.column()
        for key in keys:
            if applies(key, s):
                draw_field(col, s, key)

    return type(f"VITRIFY_PT_spec_{table}", (_SubPanel, bpy.types.Panel), {
        "bl_label": f"Spec: {table}", "bl_idname": f"VITRIFY_PT_spec_{table}",
        "bl_options": {"DEFAULT_CLOSED"}, "draw": draw})


class VITRIFY_PT_report(_SubPanel, bpy.types.Panel):
    bl_label = "Last run"
    bl_idname = "VITRIFY_PT_report"

    def draw(self, context):
        from .session import active_element
        from .scene import element_report

        coll = active_element(context)
        col = self.layout.column(align=True)
        if coll is None:
            col.label(text="No element yet")
            return
        r = element_report(coll)
        col.label(text=coll.name)
        col.label(text=f"Grains in box: {r['grains_in_box']} of {r['grains_created']}")
        col.label(text=f"Grain fraction: {r['grain_volume_fraction']:.4f}")
        col.label(text=f"Bond fraction: {r['bond_volume_fraction']:.4f} "
                       f"({len(r['bond_iterations'])} iterations)")
        col.label(text=f"Pore fraction: {r['pore_volume_fraction']:.4f}")
        col.label(text=f"Bridges: {r['bridges']}, tetrahedra: {r['tetrahedra']}")
        col.label(text=f"Time: {r['timings_s'].get('total', 0.0):.1f} s")
        _draw_properties(self.layout, coll)


def _draw_properties(layout, coll) -> None:
    """The element's properties (the last 'Properties' computed for it) and the button."""
    import json

    from .session import properties_job

    box = layout.box()
    col = box.column(align=True)
    summary = coll.get("vitrify_properties")
    if summary:
        p = json.loads(summary)
        # Short enough for the sidebar's default width (kinematic conditions give the
        # upper bound, static the lower; the tooltip-free box has no room for more).
        names = {"kinematic": "upper", "static": "lower", "periodic": "periodic"}
        for kind, e in p["E"].items():
            col.label(text=f"E {names.get(kind, kind)}: {e:.1f} GPa, ν {p['nu'][kind]:.2f}")
        if "thermal_conductivity_w_mk" in p:
            k = p["thermal_conductivity_w_mk"]
            col.label(text="k x y z: " + " ".join(f"{v:.2f}" for v in k) + " W/mK")
            f = ["–" if v is None else f"{v:.2f}" for v in p["formation_factor"]]
            col.label(text="F x y z: " + " ".join(f))
        if p.get("permeability_um2"):
            kd = ["–" if v is None else f"{v:.3g}" for v in p["permeability_um2"]]
            col.label(text="K x y z: " + " ".join(kd) + " µm²")
    job = properties_job()
    if job is not None and not job.done and job.folder == bpy.path.abspath(coll.get("vitrify_output_dir", "")):
        col.label(text=f"{job.stage} (Esc stops it)", icon="TIME")
    else:
        col.operator("vitrify.properties", icon="MOD_PHYSICS")
        col.prop(bpy.context.scene.vitrify, "properties_permeability", text="With permeability")


class VITRIFY_PT_cut(_SubPanel, bpy.types.Panel):
    bl_label = "Cutaway and figures"
    bl_idname = "VITRIFY_PT_cut"

    def draw(self, context):
        s = context.scene.vitrify
        col = self.layout.column()
        col.use_property_split = True
        col.use_property_decorate = False
        row = col.row(align=True)
        row.prop(s, "section_axis", expand=True)
        col.prop(s, "section_position_um", text="Position µm")
        row = col.row(align=True)
        row.prop(s, "section_keep", expand=True)
        row = col.row(align=True)
        row.operator("vitrify.cut", icon="MOD_BOOLEAN")
        row.operator("vitrify.uncut")
        col.prop(s, "section_pixel_um", text="Pixel µm")
        col.operator("vitrify.section_image", icon="IMAGE_DATA")
        from .session import active_element

        coll = active_element(context)
        if coll is not None and "vitrify_section_stats" in coll:
            import json

            st = json.loads(coll["vitrify_section_stats"])
            f = st["area_fractions"]
            box = col.box()
            box.label(text=f"Section {st['axis']} = {st['position_um']:.1f} µm")
            box.label(text=f"Grain {f['grain']:.3f}, bond {f['bond']:.3f}, pore {f['pore']:.3f}")
            box.label(text=f"{st['grains_per_mm2']:.0f} grain sections/mm²")
            box.label(text=f"Mean diameter {st['equivalent_diameter_um']['mean'] or 0:.1f} µm")
            box.label(text=f"Gap {st['gap_um']['mean'] or 0:.1f} µm, image 'Vitrify section'")
        col.separator()
        col.prop(s, "render_engine")
        col.prop(s, "render_size")
        if s.render_engine != "workbench":
            col.prop(s, "render_samples")
        row = col.row(heading="Show")
        row.prop(s, "render_legend")
        row.prop(s, "render_scale_bar")
        col.prop(s, "render_transparent")
        from .session import render_job

        job = render_job()
        if job is not None and not job.done:
            col.label(text=f"{job.stage} (Esc stops it)", icon="TIME")
        else:
            col.operator("vitrify.render", icon="RENDER_STILL")


spec_panels = tuple(_section_panel(t, sub) for t, sub in SCHEMA.items() if isinstance(sub, dict))
classes = (VITRIFY_PT_presets, VITRIFY_PT_main, VITRIFY_PT_report, *spec_panels, VITRIFY_PT_cut)
