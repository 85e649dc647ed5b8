"""``vitrify compare``: model sections against real images, an HTML report."""

from __future__ import annotations

import os
import sys

from .common import EXIT_OK

NAME = "compare"
HELP = "model sections against real images: an HTML report"
DESCRIPTION = ("Put the statistics of MODEL (a 'vitrify generate' directory after 'vitrify section', or its "
               "sections.json) next to REAL_STATS ('vitrify analyze-image' output): a table of means, "
               "overlaid histograms and Kolmogorov-Smirnov distances, in REPORT (HTML) with its plots "
               "and REPORT's stem + _numbers.json beside it.")


def add_arguments(cp) -> None:
    cp.add_argument("model", metavar="MODEL")
    cp.add_argument("real", metavar="REAL_STATS")
    cp.add_argument("-o", "--output", required=True, metavar="REPORT.html")


def run(args) -> int:
    from ..analysis.compare import compare

    model = args.model
    if os.path.isdir(model):
        model = os.path.join(model, "sections", "sections.json")
    numbers = compare(model, args.real, args.output)
    print(f"compared {len(numbers['distributions'])} distributions; wrote {args.output}", file=sys.stderr)
    return EXIT_OK
