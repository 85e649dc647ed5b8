"""``vitrify twin``: a CT volume's composition and grain sizes, and specs of elements
that match them (the digital twin, docs/twin.md)."""

from __future__ import annotations

import os
import sys
import time

from ..errors import InputError
from .common import EXIT_OK, check_min_area, check_number, check_phase_options, phase_options

NAME = "twin"
HELP = "estimate a real CT volume's composition and grains: specs of its twin"
DESCRIPTION = ("Digital twin of a real structure (docs/twin.md). From a CT VOLUME (a folder of slices, a "
               "multi-page TIFF, NRRD or .npy) estimate the grain, bond and pore fractions (multi-level "
               "Otsu, in the largest square prism inside the specimen) and the grain sizes (3D "
               "segmentation, minus-sampling weights), and write to DIR: estimate.json (written last), "
               "sizes.png, real_3d_labels.json (the slices measured with the 3D grain labels, readable by "
               "'vitrify compare') and a spec per grain source (convex.toml, ct.toml) whose element "
               "matches the fractions and the mean grain volume.")


def add_arguments(tw) -> None:
    tw.add_argument("volume", metavar="VOLUME")
    tw.add_argument("--voxel-um", type=float, required=True, metavar="V", help="voxel edge, um")
    phase_options(tw, "over the specimen", "VOXELS")
    tw.add_argument("--min-voxels", type=int, default=27, metavar="N",
                    help="smaller grains are noise (default: 27)")
    tw.add_argument("--grains", choices=("convex", "ct", "both"), default="both",
                    help="grain sources to write specs for (default: both; 'ct' extracts the volume's grain "
                         "library if it is not cached)")
    tw.add_argument("--library", default="", metavar="DIR", help="grain library folder for the CT spec")
    tw.add_argument("--in-box", type=int, default=90, metavar="N", help="grains in the twin's element (default: 90)")
    tw.add_argument("--seed", type=int, default=1, metavar="N", help="seed of the specs (default: 1)")
    tw.add_argument("--contacts", choices=("none", "jammed"), default="none",
                    help="packing.contacts of the specs: 'jammed' packs the grains with contacts (default: none)")
    tw.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory")


def run(args) -> int:
    from ..analysis import twin
    from ..analysis.sections import over_sections
    from ..ct import volume
    from ..native import load

    check_min_area(args)
    check_phase_options(args)
    check_number("--voxel-um", args.voxel_um, 1e-3, 1e6)
    if args.min_voxels < 1 or not 1 <= args.in_box <= 20000:
        raise InputError("--min-voxels: must be at least 1; --in-box: must be in [1, 20000]")
    if args.seed < 0:
        raise InputError(f"--seed: must be >= 0, got {args.seed}")
    t0 = time.perf_counter()

    def say(what):
        print(f"[{time.perf_counter() - t0:7.1f} s] {what}", file=sys.stderr)

    with twin.twin_folder(args.output, inputs=[args.volume]) as folder:
        vol = volume.read_volume(args.volume, args.voxel_um)
        say(f"read {args.volume}: {vol.data.shape[0]} slices of {vol.data.shape[1]} x {vol.data.shape[2]}")
        est = twin.estimate(vol.data, args.voxel_um, args.thresholds, args.mask, args.h, args.min_voxels,
                            keep_labels=True)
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
                                           ct_library=os.path.abspath(args.library) if args.library else "",
                                           contacts=args.contacts)
            sp = specs[source]
            say(f"{source} twin: {sp['element']['size_um']} um box, {sp['grains']['count']} grains of nominal "
                f"{sp['grains']['size_um']} um")
        twin.write_twin(folder, public, labels_doc, specs)
    say(f"wrote {args.output}")
    return EXIT_OK
