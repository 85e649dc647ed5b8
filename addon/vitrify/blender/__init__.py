"""The thin ``bpy`` layer: registration, the sidebar panel, operators, the scene.

Everything below runs inside Blender only. The pipeline itself is ``vitrify.pipeline``
(pure Python over the native core); this layer only turns its results into Blender
data. The native module and the TetGen worker are checked at load time: when they do
not match the running Python or cannot run, the panel says what to do instead of
raising.
"""

from __future__ import annotations

import os
import stat

import bpy
from bpy.app.handlers import persistent

from .. import native
from . import operators, panel, props, session

def _check_native() -> str:
    try:
        nat = native.load()
    except native.NativeModuleError as exc:
        return str(exc)
    from ..pipeline.params import tetgen_worker

    worker = tetgen_worker(nat)
    if not os.path.exists(worker):
        return f"The TetGen worker {worker} is missing: rebuild with ./setup."
    if not os.access(worker, os.X_OK):
        # An extension installed from a zip loses the executable bit; restore it.
        try:
            os.chmod(worker, os.stat(worker).st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
        except OSError as exc:
            return f"The TetGen worker {worker} is not executable and cannot be made so ({exc.strerror})."
    return ""


@persistent
def _on_load_pre(*_args):
    """Another file is loaded: stop a run (its result belongs to the old file) and drop
    the cached element data."""
    session.stop_job()
    session.forget_all()


def register():
    session.native_status = _check_native()
    props.register()
    bpy.types.Scene.vitrify_active = bpy.props.StringProperty(
        name="Active element", description="The element collection the panel's report and cut refer to")
    for cls in operators.classes + panel.classes:
        bpy.utils.register_class(cls)
    bpy.app.handlers.load_pre.append(_on_load_pre)


def unregister():
    session.stop_job()  # a modal run must not outlive its operator class
    if _on_load_pre in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(_on_load_pre)
    for cls in reversed(operators.classes + panel.classes):
        bpy.utils.unregister_class(cls)
    del bpy.types.Scene.vitrify_active
    props.unregister()
