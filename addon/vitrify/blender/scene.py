"""Builds Blender data from scene data (main thread only).

One collection per element holds Grains, Bond and Box, and a sub-collection with the
uncut Bond bridges (excluded from the view until the user ticks it).
Each is one mesh with an integer face attribute (``grain_id`` or ``bridge_id``), not
one object per grain: a hundred objects cost seconds to create and make the outliner
unusable at 1000 grains, one mesh is built in milliseconds with ``foreach_set``, and
the attribute keeps every grain selectable and colourable by id (docs/blender.md).
"""

from __future__ import annotations

import json

import bpy
import numpy as np

from .. import __version__
from . import materials, units

ELEMENT_TAG = "vitrify_element"  # custom property marking an element's collection
BRIDGES = "Bond bridges (uncut)"  # the sub-collection of the bridges' surfaces


def mesh_object(name: str, vertices: np.ndarray, triangles: np.ndarray,
                face_attributes: dict[str, np.ndarray] | None = None,
                material_index: np.ndarray | None = None,
                float_attributes: dict[str, np.ndarray] | None = None,
                units_per_um: float = units.BU_PER_UM) -> bpy.types.Object:
    """A mesh object from (N, 3) vertices in micrometres (placed in Blender units,
    ``units``; ``units_per_um`` for an element built with another unit) and (M, 3) triangles, with integer (and float) face attributes;
    Blender's validation must not have to correct anything."""
    v = np.ascontiguousarray(np.asarray(vertices, dtype=float) * units_per_um, dtype=np.float32)
    t = np.ascontiguousarray(triangles, dtype=np.int32)
    mesh = bpy.data.meshes.new(name)
    try:
        mesh.vertices.add(len(v))
        mesh.vertices.foreach_set("co", v.ravel())
        mesh.loops.add(3 * len(t))
        mesh.loops.foreach_set("vertex_index", t.ravel())
        mesh.polygons.add(len(t))
        mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(t), 3, dtype=np.int32))
        if not bpy.types.MeshPolygon.bl_rna.properties["loop_total"].is_readonly:  # derived in newer Blender
            mesh.polygons.foreach_set("loop_total", np.full(len(t), 3, dtype=np.int32))
        for attr_name, values in (face_attributes or {}).items():
            attr = mesh.attributes.new(attr_name, "INT", "FACE")
            if len(t):
                attr.data.foreach_set("value", np.ascontiguousarray(values, dtype=np.int32))
        for attr_name, values in (float_attributes or {}).items():
            attr = mesh.attributes.new(attr_name, "FLOAT", "FACE")
            if len(t):
                attr.data.foreach_set("value", np.ascontiguousarray(values, dtype=np.float32))
        if material_index is not None and len(t):
            mesh.polygons.foreach_set("material_index", np.ascontiguousarray(material_index, dtype=np.int32))
        mesh.update()
        if mesh.validate(verbose=False):
            raise RuntimeError(f"Blender had to correct the mesh {name!r}: invalid geometry from the pipeline")
    except Exception:
        bpy.data.meshes.remove(mesh)
        raise
    return bpy.data.objects.new(name, mesh)


def visible_bond(data):
    """The bond as shown: the solid's surface where it meets pore or the box (solid
    model), or the bond cells' boundary minus the faces against grain cells."""
    from types import SimpleNamespace

    from ..analysis import plane_cut
    from ..io.regions import REGION_BOND, REGION_GRAIN

    if data.bond_surface is not None:
        s = data.bond_surface
        return SimpleNamespace(vertices=s.vertices, triangles=s.triangles, label=s.ids)
    t = data.tets
    b = plane_cut.boundary(t.points, t.tets, t.neighbours, t.region, t.bridge_id, REGION_BOND)
    return b.select(b.other != REGION_GRAIN)


def box_object(box, name: str = "Box") -> bpy.types.Object:
    """The element's box (micrometres) as 12 edges (shown as wire, not rendered)."""
    lo, hi = units.to_bu(box[0]), units.to_bu(box[1])
    corners = np.array([[hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2]]
                        for i in range(8)], dtype=np.float32)
    edges = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(corners.tolist(), edges, [])
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    obj.display_type = "WIRE"
    obj.hide_render = True
    return obj


def build_element(data, name: str = "Vitrify element", scene: bpy.types.Scene | None = None) -> bpy.types.Collection:
    """Create the element's collection and objects and link them into the scene. All
    objects are made before anything is linked, so a failure leaves the scene as it
    was (the created data is removed again)."""
    steps = build_steps(data, name, scene)
    while True:
        try:
            next(steps)
        except StopIteration as done:
            return done.value


