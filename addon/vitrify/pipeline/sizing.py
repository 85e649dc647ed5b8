"""The work a spec asks for, estimated before any of it is done, so that a spec that
cannot finish on this machine is refused at once (with the numbers and what to
change) instead of running until memory or patience runs out.

The estimates are upper ones, from measurements on the paper's cases:
- Tetrahedra: 3.6 per largest-tetrahedron volume of the box (TetGen's quality mesh
  of the element: 2.7 on the small preset, 2.8 on the paper's case), and where
  ``mesh.max_grain_face_area_um2`` bounds the grain-surface triangles, 3 per such
  triangle, the grains' surface taken as 1.5 times that of spheres of the sieve size
  at the grain fraction (angular grains have more surface than spheres).
- Memory: 100 MB plus 1 kB per tetrahedron (measured: 117 MB for 133 000, 262 MB for
  582 000, the TetGen worker less than the Python process).
- Meshing time: 50 000 tetrahedra per second (the worker's own progress estimate).
"""

from __future__ import annotations

from .. import files
from ..spec import SpecError
from .params import box_size

TETS_PER_VOLUME_BOUND = 3.6
TETS_PER_SURFACE_TRIANGLE = 3.0
BASE_BYTES = 100e6
BYTES_PER_TET = 1000.0
TETS_PER_SECOND = 5e4


def estimate(spec: dict) -> dict:
    """Estimated tetrahedra, memory (bytes) and meshing time (s) of a validated spec."""
    x, y, z = box_size(spec)
    volume = x * y * z
    m = spec["mesh"]
    tets = TETS_PER_VOLUME_BOUND * volume / m["max_tet_volume_um3"]
    area = m.get("max_grain_face_area_um2", 0.0)
    if area > 0:
        g = spec["grains"]
        surface = 1.5 * 6.0 * g["volume_fraction"] * volume / g["size_um"]
        tets = max(tets, TETS_PER_SURFACE_TRIANGLE * surface / area)
    return {"tetrahedra": tets, "memory_bytes": BASE_BYTES + BYTES_PER_TET * tets,
            "mesh_seconds": tets / TETS_PER_SECOND}


def check(spec: dict, max_memory_bytes: float | None = None) -> dict:
    """The estimate, or a SpecError naming the mesh key if the run needs more memory
    than ``max_memory_bytes`` (default: three quarters of this machine's)."""
    e = estimate(spec)
    limit = max_memory_bytes if max_memory_bytes is not None else files.MEMORY_SHARE * files.machine_memory()
    if e["memory_bytes"] > limit:
        m = spec["mesh"]
        key = ("mesh.max_grain_face_area_um2" if m.get("max_grain_face_area_um2", 0.0) > 0 and
               e["tetrahedra"] > TETS_PER_VOLUME_BOUND * _volume(spec) / m["max_tet_volume_um3"] * 1.0001
               else "mesh.max_tet_volume_um3")
        raise SpecError(key, f"the element would need about {e['tetrahedra']:.3g} tetrahedra and "
                             f"{e['memory_bytes'] / 1e9:.3g} GB of memory (about {_duration(e['mesh_seconds'])} "
                             f"to mesh), more than the {limit / 1e9:.3g} GB allowed; make it larger or the element "
                             f"(element.size_um) smaller")
    return e


def _volume(spec: dict) -> float:
    x, y, z = box_size(spec)
    return x * y * z


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 48 * 3600:
        return f"{seconds / 3600:.0f} h"
    return f"{seconds / 86400:.3g} days"
