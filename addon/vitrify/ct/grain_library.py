"""From segmented CT grains to a grain library (paper, section 2): per grain,
marching cubes on its (lightly smoothed) mask, decimation to a face budget by
quadric error (OpenMesh), and the full validity check; then a folder of PLY files
plus ``index.json`` with each grain's volume, bounding sphere, principal axes, voxel
count and source.

The mask is padded by empty voxels, so marching cubes closes every surface. A
Gaussian of 0.6 voxels before it removes the voxel staircase, but it also shrinks
convex parts (up to 40 % of a grain of 200 voxels at the 0.5 level), so the iso level
is chosen per grain (regula falsi) such that the enclosed volume equals the voxel
count (to 0.5 %); decimation then changes it little (within 3 %, tested). A
decimated grain that self-intersects is decimated again with a larger budget.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass

import numpy as np


@dataclass
class LibraryGrain:
    label: int
    vertices: np.ndarray   # um, centred on the grain's centroid
    triangles: np.ndarray
    voxels: int
    voxel_volume_um3: float
    volume_um3: float
    faces_before: int
    centroid_um: np.ndarray  # where it was in the volume


class SurfaceError(RuntimeError):
    pass


def grain_surface(mask: np.ndarray, voxel_size_um: float, target_faces: int = 1000, sigma: float = 0.6,
                  keep_marching_cubes: bool = False):
    """Closed, decimated surface of one grain mask (z, y, x) in um, vertex order
    (x, y, z); returns (vertices, triangles, faces before decimation), and the
    marching-cubes surface too with keep_marching_cubes."""
    from scipy import ndimage
    from skimage.measure import marching_cubes

    from ..native import load

    nat = load()
    padded = np.pad(mask.astype(np.float32), 2)
    field = ndimage.gaussian_filter(padded, sigma) if sigma > 0 else padded
    target = float(mask.sum()) * voxel_size_um ** 3

    def surface(level):
        try:
            verts, faces, _, _ = marching_cubes(field, level=level, allow_degenerate=False)
        except (ValueError, RuntimeError) as exc:  # e.g. a needle whose smoothed field stays below the level
            raise SurfaceError(f"marching cubes at level {level:.3f}: {exc}") from None
        v = (verts[:, ::-1] - 2.0) * voxel_size_um  # (z, y, x) -> (x, y, z), undo the padding
        t = faces.astype(np.int64)
        vol = np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum() / 6
        return (v, t, vol) if vol > 0 else (v, t[:, ::-1].copy(), -vol)

    # The level whose surface encloses the voxel volume (a lower level encloses
    # more): regula falsi on the bracket [0.05, 0.95], safeguarded by bisection.
    lo, hi = 0.05, min(0.95, 0.999 * float(field.max()))
    level = 0.5
    v, t, vol = surface(level)
    prev = None
    for _ in range(30):
        if abs(vol / target - 1) < 0.005:
            break
        if vol < target:
            hi = level
        else:
            lo = level
        guess = 0.5 * (lo + hi)
        if prev is not None and prev[1] != vol:  # secant through the last two levels
            s = level - (level - prev[0]) * (vol - target) / (vol - prev[1])
            if lo < s < hi:
                guess = s
        prev = (level, vol)
        level = guess
        v, t, vol = surface(level)
    faces_before = len(t)
    # Marching cubes may leave duplicate vertices or slivers; the import repair
    # merges and removes them and checks the result.
    v, t, rep = nat.repair_grain_mesh(v, t, max_hole_edges=0, max_triangles=len(t) + 1)
    if rep["errors"]:
        raise SurfaceError("marching cubes: " + "; ".join(rep["errors"]))
    budget = target_faces
    for _ in range(4):
        try:
            dv, dt = nat.decimate(v, t, budget)
        except (ValueError, RuntimeError) as exc:
            raise SurfaceError(f"decimation: {exc}") from None
        dv, dt = np.asarray(dv), np.asarray(dt, dtype=np.int64)
        check = nat.check_mesh(dv, dt)
        if check["ok"]:
            return (dv, dt, faces_before, (v, t)) if keep_marching_cubes else (dv, dt, faces_before)
        budget = int(budget * 1.5)
    raise SurfaceError("decimation kept producing an invalid mesh: " + "; ".join(check["problems"][:3]))


def solid_mask(mask: np.ndarray) -> np.ndarray:
    """The grain as one solid: its largest 6-connected part (a watershed region can
    have stray voxels), with internal cavities filled (a grain is one closed surface)."""
    from scipy import ndimage

    lab, n = ndimage.label(mask)
    if n > 1:
        sizes = np.bincount(lab.ravel())
        sizes[0] = 0
        mask = lab == int(np.argmax(sizes))
    return ndimage.binary_fill_holes(mask)


def build_library(labels: np.ndarray, voxel_size_um: float, target_faces: int = 1000, progress=None,
                  rejected: list | None = None) -> list[LibraryGrain]:
    """Surfaces of every labelled grain. A grain whose surface is not a valid grain
    mesh (e.g. a thin neck that the smoothing cuts into two pieces) is left out and
    listed in ``rejected`` as (label, reason); without that list it is an error."""
    from scipy import ndimage

    from ..native import load

    nat = load()
    n = int(labels.max())
    boxes = ndimage.find_objects(labels)
    out = []
    for k, sl in enumerate(boxes, start=1):
        if sl is None:
            continue
        mask = solid_mask(labels[sl] == k)
        voxels = int(mask.sum())
        try:
            v, t, before = grain_surface(mask, voxel_size_um, target_faces)
        except SurfaceError as exc:
            if rejected is None:
                raise SurfaceError(f"grain {k}: {exc}") from None
            rejected.append((k, str(exc)))
            continue
        offset = np.array([sl[2].start, sl[1].start, sl[0].start], float) * voxel_size_um
        mp = nat.mass_properties(v, t)
        c = np.asarray(mp["centroid"])
        out.append(LibraryGrain(k, v - c, t, voxels, voxels * voxel_size_um ** 3, float(mp["volume"]), before,
                                c + offset))
        if progress is not None:
            progress("surfaces", k / n)
    return out


def check_library_folder(folder: str) -> None:
    """An InputError unless ``folder`` is absent, empty or a grain library: only a
    previous library is ever replaced, never other files (checked before an
    extraction, not after it)."""
    from ..errors import InputError

    if not os.path.lexists(folder):
        return
    entries = os.listdir(folder) if os.path.isdir(folder) else None
    library = entries is not None and all(f == "index.json" or (f.startswith("grain_") and f.endswith(".ply"))
                                          for f in entries) and (not entries or "index.json" in entries)
    if not library:
        raise InputError(f"grains.ct.library {folder}: exists and is not a grain library; choose a new folder")


def write_library(grains: list[LibraryGrain], folder: str, source: str, voxel_size_um: float,
                  extra: dict | None = None) -> str:
    """A folder of PLY files plus index.json; written to a staging folder and moved,
    so a half-written library never looks complete. ``extra`` adds top-level keys to
    index.json (the extraction options a cache is keyed by, the counts per step)."""
    import shutil
    import tempfile

    from ..io.ply import ply_bytes
    from ..io.staging import STAGING_PREFIX, replace_folder
    from ..native import load

    nat = load()
    check_library_folder(folder)
    parent = os.path.dirname(os.path.abspath(folder))
    os.makedirs(parent, exist_ok=True)
    staging = tempfile.mkdtemp(prefix=STAGING_PREFIX + "library-", dir=parent)
    try:
        index = []
        for g in grains:
            name = f"grain_{g.label:05d}.ply"
            with open(os.path.join(staging, name), "wb") as fh:
                fh.write(ply_bytes(g.vertices, g.triangles, {}, f"Vitrify grain {g.label} from {source}"))
            centre, radius = nat.bounding_sphere(g.vertices)
            mp = nat.mass_properties(g.vertices, g.triangles)
            inertia = np.asarray(mp["inertia"])
            w, axes = np.linalg.eigh(inertia)
            index.append({"file": name, "label": g.label, "voxels": g.voxels, "voxel_volume_um3": g.voxel_volume_um3,
                          "volume_um3": g.volume_um3, "faces": int(len(g.triangles)),
                          "faces_before_decimation": g.faces_before,
                          "bounding_sphere": {"center_um": list(map(float, centre)), "radius_um": float(radius)},
                          "principal_axes": axes.T.tolist(), "principal_moments": w.tolist(),
                          "centroid_in_volume_um": g.centroid_um.tolist()})
        with open(os.path.join(staging, "index.json"), "w", encoding="utf-8") as fh:
            json.dump({"source": source, "voxel_size_um": voxel_size_um, **(extra or {}), "grains": index}, fh,
                      indent=1)
        replace_folder(staging, folder)
    except BaseException:
        if os.path.isdir(staging):
            shutil.rmtree(staging)
        raise
    return folder
