"""The Darcy permeability by Stokes flow (vitrify.analysis.permeability, FEniCSx
Taylor-Hood elements) against closed forms:

- plane Poiseuille flow in a slot between two plates: the profile is a parabola,
  which quadratic velocities hold exactly, so K = h^3 / (12 H) (superficial, over the
  box of height H) to the solver's tolerance, along both directions in the slot's
  plane; nothing across it;
- a square duct: the series solution of Poiseuille flow in a rectangle
  (Boussinesq; e.g. White, Viscous Fluid Flow, 3rd ed., eq. 3-48), approached at
  a rate of at least h^3 under uniform refinement of the mesh."""

import math

import numpy as np
import pytest

from fe_meshes import BOX, cube_mesh

pm = pytest.importorskip("vitrify.analysis.permeability")
pytest.importorskip("dolfinx", reason="FEniCSx (python3-dolfinx) is installed by ./setup")


def square_duct_flow(a: float) -> float:
    """Volume flow per unit pressure gradient and viscosity through a square duct of
    side a: Q = a^4 / 12 [1 - 192 / pi^5 sum_odd tanh(n pi / 2) / n^5]."""
    s = sum(math.tanh(n * math.pi / 2) / n ** 5 for n in range(1, 400, 2))
    return a ** 4 / 12 * (1 - 192 / math.pi ** 5 * s)


def test_a_slot_between_plates_carries_plane_poiseuille_flow_exactly():
    pts, tets, centres = cube_mesh(6)
    slot = np.abs(centres[:, 0] - 0.5) < 0.2  # 1/3 < x < 2/3: a slot of width h = 1/3
    h = slot.mean()
    flows = pm.permeability(pts, tets, slot, BOX, (0, 1, 2), rtol=1e-12)
    across, along_y, along_z = flows
    assert across.cells == 0 and np.all(across.k == 0)
    for f, j in ((along_y, 1), (along_z, 2)):
        assert f.k[j] == pytest.approx(h ** 3 / 12, rel=1e-8)
        assert np.all(np.abs(np.delete(f.k, j)) < 1e-10 * f.k[j])


def test_a_square_duct_converges_to_the_series_solution():
    pts, tets, centres = cube_mesh(6)
    duct = (np.abs(centres[:, 0] - 0.5) < 0.2) & (np.abs(centres[:, 1] - 0.5) < 0.2)  # side 1/3, along z
    exact = square_duct_flow(1 / 3)  # per unit box area: the box's section is 1
    errors = []
    for refine in (0, 1, 2):
        f = pm.permeability(pts, tets, duct, BOX, (2,), rtol=1e-12, refine=refine)[0]
        errors.append(abs(f.k[2] / exact - 1))
    assert errors[0] < 0.06 and errors[2] < 1e-3
    assert errors[1] < errors[0] / 8 and errors[2] < errors[1] / 8
    # No duct across: no flow along x or y.
    assert all(f.cells == 0 for f in pm.permeability(pts, tets, duct, BOX, (0, 1)))


def test_axes_with_different_spanning_pores_get_their_own_problems():
    # Two square ducts of side 1/4 that do not touch: one along z, one along y. Each
    # axis solves on its own duct, the same problem as that duct alone.
    pts, tets, centres = cube_mesh(8)
    x, y, z = centres.T
    along_z = (np.abs(x - 3 / 8) < 0.13) & (np.abs(y - 3 / 8) < 0.13)
    along_y = (np.abs(x - 6 / 8) < 0.13) & (np.abs(z - 4 / 8) < 0.13)
    assert along_z.sum() == along_y.sum() == 4 * 8 * 6 and not np.any(along_z & along_y)
    across, fy, fz = pm.permeability(pts, tets, along_z | along_y, BOX, (0, 1, 2), rtol=1e-12)
    alone_y = pm.permeability(pts, tets, along_y, BOX, (1,), rtol=1e-12)[0]
    alone_z = pm.permeability(pts, tets, along_z, BOX, (2,), rtol=1e-12)[0]
    assert across.cells == 0 and fy.cells == fz.cells == 4 * 8 * 6
    assert fy.k[1] == pytest.approx(alone_y.k[1], rel=1e-9) and fz.k[2] == pytest.approx(alone_z.k[2], rel=1e-9)
    # Both ducts alike: the same flow, within the discretization of two tetrahedra
    # across, of the series solution.
    assert fy.k[1] == pytest.approx(fz.k[2], rel=1e-6)
    assert fz.k[2] == pytest.approx(square_duct_flow(1 / 4), rel=0.08)
    # Little flow across either duct: the mesh's tetrahedra are not symmetric about
    # the duct's axis, which at two across leaves 1e-4 of the flow sideways.
    assert np.all(np.abs(np.delete(fy.k, 1)) < 1e-3 * fy.k[1]) and np.all(np.abs(np.delete(fz.k, 2)) < 1e-3 * fz.k[2])


