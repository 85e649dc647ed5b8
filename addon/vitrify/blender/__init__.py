"""The thin ``bpy`` layer: registration, the sidebar panel and operators.

Everything below runs inside Blender only. The pipeline itself is ``vitrify.pipeline``
(pure Python over the native core); this layer only turns its results into Blender
data. The native module is checked at load time: when it does not match the running
Python, the panel says what to do instead of raising.
"""

from __future__ import annotations

import bpy

from .. import native
from . import operators, panel

_classes = (operators.VITRIFY_OT_generate, panel.VITRIFY_PT_main)

native_status: str = ""  # empty when the native module loaded


def register():
    global native_status
    try:
        native.load()
        native_status = ""
    except native.NativeModuleError as exc:
        native_status = str(exc)
    for cls in _classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.vitrify_spec_path = bpy.props.StringProperty(
        name="Spec", subtype="FILE_PATH",
        description="Specification file (TOML); empty for the paper's first element")


def unregister():
    del bpy.types.Scene.vitrify_spec_path
    for cls in reversed(_classes):
        bpy.utils.unregister_class(cls)
