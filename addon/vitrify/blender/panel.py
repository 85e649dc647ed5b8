"""Sidebar panel: 3D View > Sidebar > Vitrify. Every spec field (generated from the
schema), presets, spec load/save, Generate with stage and percent, the last report,
the cutaway and the figures."""

from __future__ import annotations

import bpy

from .. import __version__
from ..spec import SCHEMA, fields


def _wrap(text: str, width: int) -> list[str]:
    lines, cur = [], ""
    for word in text.split():
        if cur and len(cur) + 1 + len(word) > width:
            lines.append(cur)
            cur = word
        else:
            cur = f"{cur} {word}".strip()
    return lines + ([cur] if cur else [])


class _Sidebar:
    """Where every Vitrify panel sits: the 3D view's sidebar, tab Vitrify."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Vitrify"


class _SubPanel(_Sidebar):
    bl_parent_id = "VITRIFY_PT_main"


class VITRIFY_PT_main(_Sidebar, bpy.types.Panel):
    bl_label = f"Vitrify {__version__}"
    bl_idname = "VITRIFY_PT_main"

    def draw(self, context):
        from . import session

        layout = self.layout
        if session.native_status:
            box = layout.box()
            box.alert = True
            for line in _wrap(session.native_status, 40):
                box.label(text=line)
            return
        s = context.scene.vitrify
        from . import units
        from .scene import elements

        if elements(context.scene) and not units.shows_true_lengths(context.scene):
            # The element is in millimetres (units.py); this scene's units show other
            # numbers, so say so rather than change the user's settings unasked.
            box = layout.box()
            box.label(text="Scene units: 1 unit ≠ 1 mm", icon="INFO")
            box.label(text="Lengths read wrong here")
            box.operator("vitrify.use_micrometres")
        layout.prop(s, "preset")
        row = layout.row(align=True)
        row.prop(s, "spec_path", text="")
        row.operator("vitrify.load_spec", text="", icon="FILE_FOLDER")
        row.operator("vitrify.save_spec", text="", icon="FILE_TICK")
        from .props import prop_name

        layout.prop(s, prop_name("seed"))
        layout.operator("vitrify.preview_grains", icon="MESH_ICOSPHERE")
        layout.prop(s, "output_dir")
        job = session.running_job()
        if job is not None and not job.done:
            col = layout.column()
            col.label(text=f"{job.stage}: {100 * job.fraction:.0f} %", icon="TIME")
            col.operator("vitrify.cancel", icon="CANCEL")
        else:
            layout.operator("vitrify.generate", icon="PLAY")


def _section_panel(table: str, schema: dict):
    keys = [(k, f) for k, f in fields() if k.startswith(table + ".")]

    def draw(self, context):
        s = context.scene.vitrify
        from .props import prop_name

        col = self.layout.column()
        for key, _ in keys:
            col.prop(s, prop_name(key))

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


class VITRIFY_PT_cut(_SubPanel, bpy.types.Panel):
    bl_label = "Cutaway and figures"
    bl_idname = "VITRIFY_PT_cut"

    def draw(self, context):
        s = context.scene.vitrify
        col = self.layout.column()
        row = col.row(align=True)
        row.prop(s, "section_axis", expand=True)
        col.prop(s, "section_position_um")
        row = col.row(align=True)
        row.prop(s, "section_keep", expand=True)
        row = col.row(align=True)
        row.operator("vitrify.cut", icon="MOD_BOOLEAN")
        row.operator("vitrify.uncut")
        row = col.row(align=True)
        row.prop(s, "section_pixel_um")
        row.operator("vitrify.section_image", icon="IMAGE_DATA")
        from .session import active_element

        coll = active_element(context)
        if coll is not None and "vitrify_section_stats" in coll:
            import json

            st = json.loads(coll["vitrify_section_stats"])
            f = st["area_fractions"]
            box = col.box()
            box.label(text=f"Section {st['axis']} = {st['position_um']:.1f} um (image 'Vitrify section')")
            box.label(text=f"Area: grain {f['grain']:.3f}, bond {f['bond']:.3f}, pore {f['pore']:.3f}")
            box.label(text=f"{st['grains_per_mm2']:.0f} grain sections/mm², "
                           f"mean diameter {st['equivalent_diameter_um']['mean'] or 0:.1f} um")
            box.label(text=f"Nearest neighbour {st['nearest_neighbour_um']['mean'] or 0:.1f} um, "
                           f"gap {st['gap_um']['mean'] or 0:.1f} um")
        col.separator()
        col.prop(s, "render_engine")
        col.prop(s, "render_size")
        if s.render_engine == "cycles":
            col.prop(s, "render_samples")
        col.operator("vitrify.render", icon="RENDER_STILL")


spec_panels = tuple(_section_panel(t, sub) for t, sub in SCHEMA.items() if isinstance(sub, dict))
classes = (VITRIFY_PT_main, VITRIFY_PT_report, *spec_panels, VITRIFY_PT_cut)
