#!/usr/bin/env python3
"""Regenerates the documentation figures in docs/figures/ from the project's own code.

    /usr/bin/python3 scripts/figures.py

grains.png   randomized grains of each solid with the default randomization
element.png  the paper's first element after the box cut, and its octant fractions
cutaway.png  the paper's first element cut open (vitrify render, Cycles, 128 samples)
section.png  its 2D structure cut (grains grey, bond black, pores white)
cutaway_workbench.png  the same cutaway rendered with Workbench

    --no-render   skip the Blender figures (they take about two minutes)
"""

from __future__ import annotations

import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))
from vitrify import native, pipeline, spec  # noqa: E402

OUT = os.path.join(ROOT, "docs", "figures")
LIGHT = np.array([0.4, -0.5, 0.77]) / np.linalg.norm([0.4, -0.5, 0.77])
AMBER = np.array([0.80, 0.52, 0.18])


def shaded(v, t, base=AMBER):
    tri = v[t]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    k = 0.35 + 0.65 * np.clip(n @ LIGHT, 0, 1)
    return tri, np.clip(base[None, :] * k[:, None], 0, 1)


def draw(ax, v, t, base=AMBER):
    tri, colours = shaded(v, t, base)
    # Edges in the face colour: the triangulation of flat facets stays invisible.
    ax.add_collection3d(Poly3DCollection(tri, facecolors=colours, edgecolors=colours, linewidths=0.2))


def grains_figure():
    nat = native.load()
    shapes = ["tetrahedron", "octahedron", "hexahedron", "icosahedron"]
    fig = plt.figure(figsize=(10, 8.4))
    for r, shape in enumerate(shapes):
        p = nat.GrainParams()
        p.shapes = [shape]
        p.count = 5
        p.size_um = 46.0
        p.size_spread = 0.0
        grains = nat.make_grains(p, 2024 + r)
        for c, g in enumerate(grains):
            ax = fig.add_subplot(4, 5, 5 * r + c + 1, projection="3d")
            draw(ax, g.vertices, g.triangles)
            lim = 30
            ax.set_xlim(-lim, lim), ax.set_ylim(-lim, lim), ax.set_zlim(-lim, lim)
            ax.set_box_aspect((1, 1, 1))
            ax.view_init(elev=22, azim=35)
            ax.set_axis_off()
            if c == 0:
                ax.set_title(f"{shape}", loc="left", fontsize=10)
    fig.suptitle("Randomized grains, default randomization, sieve size 46 µm (same scale)", fontsize=11)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "grains.png"), dpi=110)
    plt.close(fig)


def element_figure():
    s = spec.default_spec()
    r = pipeline.run(s)
    rep = r.report()
    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    # One collection for all grains, so that matplotlib depth-sorts all faces together.
    tris, cols = zip(*(shaded(g.vertices, g.triangles) for g in r.element.grains))
    tris, cols = np.concatenate(tris), np.concatenate(cols)
    ax.add_collection3d(Poly3DCollection(tris, facecolors=cols, edgecolors=cols, linewidths=0.2))
    ax.set_xlim(0, 160), ax.set_ylim(0, 160), ax.set_zlim(0, 160)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=24, azim=35)
    ax.set_xlabel("x [µm]"), ax.set_ylabel("y [µm]"), ax.set_zlabel("z [µm]")
    ax.set_title(f"{rep['grains_in_box']} grains in the 160 µm cube, fraction "
                 f"{rep['grain_volume_fraction']:.3f}", fontsize=10)
    ax2 = fig.add_subplot(1, 2, 2)
    idx = np.arange(8)
    before = rep["octant_grain_fractions_before_relaxation"]
    after = rep["octant_grain_fractions"]
    ax2.bar(idx - 0.2, before, 0.4, label="after compaction", color="#c9a46a")
    ax2.bar(idx + 0.2, after, 0.4, label="after relaxation", color="#8a5a20")
    ax2.axhline(0.40, color="k", lw=0.8, ls="--", label="target 0.40")
    ax2.set_xticks(idx, [f"{'+' if o & 1 else '−'}{'+' if o & 2 else '−'}{'+' if o & 4 else '−'}" for o in idx])
    ax2.set_xlabel("octant (sign of x, y, z relative to the centre)")
    ax2.set_ylabel("grain volume fraction")
    ax2.set_ylim(0.25, 0.55)
    ax2.legend(fontsize=8, loc="upper right")
    ax2.set_title("Homogeneity: grain fraction per octant", fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "element.png"), dpi=110)
    plt.close(fig)


def rendered_figures():
    """The paper's first element through the user's own commands: vitrify generate,
    then vitrify render with each engine, at 960x720."""
    import shutil
    import subprocess
    import tempfile

    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "addon"))
    cmd = [sys.executable, "-m", "vitrify"]
    with tempfile.TemporaryDirectory() as tmp:
        run = os.path.join(tmp, "paper")
        subprocess.run(cmd + ["generate", "-o", run, "-q"], check=True, env=env)
        wb = os.path.join(tmp, "paper_wb")
        shutil.copytree(run, wb)
        subprocess.run(cmd + ["render", wb, "--engine", "workbench", "--resolution", "960", "720", "-q"],
                       check=True, env=env)
        subprocess.run(cmd + ["render", run, "--engine", "cycles", "--samples", "128", "--resolution", "960", "720",
                              "-q"], check=True, env=env)
        shutil.copy(os.path.join(run, "cutaway.png"), os.path.join(OUT, "cutaway.png"))
        shutil.copy(os.path.join(run, "section.png"), os.path.join(OUT, "section.png"))
        shutil.copy(os.path.join(wb, "cutaway.png"), os.path.join(OUT, "cutaway_workbench.png"))


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    grains_figure()
    element_figure()
    print(f"wrote {OUT}/grains.png, {OUT}/element.png")
    if "--no-render" not in sys.argv:
        rendered_figures()
        print(f"wrote {OUT}/cutaway.png, {OUT}/section.png, {OUT}/cutaway_workbench.png")
