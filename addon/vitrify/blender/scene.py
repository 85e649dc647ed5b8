"""Builds Blender data from pipeline results (main thread only)."""

from __future__ import annotations

import bpy
import numpy as np

from ..meshes import element_arrays


def grains_object(element, name: str = "Grains") -> bpy.types.Object:
    """One mesh for all box-cut grains, with an integer face attribute ``grain_id``.

    One mesh rather than one object per grain: creating a hundred objects costs
    seconds in Blender, one mesh milliseconds, and the attribute keeps each grain
    selectable by id (docs/blender.md).
    """
    a = element_arrays(element)
    v, t = a.vertices, a.triangles
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(v))
    mesh.vertices.foreach_set("co", v.astype(np.float32).ravel())
    mesh.loops.add(3 * len(t))
    mesh.loops.foreach_set("vertex_index", t.astype(np.int32).ravel())
    mesh.polygons.add(len(t))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(t), 3, dtype=np.int32))
    mesh.polygons.foreach_set("loop_total", np.full(len(t), 3, dtype=np.int32))
    for name_, values in (("grain_id", a.grain_id), ("box_face", a.box_face)):
        attr = mesh.attributes.new(name_, "INT", "FACE")
        if len(t):
            attr.data.foreach_set("value", values)
    mesh.update()
    if mesh.validate(verbose=False):
        raise RuntimeError("Blender had to correct the grain mesh: the native box cut produced invalid geometry")
    obj = bpy.data.objects.new(name, mesh)
    return obj
