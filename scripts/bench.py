#!/usr/bin/env python3
"""Pipeline benchmark: per-stage times, final fraction and peak memory for the paper's
case (125 grains, 160 um cube) and for 1000 grains at the same grain density (320 um
cube), plus the growth exponent between them. Each case runs in its own process so
that peak memory is its own.

    /usr/bin/python3 scripts/bench.py [--repeat N] [--threads N]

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
from vitrify import pipeline, spec
s = spec.validate(json.loads(sys.argv[2]))
t = time.perf_counter()
r = pipeline.run(s, threads=int(sys.argv[3]))
wall = time.perf_counter() - t
rep = r.report()
print(json.dumps({"timings": rep["timings_s"], "wall": wall, "fraction": rep["grain_volume_fraction"],
                  "in_box": rep["grains_in_box"], "sweeps": rep["packing"]["compaction_sweeps"],
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))
"""

CASES = {
    "paper (125 grains, 160 um)": {"grains": {"count": 125}, "element": {"size_um": 160.0}},
    "1000 grains, 320 um": {"grains": {"count": 1000}, "element": {"size_um": 320.0}},
}


def run_case(overrides: dict, threads: int) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, ADDON, json.dumps(overrides), str(threads)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per case; the fastest is reported")
    ap.add_argument("--threads", type=int, default=0, help="worker threads (0 = all cores)")
    args = ap.parse_args()
    results = {}
    for name, overrides in CASES.items():
        runs = [run_case(overrides, args.threads) for _ in range(args.repeat)]
        best = min(runs, key=lambda r: r["wall"])
        results[name] = best
        t = best["timings"]
        print(f"{name}:")
        print(f"  grains {t['grains']:.3f} s | lattice {t['packing.lattice']:.3f} s | "
              f"compaction {t['packing.compaction']:.3f} s | relaxation {t['packing.relaxation']:.3f} s | "
              f"cut {t['cut']:.3f} s")
        print(f"  total {best['wall']:.3f} s (best of {args.repeat}), fraction {best['fraction']:.6f}, "
              f"{best['in_box']} grains in box, {best['sweeps']} compaction sweeps, "
              f"peak memory {best['peak_mb']:.0f} MB")
    (a, ra), (b, rb) = list(results.items())
    n_a, n_b = 125, 1000
    print("growth exponent (time ~ n^k), n = 125 -> 1000:")
    for stage in ("grains", "packing", "cut"):
        ta, tb = ra["timings"][stage], rb["timings"][stage]
        print(f"  {stage:<10} k = {math.log(tb / ta) / math.log(n_b / n_a):.2f}  (x{tb / ta:.1f})")
    print(f"  {'total':<10} k = {math.log(rb['wall'] / ra['wall']) / math.log(n_b / n_a):.2f}  "
          f"(x{rb['wall'] / ra['wall']:.1f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
