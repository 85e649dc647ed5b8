"""Builds Blender data from pipeline results (main thread only)."""

from __future__ import annotations

import bpy
import numpy as np


def grains_object(element, name: str = "Grains") -> bpy.types.Object:
    """One mesh for all box-cut grains, with an integer face attribute ``grain_id``.

    One mesh rather than one object per grain: creating a hundred objects costs
    seconds in Blender, one mesh milliseconds, and the attribute keeps each grain
    selectable by id (docs/blender.md).
    """
    verts, tris, ids, offset = [], [], [], 0
    for g in element.grains:
        verts.append(g.vertices)
        tris.append(g.triangles + offset)
        ids.append(np.full(len(g.triangles), g.id, dtype=np.int32))
        offset += len(g.vertices)
    v = np.concatenate(verts) if verts else np.zeros((0, 3))
    t = np.concatenate(tris) if tris else np.zeros((0, 3), dtype=np.int32)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(v))
    mesh.vertices.foreach_set("co", v.astype(np.float32).ravel())
    mesh.loops.add(3 * len(t))
    mesh.loops.foreach_set("vertex_index", t.astype(np.int32).ravel())
    mesh.polygons.add(len(t))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(t), 3, dtype=np.int32))
    mesh.polygons.foreach_set("loop_total", np.full(len(t), 3, dtype=np.int32))
    attr = mesh.attributes.new("grain_id", "INT", "FACE")
    if len(t):
        attr.data.foreach_set("value", np.concatenate(ids))
    mesh.update()
    mesh.validate()
    obj = bpy.data.objects.new(name, mesh)
    return obj
