"""The ``vitrify`` command.

Exit status: 0 on success, 2 on invalid input (bad spec, missing file, unreachable
fraction), 1 on any other failure, 130 when interrupted. Errors are one line on
stderr, without a traceback (``--debug`` shows it).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from . import __version__

EXIT_OK, EXIT_FAILURE, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130


class _Progress:
    """Stage progress on stderr: a live line on a terminal, a few lines in logs."""

    def __init__(self, stream, quiet: bool):
        self.stream, self.quiet = stream, quiet
        self.tty = stream.isatty()
        self.last = ("", -1.0)
        self.t0 = time.perf_counter()

    def __call__(self, stage: str, fraction: float) -> bool:
        if self.quiet:
            return True
        step = 0.01 if self.tty else 0.25
        prev_stage, prev = self.last
        if stage == prev_stage and fraction < 1.0 and fraction - prev < step:
            return True
        self.last = (stage, fraction)
        text = f"[{time.perf_counter() - self.t0:7.2f} s] {stage:<10} {100 * fraction:5.1f} %"
        if self.tty:
            self.stream.write("\r" + text + ("\n" if fraction >= 1.0 else ""))
        else:
            self.stream.write(text + "\n")
        self.stream.flush()
        return True


class _Parser(argparse.ArgumentParser):
    """argparse with the command's one-line error format (exit status 2)."""

    def error(self, message):
        self.exit(EXIT_INVALID, f"vitrify: invalid input: {message} (see '{self.prog} --help')\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="vitrify",
        description="Model volumetric structure elements of vitrified CBN grinding wheels "
                    "(grains, packing, box cut, tetrahedral mesh, bond bridges) and render figures of them. "
                    "Lengths are in micrometres.")
    p.add_argument("--version", action="version", version=f"vitrify {__version__}")
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    # Also accepted after the command; SUPPRESS keeps it from resetting the value
    # given before the command.
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="show tracebacks on errors")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    g = sub.add_parser(
        "generate", parents=[common], help="generate a structure element",
        description="Generate a structure element from SPEC (TOML; the paper's first element, "
                    "Fig. 16 left, when omitted) and write DIR/element.vtu, DIR/grains.ply, "
                    "DIR/bridges.ply, DIR/bond.ply, DIR/grains.json (every grain and its pose) and "
                    "DIR/report.json. "
                    "DIR/report.json is written last: its presence marks a complete run.")
    g.add_argument("spec", nargs="?", metavar="SPEC.toml",
                   help="specification file (default: the built-in paper case; see 'vitrify spec')")
    g.add_argument("--preset", metavar="NAME",
                   help="start from a preset instead of a spec file: " + ", ".join(_preset_names()))
    g.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory (created if needed)")
    g.add_argument("--seed", type=int, metavar="N", help="override the spec's seed")
    g.add_argument("--threads", type=int, default=0, metavar="N",
                   help="worker threads (0 = all cores); results do not depend on it")
    g.add_argument("-q", "--quiet", action="store_true", help="no progress output")

    r = sub.add_parser(
        "render", parents=[common], help="render figures of a generated element with Blender",
        description="Build the element of DIR (the output of 'vitrify generate') in Blender "
                    "(blender -b), cut it open and write DIR/cutaway.png (3D), DIR/section.png "
                    "(2D cut: grains grey, bond black, pores white, scale bar in um) and "
                    "DIR/element.blend. Blender is 'blender' on PATH or $VITRIFY_BLENDER.")
    r.add_argument("dir", metavar="DIR", help="a 'vitrify generate' output directory")
    r.add_argument("--engine", choices=("cycles", "workbench"), default="cycles",
                   help="Cycles on the CPU (denoising off) or Workbench (default: cycles)")
    r.add_argument("--resolution", type=int, nargs=2, default=(1280, 960), metavar=("W", "H"),
                   help="image size in pixels (default: 1280 960)")
    r.add_argument("--samples", type=int, default=32, metavar="N", help="Cycles samples (default: 32)")
    r.add_argument("--axis", choices=("x", "y", "z"), default="y", help="normal of the section plane (default: y)")
    r.add_argument("--position", type=float, metavar="UM",
                   help="position of the section plane along the axis, um (default: the middle)")
    r.add_argument("--keep", choices=("below", "above"), default="below",
                   help="which side of the plane to keep (default: below)")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress output")

    x = sub.add_parser(
        "section", parents=[common], help="structure cuts of a generated element: label images and area fractions",
        description="Cut the element of DIR (the output of 'vitrify generate') by planes and write, per plane, "
                    "DIR/sections/section_NN.png (grains grey, bond black, pores white), section_NN_ids.png "
                    "(16-bit: grain id + 1, 0 elsewhere) and, last, DIR/sections/sections.json (plane, area "
                    "fractions of grain, bond and pore, and over all planes their mean with a 95 % interval). "
                    "Pixels take the label of the tetrahedron section their centre lies in.")
    x.add_argument("dir", metavar="DIR", help="a 'vitrify generate' output directory")
    x.add_argument("--axis", choices=("x", "y", "z"), default="z", help="normal of the plane (default: z)")
    x.add_argument("--at", type=float, metavar="POS_UM", help="position of the plane, um (default: the middle)")
    x.add_argument("--pixel-um", type=float, default=0.5, metavar="P", help="pixel size, um (default: 0.5)")
    x.add_argument("--random", type=int, metavar="N", help="N random planes (axes and positions) instead")
    x.add_argument("--seed", type=int, default=1, metavar="S", help="seed of the random planes (default: 1)")
    _min_area_option(x)

    ai = sub.add_parser(
        "analyze-image", parents=[common], help="measure real structure cuts (micrographs, CT slices)",
        description="Segment each grey IMAGE into grain (brightest), bond and pore (darkest) by multi-level "
                    "Otsu or --thresholds, inside the specimen (--mask auto: measured in the largest square "
                    "inside it), split touching grain sections, and write the statistics of 'vitrify section' "
                    "per image and over all images to OUT (JSON, written complete or not at all).")
    ai.add_argument("images", nargs="+", metavar="IMAGE", help="grey images (PNG, TIFF, ...), or folders of them")
    ai.add_argument("--pixel-um", type=float, required=True, metavar="P", help="pixel size, um")
    _phase_options(ai, "per image", "PIXELS")
    ai.add_argument("-o", "--output", required=True, metavar="OUT.json", help="statistics file")

    cp = sub.add_parser(
        "compare", parents=[common], help="model sections against real images: an HTML report",
        description="Put the statistics of MODEL (a 'vitrify generate' directory after 'vitrify section', or its "
                    "sections.json) next to REAL_STATS ('vitrify analyze-image' output): a table of means, "
                    "overlaid histograms and Kolmogorov-Smirnov distances, in REPORT (HTML) with its plots "
                    "and REPORT's stem + _numbers.json beside it.")
    cp.add_argument("model", metavar="MODEL")
    cp.add_argument("real", metavar="REAL_STATS")
    cp.add_argument("-o", "--output", required=True, metavar="REPORT.html")

    tw = sub.add_parser(
        "twin", parents=[common], help="estimate a real CT volume's composition and grains: specs of its twin",
        description="Digital twin of a real structure (docs/twin.md). From a CT VOLUME (a folder of slices, a "
                    "multi-page TIFF, NRRD or .npy) estimate the grain, bond and pore fractions (multi-level "
                    "Otsu, in the largest square prism inside the specimen) and the grain sizes (3D "
                    "segmentation, minus-sampling weights), and write to DIR: estimate.json (written last), "
                    "sizes.png, real_3d_labels.json (the slices measured with the 3D grain labels, readable by "
                    "'vitrify compare') and a spec per grain source (convex.toml, ct.toml) whose element "
                    "matches the fractions and the mean grain volume.")
    tw.add_argument("volume", metavar="VOLUME")
    tw.add_argument("--voxel-um", type=float, required=True, metavar="V", help="voxel edge, um")
    _phase_options(tw, "over the specimen", "VOXELS")
    tw.add_argument("--min-voxels", type=int, default=27, metavar="N",
                    help="smaller grains are noise (default: 27)")
    tw.add_argument("--grains", choices=("convex", "ct", "both"), default="both",
                    help="grain sources to write specs for (default: both; 'ct' extracts the volume's grain "
                         "library if it is not cached)")
    tw.add_argument("--library", default="", metavar="DIR", help="grain library folder for the CT spec")
    tw.add_argument("--in-box", type=int, default=90, metavar="N", help="grains in the twin's element (default: 90)")
    tw.add_argument("--seed", type=int, default=1, metavar="N", help="seed of the specs (default: 1)")
    tw.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory")

    c = sub.add_parser(
        "check-mesh", parents=[common], help="check grain mesh files (STL, OBJ, PLY)",
        description="Read each grain mesh, apply the documented repairs (duplicate vertices, degenerate "
                    "and duplicate triangles, orientation, holes of up to 8 edges) and check that it is "
                    "one closed, 2-manifold piece without self-intersections. Prints one line per file; "
                    "exit status 2 if any file is not a valid grain.")
    c.add_argument("paths", nargs="+", metavar="PATH", help="mesh files, or folders searched for *.stl, *.obj, *.ply")

    s = sub.add_parser("spec", parents=[common], help="print a specification with all defaults filled in",
                       description="Print SPEC (or the built-in default) as applied, with every key "
                                   "and a comment on each; a starting point for your own spec.")
    s.add_argument("spec", nargs="?", metavar="SPEC.toml", help="specification file to check and expand")
    s.add_argument("--preset", metavar="NAME", help="print a preset instead: " + ", ".join(_preset_names()))
    return p


