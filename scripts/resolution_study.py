#!/usr/bin/env python3
"""Resolution study for the default mesh size (docs/bond.md): the paper's case meshed
with decreasing largest-tetrahedron volumes; for each, the bond fraction at the
paper's first factor f = 0.5 (with and without bond growth) and the iteration's
result. Writes docs/figures/resolution.png and prints a table.

    /usr/bin/python3 scripts/resolution_study.py [--volumes 80 40 20 10 5]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))

from vitrify import native, pipeline, spec  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--volumes", type=float, nargs="+", default=[80.0, 40.0, 20.0, 10.0, 5.0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rows", help="re-plot the JSON lines a previous run printed, without computing")
    args = ap.parse_args()
    if args.rows:
        with open(args.rows, encoding="utf-8") as fh:
            rows = [json.loads(line) for line in fh if line.startswith("{")]
        return report(rows)
    nat = native.load()
    # The paper's packing, so that the study's element is the one it has always been.
    base = spec.validate({"seed": args.seed, "packing": {"method": "paper"}})
    grains = nat.make_grains(pipeline.grain_params(base, nat), base["seed"])
    params = pipeline.packing_params(base, nat)
    packing = nat.pack_grains(grains, params, base["seed"])
    element = nat.cut_element(grains, packing, params.box)
    rows = []
    for vol in args.volumes:
        s = spec.validate({"seed": args.seed, "mesh": {"max_tet_volume_um3": vol}})
        t = time.perf_counter()
        mesh = nat.mesh_element(element, pipeline.mesh_options(s, nat))
        t_mesh = time.perf_counter() - t
        row = {"max_tet_volume_um3": vol, "tetrahedra": mesh.num_tets, "mesh_s": t_mesh}
        for label, growth in (("grown", None), ("profile", [])):
            p = pipeline.bond_params(s, nat)
            p.max_iterations = 2
            p.volume_fraction = 0.5  # far: the first iteration (f = 0.5) is always evaluated
            if growth is not None:
                p.alpha1_deg = growth
            b = nat.make_bond(mesh, element, grains, packing, p, s["seed"])
            row[f"V_f0.5_{label}"] = b.iterations[0].bond_volume_fraction
        p = pipeline.bond_params(s, nat)
        t = time.perf_counter()
        try:
            b = nat.make_bond(mesh, element, grains, packing, p, s["seed"])
            row.update(converged_factor=b.iterations[-1].factor, converged_fraction=b.iterations[-1].bond_volume_fraction,
                       iterations=len(b.iterations))
        except nat.UnreachableTarget as exc:
            row.update(converged_factor=None, converged_fraction=exc.best, iterations=None)
        row["bond_s"] = time.perf_counter() - t
        rows.append(row)
        print(json.dumps(row), flush=True)
    return report(rows)


def report(rows: list[dict]) -> int:
    print("\n| max tet volume (um^3) | tetrahedra | mesh (s) | V(f=0.5), profile only | V(f=0.5), with growth "
          "| factor for 0.20 | iterations |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        f = f"{r['converged_factor']:.3f}" if r["converged_factor"] is not None else "unreachable"
        print(f"| {r['max_tet_volume_um3']:g} | {r['tetrahedra']} | {r['mesh_s']:.1f} | {r['V_f0.5_profile']:.4f} "
              f"| {r['V_f0.5_grown']:.4f} | {f} | {r['iterations'] or '-'} |")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    vols = [r["max_tet_volume_um3"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.semilogx(vols, [r["V_f0.5_profile"] for r in rows], "o-", label="profile cells only (sect. 3.6)")
    ax.semilogx(vols, [r["V_f0.5_grown"] for r in rows], "s-", label="with bond growth (Alg. 2)")
    ax.set_xticks(vols)
    ax.set_xticklabels([f"{v:g}" for v in vols])
    ax.minorticks_off()
    ax.invert_xaxis()
    ax.set_xlabel("largest tetrahedron volume [µm³] (finer →)")
    ax.set_ylabel("bond volume fraction at f = 0.5")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Resolution study, paper's first element", fontsize=10)
    fig.tight_layout()
    out = os.path.join(ROOT, "docs", "figures", "resolution.png")
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
