"""Figures: the cutaway in 3D (cutaway.png) and the 2D structure cut (section.png,
grains grey, bond black, pores white, with a scale bar in um), with Cycles on the CPU
(denoising off: Debian's build has no OpenImageDenoise) or Workbench."""

from __future__ import annotations

import json
import math
import os
import time
from contextlib import contextmanager

import bpy
import numpy as np
from mathutils import Matrix, Vector

from ..io.staging import atomic_path
from . import materials
from .cutaway import cutaway_of
from .units import um_per_unit

ENGINES = ("cycles", "eevee", "workbench")
RENDER_TAG = "vitrify_render"


@contextmanager
def preserved_render_settings(scene):
    """Render figures from the panel without changing the user's render setup: the
    settings a figure changes are put back afterwards."""
    r, v, d = scene.render, scene.view_settings, scene.display.shading
    saved = [(r, "engine"), (r, "resolution_x"), (r, "resolution_y"), (r, "resolution_percentage"),
             (r, "filepath"), (r, "film_transparent"), (r.image_settings, "file_format"),
             (r.image_settings, "color_mode"), (v, "view_transform"), (v, "look"), (scene, "camera"),
             (scene, "world"), (d, "light"), (d, "color_type"), (scene.display, "render_aa"),
             (scene.cycles, "samples"), (scene.cycles, "use_denoising"), (scene.cycles, "device"),
             (scene.cycles, "use_adaptive_sampling"), (scene.eevee, "taa_render_samples")]
    values = [(obj, name, getattr(obj, name)) for obj, name in saved]
    try:
        yield
    finally:
        for obj, name, value in values:
            setattr(obj, name, value)


@contextmanager
def _only(scene, coll):
    """Render one element: the other elements' collections are excluded meanwhile."""
    def walk(lc):
        yield lc
        for child in lc.children:
            yield from walk(child)

    others = [lc for lc in walk(bpy.context.view_layer.layer_collection)
              if lc.collection is not coll and lc.collection.get("vitrify_element") and not lc.exclude]
    for lc in others:
        lc.exclude = True
    try:
        yield
    finally:
        for lc in others:
            lc.exclude = False


def configure(scene: bpy.types.Scene, engine: str, resolution: tuple[int, int], samples: int,
              transparent: bool = False) -> None:
    if engine not in ENGINES:
        raise ValueError(f"engine: must be one of {', '.join(ENGINES)}, got {engine!r}")
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    # A transparent background: the world is not drawn, the PNG has alpha.
    scene.render.image_settings.color_mode = "RGBA" if transparent else "RGB"
    scene.render.film_transparent = bool(transparent)
    if engine == "cycles":
        scene.render.engine = "CYCLES"
        scene.cycles.device = "CPU"
        scene.cycles.samples = samples
        scene.cycles.use_denoising = False
        scene.cycles.use_adaptive_sampling = False
    elif engine == "eevee":
        # EEVEE renders headless through EGL (no display needed); its samples are the
        # temporal anti-aliasing passes.
        scene.render.engine = "BLENDER_EEVEE"
        scene.eevee.taa_render_samples = samples
    else:
        scene.render.engine = "BLENDER_WORKBENCH"
        scene.display.shading.color_type = "MATERIAL"
        scene.display.shading.light = "STUDIO"  # the section sets FLAT
        scene.display.render_aa = "8"


def _frame(axis: int, keep: str):
    """Right, up and toward-camera unit vectors for a view onto the cut face: the cap
    faces the removed side, n = +axis when keeping the part below the plane."""
    e = np.eye(3)
    n = e[axis] * (1.0 if keep == "below" else -1.0)
    u, w = e[(axis + 1) % 3], e[(axis + 2) % 3]
    if keep != "below":
        u = -u
    return u, w, n


def _render_collection(scene) -> bpy.types.Collection:
    for c in scene.collection.children:
        if RENDER_TAG in c:
            return c
    c = bpy.data.collections.new("Vitrify render")
    c[RENDER_TAG] = 1
    scene.collection.children.link(c)
    return c


def _replace(coll, name, data):
    old = bpy.data.objects.get(name)
    if old is not None:
        _remove_object(old)
    obj = bpy.data.objects.new(name, data)
    coll.objects.link(obj)
    return obj


