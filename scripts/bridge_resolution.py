#!/usr/bin/env python3
"""Per-bridge resolution study of both bond models (docs/bond.md, "Resolution
study"): the paper's first element meshed at the default largest tetrahedron and at a
half and a quarter of it; for each model and mesh, the bridges, the converged neck
factor, every bridge's bond volume and neck radius, and the bond fraction.

    /usr/bin/python3 scripts/bridge_resolution.py [--volumes 20 10 5] [--seed 1]

A bridge's volume is, for the paper's model, the volume of its cells; for the solid
model, its exact solid volume (outside the grains, in the box), and beside it the
volume of the cells labelled with it (what element.vtu shows). Changes are relative to
the first volume (the default). Prints JSON lines and a Markdown table per model.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))

from vitrify import native, pipeline, spec  # noqa: E402


def cell_volumes(mesh, cell_bridge, n: int) -> np.ndarray:
    p, t = np.asarray(mesh.points), np.asarray(mesh.tets)
    a = p[t[:, 0]]
    vol = np.abs(np.einsum("ij,ij->i", p[t[:, 1]] - a, np.cross(p[t[:, 2]] - a, p[t[:, 3]] - a))) / 6.0
    cb = np.asarray(cell_bridge)
    return np.bincount(cb[cb >= 0], weights=vol[cb >= 0], minlength=n)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--volumes", type=float, nargs="+", default=[20.0, 10.0, 5.0])
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    nat = native.load()
    base = spec.validate({"seed": args.seed})
    grains, packing, element, _ = pipeline.build_element(base)
    vbox = float(np.prod(np.subtract(element.box[1], element.box[0])))
    rows = {"paper": [], "solid": []}
    solid_spec = spec.validate({"seed": args.seed, "bond": {"model": "solid"}})
    t = time.perf_counter()
    solid = pipeline.solid_bond(solid_spec, grains, packing, element)
    solid_s = time.perf_counter() - t
    exact = np.array([m.volume_um3 for m in solid.measures])
    for vol in args.volumes:
        s = spec.validate({"seed": args.seed, "mesh": {"max_tet_volume_um3": vol}})
        t = time.perf_counter()
        mesh = nat.mesh_element(element, pipeline.mesh_options(s, nat))
        mesh_s = time.perf_counter() - t
        t = time.perf_counter()
        b = nat.make_bond(mesh, element, grains, packing, pipeline.bond_params(s, nat), s["seed"])
        paper_s = time.perf_counter() - t
        n = len(b.bridges)
        rows["paper"].append({
            "max_tet_volume_um3": vol, "tetrahedra": mesh.num_tets, "mesh_s": mesh_s, "bond_s": paper_s,
            "bridges": [(x.grain_i, x.grain_j) for x in b.bridges], "factor": b.iterations[-1].factor,
            "fraction": b.bond_fraction, "volumes": cell_volumes(mesh, b.cell_bridge, n).tolist(),
            "necks": [x.neck_radius_um for x in b.bridges]})
        nat.label_bond_cells(solid, mesh)
        labels = cell_volumes(mesh, solid.cell_bridge, len(solid.bridges))
        rows["solid"].append({
            "max_tet_volume_um3": vol, "tetrahedra": mesh.num_tets, "mesh_s": mesh_s, "bond_s": solid_s,
            "bridges": [(x.grain_i, x.grain_j) for x in solid.bridges], "factor": solid.iterations[-1].factor,
            "fraction": solid.bond_fraction, "volumes": exact.tolist(),
            "necks": [x.neck_radius_um for x in solid.bridges], "label_volumes": labels.tolist(),
            "label_fraction": float(labels.sum() / vbox)})
        print(json.dumps({k: v for k, v in rows["solid"][-1].items() if not isinstance(v, list)}), flush=True)
    for model, rs in rows.items():
        ref = rs[0]
        print(f"\n{model} model\n")
        head = ("| largest tet (µm³) | tetrahedra | bridges | same bridges | f | bond fraction | "
                "per-bridge volume change, mean (largest) | neck radius change, largest |")
        if model == "solid":
            head += " cells' fraction | cells vs solid per bridge, mean (largest) |"
        print(head)
        print("|" + "---|" * (head.count("|") - 1))
        for r in rs:
            same = r["bridges"] == ref["bridges"]
            line = f"| {r['max_tet_volume_um3']:g} | {r['tetrahedra']} | {len(r['bridges'])} | {'yes' if same else 'no'} "
            line += f"| {r['factor']:.3f} | {r['fraction']:.4f} "
            if same:
                v0, v = np.array(ref["volumes"]), np.array(r["volumes"])
                ok = v0 > 0
                dv = np.abs(v[ok] - v0[ok]) / v0[ok]
                dn = np.max(np.abs(np.array(r["necks"]) - np.array(ref["necks"])) / np.array(ref["necks"]))
                k = int(np.argmax(dv))
                line += f"| {100 * dv.mean():.2f} % ({100 * dv[k]:.1f} %, bridge {np.flatnonzero(ok)[k]}) | {100 * dn:.2f} % "
            else:
                line += "| - | - "
            if model == "solid":
                ex, lab = np.array(r["volumes"]), np.array(r["label_volumes"])
                ok = ex > 0
                dl = np.abs(lab[ok] - ex[ok]) / ex[ok]
                k = int(np.argmax(dl))
                line += f"| {r['label_fraction']:.4f} | {100 * dl.mean():.1f} % ({100 * dl[k]:.0f} %, bridge {np.flatnonzero(ok)[k]}) "
            print(line + "|")
    print(f"\nsolid bond (no mesh): {solid_s:.1f} s; meshes: " +
          ", ".join(f"{r['max_tet_volume_um3']:g} um^3 {r['mesh_s']:.1f} s" for r in rows["paper"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
