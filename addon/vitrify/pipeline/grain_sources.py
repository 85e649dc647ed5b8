"""Stage 1 for grains that are not randomized platonic solids: grain meshes from files
or from a CT volume (the paper's second grain source, section 2; Fig. 16 right).

- ``source = "meshes"``: a grain library folder (``index.json``, as written by
  ``grain_library.write_library``), a folder of STL/OBJ/PLY files, or a list of files.
- ``source = "ct"``: the volume is segmented and its grains meshed once into a grain
  library (a cache keyed by the volume and the extraction options); later runs reuse it.

``count`` grains are drawn from the library with the seed (without replacement while
it lasts) and scaled by one common factor so that their mean sieve size is that of
the nominal ``size_um`` (docs/ct.md). Every drawn file is read, repaired and checked
(``grain_files.load_grain_mesh``); one that is not a valid grain stops the run with
an error naming it. No ``bpy``.
"""

from __future__ import annotations

import hashlib
import json
import os
from typing import Callable

from ..errors import InputError
from ..io.grain_files import SUFFIXES, GrainFileError, load_grain_mesh
from ..spec import SpecError

ProgressFn = Callable[[str, float], bool]

#: Bumped when the extraction changes in a way that makes cached libraries stale.
EXTRACTION_VERSION = 1


def library_files(meshes) -> list[str]:
    """The grain files of ``grains.meshes``, in a fixed order (the library's own
    order for a library folder, natural name order for a plain folder)."""
    if isinstance(meshes, list):
        files = list(meshes)
    elif os.path.isdir(meshes):
        index = os.path.join(meshes, "index.json")
        if os.path.isfile(index):
            try:
                entries = _index(index)["grains"]
                files = [os.path.join(meshes, e["file"]) for e in entries]
                if any("\0" in f for f in files):
                    raise ValueError("a file name with a NUL character")
            except (InputError, ValueError, KeyError, TypeError, RecursionError) as exc:
                raise SpecError("grains.meshes", f"{index}: not a grain library index ({exc})") from None
        else:
            from ..ct.volume import natural_key

            files = [os.path.join(meshes, f) for f in sorted(os.listdir(meshes), key=natural_key)
                     if os.path.splitext(f)[1].lower() in SUFFIXES]
        if not files:
            raise SpecError("grains.meshes", f"{meshes}: no grain files ({', '.join(SUFFIXES)}) in this folder")
    elif os.path.isfile(meshes):
        files = [meshes]
    else:
        raise SpecError("grains.meshes", f"{meshes}: no such file or folder")
    for f in files:
        if os.path.splitext(f)[1].lower() not in SUFFIXES:
            raise SpecError("grains.meshes", f"{f}: not a grain mesh file (one of {', '.join(SUFFIXES)})")
    return files


def extraction_options(ct: dict) -> dict:
    """What determines a CT grain library (its cache key and its index.json record)."""
    return {"volume": os.path.abspath(ct["volume"]), "voxel_size_um": ct["voxel_size_um"],
            "threshold": ct["threshold"], "specimen_mask": ct["specimen_mask"],
            "split_h_voxels": ct["split_h_voxels"], "min_voxels": ct["min_voxels"], "faces": ct["faces"],
            "extraction_version": EXTRACTION_VERSION}


def _volume_stamp(path: str) -> list:
    """Sizes and modification times of the volume's files: a changed scan is a new key."""
    if os.path.isdir(path):
        names = sorted(os.listdir(path))
        return [[n, os.path.getsize(os.path.join(path, n)), int(os.path.getmtime(os.path.join(path, n)))]
                for n in names]
    return [[os.path.basename(path), os.path.getsize(path), int(os.path.getmtime(path))]]


def library_folder(ct: dict) -> str:
    if ct["library"]:
        return ct["library"]
    opts = extraction_options(ct)
    if not os.path.exists(opts["volume"]):
        raise SpecError("grains.ct.volume", f"{opts['volume']}: no such file or folder")
    key = hashlib.sha1(json.dumps([opts, _volume_stamp(opts["volume"])], sort_keys=True).encode()).hexdigest()[:16]
    cache = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(cache, "vitrify", "grains", key)


def _index(path: str) -> dict:
    """A library's index.json, read as a bounded regular file."""
    from ..files import read_small_text

    doc = json.loads(read_small_text(path, "grain library index"))
    if not isinstance(doc, dict):
        raise ValueError("not a table")
    return doc


def _cached(folder: str, opts: dict) -> bool:
    index = os.path.join(folder, "index.json")
    if not os.path.isfile(index):
        return False
    try:
        return _index(index).get("extraction") == opts
    except (InputError, ValueError, RecursionError) as exc:
        raise SpecError("grains.ct.library", f"{index}: not a grain library index ({exc}); remove it or "
                        "choose another library folder") from None


