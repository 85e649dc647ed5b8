"""Add-on preferences (Edit > Preferences > Add-ons > Vitrify): the shared data folder
the presets read, where runs of unsaved files go and when they are removed, the
threads a run uses, and whether Generate sets the scene's units."""

from __future__ import annotations

import os

import bpy

# The add-on's module name: "vitrify" as a legacy add-on, "bl_ext.<repo>.vitrify" as
# an extension (this file is <package>/blender/prefs.py).
ADDON = __package__.rsplit(".", 1)[0]

CLEANUP = (("unused", "Remove unused",
            "Remove the runs of unsaved files when Blender quits or opens another file, unless a saved .blend "
            "uses them"),
           ("keep", "Keep", "Keep every run's files"))


def _note_policy(policy: str) -> None:
    from . import session

    session.note_policy(policy)


class VitrifyPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON

    data_dir: bpy.props.StringProperty(
        name="Shared data", subtype="DIR_PATH", default="",
        description="Folder the presets' data paths (the CT stack) are relative to; empty: $VITRIFY_SHARED_DATA, "
                    "else ../shared/data beside the add-on's source folder")
    output_root: bpy.props.StringProperty(
        name="Runs of unsaved files", subtype="DIR_PATH", default="",
        description="Where Generate writes a run's files while the .blend is unsaved (a saved file's runs go to "
                    "the panel's Output, next to it); empty: ~/vitrify/runs")
    cleanup: bpy.props.EnumProperty(name="Clean-up", items=CLEANUP, default="unused",
                                    description="What happens to the runs of unsaved files",
                                    update=lambda self, _context: _note_policy(self.cleanup))
    threads: bpy.props.IntProperty(name="Threads", default=0, min=0, max=256,
                                   description="Threads a run uses (0: one per core but one, which the interface "
                                               "keeps); the results do not depend on it")
    set_scene_units: bpy.props.BoolProperty(
        name="Set scene units on Generate", default=False,
        description="Make the scene show micrometres (metric, 1 unit = 1 mm) when an element is generated; off: "
                    "the scene's units are left as they are and the panel offers the change")

    def draw(self, context):
        col = self.layout.column()
        col.use_property_split = True
        col.prop(self, "data_dir")
        col.prop(self, "output_root")
        col.prop(self, "cleanup")
        col.prop(self, "threads")
        col.prop(self, "set_scene_units")


def get(context=None):
    """The preferences, or the defaults when the add-on is not registered as such (a
    script importing the package without enabling it)."""
    context = context or bpy.context
    addon = context.preferences.addons.get(ADDON)
    if addon is not None and addon.preferences is not None:
        return addon.preferences
    from types import SimpleNamespace

    return SimpleNamespace(data_dir="", output_root="", cleanup="unused", threads=0, set_scene_units=False)


def runs_root(prefs) -> str:
    """The folder for runs of unsaved files."""
    root = bpy.path.abspath(prefs.output_root) if prefs.output_root else ""
    return root or os.path.join(os.path.expanduser("~"), "vitrify", "runs")


def run_threads(prefs) -> int:
    """The threads for a run started from the interface: the preference, or one per
    core but one (at least one), so that the interface keeps a core of its own while a
    run computes (with every core busy, a 2-core machine's window stalled 0.3-0.7 s
    at a time)."""
    if prefs.threads:
        return int(prefs.threads)
    return max(1, (os.cpu_count() or 2) - 1)


def data_dir(prefs) -> str | None:
    return bpy.path.abspath(prefs.data_dir) if prefs.data_dir else None


classes = (VitrifyPreferences,)