def _world(scene, colour, strength):
    """The figures' own world (the user's world is not changed)."""
    world = bpy.data.worlds.get("Vitrify render world") or bpy.data.worlds.new("Vitrify render world")
    scene.world = world
    world.color = colour[:3]
    world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    if bg is not None:
        bg.inputs["Color"].default_value = colour
        bg.inputs["Strength"].default_value = strength


def _look(obj, direction: Vector, up: Vector):
    back = -direction.normalized()
    right = up.cross(back).normalized()
    up2 = back.cross(right)
    obj.matrix_world = Matrix((
        (right.x, up2.x, back.x, obj.location.x),
        (right.y, up2.y, back.y, obj.location.y),
        (right.z, up2.z, back.z, obj.location.z),
        (0, 0, 0, 1)))


def _element_box(coll):
    """The element's box in Blender units (the rig is placed in them)."""
    b = np.array(list(coll["vitrify_box_um"]), dtype=float) / um_per_unit(coll)
    return b[:3], b[3:]


def _section_info(coll):
    """The cutaway's collection, its record, axis, plane (Blender units) and side."""
    sub = cutaway_of(coll)
    if sub is None:
        raise RuntimeError("no cutaway: cut the element first (vitrify.cut)")
    info = json.loads(sub["vitrify_cutaway"])
    return sub, info, "xyz".index(info["axis"]), info["plane_um"] / um_per_unit(coll), info["keep"]


def _remove_object(obj) -> None:
    """Remove a rig object and its data once nothing else uses it."""
    data = obj.data
    bpy.data.objects.remove(obj)
    if data is None or data.users:
        return
    for kind, store in ((bpy.types.Mesh, bpy.data.meshes), (bpy.types.Camera, bpy.data.cameras),
                        (bpy.types.Light, bpy.data.lights), (bpy.types.Curve, bpy.data.curves)):
        if isinstance(data, kind):
            store.remove(data)
            return


def remove_rig(scene) -> None:
    """Remove the figures' cameras, light, scale bar and their collection (and the
    figures' world once nothing uses it): rendering leaves the user's scene as it was,
    so the rig's sun cannot light the user's own renders."""
    for c in list(scene.collection.children):
        if RENDER_TAG in c:
            for obj in list(c.objects):
                _remove_object(obj)
            bpy.data.collections.remove(c)
    world = bpy.data.worlds.get("Vitrify render world")
    if world is not None and world.users == 0:
        bpy.data.worlds.remove(world)
    pores = bpy.data.materials.get("Vitrify section pores")
    if pores is not None and pores.users == 0:
        bpy.data.materials.remove(pores)


def _render(scene, coll, path, post=None):
    """Render to ``path`` (written whole or not at all); ``post(tmp)`` may draw onto
    the image before it takes the final name."""
    try:
        with atomic_path(path) as tmp, _only(scene, coll):
            scene.render.filepath = tmp
            bpy.ops.render.render(write_still=True)
            if post is not None:
                post(tmp)
    finally:
        remove_rig(scene)