def test_uniform_refinement_tiles_each_tetrahedron_into_eight_conforming_children():
    from vitrify.analysis import fe

    pts, tets, _ = cube_mesh(2)
    rng = np.random.default_rng(4)
    pts = pts + rng.uniform(-0.08, 0.08, pts.shape)  # skewed cells: every diagonal of the octahedra gets chosen

    def volumes(p, t):
        a, b, c, d = (p[t[:, i]] for i in range(4))
        return np.abs(np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a)) / 6

    p2, t2, parent = fe.refine_uniform(pts, tets)
    assert len(t2) == 8 * len(tets) and np.array_equal(np.bincount(parent), np.full(len(tets), 8))
    assert np.allclose(np.bincount(parent, weights=volumes(p2, t2)), volumes(pts, tets), rtol=1e-12)
    assert np.all(volumes(p2, t2) > 0.02 * volumes(pts, tets)[parent])
    # Conforming: every face is shared by two children or lies on the cube's surface.
    faces = np.sort(t2[:, [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]].reshape(-1, 3), axis=1)
    _, counts = np.unique(faces, axis=0, return_counts=True)
    surface = 6 * 8 * 4  # the cube's 6 faces, 8 triangles each before, four times as many after
    assert counts.max() == 2 and np.sum(counts == 1) == surface
    # New points only at edge midpoints, one per edge.
    assert len(p2) - len(pts) == len(np.unique(np.sort(tets[:, [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]].reshape(-1, 2), axis=1), axis=0))


def on_two_ranks(script: str):
    """``script`` run by Python on two MPI processes (skipped without mpiexec), with
    this folder and the package importable."""
    import os
    import subprocess
    import sys

    from vitrify.processes import mpi_launcher, without_mpi_environment

    launcher = mpi_launcher(2)
    if launcher is None:
        pytest.skip("no mpiexec (./setup installs Open MPI with FEniCSx)")
    here = os.path.dirname(os.path.abspath(__file__))
    env = without_mpi_environment(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([here, os.path.dirname(here)] + ([env["PYTHONPATH"]] if "PYTHONPATH" in env else []))
    return subprocess.run([*launcher, sys.executable, "-c", script], env=env, capture_output=True, text=True,
                          timeout=600)


MPI_FLOW = """
import json, sys
import numpy as np
from mpi4py import MPI
from fe_meshes import BOX, cube_mesh
from vitrify.analysis import permeability as pm
pts, tets, _ = cube_mesh(6)
pore = np.random.default_rng(3).random(len(tets)) < 0.75
flows = pm.permeability(pts, tets, pore, BOX, (0, 1, 2), rtol=1e-12, refine=1)
if MPI.COMM_WORLD.rank == 0:
    print(json.dumps([[list(f.k), f.unknowns] for f in flows]))
"""


def test_refined_flow_is_the_same_problem_on_two_ranks():
    # Randomly chosen pore cells: pieces that touch along edges only, whose cells two
    # ranks share without a face between them. The refined problem must be the same
    # one (the same unknowns) and give the same K on one process and on two.
    import json

    proc = on_two_ranks(MPI_FLOW)
    pts, tets, _ = cube_mesh(6)
    pore = np.random.default_rng(3).random(len(tets)) < 0.75
    serial = pm.permeability(pts, tets, pore, BOX, (0, 1, 2), rtol=1e-12, refine=1)
    assert proc.returncode == 0, proc.stderr
    parallel = json.loads(proc.stdout.strip().splitlines()[-1])
    for f, (k, unknowns) in zip(serial, parallel):
        assert unknowns == f.unknowns
        assert np.allclose(k, f.k, rtol=0, atol=1e-8 * np.abs(f.k).max())


SPLIT_MESH = """
import numpy as np
import dolfinx
from dolfinx.cpp.graph import AdjacencyList_int32
from mpi4py import MPI
from fe_meshes import cube_mesh
from vitrify.analysis import fe
pts, tets, centres = cube_mesh(6)
pore = np.random.default_rng(3).random(len(tets)) < 0.75
create = dolfinx.mesh.create_mesh


def scattered(comm, parts, tdim, cells, ghost_mode):
    # Every other cell to the other rank: a partition whose ranks share vertices
    # that FEniCSx does not match up.
    n = cells.num_nodes
    return AdjacencyList_int32(np.ascontiguousarray((np.arange(n) % parts).astype(np.int32).reshape(-1, 1)))


def with_partition(*args, **kwargs):
    return create(*args, partitioner=scattered, **kwargs)


dolfinx.mesh.create_mesh = with_partition
try:
    fe.SubMesh(pts, tets, np.flatnonzero(pore), MPI.COMM_WORLD)
    print("built")
except RuntimeError as exc:
    print("refused:", exc)
"""


def test_a_distributed_mesh_that_lost_shared_vertices_is_refused():
    proc = on_two_ranks(SPLIT_MESH)
    assert proc.returncode == 0, proc.stderr
    assert "refused: the mesh distributed over 2 MPI processes has" in proc.stdout, proc.stdout
