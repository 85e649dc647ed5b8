#!/usr/bin/env python3
"""Extract a grain library from a CT volume: read, segment (threshold, specimen mask,
components, watershed split, border/edge and size filters), marching cubes,
decimation, PLY files + index.json. Prints the counts after each step, the times,
grains per second and faces per grain before and after decimation.

    /usr/bin/python3 scripts/extract_grains.py VOLUME OUT_DIR [--voxel-size UM] [--faces N] [--h VOXELS]

Default VOLUME: ../shared/data/ct-bonded-sand/slices (voxel size 15 um, a plausible
value; the source does not state it).
"""

import argparse
import os
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))
from vitrify.ct import grain_library, segment, volume  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("volume", nargs="?", default=os.path.join(ROOT, "..", "shared", "data", "ct-bonded-sand", "slices"))
    ap.add_argument("out", nargs="?", default=os.path.join(ROOT, "out", "ct-grains"))
    ap.add_argument("--voxel-size", type=float, default=15.0)
    ap.add_argument("--faces", type=int, default=1000)
    ap.add_argument("--h", type=float, default=2.0)
    ap.add_argument("--min-voxels", type=int, default=500)
    a = ap.parse_args()
    t0 = time.perf_counter()
    v = volume.read_volume(a.volume, a.voxel_size)
    t_read = time.perf_counter() - t0
    t = time.perf_counter()
    s = segment.segment(v.data, segment.SegmentOptions(h_voxels=a.h, min_voxels=a.min_voxels))
    t_seg = time.perf_counter() - t
    t = time.perf_counter()
    rejected = []
    grains = grain_library.build_library(s.labels, a.voxel_size, a.faces, rejected=rejected)
    t_surf = time.perf_counter() - t
    grain_library.write_library(grains, a.out, os.path.abspath(a.volume), a.voxel_size)
    total = time.perf_counter() - t0
    rel = np.array([g.volume_um3 / g.voxel_volume_um3 - 1 for g in grains])
    print(f"volume {v.data.shape} {v.data.dtype}, voxel {a.voxel_size} um, threshold {s.threshold:.1f}")
    print("counts: " + ", ".join(f"{k} {n}" for k, n in s.counts.items()))
    print(f"times: read {t_read:.1f} s, segmentation {t_seg:.1f} s, surfaces {t_surf:.1f} s, total {total:.1f} s; "
          f"{len(grains) / total:.2f} grains/s")
    print(f"faces per grain: before decimation {np.mean([g.faces_before for g in grains]):.0f} "
          f"(max {max(g.faces_before for g in grains)}), after {np.mean([len(g.triangles) for g in grains]):.0f}")
    print(f"surfaces: {len(grains)} valid, {len(rejected)} rejected"
          + (f" (e.g. grain {rejected[0][0]}: {rejected[0][1]})" if rejected else ""))
    print(f"volume vs voxels: max |rel| {np.abs(rel).max():.4f}, mean {rel.mean():+.4f}")
    sizes = [g.voxels for g in grains]
    eq = (6 / np.pi * np.array(sizes)) ** (1 / 3) * a.voxel_size
    print(f"equivalent diameters: median {np.median(eq):.0f} um, range {eq.min():.0f}-{eq.max():.0f} um")
    print(f"wrote {a.out} ({len(grains)} grains)")


if __name__ == "__main__":
    main()
