#!/usr/bin/env python3
"""Slices through single bond bridges of the paper's first element, the paper's bond
cells beside the solid model (docs/bond.md, "The solid model"; the paper's figures
11, 13 and 14 show such slices of its cells). Writes docs/figures/solid_bridges.png.

    /usr/bin/python3 scripts/solid_figures.py

Each row is one bridge, cut by the plane through its axis and its `normal`: the two
grains' outlines (brown), the paper model's bond cells' boundary (left, grey: cell
faces, one cell layer thick at the grains) and the solid model's surface (right, blue:
the surface of revolution and the attachments). The rows are bridges whose faces make
small, medium and large angles with the axis (Algorithm 2's alpha1 steps).
"""

from __future__ import annotations

import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))

from vitrify import native, pipeline, spec  # noqa: E402


def slice_segments(v, t, origin, e1, e2, n, keep):
    """Segments where the triangles cross the plane {x : n.(x - origin) = 0}, in the
    plane's (e1, e2) coordinates; only triangles `keep` (a mask)."""
    tri = v[t[keep]]
    d = np.einsum("ijk,k->ij", tri - origin, n)
    crossing = (d.min(axis=1) < 0) & (d.max(axis=1) >= 0)
    tri, d = tri[crossing], d[crossing]
    segs = []
    for p, s in zip(tri, d):
        pts = []
        for a, b in ((0, 1), (1, 2), (2, 0)):
            if (s[a] < 0) != (s[b] < 0):
                q = p[a] + (p[b] - p[a]) * (s[a] / (s[a] - s[b]))
                pts.append(((q - origin) @ e1, (q - origin) @ e2))
        if len(pts) == 2:
            segs.append(pts)
    return segs


def main() -> int:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    nat = native.load()
    paper_spec = spec.validate({})
    solid_spec = spec.validate({"bond": {"model": "solid"}})
    grains, packing, element, _ = pipeline.build_element(paper_spec)
    mesh = nat.mesh_element(element, pipeline.mesh_options(paper_spec, nat))
    paper = nat.make_bond(mesh, element, grains, packing, pipeline.bond_params(paper_spec, nat), 1)
    solid = pipeline.solid_bond(solid_spec, grains, packing, element)
    sv, st, sb, _ = nat.solid_bond_surface(solid)
    pv, pt, pb = nat.bond_surface(mesh, paper.cell_bridge)
    posed = {}
    rot, tr = packing.rotations, packing.translations
    for k, g in enumerate(grains):
        posed[g.id] = (np.asarray(g.vertices) @ np.asarray(rot[k]).T + np.asarray(tr[k]), np.asarray(g.triangles))
    lo_box, hi_box = np.array(element.box[0]) + 15, np.array(element.box[1]) - 15

    def inside(k):  # the whole bridge in the box, so that no box face cuts it
        return all(((np.array(x) > lo_box) & (np.array(x) < hi_box)).all() for x in solid.bridges[k].axis_um)

    angles = [(k, max(m.angle_i_deg, m.angle_j_deg)) for k, m in enumerate(solid.measures) if inside(k)]
    picks = []
    for lo, hi in ((0, 25), (35, 55), (60, 80)):
        cand = sorted((solid.measures[k].length_um, k) for k, a in angles if lo <= a < hi)
        if cand:
            picks.append(cand[int(0.8 * (len(cand) - 1))][1])  # a long one: the body shows
    fig = Figure(figsize=(8, 4.0 * len(picks)), dpi=110)
    axes = fig.subplots(len(picks), 2, squeeze=False)
    for row, k in enumerate(picks):
        b, m = solid.bridges[k], solid.measures[k]
        ci, cj = (np.array(x) for x in b.axis_um)
        axis = cj - ci
        e1 = axis / np.linalg.norm(axis)
        e2 = np.array(b.normal)
        n = np.cross(e1, e2)
        mid = 0.5 * (np.array(b.exits_um[0]) + np.array(b.exits_um[1]))
        half = 0.5 * m.length_um + 25  # the attachments reach well past the neck
        for col, (name, v, t, ids, colour) in enumerate((("paper model (cells)", pv, pt, pb, "#666666"),
                                                         ("solid model", sv, st, sb, "#2f7fb5"))):
            ax = axes[row][col]
            for gid in (b.grain_i, b.grain_j):
                gv, gt = posed[gid]
                segs = slice_segments(gv, gt, mid, e1, e2, n, np.ones(len(gt), bool))
                ax.add_collection(LineCollection(segs, colors="#8a5a2b", linewidths=1.2))
            # All bond near it (paper: the cells' boundary; solid: its surface), since
            # neighbouring bridges merge with this one.
            segs = slice_segments(np.asarray(v), np.asarray(t), mid, e1, e2, n, np.ones(len(t), bool))
            ax.add_collection(LineCollection(segs, colors=colour, linewidths=0.9))
            ax.set_xlim(-half, half)
            ax.set_ylim(-half, half)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=7)
            ax.set_title(f"{name}: bridge {k}, face angles {m.angle_i_deg:.0f}° / {m.angle_j_deg:.0f}°", fontsize=8)
            if row == len(picks) - 1:
                ax.set_xlabel("along the axis (µm)", fontsize=8)
    fig.tight_layout()
    out = os.path.join(ROOT, "docs", "figures", "solid_bridges.png")
    fig.savefig(out, metadata={"Software": None})
    print(f"wrote {out}: bridges {picks}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