def render_cutaway(coll, path: str, engine: str = "cycles", resolution=(1280, 960), samples: int = 32,
                   scene=None, transparent: bool = False, legend: bool = True, scale_bar: bool = True,
                   colour_bar=None) -> float:
    """Render the cut-open element in 3D, framed to fill the image; with a legend of
    the cut faces' colours and a scale bar valid on the cut face (drawn onto the
    image), optionally on a transparent background. With ``colour_bar`` (an
    io.colour_scale.ColourScale; the cutaway coloured by cutaway.colour_by_cells) the
    colour bar takes the legend's place. Returns the seconds taken."""
    scene = scene or bpy.context.scene
    sub, info, axis, plane, keep = _section_info(coll)
    _check_colours(sub, colour_bar)
    resolution = _beside_colour_bar(resolution, colour_bar)
    configure(scene, engine, resolution, samples, transparent)
    _field_look(scene, colour_bar)
    lo, hi = _element_box(coll)
    kept_lo, kept_hi = lo.copy(), hi.copy()
    if keep == "below":
        kept_hi[axis] = plane
    else:
        kept_lo[axis] = plane
    centre = Vector((kept_lo + kept_hi) / 2)
    diag = float(np.linalg.norm(hi - lo))
    u, w, n = _frame(axis, keep)
    view_from = Vector(0.95 * n + 0.75 * u - 0.55 * w).normalized()
    rc = _render_collection(scene)
    cam_data = bpy.data.cameras.new("Vitrify cutaway camera")
    cam_data.lens = 50
    cam_data.clip_start, cam_data.clip_end = 0.01 * diag, 10 * diag
    cam = _replace(rc, "Vitrify cutaway camera", cam_data)
    up = Vector(w) if abs(float(np.dot(w, n))) < 0.9 else Vector(u)
    up = Vector((0, 0, 1)) if abs(view_from.z) < 0.95 else up
    corners = [Vector((kept_hi[0] if i & 1 else kept_lo[0], kept_hi[1] if i & 2 else kept_lo[1],
                       kept_hi[2] if i & 4 else kept_lo[2])) for i in range(8)]
    _fit(scene, cam, centre, view_from, up, corners, diag, margin=0.05)
    sun_data = bpy.data.lights.new("Vitrify sun", "SUN")
    sun_data.energy = 2.2
    sun_data.angle = math.radians(8)
    sun = _replace(rc, "Vitrify sun", sun_data)
    sun.location = centre + Vector(n + u + w) * diag
    _look(sun, -Vector(0.8 * n + 0.4 * u + 0.5 * w), Vector((0, 0, 1)) if abs(n[2]) < 0.9 else Vector(u))
    _world(scene, (0.85, 0.86, 0.88, 1.0), 0.45)
    scene.camera = cam
    section = [o for o in sub.objects if o.name.startswith("Section")]
    for o in section:
        o.hide_render = True
    for o in sub.objects:
        if not o.name.startswith("Section"):
            o.hide_render = False
    for o in rc.objects:
        if o.name.startswith("Vitrify scale"):
            o.hide_render = True
    # The scale on the cut face: pixels per micrometre at its centre, along u.
    face_centre = Vector((lo + hi) / 2)
    face_centre[axis] = plane
    um = um_per_unit(coll)
    width_um = float(abs(np.dot(hi - lo, u))) * um
    bar_um = _nice_length(width_um)
    a = _pixel(scene, cam, face_centre - Vector(u) * (bar_um / um / 2))
    b = _pixel(scene, cam, face_centre + Vector(u) * (bar_um / um / 2))
    bar_px = float(np.hypot(b[0] - a[0], b[1] - a[1]))

    def annotate(tmp):
        from ..io.annotate import annotate_png

        annotate_png(tmp, legend=_legend() if legend and colour_bar is None else None,
                     scale_bar=(bar_um, bar_px, "on the cut face") if scale_bar else None, colour_bar=colour_bar)

    t0 = time.perf_counter()
    _render(scene, coll, path, annotate if (legend or scale_bar or colour_bar is not None) else None)
    return time.perf_counter() - t0


def _check_colours(sub, colour_bar) -> None:
    """A cutaway coloured by a field is drawn with that field's colour bar, a region
    cutaway with its legend: not the one with the other's key."""
    from .cutaway import FIELD

    if sub.get(FIELD) and colour_bar is None:
        raise RuntimeError("the cutaway is coloured by a field: pass its colour_bar (from colour_by_stress), "
                           "or cut again for the region colours")
    if colour_bar is not None and not sub.get(FIELD):
        raise RuntimeError("colour_bar: the cutaway is not coloured by a field (colour_by_stress first)")


def _beside_colour_bar(resolution, colour_bar):
    """The render's size: narrower by the strip the colour bar adds, so the figure
    keeps the requested size."""
    if colour_bar is None:
        return tuple(resolution)
    from ..io.annotate import colour_bar_width

    w, h = resolution
    return max(16, w - colour_bar_width(w, h, colour_bar)), h


def _field_look(scene, colour_bar) -> None:
    """Filmic for the structure's look; for a field, the Standard view transform (the
    colours as the colour bar shows them) and Workbench drawing the colour attribute."""
    if colour_bar is None:
        scene.view_settings.view_transform = "Filmic"
        return
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.display.shading.color_type = "VERTEX"


def _pixel(scene, cam, point: Vector) -> tuple[float, float]:
    """A point's position in the rendered image (pixels from the top left)."""
    from bpy_extras.object_utils import world_to_camera_view

    p = world_to_camera_view(scene, cam, point)
    return p.x * scene.render.resolution_x, (1.0 - p.y) * scene.render.resolution_y


