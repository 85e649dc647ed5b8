#!/usr/bin/env python3
"""Which compositions the solid bond model reaches (docs/bond.md, "Reachable
compositions"): a grid over grain shapes, grain fractions and bond fractions.

    /usr/bin/python3 scripts/bond_grid.py -o DIR [--shapes tetrahedron,...,mixed,ct]
        [--grain-fractions 0.30,0.35,0.40,0.45] [--bond-fractions 0.05,0.10,0.15,0.20,0.25]
        [--min-pores 0.10] [--ct-slices 60] [--threads 0]

Every element is the paper's first one (125 grains of 46 um, a 160 um box, seed 1) with
the shape and grain fraction of its row; `ct` draws the grains from a library of the
shared CT stack (its first --ct-slices slices, extracted once into DIR/ct-library).
Bond fractions that would leave fewer than --min-pores pores are not tried. Each cell is
`vitrify generate`'s bond stage with `bond.model = "solid"` (no mesh is needed): either
the fraction is met within the tolerance, or it is refused, and the message names the
reason and the nearest fraction the bridges reach, which the grid records. A grain
fraction the packing cannot reach marks the whole row.

Into DIR (a staged set, grid.json last): grid.json (every cell: target, outcome, the
fraction reached or the nearest reachable, neck factor, iterations, seconds) and
grid.png.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import shutil
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))

from vitrify import spec as specs  # noqa: E402
from vitrify.analysis import bond_grid  # noqa: E402
from vitrify.io.staging import StagedSet  # noqa: E402
from vitrify.spec import presets  # noqa: E402

SHAPES = ("tetrahedron", "octahedron", "hexahedron", "icosahedron", "mixed", "ct")


def draw(cells: list[dict], shapes, grains, bonds, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    colours = {"reached": "#5fa85f", "refused": "#e0a040", "packing": "#808080", "not converged": "#c05050",
               "skipped": "#ffffff"}
    fig = Figure(figsize=(3.0 * len(shapes), 3.8), dpi=110)
    axes = fig.subplots(1, len(shapes), sharey=True, squeeze=False)[0]
    by = {(c["shape"], c["grain"], c["bond"]): c for c in cells}
    for ax, shape in zip(axes, shapes):
        for i, gf in enumerate(grains):
            for j, bf in enumerate(bonds):
                c = by.get((shape, gf, bf), {"outcome": "skipped"})
                ax.add_patch(matplotlib.patches.Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor=colours[c["outcome"]],
                                                          edgecolor="k", lw=0.5))
                if c["outcome"] == "reached":
                    ax.text(j, i, f"{c['reached']:.3f}", ha="center", va="center", fontsize=7)
                elif c["outcome"] == "refused" and c.get("nearest") is not None:
                    ax.text(j, i, f"{'≥' if c['side'] == 'floor' else '≤'}{c['nearest']:.3f}", ha="center",
                            va="center", fontsize=7)
        ax.set_xlim(-0.5, len(bonds) - 0.5)
        ax.set_ylim(-0.5, len(grains) - 0.5)
        ax.set_xticks(range(len(bonds)), [f"{b:.2f}" for b in bonds], fontsize=8)
        ax.set_yticks(range(len(grains)), [f"{g:.2f}" for g in grains], fontsize=8)
        ax.set_title(shape, fontsize=10)
        ax.set_xlabel("bond fraction", fontsize=9)
    axes[0].set_ylabel("grain fraction", fontsize=9)
    fig.legend(handles=[Patch(facecolor=colours[k], edgecolor="k", label=k) for k in
                        ("reached", "refused", "packing", "not converged")] +
               [Patch(facecolor="white", edgecolor="k", label="< 10 % pores")],
               loc="lower center", ncol=5, fontsize=8)
    fig.subplots_adjust(left=0.06, right=0.99, top=0.9, bottom=0.3, wspace=0.08)
    fig.savefig(path, metadata={"Software": None})


def ct_library(out: str, slices: int) -> dict:
    """The CT grain source: the stack's first `slices` slices, its library under out."""
    src = os.path.join(presets.shared_data(), "ct-bonded-sand", "slices")
    names = sorted(os.listdir(src))[:slices]
    folder = os.path.join(out, "ct-slices")
    os.makedirs(folder, exist_ok=True)
    for n in names:
        if not os.path.exists(os.path.join(folder, n)):
            shutil.copy(os.path.join(src, n), os.path.join(folder, n))
    return {"volume": folder, "voxel_size_um": 15.0, "library": os.path.join(out, "ct-library")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--shapes", default=",".join(SHAPES))
    ap.add_argument("--grain-fractions", default="0.30,0.35,0.40,0.45")
    ap.add_argument("--bond-fractions", default="0.05,0.10,0.15,0.20,0.25")
    ap.add_argument("--min-pores", type=float, default=0.10)
    ap.add_argument("--ct-slices", type=int, default=60)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--cells", nargs="+", metavar="LOG",
                    help="draw the cells earlier runs printed (JSON lines) instead of computing; the shapes and "
                         "fractions still say what the picture shows")
    a = ap.parse_args(argv)
    shapes = a.shapes.split(",")
    grains = [float(x) for x in a.grain_fractions.split(",")]
    bonds = [float(x) for x in a.bond_fractions.split(",")]
    os.makedirs(a.output, exist_ok=True)
    ct = ct_library(a.output, a.ct_slices) if "ct" in shapes and not a.cells else None
    cells, t0 = [], time.perf_counter()
    base = specs.default_spec()
    if a.cells:
        for name in a.cells:
            with open(name, encoding="utf-8") as fh:
                cells += [json.loads(line) for line in fh if line.startswith("{")]
        shapes = [x for x in shapes if any(c["shape"] == x for c in cells)]

    def show(c):  # one JSON line per cell: --cells re-plots them
        print(json.dumps(c), flush=True)

    for shape in shapes if not a.cells else ():
        for gf in grains:
            row_bonds = [b for b in bonds if b <= 1.0 - gf - a.min_pores + 1e-12]
            if row_bonds:
                cells += bond_grid.row(base, shape, gf, row_bonds, copy.deepcopy(ct), a.threads, log=show)
    summary = {"element": "the paper's first (125 grains of 46 um, 160 um box, seed 1), bond.model = solid",
               "shapes": shapes, "grain_fractions": grains, "bond_fractions": bonds, "min_pores": a.min_pores,
               "ct_slices": a.ct_slices if ct else None, "seconds": time.perf_counter() - t0,
               "counts": {k: sum(1 for c in cells if c["outcome"] == k)
                          for k in ("reached", "refused", "packing", "not converged")},
               "cells": cells}
    with StagedSet(a.output, "grid.json") as staged:
        draw(cells, shapes, grains, bonds, staged.path("grid.png"))
        staged.write_json("grid.json", summary)
        staged.commit()
    print(json.dumps(summary["counts"]), f"{summary['seconds']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
