"""``vitrify section``: structure cuts of a generated element (label images and their
statistics)."""

from __future__ import annotations

import os
import sys

from ..errors import InputError
from .common import EXIT_OK, check_min_area, min_area_option

NAME = "section"
HELP = "structure cuts of a generated element: label images and area fractions"
DESCRIPTION = ("Cut the element of DIR (the output of 'vitrify generate') by planes and write, per plane, "
               "DIR/sections/section_NN.png (grains grey, bond black, pores white), section_NN_ids.png "
               "(16-bit: grain id + 1, 0 elsewhere) and, last, DIR/sections/sections.json (plane, area "
               "fractions of grain, bond and pore, and over all planes their mean with a 95 % interval). "
               "Pixels take the label of the tetrahedron section their centre lies in.")


def add_arguments(x) -> None:
    x.add_argument("dir", metavar="DIR", help="a 'vitrify generate' output directory")
    x.add_argument("--axis", choices=("x", "y", "z"), default="z", help="normal of the plane (default: z)")
    x.add_argument("--at", type=float, metavar="POS_UM", help="position of the plane, um (default: the middle)")
    x.add_argument("--pixel-um", type=float, default=0.5, metavar="P", help="pixel size, um (default: 0.5)")
    x.add_argument("--random", type=int, metavar="N", help="N random planes (axes and positions) instead")
    x.add_argument("--seed", type=int, default=1, metavar="S", help="seed of the random planes (default: 1)")
    min_area_option(x)


def run(args) -> int:
    from ..analysis import sections as sc
    from ..io.regions import tet_regions
    from ..files import sha256_file
    from ..io.outputs import REPORT
    from ..io.run_folder import RunFolder
    from ..io.vtu import read_vtu

    check_min_area(args)
    if args.random is not None and not 1 <= args.random <= 1000:
        raise InputError(f"--random: must be in [1, 1000] planes, got {args.random}")
    if args.seed < 0:
        raise InputError(f"--seed: must be >= 0, got {args.seed}")
    vtu = os.path.join(args.dir, "element.vtu")
    if not os.path.isfile(os.path.join(args.dir, "report.json")) or not os.path.isfile(vtu):
        raise InputError(f"{args.dir}: not a complete 'vitrify generate' output (report.json and element.vtu needed)")
    # The folder's lock for the whole cut: a generate into it waits its turn (is
    # refused), so the sections written are of the element read.
    with RunFolder(args.dir, REPORT, option="DIR").lock_only():
        points, tets, cells = read_vtu(vtu)
        region = tet_regions(cells["grain_id"], cells["bridge_id"])
        lo, hi = points.min(axis=0), points.max(axis=0)
        if args.random is not None:
            if args.at is not None:
                raise InputError("--random and --at: give one of them")
            planes = sc.random_planes(args.random, lo, hi, args.seed)
        else:
            a = "xyz".index(args.axis)
            planes = [(a, 0.5 * (lo[a] + hi[a]) if args.at is None else args.at)]
        out = os.path.join(args.dir, "sections")
        doc = sc.write_sections(out, points, tets, region, cells["grain_id"], cells["bridge_id"], planes,
                                args.pixel_um, args.min_area_um2, element_sha256=sha256_file(vtu))
    m = doc["area_fractions"]
    print(f"{len(doc['sections'])} section(s): grain {m['grain']['mean']:.4f}, bond {m['bond']['mean']:.4f}, "
          f"pore {m['pore']['mean']:.4f} (area fractions); wrote {out}", file=sys.stderr)
    return EXIT_OK
