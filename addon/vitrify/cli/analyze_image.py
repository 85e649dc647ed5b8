"""``vitrify analyze-image``: real structure cuts (micrographs, CT slices) measured as
'vitrify section' measures the model's."""

from __future__ import annotations

import os
import sys
import time

from ..errors import InputError
from .common import EXIT_OK, check_min_area, check_number, check_phase_options, phase_options

NAME = "analyze-image"
HELP = "measure real structure cuts (micrographs, CT slices)"
DESCRIPTION = ("Segment each grey IMAGE into grain (brightest), bond and pore (darkest) by multi-level "
               "Otsu or --thresholds, inside the specimen (--mask auto: measured in the largest square "
               "inside it), split touching grain sections, and write the statistics of 'vitrify section' "
               "per image and over all images to OUT (JSON, written complete or not at all).")
IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp")


def add_arguments(ai) -> None:
    ai.add_argument("images", nargs="+", metavar="IMAGE", help="grey images (PNG, TIFF, ...), or folders of them")
    ai.add_argument("--pixel-um", type=float, required=True, metavar="P", help="pixel size, um")
    phase_options(ai, "per image", "PIXELS")
    ai.add_argument("-o", "--output", required=True, metavar="OUT.json", help="statistics file")


def run(args) -> int:
    import json

    from ..analysis import images as ia
    from ..analysis.sections import over_sections
    from ..io.staging import checked_destination, write_atomic

    check_min_area(args)
    check_phase_options(args)
    # A pixel from a nanometre to a metre: beyond that the areas over- or underflow.
    check_number("--pixel-um", args.pixel_um, 1e-3, 1e6)
    files = []
    for p in args.images:
        if os.path.isdir(p):
            files += sorted(os.path.join(p, f) for f in os.listdir(p) if f.lower().endswith(IMAGE_SUFFIXES))
        else:
            files.append(p)
    if not files:
        raise InputError(f"no images in {' '.join(args.images)}")
    out = os.path.realpath(args.output)
    if out in {os.path.realpath(f) for f in files}:
        raise InputError(f"--output {args.output}: is one of the images: give another file name (OUT.json)")
    if os.path.isdir(args.output):
        raise InputError(f"--output {args.output}: is a folder: give a file name (OUT.json)")
    checked_destination(args.output)  # before the work, not after it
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
    write_atomic(args.output, json.dumps(doc, indent=1) + "\n")
    m = doc["area_fractions"]
    print(f"{len(rows)} image(s) in {doc['seconds']:.1f} s: grain {m['grain']['mean']:.4f}, bond "
          f"{m['bond']['mean']:.4f}, pore {m['pore']['mean']:.4f}, {doc['grains_per_mm2']['mean']:.1f} grain "
          f"sections per mm^2; wrote {args.output}", file=sys.stderr)
    return EXIT_OK
