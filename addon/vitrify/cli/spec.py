"""``vitrify spec``: a spec as applied, with every key, its default and unit."""

from __future__ import annotations

import sys

from .common import EXIT_OK, load_spec, preset_names

NAME = "spec"
HELP = "print a specification with all defaults filled in"
DESCRIPTION = ("Print SPEC (or the built-in default) as applied, with every key "
               "and a comment on each; a starting point for your own spec.")


def add_arguments(s) -> None:
    s.add_argument("spec", nargs="?", metavar="SPEC.toml", help="specification file to check and expand")
    s.add_argument("--preset", metavar="NAME", help="print a preset instead: " + ", ".join(preset_names()))


def run(args) -> int:
    from ..spec import to_toml

    sys.stdout.write(to_toml(load_spec(args.spec, None, args.preset)))
    return EXIT_OK