def build_steps(data, name: str = "Vitrify element", scene: bpy.types.Scene | None = None):
    """``build_element`` in steps: a generator that yields after each object's mesh
    (the interface runs one step per event-loop turn, so that it is not blocked for
    the whole build) and returns the collection. Closed before its end (a cancel), it
    removes what it made."""
    scene = scene or bpy.context.scene
    created: list = []
    try:
        gvol = np.array([data.grain_volume.get(int(i), 0.0) for i in data.grains.ids])
        grains = mesh_object("Grains", data.grains.vertices, data.grains.triangles, {"grain_id": data.grains.ids},
                             float_attributes={"grain_volume_um3": gvol})
        created.append(grains)
        yield
        bvol = data.bond_volume()
        # The bond as shown: its boundary without the faces it shares with the grains,
        # which lie on the grain surfaces and would flicker against them (bond.ply
        # keeps the whole closed boundary).
        shown = visible_bond(data)
        bond = mesh_object("Bond", shown.vertices, shown.triangles, {"bridge_id": shown.label},
                           float_attributes={"bond_volume_um3": bvol[shown.label]})
        created.append(bond)
        yield
        bridges = mesh_object("Bond bridges", data.bridges.vertices, data.bridges.triangles,
                              {"bridge_id": data.bridges.ids}, float_attributes={"bond_volume_um3": bvol[data.bridges.ids]})
        created.append(bridges)
        yield
        box = box_object(data.box)
        created.append(box)
        mats = materials.ensure()
        grains.data.materials.append(mats.grain)
        bridges.data.materials.append(mats.bridge)
        bond.data.materials.append(mats.bond)
        coll = bpy.data.collections.new(name)
        created.append(coll)
        bridge_coll = bpy.data.collections.new(BRIDGES)
        created.append(bridge_coll)
    except BaseException:  # an error, or GeneratorExit when the build is abandoned
        remove_data(created)
        raise
    r = data.report
    coll[ELEMENT_TAG] = __version__
    coll[units.UNIT_TAG] = units.UM_PER_BU
    coll["vitrify_spec"] = json.dumps(data.spec, sort_keys=True)
    coll["vitrify_report"] = json.dumps(r, sort_keys=True)
    coll["vitrify_box_um"] = [float(x) for x in (*data.box[0], *data.box[1])]
    grains["vitrify_grains_in_box"] = int(len(np.unique(data.grains.ids)))
    grains["vitrify_grain_volume_fraction"] = float(r.get("grain_volume_fraction", 0.0))
    bond["vitrify_bond_volume_fraction"] = float(r.get("bond_volume_fraction", 0.0))
    bridges["vitrify_bridges"] = int(r.get("bridges", len(np.unique(data.bridges.ids))))
    # Per grain and per bridge, in double precision (the face attributes are float32).
    ids = sorted(data.grain_volume)
    grains["vitrify_grain_ids"] = ids
    grains["vitrify_grain_volumes_um3"] = [float(data.grain_volume[i]) for i in ids]
    bond["vitrify_bond_volumes_um3"] = [float(x) for x in bvol]
    for obj in (grains, bond, box):
        coll.objects.link(obj)
    # The bridges' surfaces of revolution reach beyond the box and through the grains:
    # what the bond is made from, not the bond. Their own sub-collection, excluded
    # from the view layers until the user ticks it in the outliner.
    bridge_coll.objects.link(bridges)
    coll.children.link(bridge_coll)
    scene.collection.children.link(coll)
    for layer in scene.view_layers:
        lc = _layer_collection(layer.layer_collection, bridge_coll)
        if lc is not None:
            lc.exclude = True
    return coll


def _layer_collection(lc, coll):
    if lc.collection is coll:
        return lc
    for child in lc.children:
        found = _layer_collection(child, coll)
        if found is not None:
            return found
    return None


def remove_data(items) -> None:
    """Remove objects, their meshes and collections created by a failed build."""
    for item in reversed(items):
        if isinstance(item, bpy.types.Object):
            mesh = item.data
            bpy.data.objects.remove(item)
            if mesh is not None and mesh.users == 0:
                bpy.data.meshes.remove(mesh)
        elif isinstance(item, bpy.types.Collection):
            bpy.data.collections.remove(item)


def elements(scene: bpy.types.Scene | None = None) -> list[bpy.types.Collection]:
    scene = scene or bpy.context.scene
    return [c for c in scene.collection.children if ELEMENT_TAG in c]


def element_report(coll: bpy.types.Collection) -> dict:
    return json.loads(coll["vitrify_report"])
