"""Pour the paper's grains with Blender's Bullet rigid bodies: the packing a Blender user
would try first, as a reference for the Monte Carlo packing (docs/packing.md).

    blender -b --factory-startup --python-exit-code 1 --python scripts/bullet_pour.py -- \
        [--count 125] [--seed 1] [--frames 600]

The grains of the default spec (the same randomized tetrahedra, same seed) are dropped
from a loose grid into a box open at the top whose floor is the element's 160 um square,
as convex-hull rigid bodies without collision margin, and simulated frame by frame.
Printed (one JSON line): the simulation's wall time, the grain fraction of the bed's
core (the floor square shrunk by a grain size on each side, from one grain size above
the floor to 1.5 grain sizes below the bed's top, the 90th percentile of the centroid
heights) and how much the
grains overlap there, both by 400 000 points sampled uniformly in the core and tested
against every grain's faces (each grain is convex): the share inside at least one grain,
the share inside two or more, and the pairs that share a point.

Units: one Blender unit is 10 um (Bullet is tuned for bodies of about a unit; gravity
stays 9.81 units/s^2).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "addon"))

from vitrify import native, spec  # noqa: E402
from vitrify.pipeline import params  # noqa: E402

UNIT_UM = 10.0


def args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=125)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--frames", type=int, default=600)
    return ap.parse_args(argv)


def box_object(name, lo, hi):
    """A passive box between lo and hi (Blender units)."""
    # Centred on its origin: Bullet's box shape is centred on the object's origin.
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    c, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    v = [(x, y, z) for z in (-h[2], h[2]) for y in (-h[1], h[1]) for x in (-h[0], h[0])]
    f = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    me = bpy.data.meshes.new(name)
    me.from_pydata(v, [], f)
    ob = bpy.data.objects.new(name, me)
    ob.location = tuple(c)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def add_rigid_body(ob, kind):
    view = bpy.context.view_layer
    for other in view.objects:
        other.select_set(False)
    ob.select_set(True)
    view.objects.active = ob
    bpy.ops.rigidbody.object_add(type=kind)
    rb = ob.rigid_body
    rb.collision_shape = "CONVEX_HULL" if kind == "ACTIVE" else "BOX"
    rb.use_margin = True
    rb.collision_margin = 0.0
    rb.friction = 0.5


def main():
    a = args()
    s = spec.validate({"seed": a.seed, "grains": {"count": a.count}})
    nat = native.load()
    grains = list(nat.make_grains(params.grain_params(s, nat), a.seed))
    size_um = float(np.mean([g.size for g in grains]))
    side = float(params.box_size(s)[0]) / UNIT_UM

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    bpy.ops.rigidbody.world_add()
    scene.rigidbody_world.substeps_per_frame = 20
    scene.rigidbody_world.solver_iterations = 20
    scene.frame_start, scene.frame_end = 1, a.frames
    scene.rigidbody_world.point_cache.frame_end = a.frames

    wall = 2.0
    height = 40.0 * side
    for name, lo, hi in (("floor", (-wall, -wall, -wall), (side + wall, side + wall, 0.0)),
                         ("x0", (-wall, -wall, 0.0), (0.0, side + wall, height)),
                         ("x1", (side, -wall, 0.0), (side + wall, side + wall, height)),
                         ("y0", (0.0, -wall, 0.0), (side, 0.0, height)),
                         ("y1", (0.0, side, 0.0), (side, side + wall, height))):
        add_rigid_body(box_object(name, lo, hi), "PASSIVE")

    rng = np.random.default_rng(a.seed)
    # Bounding spheres a little apart: no two grains overlap at the start.
    spacing = 1.02 * max(2.0 * g.bounding_sphere[1] for g in grains) / UNIT_UM
    per_row = max(1, int(side // spacing))
    objects = []
    for k, g in enumerate(grains):
        v = np.asarray(g.vertices) / UNIT_UM
        me = bpy.data.meshes.new(f"grain{k}")
        me.from_pydata([tuple(p) for p in v], [], [tuple(int(i) for i in t) for t in np.asarray(g.triangles)])
        ob = bpy.data.objects.new(f"grain{k}", me)
        scene.collection.objects.link(ob)
        i, j, layer = k % per_row, (k // per_row) % per_row, k // (per_row * per_row)
        ob.location = ((i + 0.5) * side / per_row, (j + 0.5) * side / per_row, spacing * (layer + 1))
        q = rng.normal(size=4)
        ob.rotation_mode = "QUATERNION"
        ob.rotation_quaternion = tuple(q / np.linalg.norm(q))
        add_rigid_body(ob, "ACTIVE")
        objects.append((ob, g))

    t0 = time.perf_counter()
    for f in range(1, a.frames + 1):
        scene.frame_set(f)
    seconds = time.perf_counter() - t0

    # World vertices (um) and each grain's faces as half-spaces (convex grains).
    posed = []
    for ob, g in objects:
        m = np.array(ob.matrix_world)
        v = (np.asarray(g.vertices) / UNIT_UM) @ m[:3, :3].T + m[:3, 3]
        posed.append((v * UNIT_UM, np.asarray(g.triangles)))
    # The bed's top: the 90th percentile of the grain centroids' heights (the top layer
    # is loose and uneven).
    side_um = side * UNIT_UM
    bed_top = float(np.quantile([v.mean(axis=0)[2] for v, _ in posed], 0.9))
    lo = np.array([size_um, size_um, size_um])
    hi = np.array([side_um - size_um, side_um - size_um, bed_top - 1.5 * size_um])
    out = {"grains": len(grains), "frames": a.frames, "simulation_s": seconds, "mean_sieve_size_um": size_um,
           "bed_top_um": bed_top, "core_lo_um": lo.tolist(), "core_hi_um": hi.tolist()}
    if np.all(hi > lo):
        pts = lo + rng.uniform(size=(400000, 3)) * (hi - lo)
        inside = np.zeros(len(pts), dtype=np.int32)
        pairs = set()
        owner = np.full(len(pts), -1)
        for k, (v, t) in enumerate(posed):
            n = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
            near = np.all((pts >= v.min(axis=0)) & (pts <= v.max(axis=0)), axis=1)
            idx = np.nonzero(near)[0]
            if not len(idx):
                continue
            d = (pts[idx, None, :] - v[t[:, 0]][None, :, :]) * n[None, :, :]
            hit = idx[np.all(d.sum(axis=2) <= 0.0, axis=1)]
            for p in hit[owner[hit] >= 0]:
                pairs.add((int(owner[p]), k))
            owner[hit] = k
            inside[hit] += 1
        out.update({"core_grain_fraction": float((inside >= 1).mean()),
                    "core_overlap_fraction": float((inside >= 2).mean()),
                    "overlapping_pairs_seen": len(pairs)})
    print(json.dumps(out))


main()