def _min_area_option(p) -> None:
    p.add_argument("--min-area-um2", type=float, default=0.0, metavar="A",
                   help="leave grain sections smaller than A um^2 out of the statistics (not of the area "
                        "fractions): a detection limit, the same for model and real cuts (default: 0)")


def _phase_options(p, otsu_over: str, unit: str) -> None:
    """The options of grey-value segmentation shared by analyze-image and twin."""
    p.add_argument("--thresholds", type=float, nargs=2, metavar=("PORE_BOND", "BOND_GRAIN"),
                   help=f"grey thresholds (default: multi-level Otsu {otsu_over})")
    p.add_argument("--mask", choices=("auto", "none"), default="auto", help="specimen mask (default: auto)")
    p.add_argument("--h", type=float, default=2.0, metavar=unit,
                   help=f"saddle depth that splits touching grains, {unit.lower()} (default: 2)")
    _min_area_option(p)


def _preset_names() -> list[str]:
    from .presets import PRESETS

    return list(PRESETS)


def _load_spec(path: str | None, seed: int | None, preset: str | None = None) -> dict:
    from . import spec as specmod
    from .presets import PRESETS, preset as preset_spec

    if preset is not None:
        if path:
            raise _Invalid("--preset and SPEC.toml: give one of them")
        if preset not in PRESETS:
            raise _Invalid(f"--preset: must be one of {', '.join(PRESETS)}, got {preset!r}")
        data = preset_spec(preset)
    else:
        data = specmod.load(path) if path else specmod.default_spec()
    if seed is not None:
        data = dict(data, seed=seed)
    return specmod.validate(data)


