"""Run inside ``blender -b`` by ``vitrify render``: build the element of a generate
directory, cut it open, render cutaway.png and section.png and save element.blend.

    blender -b --factory-startup --python-exit-code 1 --python render_main.py -- \
        DIR --engine cycles --resolution 1280 960 --samples 32 --axis y --position P --keep below \
        [--transparent] [--no-legend] [--no-scale-bar] [--no-frame] [--no-blend] [--field stress]

Prints ``vitrify-render-progress: NAME`` before each figure and one ``vitrify-render:
{json}`` line with the timings at the end; any failure raises, so Blender exits 1
(--python-exit-code 1).
"""

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

import bpy  # noqa: E402

from vitrify.pipeline import scene_data  # noqa: E402
from vitrify.blender import cutaway, render, scene, units  # noqa: E402
from vitrify.io.staging import atomic_path  # noqa: E402


def main(argv):
    ap = argparse.ArgumentParser(prog="render_main")
    ap.add_argument("dir")
    ap.add_argument("--engine", default="cycles")
    ap.add_argument("--resolution", type=int, nargs=2, default=(1280, 960))
    ap.add_argument("--samples", type=int, default=32)
    ap.add_argument("--axis", default="y")
    ap.add_argument("--position", type=float, default=None)
    ap.add_argument("--keep", default="below")
    ap.add_argument("--transparent", action="store_true")
    ap.add_argument("--no-legend", dest="legend", action="store_false")
    ap.add_argument("--no-scale-bar", dest="scale_bar", action="store_false")
    ap.add_argument("--no-frame", dest="frame", action="store_false")
    ap.add_argument("--no-blend", dest="blend", action="store_false")
    ap.add_argument("--field", default="regions")
    a = ap.parse_args(argv)
    times = {}
    t = time.perf_counter()
    data = scene_data.from_directory(a.dir)
    times["read"] = time.perf_counter() - t
    bpy.ops.wm.read_factory_settings(use_empty=True)
    t = time.perf_counter()
    coll = scene.build_element(data)
    units.use_micrometres(bpy.context.scene)  # a scene of its own: it shows true micrometres
    coll["vitrify_output_dir"] = os.path.abspath(a.dir)  # the cutaway reads the tetrahedra from there
    times["scene"] = time.perf_counter() - t
    axis = "xyz".index(a.axis)
    position = a.position if a.position is not None else 0.5 * (data.box[0][axis] + data.box[1][axis])
    t = time.perf_counter()
    cutaway.make_cutaway(coll, data, a.axis, position, a.keep)
    times["cut"] = time.perf_counter() - t
    if a.field == "stress":
        _stress_figures(a, coll, times)
        print("vitrify-render: " + json.dumps(times), flush=True)
        return
    print("vitrify-render-progress: cutaway.png", flush=True)
    times["cutaway.png"] = render.render_cutaway(coll, os.path.join(a.dir, "cutaway.png"), a.engine,
                                                 tuple(a.resolution), a.samples, transparent=a.transparent,
                                                 legend=a.legend, scale_bar=a.scale_bar)
    print("vitrify-render-progress: section.png", flush=True)
    times["section.png"] = render.render_section(coll, os.path.join(a.dir, "section.png"), a.engine,
                                                 tuple(a.resolution), a.samples, transparent=a.transparent,
                                                 frame=a.frame)
    if not a.blend:
        print("vitrify-render: " + json.dumps(times), flush=True)
        return
    t = time.perf_counter()
    # element.blend lies in DIR: the folder it reads the tetrahedra from is its own,
    # stored relative so that DIR can be moved or copied whole.
    coll["vitrify_output_dir"] = "//"
    with atomic_path(os.path.join(a.dir, "element.blend")) as tmp:
        bpy.ops.wm.save_as_mainfile(filepath=tmp, check_existing=False, compress=True, copy=True)
    times["save"] = time.perf_counter() - t
    print("vitrify-render: " + json.dumps(times), flush=True)


def _stress_figures(a, coll, times) -> None:
    """cutaway_stress.png and section_stress.png: the cutaway coloured by the largest
    principal stress of each tetrahedron (stress.vtu, from 'vitrify properties')."""
    t = time.perf_counter()
    scale = cutaway.colour_by_stress(coll, a.dir)
    times["colour"] = time.perf_counter() - t
    print("vitrify-render-progress: cutaway_stress.png", flush=True)
    times["cutaway_stress.png"] = render.render_cutaway(coll, os.path.join(a.dir, "cutaway_stress.png"), a.engine,
                                                        tuple(a.resolution), a.samples, transparent=a.transparent,
                                                        scale_bar=a.scale_bar, colour_bar=scale)
    print("vitrify-render-progress: section_stress.png", flush=True)
    times["section_stress.png"] = render.render_section(coll, os.path.join(a.dir, "section_stress.png"), a.engine,
                                                        tuple(a.resolution), a.samples, transparent=a.transparent,
                                                        frame=a.frame, colour_bar=scale)


main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
