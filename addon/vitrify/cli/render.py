"""``vitrify render``: figures of a generated element, made by Blender in the
background (``blender -b`` runs ``blender/render_main.py``)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

from ..errors import InputError
from ..processes import dies_with_parent
from .common import EXIT_OK

NAME = "render"
HELP = "render figures of a generated element with Blender"
DESCRIPTION = ("Build the element of DIR (the output of 'vitrify generate') in Blender "
               "(blender -b), cut it open and write DIR/cutaway.png (3D), DIR/section.png "
               "(2D cut: grains grey, bond black, pores white, scale bar in um) and "
               "DIR/element.blend; with --field stress, DIR/cutaway_stress.png and DIR/section_stress.png "
               "coloured by the largest principal stress from 'vitrify properties' (stress.vtu), with a colour "
               "bar. Blender is 'blender' on PATH or $VITRIFY_BLENDER.")


def add_arguments(r) -> None:
    r.add_argument("dir", metavar="DIR", help="a 'vitrify generate' output directory")
    r.add_argument("--engine", choices=("cycles", "eevee", "workbench"), default="cycles",
                   help="the cutaway by Cycles on the CPU (denoising off), EEVEE or Workbench; the section "
                        "is always drawn by Workbench (default: cycles)")
    r.add_argument("--resolution", type=int, nargs=2, default=(1280, 960), metavar=("W", "H"),
                   help="image size in pixels (default: 1280 960)")
    r.add_argument("--samples", type=int, default=32, metavar="N", help="Cycles samples (default: 32)")
    r.add_argument("--axis", choices=("x", "y", "z"), default="y", help="normal of the section plane (default: y)")
    r.add_argument("--position", type=float, metavar="UM",
                   help="position of the section plane along the axis, um (default: the middle)")
    r.add_argument("--keep", choices=("below", "above"), default="below",
                   help="which side of the plane to keep (default: below)")
    r.add_argument("--transparent", action="store_true",
                   help="transparent background (PNG with alpha): the cutaway without its world, the section's "
                        "pores clear")
    r.add_argument("--no-legend", dest="legend", action="store_false", help="no legend on the cutaway")
    r.add_argument("--no-scale-bar", dest="scale_bar", action="store_false",
                   help="no scale bar on the cutaway (the section keeps its own)")
    r.add_argument("--no-frame", dest="frame", action="store_false", help="no frame around the section")
    r.add_argument("--no-blend", dest="blend", action="store_false", help="do not write element.blend")
    r.add_argument("--field", choices=("regions", "stress"), default="regions",
                   help="what colours the figures: regions (grain, bond; default) or stress, the largest principal "
                        "stress per tetrahedron under the uniaxial load of 'vitrify properties' (writes "
                        "cutaway_stress.png and section_stress.png only)")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress output")


def run(args) -> int:
    from ..pipeline import scene_data

    w, h = args.resolution
    if not (16 <= w <= 16384 and 16 <= h <= 16384):
        raise InputError(f"--resolution: width and height must be in [16, 16384], got {w} {h}")
    if not 1 <= args.samples <= 65536:
        raise InputError(f"--samples: must be in [1, 65536], got {args.samples}")
    # The element's files read here first, as Blender will read them: a damaged one
    # is refused with its name, not by a traceback from inside Blender.
    data = scene_data.from_directory(args.dir)
    if args.position is not None:
        size = data.spec["element"]["size_um"]
        size = size if isinstance(size, list) else [size] * 3
        extent = size["xyz".index(args.axis)]
        if not 0 < args.position < extent:
            raise InputError(f"--position: must lie inside the element along {args.axis} (0 < position < "
                             f"{extent:g} um), got {args.position:g}")
    if args.field == "stress":
        from ..io.annotate import colour_bar_width

        if w < 2 * colour_bar_width(w, h):
            raise InputError(f"--resolution: with --field stress the width must be at least "
                             f"{2 * colour_bar_width(w, h)} pixels at height {h} (the colour bar's strip takes "
                             f"{colour_bar_width(w, h)}), got {w}")
    blender = os.environ.get("VITRIFY_BLENDER") or shutil.which("blender")
    if not blender:
        raise RuntimeError("Blender not found: install it (./setup does) or set VITRIFY_BLENDER")
    package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    script = os.path.join(package, "blender", "render_main.py")
    cmd = [blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", script, "--",
           os.path.abspath(args.dir), "--engine", args.engine, "--resolution", str(w), str(h),
           "--samples", str(args.samples), "--axis", args.axis, "--keep", args.keep]
    if args.position is not None:
        cmd += ["--position", repr(args.position)]
    if args.field != "regions":
        cmd += ["--field", args.field]
    cmd += [flag for flag, on in (("--transparent", args.transparent), ("--no-legend", not args.legend),
                                  ("--no-scale-bar", not args.scale_bar), ("--no-frame", not args.frame),
                                  ("--no-blend", not args.blend)) if on]
    # The folder's lock while Blender renders into it: a generate meanwhile is refused,
    # so the figures are of the element read.
    from ..io.outputs import REPORT
    from ..io.run_folder import RunFolder

    try:
        with RunFolder(args.dir, REPORT, option="DIR").lock_only():
            if args.field == "stress":  # checked under the lock: a properties run cannot replace it meanwhile
                from ..io import stress_field

                stress_field.check(args.dir)
            if not args.quiet:
                print(f"vitrify: rendering with {os.path.basename(blender)} ({args.engine}, {w}x{h})",
                      file=sys.stderr)
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=4 * 3600,
                                  preexec_fn=dies_with_parent(os.getpid()))
    except subprocess.TimeoutExpired:
        raise RuntimeError("Blender did not finish rendering within 4 hours (killed)") from None
    result = [ln for ln in proc.stdout.splitlines() if ln.startswith("vitrify-render: ")]
    if proc.returncode != 0 or not result:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        raise RuntimeError(f"Blender failed (exit {proc.returncode}):\n{tail}")
    if not args.quiet:
        times = json.loads(result[-1][len("vitrify-render: "):])
        print("vitrify: " + ", ".join(f"{k} {v:.2f} s" for k, v in times.items()), file=sys.stderr)
        names = (("cutaway_stress.png", "section_stress.png") if args.field == "stress" else
                 ("cutaway.png", "section.png") + (("element.blend",) if args.blend else ()))
        print(f"wrote {', '.join(os.path.join(args.dir, f) for f in names)}", file=sys.stderr)
    return EXIT_OK