def _fit(scene, cam, centre, direction, up, corners, diag, margin):
    """Place the camera on the ray centre + t * direction, looking back at the centre,
    as close as it can be with every corner inside the image less ``margin``
    (bisection on t; the view's angle is the camera's)."""
    from bpy_extras.object_utils import world_to_camera_view

    def inside(t):
        cam.location = centre + direction * t
        _look(cam, -direction, up)
        for c in corners:
            p = world_to_camera_view(scene, cam, c)
            if not (margin <= p.x <= 1 - margin and margin <= p.y <= 1 - margin and p.z > 0):
                return False
        return True

    near, far = 0.2 * diag, 8.0 * diag
    if not inside(far):
        return inside(far)
    for _ in range(30):
        mid = 0.5 * (near + far)
        if inside(mid):
            far = mid
        else:
            near = mid
    inside(far)


def _legend():
    """The cutaway's legend: the cut faces' colours (their viewport colours, which the
    cap materials render as) in sRGB."""
    def srgb(c):
        return tuple(int(round(255 * (12.92 * x if x <= 0.0031308 else 1.055 * x ** (1 / 2.4) - 0.055)))
                     for x in c[:3])

    return [("CBN grain", srgb(materials.GRAIN_CAP_VIEW)), ("Bond", srgb(materials.BOND_CAP_VIEW)),
            ("Pore (open space)", None)]


def _frame_object(rc, centre: Vector, right: Vector, up: Vector, lift: Vector, width: float, height: float,
                  line: float):
    """A black frame of ``line`` width just outside the section's rectangle."""
    mats = materials.ensure()
    hw, hh = width / 2, height / 2
    verts, faces = [], []
    for (x0, y0, x1, y1) in ((-hw - line, -hh - line, hw + line, -hh), (-hw - line, hh, hw + line, hh + line),
                             (-hw - line, -hh, -hw, hh), (hw, -hh, hw + line, hh)):
        k = len(verts)
        verts += [tuple(centre + lift + right * x + up * y) for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
        faces.append((k, k + 1, k + 2, k + 3))
    mesh = bpy.data.meshes.new("Vitrify section frame")
    mesh.from_pydata(verts, [], faces)
    mesh.materials.append(mats.scale_bar)
    obj = _replace(rc, "Vitrify section frame", mesh)
    obj.hide_viewport = True
    return obj


PORE_GREY = (0.35, 0.35, 0.35, 1.0)  # linear; sRGB 160


def _backing(rc, centre: Vector, right: Vector, up: Vector, lift: Vector, width: float, height: float):
    """A flat grey rectangle of the section's size just behind it: the pores' colour."""
    name = "Vitrify section pores"
    mat = bpy.data.materials.get(name) or materials.flat(name, PORE_GREY)
    hw, hh = width / 2, height / 2
    verts = [tuple(centre + lift + right * x + up * y) for x, y in ((-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh))]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], [(0, 1, 2, 3)])
    mesh.materials.append(mat)
    obj = _replace(rc, name, mesh)
    obj.hide_viewport = True
    return obj


def _nice_length(span: float) -> float:
    """The largest 1, 2 or 5 x 10^k not above a quarter of the span."""
    target = span / 4
    k = math.floor(math.log10(target))
    for m in (5, 2, 1):
        if m * 10 ** k <= target:
            return m * 10 ** k
    return 10 ** k


def _scale_bar(rc, origin: Vector, right: Vector, up: Vector, toward: Vector, length: float, height: float,
               text_size: float, length_um: float):
    mats = materials.ensure()
    p = [origin, origin + right * length, origin + right * length + up * height, origin + up * height]
    mesh = bpy.data.meshes.new("Vitrify scale bar")
    mesh.from_pydata([tuple(x) for x in p], [], [(0, 1, 2, 3)])
    mesh.materials.append(mats.scale_bar)
    bar = _replace(rc, "Vitrify scale bar", mesh)
    bar.hide_viewport = True  # a render prop, not part of the model
    curve = bpy.data.curves.new("Vitrify scale label", "FONT")
    curve.body = f"{length_um:g} µm"
    curve.size = text_size
    curve.align_y = "BOTTOM"
    curve.materials.append(mats.scale_bar)
    label = _replace(rc, "Vitrify scale label", curve)
    label.hide_viewport = True
    label.location = origin + right * (length + 0.6 * text_size) - up * (0.1 * text_size)
    _look(label, -toward, up)
    label.location = origin + right * (length + 0.6 * text_size) - up * (0.1 * text_size)
    return bar, label


