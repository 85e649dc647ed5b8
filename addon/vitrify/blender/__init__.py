"""The thin ``bpy`` layer: registration, the sidebar panel, operators, the scene.

Everything below runs inside Blender only. The pipeline itself is ``vitrify.pipeline``
(pure Python over the native core); this layer only turns its results into Blender
data. The native module and the TetGen worker are checked at load time: when they do
not match the running Python or cannot run, the panel says what to do instead of
raising.
"""

from __future__ import annotations

import atexit
import os
import stat

import bpy
from bpy.app.handlers import persistent

from .. import native
from . import operators, panel, prefs, props, session

# The Python packages the add-on imports beyond Blender's own (Debian: python3-<name>).
PACKAGES = (("PIL", "python3-pil"), ("scipy", "python3-scipy"), ("skimage", "python3-skimage"),
            ("tifffile", "python3-tifffile"))


def _check_native() -> str:
    import importlib.util

    missing = [deb for module, deb in PACKAGES if importlib.util.find_spec(module) is None]
    if missing:
        return (f"This Blender's Python lacks {', '.join(missing)} (Debian packages; the extension ships no "
                f"wheels): install them, or use the system's Blender.")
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
    """Another file is loaded: stop a run (its result belongs to the old file), drop
    the cached element data and apply the clean-up policy to unsaved runs."""
    session.stop_job()
    session.forget_all()
    policy = prefs.get().cleanup
    session.note_policy(policy)
    session.remove_unused_runs(policy)


@persistent
def _on_save_post(*_args):
    session.keep_runs_used_by_file()


_exit_registered = False


def _at_exit():
    """Blender quits normally: the clean-up policy, and the recovery copy is no longer
    needed (after a crash this does not run, and the copy stays)."""
    try:
        session.stop_job()
        # Nothing of bpy here: Blender has freed its data when Python finalizes (reading
        # the preferences then crashed Blender). The policy is the one last read from
        # them (on each run, file change, change of the preference and at disabling).
        session.remove_unused_runs(session.last_policy())
        session.remove_recovery_copy()
    except Exception:  # noqa: BLE001 - Python is finalizing; nothing to report to
        pass


def register():
    session.native_status = _check_native()
    for cls in prefs.classes:
        bpy.utils.register_class(cls)
    props.register()
    bpy.types.Scene.vitrify_active = bpy.props.StringProperty(
        name="Active element", description="The element collection the panel's report and cut refer to")
    for cls in operators.classes + panel.classes:
        bpy.utils.register_class(cls)
    # The folder of the user's own presets, so that the preset popover lists it (empty
    # until the user saves one).
    bpy.utils.user_resource("SCRIPTS", path=os.path.join("presets", operators.PRESET_SUBDIR), create=True)
    bpy.app.handlers.load_pre.append(_on_load_pre)
    bpy.app.handlers.save_post.append(_on_save_post)
    global _exit_registered
    if not _exit_registered:  # once per process: disabling the add-on must not skip the clean-up at exit
        atexit.register(_at_exit)
        _exit_registered = True


def unregister():
    session.stop_job()  # a modal run must not outlive its operator class
    try:
        session.note_policy(prefs.get().cleanup)  # what the exit clean-up applies after this
    except Exception:  # noqa: BLE001 - preferences already gone
        pass
    for handlers, fn in ((bpy.app.handlers.load_pre, _on_load_pre), (bpy.app.handlers.save_post, _on_save_post)):
        if fn in handlers:
            handlers.remove(fn)
    for cls in reversed(operators.classes + panel.classes):
        bpy.utils.unregister_class(cls)
    del bpy.types.Scene.vitrify_active
    props.unregister()
    for cls in reversed(prefs.classes):
        bpy.utils.unregister_class(cls)