def _check_output_dir(path: str) -> None:
    """Fail before the run, not after it, when DIR cannot take the outputs."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise _Invalid(f"--output {path}: exists and is not a directory")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise _Invalid(f"--output {path}: cannot create it ({exc.strerror})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise _Invalid(f"--output {path}: not writable")


def _generate(args) -> int:
    from .outputs import write_outputs
    from .pipeline import run

    spec = _load_spec(args.spec, args.seed, args.preset)
    if args.threads < 0:
        raise _Invalid("--threads must be >= 0")
    _check_output_dir(args.output)
    result = run(spec, progress=_Progress(sys.stderr, args.quiet), threads=args.threads)
    paths = write_outputs(result, args.output)
    if not args.quiet:
        r = result.report()
        print(f"grains: {r['grains_in_box']} of {r['grains_created']} in the element, "
              f"grain volume fraction {r['grain_volume_fraction']:.4f}", file=sys.stderr)
        print(f"bond: {r['bridges']} bridges, bond volume fraction {r['bond_volume_fraction']:.4f} in "
              f"{len(r['bond_iterations'])} iterations, pores {r['pore_volume_fraction']:.4f}; "
              f"{r['tetrahedra']} tetrahedra", file=sys.stderr)
        print(f"wrote {', '.join(paths.values())}", file=sys.stderr)
    return EXIT_OK


def _render(args) -> int:
    import json
    import shutil
    import subprocess

    from .scene_data import FILES

    w, h = args.resolution
    if not (16 <= w <= 16384 and 16 <= h <= 16384):
        raise _Invalid(f"--resolution: width and height must be in [16, 16384], got {w} {h}")
    if not 1 <= args.samples <= 65536:
        raise _Invalid(f"--samples: must be in [1, 65536], got {args.samples}")
    if not os.path.isdir(args.dir):
        raise _Invalid(f"{args.dir}: no such directory (run 'vitrify generate -o {args.dir}' first)")
    missing = [f for f in FILES if not os.path.exists(os.path.join(args.dir, f))]
    if missing:
        raise _Invalid(f"{args.dir}: not a complete 'vitrify generate' output (missing {', '.join(missing)})")
    if args.position is not None:
        with open(os.path.join(args.dir, "report.json"), encoding="utf-8") as fh:
            size = json.load(fh)["spec"]["element"]["size_um"]
        size = size if isinstance(size, list) else [size] * 3
        extent = size["xyz".index(args.axis)]
        if not 0 < args.position < extent:
            raise _Invalid(f"--position: must lie inside the element along {args.axis} (0 < position < {extent:g} um), "
                           f"got {args.position:g}")
    blender = os.environ.get("VITRIFY_BLENDER") or shutil.which("blender")
    if not blender:
        raise RuntimeError("Blender not found: install it (./setup does) or set VITRIFY_BLENDER")
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "blender", "render_main.py")
    cmd = [blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", script, "--",
           os.path.abspath(args.dir), "--engine", args.engine, "--resolution", str(w), str(h),
           "--samples", str(args.samples), "--axis", args.axis, "--keep", args.keep]
    if args.position is not None:
        cmd += ["--position", repr(args.position)]
    if not args.quiet:
        print(f"vitrify: rendering with {os.path.basename(blender)} ({args.engine}, {w}x{h})", file=sys.stderr)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=4 * 3600)
    except subprocess.TimeoutExpired:
        raise RuntimeError("Blender did not finish rendering within 4 hours (killed)") from None
    result = [ln for ln in proc.stdout.splitlines() if ln.startswith("vitrify-render: ")]
    if proc.returncode != 0 or not result:
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        raise RuntimeError(f"Blender failed (exit {proc.returncode}):\n{tail}")
    if not args.quiet:
        times = json.loads(result[-1][len("vitrify-render: "):])
        print("vitrify: " + ", ".join(f"{k} {v:.2f} s" for k, v in times.items()), file=sys.stderr)
        print(f"wrote {', '.join(os.path.join(args.dir, f) for f in ('cutaway.png', 'section.png', 'element.blend'))}",
              file=sys.stderr)
    return EXIT_OK


def _check_mesh(args) -> int:
    import glob

    from .grain_files import SUFFIXES, GrainFileError, load_grain_mesh

    files = []
    for p in args.paths:
        if os.path.isdir(p):
            files += sorted(f for f in glob.glob(os.path.join(p, "**", "*"), recursive=True)
                            if f.lower().endswith(SUFFIXES))
        else:
            files.append(p)
    if not files:
        raise _Invalid(f"no mesh files ({', '.join(SUFFIXES)}) in {' '.join(args.paths)}")
    bad = 0
    for f in files:
        try:
            g = load_grain_mesh(f)
            print(f"{f}: ok, {len(g.triangles)} triangles" + (f" ({'; '.join(g.repairs)})" if g.repairs else ""))
        except GrainFileError as exc:
            bad += 1
            print(f"{f}: not a grain: {'; '.join(exc.reasons)}")
        except Exception as exc:  # an internal failure on this file: reported as its result, the others still run
            bad += 1
            print(f"{f}: failed: {type(exc).__name__}: {exc}")
    print(f"{len(files) - bad} of {len(files)} files are valid grains", file=sys.stderr)
    return EXIT_INVALID if bad else EXIT_OK


def _section(args) -> int:
    import json
    import shutil
    import tempfile

    import numpy as np
    from PIL import Image

    from . import structure_cut as sc
    from .section import tet_regions
    from .vtu import read_vtu

    vtu = os.path.join(args.dir, "element.vtu")
    if not os.path.isfile(os.path.join(args.dir, "report.json")) or not os.path.isfile(vtu):
        raise _Invalid(f"{args.dir}: not a complete 'vitrify generate' output (report.json and element.vtu needed)")
    points, tets, cells = read_vtu(vtu)
    region = tet_regions(cells["grain_id"], cells["bridge_id"])
    lo, hi = points.min(axis=0), points.max(axis=0)
    if args.random is not None:
        if args.at is not None:
            raise _Invalid("--random and --at: give one of them")
        planes = sc.random_planes(args.random, lo, hi, args.seed)
    else:
        a = "xyz".index(args.axis)
        planes = [(a, 0.5 * (lo[a] + hi[a]) if args.at is None else args.at)]
    if int(cells["grain_id"].max(initial=-1)) >= 65535:
        raise _Invalid("grain ids above 65534 do not fit the 16-bit id images")
    out = os.path.join(args.dir, "sections")
    os.makedirs(out, exist_ok=True)
    staging = tempfile.mkdtemp(prefix=".vitrify-partial-", dir=out)
    try:
        rows = []
        for k, (axis, pos) in enumerate(planes):
            im = sc.section_image(points, tets, region, cells["grain_id"], axis, pos, args.pixel_um,
                                  cells["bridge_id"])
            name = f"section_{k:02d}"
            Image.fromarray(im.grey()).save(os.path.join(staging, name + ".png"))
            Image.fromarray((im.grain + 1).astype(np.uint16)).save(os.path.join(staging, name + "_ids.png"))
            rows.append({"image": name + ".png", "ids": name + "_ids.png", "axis": "xyz"[axis],
                         "position_um": im.position, "pixel_um": im.pixel_um,
                         "pixels": [int(im.region.shape[0]), int(im.region.shape[1])],
                         "area_fractions": im.area_fractions(),
                         "statistics": {k: v for k, v in sc.section_statistics(im, args.min_area_um2).items() if k != "area_fractions"}})
        summary = sc.over_sections([dict(r["statistics"], area_fractions=r["area_fractions"]) for r in rows])
        doc = {"sections": rows, **summary,
               "definition": "pixels take the label of the tetrahedron section their centre lies in; by the "
                             "Delesse principle the mean area fractions estimate the volume fractions; ci95: "
                             "mean +- 1.96 standard errors over the sections (normal approximation; for the "
                             "distributions the pooled mean with the sections as clusters, docs/sections.md)"}
        # Commit: invalidate the old set first, so that a failure never leaves a
        # sections.json next to images it does not describe.
        if os.path.exists(os.path.join(out, "sections.json")):
            os.remove(os.path.join(out, "sections.json"))
        for r in rows:
            for f in (r["image"], r["ids"]):
                os.replace(os.path.join(staging, f), os.path.join(out, f))
        with open(os.path.join(staging, "sections.json"), "w", encoding="utf-8") as fh:
            json.dump(doc, fh, indent=2)
            fh.write("\n")
        os.replace(os.path.join(staging, "sections.json"), os.path.join(out, "sections.json"))
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    m = summary["area_fractions"]
    print(f"{len(rows)} section(s): grain {m['grain']['mean']:.4f}, bond {m['bond']['mean']:.4f}, "
          f"pore {m['pore']['mean']:.4f} (area fractions); wrote {out}", file=sys.stderr)
    return EXIT_OK


def _analyze_image(args) -> int:
    import json
    import time

    from . import image_analysis as ia
    from .structure_cut import over_sections

    files = []
    for p in args.images:
        if os.path.isdir(p):
            files += sorted(os.path.join(p, f) for f in os.listdir(p)
                            if f.lower().endswith((".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp")))
        else:
            files.append(p)
    if not files:
        raise _Invalid(f"no images in {' '.join(args.images)}")
    t0 = time.perf_counter()
    rows = []
    for k, f in enumerate(files):
        a = ia.analyze(ia.read_grey(f), args.pixel_um, tuple(args.thresholds) if args.thresholds else None,
                       args.mask, args.h, args.min_area_um2)
        rows.append({"image": os.path.abspath(f), "thresholds": list(a.thresholds), "window_rows_cols": list(a.window),
                     "pixel_um": args.pixel_um, **a.statistics})
        if sys.stderr.isatty():
            print(f"\r[{time.perf_counter() - t0:7.1f} s] {k + 1}/{len(files)} images", end="", file=sys.stderr)
    if sys.stderr.isatty():
        print(file=sys.stderr)  # end the progress line
    doc = {"images": rows, **over_sections(rows),
           "seconds": time.perf_counter() - t0,
           "definition": "three phases by grey value (grain brightest, pore darkest); statistics as 'vitrify "
                         "section' (docs/sections.md), in the largest square inside the specimen"}
    tmp = args.output + ".partial"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(doc, fh, indent=1)
        fh.write("\n")
    os.replace(tmp, args.output)
    m = doc["area_fractions"]
    print(f"{len(rows)} image(s) in {doc['seconds']:.1f} s: grain {m['grain']['mean']:.4f}, bond "
          f"{m['bond']['mean']:.4f}, pore {m['pore']['mean']:.4f}, {doc['grains_per_mm2']['mean']:.1f} grain "
          f"sections per mm^2; wrote {args.output}", file=sys.stderr)
    return EXIT_OK


def _twin(args) -> int:
    import json
    import shutil
    import tempfile
    import time

    from . import twin, volume
    from .native import load
    from .spec import to_toml
    from .structure_cut import over_sections

    if not args.voxel_um > 0:
        raise _Invalid(f"--voxel-um: must be > 0, got {args.voxel_um}")
    if args.min_voxels < 1 or args.in_box < 1:
        raise _Invalid("--min-voxels and --in-box: must be at least 1")
    t0 = time.perf_counter()

    def say(what):
        print(f"[{time.perf_counter() - t0:7.1f} s] {what}", file=sys.stderr)

    try:
        vol = volume.read_volume(args.volume, args.voxel_um)
    except volume.VolumeError as exc:
        raise _Invalid(str(exc)) from None
    say(f"read {args.volume}: {vol.data.shape[0]} slices of {vol.data.shape[1]} x {vol.data.shape[2]}")
    try:
        est = twin.estimate(vol.data, args.voxel_um, args.thresholds, args.mask, args.h, args.min_voxels,
                            keep_labels=True)
    except twin.TwinError as exc:
        raise _Invalid(str(exc)) from None
    f, g = est["volume_fractions"], est["grains"]
    say(f"fractions grain {f['grain']:.4f}, bond {f['bond']:.4f}, pore {f['pore']:.4f}; {g['count']} grains, "
        f"mean equivalent diameter {g['mean_equivalent_diameter_um']:.1f} um")
    rows = twin.volume_sections(vol.data, est, min_area_um2=args.min_area_um2)
    labels_doc = {"images": rows, **over_sections(rows),
                  "definition": "the volume's slices in the measuring prism, grain ids from the 3D segmentation "
                                "(vitrify twin, docs/twin.md)"}
    say(f"measured {len(rows)} slices with the 3D grain labels")
    public = {k: v for k, v in est.items() if not k.startswith("_")}
    native = load()
    specs = {}
    for source in (("convex", "ct") if args.grains == "both" else (args.grains,)):
        specs[source] = twin.twin_spec(public, source, native, args.in_box, args.seed,
                                       ct_volume=os.path.abspath(args.volume),
                                       ct_library=os.path.abspath(args.library) if args.library else "")
        sp = specs[source]
        say(f"{source} twin: {sp['element']['size_um']} um box, {sp['grains']['count']} grains of nominal "
            f"{sp['grains']['size_um']} um")
    os.makedirs(args.output, exist_ok=True)
    staging = tempfile.mkdtemp(prefix=".vitrify-partial-", dir=args.output)
    try:
        _size_plot(public, os.path.join(staging, "sizes.png"))
        with open(os.path.join(staging, "real_3d_labels.json"), "w", encoding="utf-8") as fh:
            json.dump(labels_doc, fh, indent=1)
            fh.write("\n")
        for source, sp in specs.items():
            with open(os.path.join(staging, f"{source}.toml"), "w", encoding="utf-8") as fh:
                fh.write(to_toml(sp))
        with open(os.path.join(staging, "estimate.json"), "w", encoding="utf-8") as fh:
            json.dump(public, fh, indent=1)
            fh.write("\n")
        # The old set goes first (estimate.json first of all, and specs of a source
        # not written now); estimate.json comes last: its presence marks a complete set.
        for name in ("estimate.json", "sizes.png", "real_3d_labels.json", "convex.toml", "ct.toml"):
            if os.path.exists(os.path.join(args.output, name)):
                os.remove(os.path.join(args.output, name))
        for name in sorted(os.listdir(staging), key=lambda n: n == "estimate.json"):
            os.replace(os.path.join(staging, name), os.path.join(args.output, name))
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    say(f"wrote {args.output}")
    return EXIT_OK


def _size_plot(est: dict, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    g = est["grains"]
    d = np.asarray(g["equivalent_diameter_um"], float)
    w = np.array([np.nan if x is None else x for x in g["weights"]], float)
    ok = np.isfinite(w)
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=100)
    bins = np.histogram_bin_edges(d, bins=30)
    ax.hist(d, bins=bins, density=True, alpha=0.5, color="#999999", label=f"grains wholly inside (n = {len(d)})")
    ax.hist(d[ok], bins=bins, weights=w[ok], density=True, histtype="step", lw=2, color="#3a7ec0",
            label="minus-sampling weighted")
    ax.axvline(g["mean_equivalent_diameter_um"], color="#3a7ec0", ls="--", lw=1)
    ax.set_xlabel("volume-equivalent diameter (µm)")
    ax.set_ylabel("density (number)")
    ax.set_title(f"grain sizes at {est['voxel_size_um']:g} µm voxels")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


class _Invalid(Exception):
    pass


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command is None:
        _parser().print_help(sys.stderr)
        return EXIT_INVALID
    from .native import NativeModuleError
    from .compare import CompareError
    from .image_analysis import ImageError
    from .section import SectionError
    from .spec import SpecError

    try:
        if not getattr(args, "min_area_um2", 0.0) >= 0:  # also refuses nan
            raise _Invalid(f"--min-area-um2: must be >= 0, got {args.min_area_um2}")
        if args.command == "generate":
            return _generate(args)
        if args.command == "render":
            return _render(args)
        if args.command == "check-mesh":
            return _check_mesh(args)
        if args.command == "section":
            return _section(args)
        if args.command == "analyze-image":
            return _analyze_image(args)
        if args.command == "compare":
            from .compare import compare

            model = args.model
            if os.path.isdir(model):
                model = os.path.join(model, "sections", "sections.json")
            numbers = compare(model, args.real, args.output)
            print(f"compared {len(numbers['distributions'])} distributions; wrote {args.output}", file=sys.stderr)
            return EXIT_OK
        if args.command == "twin":
            return _twin(args)
        if args.command == "spec":
            from .spec import to_toml

            sys.stdout.write(to_toml(_load_spec(args.spec, None, args.preset)))
            return EXIT_OK
        raise AssertionError(args.command)
    except (SpecError, _Invalid, SectionError, ImageError, CompareError) as exc:
        return _fail(args, f"invalid input: {exc}", EXIT_INVALID)
    except NativeModuleError as exc:
        return _fail(args, str(exc), EXIT_FAILURE)
    except KeyboardInterrupt:
        return _fail(args, "interrupted", EXIT_INTERRUPTED)
    except Exception as exc:  # an internal failure: report it, exit 1
        return _fail(args, f"error: {type(exc).__name__}: {exc}", EXIT_FAILURE)


def _fail(args, message: str, code: int) -> int:
    if getattr(args, "debug", False):
        import traceback

        traceback.print_exc()
    print(f"vitrify: {message}", file=sys.stderr)
    return code
