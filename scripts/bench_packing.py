#!/usr/bin/env python3
"""Packing benchmark: the paper's method and the Monte Carlo compression on the same
grains (the paper's randomized tetrahedra of 46 um at the paper's grain density), for
125 grains at 40 % and 58 % in the 160 um cube, 1000 grains at 50 % (320 um) and
10 000 grains at 50 % (689 um): packing only (grains created, packed and the box cut,
no mesh), each case and method in its own process so that its peak memory is its own.

    /usr/bin/python3 scripts/bench_packing.py [--cases 125@0.40,125@0.58,1000@0.50,10000@0.50]
        [--methods paper,monte_carlo] [--seed 1] [--json OUT.json]

With --grains ct the grains are the shared CT stack's (the preset paper_right_ct's
library, 91 um, extracted once into the cache: about 450 s) in a 250 um box, e.g.

    /usr/bin/python3 scripts/bench_packing.py --grains ct --methods monte_carlo \
        --cases 40@0.30,40@0.50,40@0.55,40@0.60 --max-sweeps 60000

and the grains in the box are checked for overlaps by the tests' independent NumPy
check (addon/tests/overlap.py).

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
check = sys.argv[3] == "1"
out = {}
t = time.perf_counter()
try:
    grains, packing, element, _ = run.build_element(s)
    st = packing.stats
    out.update(met=True, fraction=element.grain_fraction, sweeps=st.compaction_sweeps,
               pressure_sweeps=getattr(st, "pressure_sweeps", 0), images=getattr(st, "images", 0),
               grains_in_box=len(element.grains))
    out["seconds"] = time.perf_counter() - t
    if check:  # the tests' independent overlap check, outside the timing
        sys.path.insert(0, sys.argv[4])
        from overlap import overlapping_pairs, posed_meshes
        out["overlapping_pairs"] = len(overlapping_pairs(posed_meshes(grains, packing, {g.id for g in element.grains})))
except SpecError as exc:
    out.update(met=False, error=str(exc))
out.setdefault("seconds", time.perf_counter() - t)
out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
print(json.dumps(out))
"""


def spec_for(count: int, fraction: float, method: str, seed: int) -> dict:
    # The paper's grain density: 125 grains in a 160 um cube.
    edge = round(160.0 * (count / 125.0) ** (1.0 / 3.0), 1)
    return {"seed": seed, "element": {"size_um": edge},
            "grains": {"count": count, "volume_fraction": fraction},
            "packing": {"method": method}, "bond": {"model": "paper" if method == "paper" else "solid"}}


def ct_spec_for(count: int, fraction: float, method: str, seed: int, max_sweeps: int) -> dict:
    sys.path.insert(0, ADDON)
    from vitrify.spec import presets
    s = presets.preset("paper_right_ct")
    s["seed"] = seed
    s["element"]["size_um"] = 250.0
    s["grains"].update(count=count, volume_fraction=fraction)
    s["packing"].update(method=method, max_sweeps=max_sweeps)
    return s


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="125@0.40,125@0.58,1000@0.50,10000@0.50")
    ap.add_argument("--methods", default="paper,monte_carlo")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--grains", choices=("tetrahedra", "ct"), default="tetrahedra")
    ap.add_argument("--max-sweeps", type=int, default=0, help="packing.max_sweeps (0: the default)")
    ap.add_argument("--json", default="", help="also write the results here")
    a = ap.parse_args()
    results = []
    for case in a.cases.split(","):
        count, fraction = case.split("@")
        for method in a.methods.split(","):
            if a.grains == "ct":
                s = ct_spec_for(int(count), float(fraction), method, a.seed, a.max_sweeps or 100000)
            else:
                s = spec_for(int(count), float(fraction), method, a.seed)
                if a.max_sweeps:
                    s["packing"]["max_sweeps"] = a.max_sweeps
            check = "1" if a.grains == "ct" else "0"
            proc = subprocess.run([sys.executable, "-c", CHILD, ADDON, json.dumps(s), check,
                                   os.path.join(ADDON, "tests")], capture_output=True, text=True)
            if proc.returncode != 0:
                print(f"{case} {method}: failed\n{proc.stderr}", file=sys.stderr)
                return 1
            r = {"case": case, "method": method, "box_um": s["element"]["size_um"], **json.loads(proc.stdout)}
            results.append(r)
            if r["met"]:
                what = (f"met {r['fraction']:.4f}: {r['sweeps']} sweeps ({r['pressure_sweeps']} isobaric), "
                        f"{r['grains_in_box']} grains in the box, {r['images']} images")
                if "overlapping_pairs" in r:
                    what += f", {r['overlapping_pairs']} overlapping pairs"
            else:
                what = r["error"]
            print(f"{case:>12} {method:>11} {r['seconds']:8.1f} s {r['peak_mb']:7.0f} MB  {what}", flush=True)
    if a.json:
        with open(a.json, "w", encoding="utf-8") as fh:
            json.dump(results, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
