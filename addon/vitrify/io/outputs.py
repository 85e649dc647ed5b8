"""Writes a run's files (grains.ply, grains.json, element.vtu, bridges.ply, bond.ply,
bond.png, packing.png, report.json) as one set into the run's output folder
(``run_folder.RunFolder``): staged beside it and switched in whole, so the folder
always holds one complete run, the new or the earlier one, and a failed or killed
run leaves the earlier one untouched.
"""

from __future__ import annotations

import json
import os
import time

from .. import __version__
from .element_arrays import element_arrays
from .figures import FIGURE, PACKING_FIGURE, bond_figure_png, packing_figure_png
from .ply import ply_bytes
from .regions import tet_regions
from .run_folder import RunFolder
from .vtu import vtu_bytes

REPORT = "report.json"
# A generated element's set, and what other commands add from it to its folder
# (``vitrify section``, ``vitrify render``): those no longer match a new element and
# go when it replaces the set.
SET_FILES = ("grains.ply", "grains.json", "element.vtu", "bridges.ply", "bond.ply", FIGURE, PACKING_FIGURE, REPORT)
DERIVED = ("sections", "cutaway.png", "section.png", "element.blend", "properties.json", "stress.vtu",
           "bridge_stress.png", "bridge_stress_spin.png", "cutaway_stress.png", "section_stress.png")


def run_folder(path: str, force: bool = False, inputs=()) -> RunFolder:
    """The output folder of a ``generate`` run (to open before the run, so that a
    folder that cannot take it is refused before the work)."""
    return RunFolder(path, REPORT, names=SET_FILES, derived=DERIVED, force=force, inputs=inputs)


def element_grains_ply(element) -> bytes:
    """All box-cut grains in one PLY: one closed component per grain, per-face
    ``grain_id`` and ``box_face`` (the box face a cap triangle lies on: 0 x-min,
    1 x-max, 2 y-min, 3 y-max, 4 z-min, 5 z-max; -1 on a grain's own surface)."""
    a = element_arrays(element)
    lo, hi = element.box
    comment = (f"Vitrify {__version__}: box-cut grains in micrometres\n"
               f"box {' '.join(f'{x:.17g}' for x in (*lo, *hi))}")
    return ply_bytes(a.vertices, a.triangles, {"grain_id": a.grain_id, "box_face": a.box_face}, comment)


def element_vtu(result) -> bytes:
    """The tetrahedral mesh with cell data region (0 pore, 1 grain, 2 bond), grain_id
    and bridge_id (-1 where none); a periodic element's also with point data
    periodic_x, periodic_y and periodic_z (the node's copy on the low face, or -1)."""
    grain = result.mesh.grain
    bridge = result.bond.cell_bridge
    region = tet_regions(grain, bridge)
    # A periodic element's node pairs on opposite faces (element_arrays.periodic_partners).
    point_data = result.periodic_partners() if result.element.periodic else None
    return vtu_bytes(result.mesh.points, result.mesh.tets,
                     {"region": region, "grain_id": grain, "bridge_id": bridge}, point_data)


def bridges_ply(result) -> bytes:
    """Every bridge's surface of revolution (eqs. 15-16) with its per-face bridge_id."""
    from ..native import load

    v, t, ids = load().bridge_surfaces(result.bond.bridges, 30)
    return ply_bytes(v, t, {"bridge_id": ids}, f"Vitrify {__version__}: bond bridge surfaces in micrometres")


def bond_ply(result) -> bytes:
    """The bond's surface, oriented out of the bond, per-face bridge_id: with the solid
    model the solid's own surface (also grain_id, the grain a face lies on or -1 where
    it meets pore or the box), with the paper's the boundary of the bond cells."""
    from ..native import load

    if result.bond_surface is not None:
        v, t, ids, grain = result.bond_surface
        return ply_bytes(v, t, {"bridge_id": ids, "grain_id": grain},
                         f"Vitrify {__version__}: surface of the bond solid in micrometres")
    v, t, ids = load().bond_surface(result.mesh, result.bond.cell_bridge)
    return ply_bytes(v, t, {"bridge_id": ids}, f"Vitrify {__version__}: surface of the bond cells in micrometres")


def grains_json(result) -> dict:
    """Every grain created, with its pose in the arrangement (before the cut): what a
    later stage or an analysis needs to rebuild or inspect the uncut grains."""
    in_box = {g.id: g for g in result.element.grains}
    rotations = result.packing.rotations
    translations = result.packing.translations
    grains = []
    created = len(result.grains) - len(result.packing.image_of)
    for i, g in enumerate(result.grains):
        cut = in_box.get(g.id)
        centre, radius = g.bounding_sphere
        grains.append({
            "id": g.id,
            "shape": g.shape,
            "sieve_size_um": g.size,
            "volume_um3": g.volume,
            "centroid_um": translations[i].tolist(),
            "rotation": rotations[i].tolist(),
            "bounding_sphere_local_um": {"center": list(centre), "radius": radius},
            "in_box": cut is not None,
            "volume_in_box_um3": cut.volume if cut is not None else 0.0,
            "cut_by_box": bool(cut.cut) if cut is not None else False,
        })
        if i >= created:  # Monte Carlo: a further image of a grain across the periodic cell
            grains[-1]["image_of"] = result.grains[result.packing.image_of[i - created]].id
    return {"version": __version__, "frame": "world = rotation @ local + centroid; local vertices "
            "are centred on the grain's centroid", "grains": grains}


def _matplotlib() -> bool:
    """Whether matplotlib is there (a Blender with its own Python may lack it): the
    figures are views of report.json's numbers, not worth failing a run for."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        import sys

        print(f"vitrify: matplotlib is not installed: {FIGURE} and {PACKING_FIGURE} not drawn", file=sys.stderr)
        return False
    return True


def write_outputs(result, out: "str | RunFolder") -> dict[str, str]:
    """Write a pipeline Result's files into the output folder ``out`` (a path, or a
    ``RunFolder`` opened before the run), switched in whole; returns their paths."""
    if not isinstance(out, RunFolder):
        with run_folder(out) as folder:
            return write_outputs(result, folder)
    t0 = time.perf_counter()
    staged = out.stage()
    staged.write_bytes("grains.ply", element_grains_ply(result.element))
    staged.write_bytes("grains.json", (json.dumps(grains_json(result), indent=1) + "\n").encode("utf-8"))
    staged.write_bytes("element.vtu", element_vtu(result))
    staged.write_bytes("bridges.ply", bridges_ply(result))
    staged.write_bytes("bond.ply", bond_ply(result))
    if _matplotlib():
        staged.write_bytes(FIGURE, bond_figure_png(result))
        staged.write_bytes(PACKING_FIGURE, packing_figure_png(result.randomness(), result.spec["packing"]["method"]))
    staged.write_json(REPORT, result.report({"write": time.perf_counter() - t0}), indent=2)
    out.commit("generate")
    return {name: os.path.join(out.path, name) for name in staged.names}
