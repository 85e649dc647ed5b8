"""What the Blender scene is built from, as plain arrays: from a pipeline result in
memory, or from the files of a ``vitrify generate`` directory. No ``bpy`` here, so the
conversion is tested in plain pytest and ``vitrify render`` reads the same files a
user would."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

import numpy as np

from ..io.regions import tet_regions


@dataclass
class TriSurface:
    vertices: np.ndarray   # (N, 3) float64, micrometres
    triangles: np.ndarray  # (M, 3) int64
    ids: np.ndarray        # (M,) int32: grain or bridge id per face


@dataclass
class TetData:
    points: np.ndarray
    tets: np.ndarray
    neighbours: np.ndarray
    grain_id: np.ndarray
    bridge_id: np.ndarray

    @property
    def region(self) -> np.ndarray:
        return tet_regions(self.grain_id, self.bridge_id)


@dataclass
class SceneData:
    box: tuple[tuple[float, float, float], tuple[float, float, float]]
    grains: TriSurface
    bridges: TriSurface
    tets: TetData  # the bond's surface is derived from it (blender.scene.visible_bond)
    spec: dict
    report: dict = field(default_factory=dict)
    grain_volume: dict = field(default_factory=dict)  # grain id -> volume in the box, um^3
    # Solid bond model: the solid's surface where it meets pore or the box (ids: bridge)
    bond_surface: TriSurface | None = None

    def bond_volume(self) -> np.ndarray:
        """Bond volume per bridge (um^3): the solid's exact volumes (solid model),
        else summed from the bridge's tetrahedra."""
        per = self.report.get("bond", {}).get("per_bridge")
        if per is not None:
            return np.array([b["volume_um3"] for b in per], dtype=float)
        t = self.tets
        p = t.points[t.tets]
        v = np.abs(np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])) / 6
        n = int(self.report.get("bridges", 0)) or int(t.bridge_id.max(initial=-1)) + 1
        bond = t.bridge_id >= 0
        return np.bincount(t.bridge_id[bond], weights=v[bond], minlength=n)


def tet_neighbours(tets: np.ndarray) -> np.ndarray:
    """Face neighbours of tetrahedra (-1 on the boundary): neighbours[t, k] shares the
    face opposite corner k. For meshes read from a file, which does not store them."""
    tets = np.asarray(tets, dtype=np.int64)
    m = len(tets)
    faces = np.concatenate([np.sort(np.delete(tets, k, axis=1), axis=1) for k in range(4)])
    owner = np.tile(np.arange(m), 4)
    corner = np.repeat(np.arange(4), m)
    order = np.lexsort((faces[:, 2], faces[:, 1], faces[:, 0]))
    f = faces[order]
    same = np.all(f[1:] == f[:-1], axis=1)
    nb = -np.ones((m, 4), dtype=np.int64)
    i = np.nonzero(same)[0]
    a, b = order[i], order[i + 1]
    nb[owner[a], corner[a]] = owner[b]
    nb[owner[b], corner[b]] = owner[a]
    return nb


def from_result(result) -> SceneData:
    from ..io.element_arrays import element_arrays
    from ..native import load

    nat = load()
    a = element_arrays(result.element)
    bv, bt, bids = nat.bridge_surfaces(result.bond.bridges, 30)
    m = result.mesh
    lo, hi = result.element.box
    return SceneData(
        box=(tuple(lo), tuple(hi)),
        grains=TriSurface(a.vertices, a.triangles.astype(np.int64), a.grain_id),
        bridges=TriSurface(np.asarray(bv), np.asarray(bt, dtype=np.int64), np.asarray(bids, dtype=np.int32)),
        tets=TetData(np.asarray(m.points), np.asarray(m.tets, dtype=np.int64), np.asarray(m.neighbours, dtype=np.int64),
                     np.asarray(m.grain, dtype=np.int32), np.asarray(result.bond.cell_bridge, dtype=np.int32)),
        spec=result.spec, report=result.report(),
        grain_volume={g.id: g.volume for g in result.element.grains},
        bond_surface=None if result.bond_surface is None else free_surface(*result.bond_surface))