def ct_library(ct: dict, progress: ProgressFn | None = None, extract: bool = True) -> tuple[str, dict]:
    """The grain library of a CT volume: reused when its index records the same
    extraction, else extracted (read, segment, surfaces) and written. Returns the
    folder and a summary (counts per step, whether it was reused)."""
    from ..ct import grain_library, segment, volume

    opts = extraction_options(ct)
    folder = library_folder(ct)
    if _cached(folder, opts):
        idx = _index(os.path.join(folder, "index.json"))
        return folder, {"reused": True, "library": folder, "grains": len(idx["grains"]),
                        "counts": idx.get("counts", {})}

    grain_library.check_library_folder(folder)
    if not extract:
        raise SpecError("grains.ct", f"{opts['volume']}: its grain library is not extracted yet (run Generate "
                        "once, or scripts/extract_grains.py, which shows progress)")

    def report(stage, f):
        if progress is not None and progress(stage, f) is False:
            from ..native import load

            raise load().Cancelled("cancelled by the caller")

    report("ct read", 0.0)
    try:
        vol = volume.read_volume(opts["volume"], opts["voxel_size_um"])
    except volume.VolumeError as exc:
        raise SpecError("grains.ct.volume", str(exc)) from None
    report("ct segment", 0.0)
    seg = segment.segment(vol.data, segment.SegmentOptions(
        threshold=None if opts["threshold"] == "otsu" else opts["threshold"],
        specimen_mask=opts["specimen_mask"], h_voxels=opts["split_h_voxels"], min_voxels=opts["min_voxels"]))
    report("ct segment", 1.0)
    rejected: list = []
    grains = grain_library.build_library(seg.labels, opts["voxel_size_um"], opts["faces"],
                                         progress=lambda s, f: report("ct surfaces", f), rejected=rejected)
    if not grains:
        raise SpecError("grains.ct", f"{opts['volume']}: no grains found (counts per step: {seg.counts})")
    counts = dict(seg.counts)
    counts["valid surfaces"] = len(grains)
    grain_library.write_library(grains, folder, opts["volume"], opts["voxel_size_um"],
                                extra={"extraction": opts, "counts": counts, "threshold_used": float(seg.threshold),
                                       "rejected": [[int(k), r] for k, r in rejected]})
    return folder, {"reused": False, "library": folder, "grains": len(grains), "counts": counts}


def library_grains(spec: dict, native, threads: int = 0, progress: ProgressFn | None = None, extract: bool = True):
    """The element's grains for source 'meshes' or 'ct': (native GrainList, summary).
    With extract=False a CT volume whose library is not cached is an error."""
    g = spec["grains"]
    summary: dict = {"source": g["source"]}
    if g["source"] == "ct":
        folder, info = ct_library(g["ct"], progress, extract)
        summary.update(info)
        files = library_files(folder)
    else:
        files = library_files(g["meshes"])
    picks = native.draw_from_library(len(files), g["count"], spec["seed"])
    meshes, repaired = [], 0
    cache: dict[int, tuple] = {}
    for n, k in enumerate(picks):
        if k not in cache:
            try:
                m = load_grain_mesh(files[k])
            except GrainFileError as exc:
                raise SpecError("grains.meshes" if g["source"] == "meshes" else "grains.ct", str(exc)) from None
            repaired += bool(m.repairs)
            cache[k] = (m.vertices, m.triangles)
        meshes.append(cache[k])
        if progress is not None and progress("grains", 0.5 * (n + 1) / len(picks)) is False:
            raise native.Cancelled("cancelled by the caller")
    grains = native.grains_from_meshes(meshes, g["size_um"], threads,
                                       (lambda s, f: progress("grains", 0.5 + 0.5 * f)) if progress else None)
    summary.update({"library_grains": len(files), "distinct_grains_drawn": len(cache),
                    "files_repaired": repaired, "files": [os.path.basename(files[k]) for k in picks]})
    return grains, summary


def preview(spec: dict, native, limit: int = 25) -> list[dict]:
    """The first grains an element of this spec would draw (at most ``limit``), scaled
    as in the element and laid out on a square grid in the z = 0 plane, for a look
    before a run: [{"name", "vertices", "triangles", "size_um", "convex", "file"}].
    A CT volume must already have its library (no extraction here)."""
    import copy

    import numpy as np

    s = copy.deepcopy(spec)
    s["grains"]["count"] = min(s["grains"]["count"], limit)
    if s["grains"]["source"] == "convex":
        from .params import grain_params

        grains, files = native.make_grains(grain_params(s, native), s["seed"]), None
    else:
        grains, summary = library_grains(s, native, extract=False)
        files = summary["files"]
    n = len(grains)
    cols = int(np.ceil(np.sqrt(n)))
    pitch = 2.2 * max(g.bounding_sphere[1] for g in grains)
    out = []
    for k, g in enumerate(grains):
        offset = np.array([(k % cols) * pitch, (k // cols) * pitch, 0.0])
        out.append({"name": f"grain {k:03d}", "vertices": np.asarray(g.vertices) + offset,
                    "triangles": np.asarray(g.triangles), "size_um": g.size, "convex": g.convex,
                    "file": files[k] if files else None})
    return out
