"""``vitrify generate``: a structure element from a spec, its files written."""

from __future__ import annotations

import os
import sys

from ..errors import InputError
from .common import EXIT_OK, Progress, load_spec, preset_names, spec_inputs

NAME = "generate"
HELP = "generate a structure element"
DESCRIPTION = ("Generate a structure element from SPEC (TOML; the paper's first element, "
               "Fig. 16 left, when omitted) and write DIR/element.vtu, DIR/grains.ply, "
               "DIR/bridges.ply, DIR/bond.ply, DIR/bond.png (bridges per grain and neck radii), "
               "DIR/packing.png (g(r) and structure factors of the grain centroids), "
               "DIR/grains.json (every grain and its pose) and "
               "DIR/report.json. The set replaces an earlier run's in DIR whole (with the sections "
               "and renders made from it; other files stay), and only when the run has finished; "
               "a second run into DIR meanwhile is refused.")


def add_arguments(g) -> None:
    g.add_argument("spec", nargs="?", metavar="SPEC.toml",
                   help="specification file (default: the built-in paper case; see 'vitrify spec')")
    g.add_argument("--preset", metavar="NAME",
                   help="start from a preset instead of a spec file: " + ", ".join(preset_names()))
    g.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory (created if needed)")
    g.add_argument("--force", action="store_true",
                   help="write into a non-empty folder that is not a Vitrify output (its files of the same "
                        "names are replaced, the others kept)")
    g.add_argument("--seed", type=int, metavar="N", help="override the spec's seed")
    g.add_argument("--threads", type=int, default=0, metavar="N",
                   help="worker threads (0 = all cores); results do not depend on it")
    g.add_argument("--max-memory-gb", type=float, metavar="GB",
                   help="refuse a spec whose estimated memory exceeds GB (default: 3/4 of this machine's)")
    g.add_argument("-q", "--quiet", action="store_true", help="no progress output")


def run(args) -> int:
    from ..io.outputs import run_folder, write_outputs
    from ..pipeline.run import run as run_pipeline

    spec = load_spec(args.spec, args.seed, args.preset)
    if not 0 <= args.threads <= 256:
        raise InputError(f"--threads: must be in [0, 256] (0 = all cores), got {args.threads}")
    if args.max_memory_gb is not None and not args.max_memory_gb > 0:
        raise InputError(f"--max-memory-gb: must be > 0, got {args.max_memory_gb}")
    limit = None if args.max_memory_gb is None else args.max_memory_gb * 1e9
    from ..pipeline import sizing

    sizing.check(spec, limit)  # before the output folder is touched
    with run_folder(args.output, args.force, inputs=spec_inputs(args.spec, spec)) as folder:
        result = run_pipeline(spec, progress=Progress(sys.stderr, args.quiet), threads=args.threads,
                              max_memory_bytes=limit)
        try:
            in_it = os.path.realpath(os.getcwd()) == folder.path
        except OSError:
            in_it = False
        paths = write_outputs(result, folder)
    if in_it:  # the folder was switched for a new one: a shell in it still sees the old
        print(f"vitrify: note: {args.output} was replaced whole; in a shell standing in it, 'cd .' "
              "to see the new files", file=sys.stderr)
    if not args.quiet:
        r = result.report()
        images = r["packing"].get("images", 0)
        across = f" ({images} of them further images across the periodic cell)" if images else ""
        if "periodic" in r:
            print(f"grains: {r['grains_in_box']} in the periodic element{across}: the first "
                  f"{r['periodic']['grains']} of {spec['grains']['count']} created fill it, scaled by "
                  f"{r['periodic']['grain_scale']:.4f}; grain volume fraction {r['grain_volume_fraction']:.4f}",
                  file=sys.stderr)
        else:
            print(f"grains: {r['grains_in_box']} in the element{across}, of {r['grains_created']} created; "
                  f"grain volume fraction {r['grain_volume_fraction']:.4f}", file=sys.stderr)
        print(f"bond: {r['bridges']} bridges, bond volume fraction {r['bond_volume_fraction']:.4f} in "
              f"{len(r['bond_iterations'])} iterations, pores {r['pore_volume_fraction']:.4f}; "
              f"{r['tetrahedra']} tetrahedra", file=sys.stderr)
        print(f"wrote {', '.join(paths.values())}", file=sys.stderr)
    return EXIT_OK
