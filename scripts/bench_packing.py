#!/usr/bin/env python3
"""Packing benchmark: the paper's method and the Monte Carlo compression on the same
grains (the paper's randomized tetrahedra of 46 um at the paper's grain density), for
125 grains at 40 % and 58 % in the 160 um cube, 1000 grains at 50 % (320 um) and
10 000 grains at 50 % (689 um): packing only (grains created, packed and the box cut,
no mesh), each case and method in its own process so that its peak memory is its own.

    /usr/bin/python3 scripts/bench_packing.py [--cases 125@0.40,125@0.58,1000@0.50,10000@0.50]
        [--methods paper,monte_carlo] [--seed 1] [--json OUT.json]

Per run it prints the time, the compression's sweeps (and the isobaric ones), the
fraction met or the densest fraction reached, and the peak resident memory.
A benchmark prints; it asserts nothing (the tests do that).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ADDON = os.path.join(os.path.dirname(HERE), "addon")

CHILD = r"""
import importlib, json, resource, sys, time
sys.path.insert(0, sys.argv[1])
from vitrify import spec
from vitrify.errors import InputError as SpecError
run = importlib.import_module("vitrify.pipeline.run")
s = spec.validate(json.loads(sys.argv[2]))
out = {}
t = time.perf_counter()
try:
    grains, packing, element, _ = run.build_element(s)
    st = packing.stats
    out.update(met=True, fraction=element.grain_fraction, sweeps=st.compaction_sweeps,
               pressure_sweeps=getattr(st, "pressure_sweeps", 0), images=getattr(st, "images", 0),
               grains_in_box=len(element.grains))
except SpecError as exc:
    out.update(met=False, error=str(exc))
out["seconds"] = time.perf_counter() - t
out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps(out))
"""


def spec_for(count: int, fraction: float, method: str, seed: int) -> dict:
    # The paper's grain density: 125 grains in a 160 um cube.
    edge = round(160.0 * (count / 125.0) ** (1.0 / 3.0), 1)
    return {"seed": seed, "element": {"size_um": edge},
            "grains": {"count": count, "volume_fraction": fraction},
            "packing": {"method": method}, "bond": {"model": "paper" if method == "paper" else "solid"}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="125@0.40,125@0.58,1000@0.50,10000@0.50")
    ap.add_argument("--methods", default="paper,monte_carlo")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", default="", help="also write the results here")
    a = ap.parse_args()
    results = []
    for case in a.cases.split(","):
        count, fraction = case.split("@")
        for method in a.methods.split(","):
            s = spec_for(int(count), float(fraction), method, a.seed)
            proc = subprocess.run([sys.executable, "-c", CHILD, ADDON, json.dumps(s)], capture_output=True, text=True)
            if proc.returncode != 0:
                print(f"{case} {method}: failed\n{proc.stderr}", file=sys.stderr)
                return 1
            r = {"case": case, "method": method, "box_um": s["element"]["size_um"], **json.loads(proc.stdout)}
            results.append(r)
            if r["met"]:
                what = (f"met {r['fraction']:.4f}: {r['sweeps']} sweeps ({r['pressure_sweeps']} isobaric), "
                        f"{r['grains_in_box']} grains in the box, {r['images']} images")
            else:
                what = r["error"]
            print(f"{case:>12} {method:>11} {r['seconds']:8.1f} s {r['peak_mb']:7.0f} MB  {what}", flush=True)
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(results, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