def free_surface(vertices, triangles, bridge, grain) -> TriSurface:
    """The part of a solid bond surface not lying on a grain, its vertices compacted."""
    keep = np.asarray(grain) < 0
    tri = np.asarray(triangles, dtype=np.int64)[keep]
    used, inverse = np.unique(tri, return_inverse=True)
    return TriSurface(np.asarray(vertices)[used], inverse.reshape(-1, 3).astype(np.int64),
                      np.asarray(bridge, dtype=np.int32)[keep])


FILES = ("report.json", "grains.json", "grains.ply", "bridges.ply", "bond.ply", "element.vtu")


def from_directory(path: str) -> SceneData:
    """Read a complete ``vitrify generate`` output directory. A directory without
    ``report.json`` is not a complete run (io/outputs.py writes it last). A file that
    is missing, damaged or not what generate writes is an InputError naming it."""
    from ..errors import InputError
    from ..io.ply import read_ply
    from ..io.vtu import read_vtu

    if not os.path.isdir(path):
        raise InputError(f"{path}: no such directory (run 'vitrify generate -o {path}' first)")
    missing = [f for f in FILES if not os.path.exists(os.path.join(path, f))]
    if missing:
        raise InputError(f"{path}: not a complete 'vitrify generate' output (missing {', '.join(missing)})")

    def read(name, reader):
        full = os.path.join(path, name)
        try:
            return reader(full)
        except InputError:
            raise
        except (OSError, ValueError, KeyError, TypeError, IndexError, AttributeError, RecursionError) as exc:
            raise InputError(f"{full}: not the file 'vitrify generate' writes ({type(exc).__name__}: {exc})") from None

    def json_file(full):
        from ..files import read_small_text

        return json.loads(read_small_text(full, "element file"))

    def surface(full, attribute):
        v, t, a = read_ply(full)
        return TriSurface(v, t.astype(np.int64), a[attribute].astype(np.int32))

    report = read("report.json", json_file)
    grains = read("grains.ply", lambda f: surface(f, "grain_id"))
    bridges = read("bridges.ply", lambda f: surface(f, "bridge_id"))
    points, tets, cells = read("element.vtu", read_vtu)
    volumes = read("grains.json", lambda f: {g["id"]: g["volume_in_box_um3"] for g in json_file(f)["grains"]
                                             if g["in_box"]})
    spec = read("report.json", lambda f: report["spec"])
    bond_surface = read("bond.ply", lambda f: solid_surface_file(path))
    lo = tuple(float(x) for x in points.min(axis=0))
    hi = tuple(float(x) for x in points.max(axis=0))
    data = SceneData(
        box=(lo, hi), grains=grains, bridges=bridges,
        tets=TetData(points, tets, tet_neighbours(tets), cells["grain_id"], cells["bridge_id"]),
        spec=spec, report=report, grain_volume=volumes, bond_surface=bond_surface)

    def consistent(full):
        # What the scene indexes by: every bridge of bridges.ply has its volume.
        volumes = data.bond_volume()
        ids = np.asarray(data.bridges.ids)
        if ids.size and (ids.min() < 0 or ids.max() >= len(volumes)):
            raise ValueError(f"bridges.ply names bridge {int(ids.max())}, the report's bond has {len(volumes)}")
        return data
    return read("report.json", consistent)


def solid_surface_file(path: str) -> TriSurface | None:
    """The solid bond's free surface from DIR/bond.ply, when it is the solid's (its faces
    carry grain_id); None for the paper's cell boundary."""
    from ..io.ply import read_ply

    v, t, a = read_ply(os.path.join(path, "bond.ply"))
    if "grain_id" not in a:
        return None
    return free_surface(v, t, a["bridge_id"], a["grain_id"])
