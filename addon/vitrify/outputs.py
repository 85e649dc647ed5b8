"""Writes a run's files. Everything is first written to a staging directory inside
the output directory and then moved into place; ``report.json`` is removed first and
moved last, so a directory with a ``report.json`` always holds a complete, consistent
set of outputs, and a failed run leaves the previous outputs untouched.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time

import numpy as np

from . import __version__
from .plyio import ply_bytes

REPORT = "report.json"


def element_grains_ply(element) -> bytes:
    """All box-cut grains in one PLY: one closed component per grain, per-face grain_id."""
    verts, tris, ids = [], [], []
    offset = 0
    for g in element.grains:
        v, t = g.vertices, g.triangles
        verts.append(v)
        tris.append(t + offset)
        ids.append(np.full(len(t), g.id, dtype=np.int32))
        offset += len(v)
    v = np.concatenate(verts) if verts else np.zeros((0, 3))
    t = np.concatenate(tris) if tris else np.zeros((0, 3), dtype=np.int32)
    i = np.concatenate(ids) if ids else np.zeros(0, dtype=np.int32)
    lo, hi = element.box
    comment = (f"Vitrify {__version__}: box-cut grains in micrometres\n"
               f"box {lo[0]:g} {lo[1]:g} {lo[2]:g} {hi[0]:g} {hi[1]:g} {hi[2]:g}")
    return ply_bytes(v, t, {"grain_id": i}, comment)


def write_outputs(result, out_dir: str) -> dict[str, str]:
    """Write grains.ply and report.json for a pipeline Result; returns their paths."""
    t0 = time.perf_counter()
    os.makedirs(out_dir, exist_ok=True)
    staging = tempfile.mkdtemp(prefix=".vitrify-partial-", dir=out_dir)
    try:
        files = {"grains.ply": element_grains_ply(result.element)}
        for name, data in files.items():
            with open(os.path.join(staging, name), "wb") as fh:
                fh.write(data)
        report = result.report()
        report["timings_s"]["write"] = time.perf_counter() - t0
        report["timings_s"]["total"] = sum(v for k, v in report["timings_s"].items() if "." not in k)
        with open(os.path.join(staging, REPORT), "w", encoding="utf-8") as fh:
            json.dump(report, fh, indent=2)
            fh.write("\n")
        # Commit: invalidate the old set, move the new files, mark complete last.
        final = os.path.join(out_dir, REPORT)
        if os.path.exists(final):
            os.remove(final)
        paths = {}
        for name in list(files) + [REPORT]:
            os.replace(os.path.join(staging, name), os.path.join(out_dir, name))
            paths[name] = os.path.join(out_dir, name)
        return paths
    finally:
        shutil.rmtree(staging)
