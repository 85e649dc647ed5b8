"""Operators. Under ``blender -b`` there is no event loop, so generation runs
synchronously in ``execute`` (the modal, threaded variant is issue 4)."""

from __future__ import annotations

import bpy

from .. import native


class VITRIFY_OT_generate(bpy.types.Operator):
    """Generate a structure element from the spec file (or the paper's default)"""

    bl_idname = "vitrify.generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from .. import spec as specmod
        from ..pipeline import run
        from .scene import grains_object

        try:
            native.load()
            path = bpy.path.abspath(context.scene.vitrify_spec_path)
            spec = specmod.load(path) if path else specmod.default_spec()
            spec = specmod.validate(spec)
            result = run(spec)
            obj = grains_object(result.element)
        except (native.NativeModuleError, specmod.SpecError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        except Exception as exc:  # a native failure must not leave a traceback popup only
            self.report({"ERROR"}, f"Vitrify failed: {type(exc).__name__}: {exc}")
            return {"CANCELLED"}
        # Only now, with everything built, touch the scene.
        coll = bpy.data.collections.new("Vitrify element")
        context.scene.collection.children.link(coll)
        obj["vitrify_grain_volume_fraction"] = result.element.grain_fraction
        obj["vitrify_grains_in_box"] = len(result.element.grains)
        coll.objects.link(obj)
        self.report({"INFO"}, f"{len(result.element.grains)} grains, fraction "
                              f"{result.element.grain_fraction:.4f}")
        return {"FINISHED"}
