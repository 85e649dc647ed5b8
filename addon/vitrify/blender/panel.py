"""Sidebar panel: 3D View > Sidebar > Vitrify."""

from __future__ import annotations

import bpy

from .. import __version__


class VITRIFY_PT_main(bpy.types.Panel):
    bl_label = f"Vitrify {__version__}"
    bl_idname = "VITRIFY_PT_main"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Vitrify"

    def draw(self, context):
        from . import native_status

        layout = self.layout
        if native_status:
            box = layout.box()
            box.alert = True
            for line in _wrap(native_status, 40):
                box.label(text=line)
            return
        layout.prop(context.scene, "vitrify_spec_path")
        layout.operator("vitrify.generate")


def _wrap(text: str, width: int) -> list[str]:
    lines, cur = [], ""
    for word in text.split():
        if cur and len(cur) + 1 + len(word) > width:
            lines.append(cur)
            cur = word
        else:
            cur = f"{cur} {word}".strip()
    return lines + ([cur] if cur else [])
