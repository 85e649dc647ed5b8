"""``vitrify check-mesh``: is each file a valid grain, and if not, why."""

from __future__ import annotations

import os
import sys

from ..errors import InputError
from .common import EXIT_INVALID, EXIT_OK

NAME = "check-mesh"
HELP = "check grain mesh files (STL, OBJ, PLY)"
DESCRIPTION = ("Read each grain mesh, apply the documented repairs (duplicate vertices, degenerate "
               "and duplicate triangles, orientation, holes of up to 8 edges) and check that it is "
               "one closed, 2-manifold piece without self-intersections. Prints one line per file; "
               "exit status 2 if any file is not a valid grain.")


def add_arguments(c) -> None:
    c.add_argument("paths", nargs="+", metavar="PATH", help="mesh files, or folders searched for *.stl, *.obj, *.ply")


def run(args) -> int:
    from ..files import files_under
    from ..io.grain_files import SUFFIXES, GrainFileError, load_grain_mesh

    files = []
    for p in args.paths:
        if os.path.isdir(p):
            files += files_under(p, SUFFIXES)
        else:
            files.append(p)
    if not files:
        raise InputError(f"no mesh files ({', '.join(SUFFIXES)}) in {' '.join(args.paths)}")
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
