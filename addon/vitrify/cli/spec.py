"""``vitrify spec``: a spec as applied, with every key, its default and unit."""

from __future__ import annotations

import sys

from .common import EXIT_OK, load_spec, preset_names

HELP = "print a specification with all defaults filled in"


def add_parser(sub, parents) -> None:
    s = sub.add_parser("spec", parents=parents, help=HELP,
                       description="Print SPEC (or the built-in default) as applied, with every key "
                                   "and a comment on each; a starting point for your own spec.")
    s.add_argument("spec", nargs="?", metavar="SPEC.toml", help="specification file to check and expand")
    s.add_argument("--preset", metavar="NAME", help="print a preset instead: " + ", ".join(preset_names()))


def run(args) -> int:
    from ..spec import to_toml

    sys.stdout.write(to_toml(load_spec(args.spec, None, args.preset)))
    return EXIT_OK
