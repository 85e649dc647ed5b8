#!/usr/bin/env python3
"""Pipeline benchmark: per-stage times, tetrahedra, final fractions and peak memory for
the paper's case (125 grains, 160 um cube) and for 1000 grains at the same grain
density (320 um cube), the growth exponent between them, and the ratio of the paper's
plain loops to Embree for the bond's axis and circle queries. Each case runs in its
own process so that peak memory is its own.

    /usr/bin/python3 scripts/bench.py [--repeat N] [--threads N] [--model paper|solid]

"total" is the run's wall time plus writing every output file (into a temporary
folder), i.e. `vitrify generate` end to end without the interpreter's start.

A benchmark prints; it asserts nothing (the tests do that).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ADDON = os.path.join(os.path.dirname(HERE), "addon")

CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, sys.argv[1])
from vitrify import native, pipeline, spec
nat = native.load()
s = spec.validate(json.loads(sys.argv[2]))
threads = int(sys.argv[3])
t = time.perf_counter()
r = pipeline.run(s, threads=threads)
import tempfile
from vitrify.io.outputs import write_outputs
with tempfile.TemporaryDirectory() as out:
    tw = time.perf_counter()
    write_outputs(r, out)
    r.timings_s["write"] = time.perf_counter() - tw
wall = time.perf_counter() - t
rep = r.report()
rep["timings_s"]["write"] = r.timings_s["write"]
# The same bridges' queries forced to Embree and to the paper's plain loops.
timed = {}
for q in ("embree", "plain"):
    p = pipeline.bond_params(s, nat)
    p.queries = q
    p.max_iterations = 2
    p.model = "paper"
    timed[q] = nat.make_bond(r.mesh, r.element, r.grains, r.packing, p, s["seed"], threads).queries_seconds
print(json.dumps({"timings": rep["timings_s"], "wall": wall, "fraction": rep["grain_volume_fraction"],
                  "bond": rep["bond_volume_fraction"], "iterations": len(rep["bond_iterations"]),
                  "bridges": rep["bridges"], "tets": rep["tetrahedra"], "in_box": rep["grains_in_box"],
                  "sweeps": rep["packing"]["compaction_sweeps"],
                  "query_embree": timed["embree"], "query_plain": timed["plain"],
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""

CASES = {
    "paper (125 grains, 160 um)": {"grains": {"count": 125}, "element": {"size_um": 160.0}},
    "1000 grains, 320 um": {"grains": {"count": 1000}, "element": {"size_um": 320.0}},
}

STAGES = ("grains", "packing", "cut", "mesh", "bond", "write")


def run_case(overrides: dict, threads: int) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, ADDON, json.dumps(overrides), str(threads)],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"benchmark case failed:\n{out.stderr}")
    return json.loads(out.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="runs per case; the fastest is reported")
    ap.add_argument("--threads", type=int, default=0, help="worker threads (0 = all cores)")
    ap.add_argument("--model", choices=("paper", "solid"), default="paper", help="bond.model")
    args = ap.parse_args()
    results = {}
    for name, overrides in CASES.items():
        overrides = dict(overrides, bond={"model": args.model})
        runs = [run_case(overrides, args.threads) for _ in range(args.repeat)]
        best = min(runs, key=lambda r: r["wall"])
        results[name] = best
        t = best["timings"]
        print(f"{name}:")
        print("  " + " | ".join(f"{st} {t.get(st, 0.0):.3f} s" for st in STAGES if st in t))
        print(f"  packing: lattice {t['packing.lattice']:.3f} s, compaction {t['packing.compaction']:.3f} s "
              f"({best['sweeps']} sweeps), relaxation {t['packing.relaxation']:.3f} s; "
              f"bond: init {t['bond.init']:.3f} s, cells {t['bond.cells']:.3f} s" +
              (f", surface {t['bond.surface']:.3f} s, labels {t['bond.labels']:.3f} s (the bond runs beside the mesh)"
               if "bond.surface" in t else ""))
        print(f"  total {best['wall']:.2f} s (best of {args.repeat}), {best['tets']} tetrahedra, "
              f"{best['in_box']} grains in box, grain {best['fraction']:.4f}, bond {best['bond']:.4f} "
              f"in {best['iterations']} iterations, {best['bridges']} bridges, peak memory {best['peak_mb']:.0f} MB")
        print(f"  axis and circle queries (all bridges): Embree {best['query_embree'] * 1e3:.1f} ms, plain loops "
              f"{best['query_plain'] * 1e3:.1f} ms (ratio plain/Embree {best['query_plain'] / best['query_embree']:.2f}; "
              f"grains under {256} faces use the plain loops)")
    (_, ra), (_, rb) = list(results.items())
    n_a, n_b = 125, 1000
    print("growth exponent (time ~ n^k), n = 125 -> 1000:")
    for stage in STAGES:
        ta, tb = ra["timings"].get(stage), rb["timings"].get(stage)
        if ta and tb:
            print(f"  {stage:<10} k = {math.log(tb / ta) / math.log(n_b / n_a):.2f}  (x{tb / ta:.1f})")
    print(f"  {'total':<10} k = {math.log(rb['wall'] / ra['wall']) / math.log(n_b / n_a):.2f}  "
          f"(x{rb['wall'] / ra['wall']:.1f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
