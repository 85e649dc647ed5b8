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


PACKING_FIGURE = "packing.png"


def packing_figure_png(measures: dict, method: str) -> bytes:
    """``packing.png`` of report.json's ``randomness`` (``measures``) for a packing by
    ``method``: g(r) of the grain centroids in the box, the isotropic S(q), and S(lambda)
    along x, y and z against the 99th percentile of uniformly random centres (a layered
    packing peaks above it at its layer spacing)."""
    from matplotlib.figure import Figure

    m = measures
    fig = Figure(figsize=(12.0, 3.5), dpi=100, layout="constrained")
    left, mid, right = fig.subplots(1, 3)
    pc = m["pair_correlation"]
    left.plot(pc["r_um"], pc["g"], color="#30506e", lw=1.2, drawstyle="steps-mid")
    left.axhline(1.0, color="k", lw=0.6)
    left.axhline(1.3, color="#b04030", lw=0.8, ls=":")
    left.axvline(pc["two_shells_um"], color="#b04030", lw=0.8, ls=":")
    left.set_xlabel("r (µm)")
    left.set_ylabel("g(r)")
    left.set_title(f"pair correlation of {m['centres']} centroids", fontsize=10)
    sq = m["isotropic_structure_factor"]
    mid.plot(sq["q_per_um"], sq["s"], color="#30506e", lw=1.2)
    mid.axhline(1.0, color="k", lw=0.6)
    mid.set_xlabel("q (1/µm)")
    mid.set_ylabel("S(q)")
    mid.set_title(f"isotropic structure factor, largest {sq['largest']:.2f}", fontsize=10)
    ax = m["structure_factor_along_axes"]
    for k, (name, colour) in enumerate(zip("xyz", ("#c0803a", "#3a8a50", "#30506e"))):
        right.plot(ax["curves"]["wavelength_um"][k], ax["curves"]["s"][k], color=colour, lw=1.0,
                   label=f"{name}: largest {ax['largest'][k]:.1f}")
        right.axhline(ax["random_99th_percentile"][k], color=colour, lw=0.8, ls=":")
    right.set_xlabel("wavelength λ (µm)")
    right.set_ylabel("S(λ)")
    right.set_title("along the axes (dotted: random, 99 %)", fontsize=10)
    right.legend(fontsize=8, frameon=False)
    o = m["orientation"]
    fig.suptitle(f"{method} packing; orientations: Bingham p = {o['p_value']:.3f}",
                 fontsize=11)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()
