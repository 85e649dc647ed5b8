"""The thin ``bpy`` layer: registration, the sidebar panel, operators, the scene.

Everything below runs inside Blender only. The pipeline itself is ``vitrify.pipeline``
(pure Python over the native core); this layer only turns its results into Blender
data. The native module is checked at load time: when it does not match the running
Python, the panel says what to do instead of raising.
"""

from __future__ import annotations

import bpy

from .. import native
from . import operators, panel, props

native_status: str = ""  # empty when the native module loaded


def register():
    global native_status
    try:
        native.load()
        native_status = ""
    except native.NativeModuleError as exc:
        native_status = str(exc)
    props.register()
    bpy.types.Scene.vitrify_active = bpy.props.StringProperty(
        name="Active element", description="The element collection the panel's report and cut refer to")
    for cls in operators.classes + panel.classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(operators.classes + panel.classes):
        bpy.utils.unregister_class(cls)
    del bpy.types.Scene.vitrify_active
    props.unregister()