def render_section(coll, path: str, engine: str = "cycles", resolution=(1280, 960), samples: int = 32,
                   scene=None, transparent: bool = False, frame: bool = True, colour_bar=None) -> float:
    """Render the 2D structure cut: the caps alone, orthographic, flat colours (grains
    grey, bond black, pores white), with a scale bar below the element and a frame on
    the element's edge (where pores meet it, the edge would vanish into the white);
    optionally with the pores transparent. With ``colour_bar`` (the cutaway coloured
    by cutaway.colour_by_cells) the caps show the field, with its colour bar."""
    scene = scene or bpy.context.scene
    sub, info, axis, plane, keep = _section_info(coll)
    _check_colours(sub, colour_bar)
    # By Workbench (a field: EEVEE, below), whatever ``engine`` (checked, for the same errors): flat
    # colours need no light transport, and the image is the same (Cycles took 26 s
    # for what Workbench draws in 1.5 s).
    resolution = _beside_colour_bar(resolution, colour_bar)
    configure(scene, engine, resolution, samples)
    if colour_bar is None:
        configure(scene, "workbench", resolution, samples, transparent)
    else:
        # A field's colours come from a colour attribute, which Workbench draws only
        # for every object at once (the scale bar and frame would lose their black):
        # EEVEE draws the same flat emission colours, each object its own.
        configure(scene, "eevee", resolution, 16, transparent)
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.display.shading.light = "FLAT"
    lo, hi = _element_box(coll)
    u, w, n = _frame(axis, keep)
    ext = hi - lo
    width, height = float(abs(np.dot(ext, u))), float(abs(np.dot(ext, w)))
    centre = (lo + hi) / 2
    centre[axis] = plane
    margin = 0.04 * max(width, height)
    bar_band = 0.14 * height
    W, H = resolution
    need_w = width + 2 * margin
    need_h = height + 2 * margin + bar_band
    scale = max(need_w, need_h * W / H) if W >= H else max(need_h, need_w * H / W)
    rc = _render_collection(scene)
    cam_data = bpy.data.cameras.new("Vitrify section camera")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = scale
    diag = float(np.linalg.norm(ext))
    cam_data.clip_start, cam_data.clip_end = 0.01 * diag, 4 * diag
    cam = _replace(rc, "Vitrify section camera", cam_data)
    view_centre = centre - w * (bar_band / 2)
    cam.location = Vector(view_centre + n * diag)
    _look(cam, -Vector(n), Vector(w))
    um = um_per_unit(coll)
    length_um = _nice_length(width * um)
    length = length_um / um
    bar_origin = centre - u * (width / 2) - w * (height / 2 + margin + 0.55 * bar_band) + n * (0.01 * diag)
    bar, label = _scale_bar(rc, Vector(bar_origin), Vector(u), Vector(w), Vector(n), length, 0.12 * bar_band,
                            0.45 * bar_band, length_um)
    shown = [bar, label]
    if frame:
        line = 2.0 * scale / max(W, H)  # two pixels wide (the ortho scale spans the longer side), outside
        shown.append(_frame_object(rc, Vector(centre), Vector(u), Vector(w), Vector(n) * (0.01 * diag),
                                   width, height, line))
    if colour_bar is not None and not transparent:
        # A field's colour scale is white at zero: the pores are grey behind the cut
        # (white would read as unstressed solid); clear with --transparent.
        shown.append(_backing(rc, Vector(centre), Vector(u), Vector(w), -Vector(n) * (0.01 * diag), width, height))
    _world(scene, (1.0, 1.0, 1.0, 1.0), 1.0)
    scene.camera = cam
    section = [o for o in sub.objects if o.name.startswith("Section")]
    hidden = []
    rig = set(rc.objects)  # removed after the render: not hidden, not restored
    for obj in scene.objects:
        if obj in shown or obj in section:
            obj.hide_render = False
        elif obj not in rig and not obj.hide_render:
            obj.hide_render = True
            hidden.append(obj)
    def annotate(tmp):
        from ..io.annotate import annotate_png

        annotate_png(tmp, colour_bar=colour_bar)

    t0 = time.perf_counter()
    try:
        _render(scene, coll, path, annotate if colour_bar is not None else None)
    finally:
        for obj in hidden:
            obj.hide_render = False
        for o in section:
            o.hide_render = True
    return time.perf_counter() - t0
