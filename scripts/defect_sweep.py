#!/usr/bin/env python3
"""Import every mesh in ../shared/data/defect-meshes/ as a grain: each file gives a
valid grain (after the documented repairs) or a clear error. Prints a table per
category and the slowest file. A benchmark and a report: it asserts nothing (the
test does).

    /usr/bin/python3 scripts/defect_sweep.py [DIR]
"""

import collections
import re
import glob
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))
from vitrify.io.grain_files import GrainFileError, load_grain_mesh  # noqa: E402


def sweep(directory):
    rows = []
    for path in sorted(glob.glob(os.path.join(directory, "*", "*.stl"))):
        t = time.perf_counter()
        try:
            g = load_grain_mesh(path)
            rows.append((path, True, "; ".join(g.repairs) or "valid as read", time.perf_counter() - t, len(g.triangles)))
        except GrainFileError as exc:
            rows.append((path, False, "; ".join(exc.reasons), time.perf_counter() - t, 0))
    return rows


def main():
    directory = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "..", "shared", "data", "defect-meshes")
    rows = sweep(directory)
    by = collections.defaultdict(list)
    for r in rows:
        by[os.path.basename(os.path.dirname(r[0]))].append(r)
    print("| category | files | valid grains | errors | slowest (s) |")
    print("|---|---|---|---|---|")
    for cat, rs in sorted(by.items()):
        print(f"| {cat} | {len(rs)} | {sum(r[1] for r in rs)} | {sum(not r[1] for r in rs)} | "
              f"{max(r[3] for r in rs):.3f} |")
    reasons = collections.Counter()
    for r in rows:
        if not r[1]:
            for reason in r[2].split("; "):
                reasons[re.sub(r"\d+", "N", reason.split(" (")[0])] += 1
    print("\nerror reasons (files):")
    for reason, n in reasons.most_common():
        print(f"  {n:3d}  {reason}")
    slow = max(rows, key=lambda r: r[3])
    print(f"\n{len(rows)} files in {sum(r[3] for r in rows):.2f} s; slowest {os.path.relpath(slow[0], directory)} "
          f"{slow[3]:.3f} s")


if __name__ == "__main__":
    main()
