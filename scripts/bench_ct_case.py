#!/usr/bin/env python3
"""Benchmark of the paper's right element from CT grains (preset paper_right_ct):
the extraction of the whole shared stack (time, grains per second, faces per grain
before and after decimation), then the element, stage by stage, and its outputs.

    /usr/bin/python3 scripts/bench_ct_case.py [--library DIR] [--out DIR] [--threads N]

Without --library the stack is extracted afresh into a temporary folder (about
8 minutes on 2 cores); with it, an extracted library is reused (or made there).
--out also writes the element's files there (for 'vitrify render').
A benchmark prints; it asserts nothing (tests/test_ct_case.py does that).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))
from vitrify.pipeline import grain_sources
from vitrify.io import outputs
from vitrify import pipeline, spec
from vitrify.spec import presets  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--library", help="grain library folder (reused when it matches, else made there)")
    ap.add_argument("--out", help="also write the element's files to this folder")
    ap.add_argument("--threads", type=int, default=0, help="worker threads (0 = all cores)")
    args = ap.parse_args()

    s = presets.preset("paper_right_ct")
    library = args.library or tempfile.mkdtemp(prefix="vitrify-ct-bench-")
    s["grains"]["ct"]["library"] = os.path.abspath(library)
    s = spec.validate(s)

    stages: dict[str, float] = {}
    last = {"stage": None, "t": time.perf_counter()}

    def progress(stage, fraction):
        now = time.perf_counter()
        if stage != last["stage"]:
            last["stage"], last["t0"] = stage, now
        if fraction >= 1.0:
            stages[stage] = now - last["t0"]
        return True

    t = time.perf_counter()
    folder, summary = grain_sources.ct_library(s["grains"]["ct"], progress)
    extraction = time.perf_counter() - t
    with open(os.path.join(folder, "index.json"), encoding="utf-8") as fh:
        idx = json.load(fh)
    before = [g["faces_before_decimation"] for g in idx["grains"]]
    after = [g["faces"] for g in idx["grains"]]
    print(f"CT extraction of {s['grains']['ct']['volume']} ({'reused' if summary['reused'] else 'extracted'}):")
    if not summary["reused"]:
        print(f"  {extraction:.1f} s for {summary['grains']} grains: {summary['grains'] / extraction:.2f} grains/s "
              f"(surfaces {stages.get('ct surfaces', float('nan')):.1f} s)")
    print("  counts: " + ", ".join(f"{k} {v}" for k, v in summary["counts"].items()))
    print(f"  faces per grain: before decimation mean {sum(before) / len(before):.0f} (max {max(before)}), "
          f"after mean {sum(after) / len(after):.0f} (max {max(after)})")

    t = time.perf_counter()
    result = pipeline.run(s, threads=args.threads)
    wall = time.perf_counter() - t
    if args.out:
        outputs.write_outputs(result, args.out)
    rep = result.report()
    ti = rep["timings_s"]
    print("paper right element, CT grains (125 drawn, 91 um, 35 %, 320 um, bond 15 %):")
    print("  " + " | ".join(f"{st} {ti[st]:.2f} s" for st in ("grains", "packing", "cut", "mesh", "bond")
                          if st in ti) + (f" | write {ti['write']:.2f} s" if "write" in ti else ""))
    print(f"  packing: lattice {ti['packing.lattice']:.2f} s, compaction {ti['packing.compaction']:.2f} s "
          f"({rep['packing']['compaction_sweeps']} sweeps), relaxation {ti['packing.relaxation']:.2f} s; "
          f"bond: init {ti['bond.init']:.2f} s, cells {ti['bond.cells']:.2f} s, queries {ti['bond.queries']:.2f} s")
    print(f"  mesh: largest grain-region error {rep['mesh_grain_region_error']:.2e}")
    print(f"  total {wall:.1f} s; {rep['tetrahedra']} tetrahedra; {rep['grains_in_box']} grains in the box "
          f"({rep['grains_cut_by_box']} cut); grain {rep['grain_volume_fraction']:.4f}, bond "
          f"{rep['bond_volume_fraction']:.4f} in {len(rep['bond_iterations'])} iterations, pores "
          f"{rep['pore_volume_fraction']:.4f}; {rep['bridges']} bridges; peak memory "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
