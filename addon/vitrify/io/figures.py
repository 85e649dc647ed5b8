"""The run's figure beside report.json: ``bond.png``, the bridges per grain and the
bridges' neck radii, the two numbers that say how firmly the bond holds the grains.

Drawn with matplotlib's Agg backend, without a display and without ``bpy``. The PNG
carries no date or software version, so the same run gives the same bytes."""

from __future__ import annotations

import io

import numpy as np

FIGURE = "bond.png"


def bond_figure_png(result) -> bytes:
    """``bond.png`` of a pipeline Result: its bridges per grain (as report.json's
    ``bridges_per_grain``) and its bridges' neck radii (the narrowest profile radius
    between the two axis exits, the same number for both bond models)."""
    # A Figure without pyplot and without choosing a backend: savefig renders PNG with
    # Agg, and a host's (Blender's) matplotlib state is left alone.
    from matplotlib.figure import Figure

    per_grain = {int(k): int(v) for k, v in result.bridges_per_grain().items()}
    necks = np.asarray([b.neck_radius_um for b in result.bond.bridges], dtype=float)
    grains = sum(per_grain.values())
    mean = sum(k * v for k, v in per_grain.items()) / grains if grains else 0.0

    fig = Figure(figsize=(8.4, 3.4), dpi=100, layout="constrained")
    left, right = fig.subplots(1, 2)
    ks = np.arange(0, (max(per_grain) if per_grain else 0) + 1)
    left.bar(ks, [per_grain.get(int(k), 0) for k in ks], width=0.8, color="#7a8aa0")
    left.set_xlabel("bridges per grain")
    left.set_ylabel("grains")
    left.set_title(f"{grains} grains in the box, mean {mean:.2f}", fontsize=10)
    left.set_xticks(ks if len(ks) <= 16 else ks[:: int(np.ceil(len(ks) / 16))])

    if len(necks):
        left_edge = min(0.0, float(necks.min()))
        bins = np.histogram_bin_edges(necks, bins=min(30, max(5, len(necks) // 8)), range=(left_edge, float(necks.max())))
        right.hist(necks, bins=bins, color="#c0803a")
        med = float(np.median(necks))
        right.axvline(med, color="k", lw=1, ls="--")
        right.set_title(f"{len(necks)} bridges, median {med:.2f} µm", fontsize=10)
    else:
        right.set_title("no bridges", fontsize=10)
    right.set_xlabel("neck radius (µm)")
    right.set_ylabel("bridges")
    model = result.spec["bond"]["model"]
    its = result.bond.iterations
    f = f", neck factor f = {its[-1].factor:.3f}" if len(its) else ""
    fig.suptitle(f"bond fraction {result.bond_fraction():.4f}, {model} model{f}", fontsize=11)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()
