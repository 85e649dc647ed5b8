"""What the finite-element analyses of an element share: the FEniCSx mesh of a subset
of the element's tetrahedra (serial, or distributed over MPI ranks), the pieces of a
region connected through faces, the box faces, sums over ranks and cell values
gathered back into the element's cell order.

Under MPI every rank reads the same element and makes the same choices (which cells,
which pieces); rank 0 hands the cells to FEniCSx, which partitions them. Results that
depend on the partition (cell values, sums) are brought back to the element's order
or summed, so 1 and N ranks give the same numbers to the solver's tolerance.
"""

from __future__ import annotations

import contextlib
import logging

import numpy as np


@contextlib.contextmanager
def quiet_compiler():
    """FEniCSx compiles its forms through setuptools, which turns the root logger to
    INFO and prints every compiler command: quiet while we run, as it was after."""
    level, disabled = logging.getLogger().level, logging.root.manager.disable
    logging.disable(logging.INFO)
    try:
        yield
    finally:
        logging.getLogger().setLevel(level)
        logging.disable(disabled)


@contextlib.contextmanager
def option_defaults(prefix: str, defaults: dict):
    """PETSc options for one solver's setup: each of ``defaults`` (names without
    ``prefix``) unless the user set it (e.g. in PETSC_OPTIONS), removed again after
    the block, since the options database is the process's and other solvers read it
    too. A solver reads its options in setFromOptions, and multigrid levels and
    field splits only in setUp: both belong inside the block."""
    from petsc4py import PETSc

    options = PETSc.Options()
    added = [k for k in defaults if not options.hasName(prefix + k)]
    for k in added:
        options[prefix + k] = defaults[k]
    try:
        yield
    finally:
        for k in added:
            options.delValue(prefix + k)


def world():
    from mpi4py import MPI

    return MPI.COMM_WORLD


def face_components(tets: np.ndarray) -> np.ndarray:
    """Connected pieces of a tetrahedral mesh through shared faces (a piece joined to
    another by an edge or a vertex only is a mechanism, not a load or flow path)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = len(tets)
    if m == 0:
        return np.zeros(0, dtype=np.int64)
    faces = np.sort(tets[:, [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]].reshape(-1, 3), axis=1)
    owner = np.repeat(np.arange(m), 4)
    order = np.lexsort(faces.T[::-1])
    fs, ow = faces[order], owner[order]
    same = np.all(fs[1:] == fs[:-1], axis=1)
    a, b = ow[:-1][same], ow[1:][same]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(m, m))
    return connected_components(graph, directed=False)[1].astype(np.int64)


def on_plane(x: np.ndarray, axis: int, value: float, tol: float) -> np.ndarray:
    """Points (3, n) on the plane x[axis] = value."""
    return np.abs(x[axis] - value) < tol


def on_box(x: np.ndarray, lo, hi, tol: float) -> np.ndarray:
    """Points (3, n) on a face of the box [lo, hi]."""
    near = np.zeros(x.shape[1], dtype=bool)
    for k in range(3):
        near |= on_plane(x, k, lo[k], tol) | on_plane(x, k, hi[k], tol)
    return near


def periodic_merge(points: np.ndarray, box) -> np.ndarray:
    """Per point of a periodic element's mesh, the point it is a copy of on the low
    faces (itself off the high faces): the high faces' nodes follow their partners
    (``io.element_arrays.periodic_partners``) to the low corner."""
    from ..io.element_arrays import periodic_partners

    partners = periodic_partners(points, box)
    merge = np.arange(len(points))
    for _ in range(3):  # a corner node needs one step per axis
        for axis in "xyz":
            p = partners[f"periodic_{axis}"][merge]
            merge = np.where(p >= 0, p, merge)
    return merge


def faces_on(points: np.ndarray, tets: np.ndarray, mask_points: np.ndarray) -> np.ndarray:
    """Per tetrahedron, whether one of its faces has all three corners in
    ``mask_points`` (a face on a plane, when the mask is the plane's points)."""
    hits = mask_points[tets]
    return hits.sum(axis=1) >= 3


def cg_amg(A, comm, rtol: float, scalar: bool = False, threshold: float = 0.0):
    """Conjugate gradients preconditioned by algebraic multigrid.

    - Elasticity: PETSc's smoothed aggregation (GAMG), which takes the rigid-body
      modes as its near null space. ``threshold`` drops weak couplings from the
      aggregation graph: on the paper's element (582 000 tetrahedra, one process)
      0.01 takes the static cases (a singular, traction-loaded problem) from 350 to
      150 iterations and from 209 s to 122 s, while the kinematic cases are fastest
      at PETSc's default 0 (31 s against 41 s at 0.01 and 81 s at 0.05: the setup
      grows faster than the iterations fall). PETSc's own default, -1, keeps even the
      zero entries in the graph.
    - Scalar conduction: hypre's BoomerAMG, which stays positive definite at the
      thermal contrasts here (CBN 240 against air 0.026 W/(m K)), where GAMG's
      Chebyshev smoothers can turn indefinite.

    PETSc options with the prefix ``vitrify_`` (e.g. in the PETSC_OPTIONS environment
    variable) override these choices."""
    from petsc4py import PETSc

    solver = PETSc.KSP().create(comm)
    solver.setOptionsPrefix("vitrify_")
    solver.setOperators(A)
    solver.setType("cg")
    if scalar:
        solver.getPC().setType("hypre")
        solver.getPC().setHYPREType("boomeramg")
    else:
        solver.getPC().setType("gamg")
    with option_defaults("vitrify_", {} if scalar else {"pc_gamg_threshold": threshold}):
        solver.setFromOptions()
    solver.setTolerances(rtol=rtol, atol=1e-30, max_it=5000)
    return solver


def cg_p_multigrid(A, A1, interpolation, comm, rtol: float, threshold: float = 0.0):
    """Conjugate gradients for quadratic (P2) elasticity, preconditioned by a two-level
    p-multigrid: one Chebyshev-Jacobi step before and after the coarse correction on
    the quadratic operator ``A``, and as the coarse solve one GAMG V-cycle on ``A1``,
    the same problem discretized with linear elements on the same tetrahedra
    (``interpolation`` maps linear to quadratic unknowns).

    GAMG applied to the quadratic operator itself aggregates its denser graph into
    dense coarse operators; going through the linear operator keeps the hierarchy of
    the linear problem (p-multigrid: Rønquist & Patera, Int. J. Numer. Methods Eng.
    24, 2273, 1987). On a 138 000-tetrahedron element it cuts the iterations (75 to
    53 kinematic, 126 to 72 static) and, on 2 processes, takes the six kinematic cases from 70 s to 26 s
    and the static ones from 110 s to 36 s. More smoothing steps lower the
    iterations less than they cost: the coarse correction sets the rate.

    ``A1`` carries the rigid-body modes as its near null space. PETSc options with the
    prefix ``vitrify_`` override these choices."""
    from petsc4py import PETSc

    solver = PETSc.KSP().create(comm)
    solver.setOptionsPrefix("vitrify_")
    solver.setOperators(A)
    solver.setType("cg")
    pc = solver.getPC()
    pc.setType("mg")
    pc.setMGLevels(2)
    pc.setMGType(PETSc.PC.MGType.MULTIPLICATIVE)
    pc.setMGInterpolation(1, interpolation)
    smoother = pc.getMGSmoother(1)
    smoother.setType("chebyshev")
    smoother.getPC().setType("jacobi")
    smoother.setTolerances(max_it=1)
    coarse = pc.getMGCoarseSolve()
    coarse.setOperators(A1)
    coarse.setType("preonly")
    coarse.getPC().setType("gamg")
    with option_defaults("vitrify_", {"mg_coarse_pc_gamg_threshold": threshold}):
        solver.setFromOptions()
        solver.setTolerances(rtol=rtol, atol=1e-30, max_it=5000)
        solver.setUp()  # the levels' solvers read their options here
    return solver


def blocked(dofs: np.ndarray, owned: int, bs: int = 3) -> np.ndarray:
    """The entries of a blocked vector (``bs`` per node) for the owned nodes among
    ``dofs`` (node indices, local numbering)."""
    dofs = np.asarray(dofs)
    dofs = dofs[dofs < owned]
    return (dofs[:, None] * bs + np.arange(bs)).ravel()


def split_pinches(tets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mesh with each vertex split into one copy per fan of its cells (the cells
    around it connected through faces that contain it): pieces that touch only at a
    vertex or along an edge no longer share nodes. Returns the new cells and, per new
    vertex, the vertex it copies.

    Why: such a touch is a point contact of the meshing, not a load or flow path (as
    for ``face_components``); and FEniCSx finds the nodes that ranks share through the
    faces between them, so a node shared only through a pinch would be two
    disconnected nodes under MPI and one node in serial."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    tets = np.asarray(tets, dtype=np.int64)
    m = len(tets)
    if m == 0:
        return tets.copy(), np.zeros(0, dtype=np.int64)
    # Corners (cell, j) as graph nodes 4c + j; two corners of the same vertex are
    # joined when their cells share a face that contains the vertex.
    local = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    faces = tets[:, local]                                      # (m, 4, 3) vertex ids
    corner = (4 * np.arange(m)[:, None, None] + local[None]).reshape(-1, 3)
    faces = faces.reshape(-1, 3)
    order = np.argsort(faces, axis=1)
    fs = np.take_along_axis(faces, order, axis=1)
    cs = np.take_along_axis(corner, order, axis=1)              # corners in the same vertex order
    srt = np.lexsort(fs.T[::-1])
    fs, cs = fs[srt], cs[srt]
    same = np.flatnonzero(np.all(fs[1:] == fs[:-1], axis=1))
    a, b = cs[same].ravel(), cs[same + 1].ravel()
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(4 * m, 4 * m))
    n, label = connected_components(graph, directed=False)
    # Number the copies in the order of their first corner, so the result does not
    # depend on the graph library's labelling.
    first = np.full(n, 4 * m, dtype=np.int64)
    np.minimum.at(first, label, np.arange(4 * m))
    rank = np.empty(n, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(n)
    new = rank[label]
    vertex = np.empty(n, dtype=np.int64)
    vertex[new] = tets.ravel()
    return new.reshape(m, 4), vertex


# A tetrahedron's edges as pairs of its corners, in the order of the midpoints below.
_EDGE_PAIRS = np.array([(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
# Its eight children (Bey, Computing 55, 271, 1995): corners 0-3, edge midpoints 4-9 in
# _EDGE_PAIRS' order; the inner octahedron is split along one of its three diagonals
# (midpoints 4-9, 5-8 or 6-7), the shortest, which keeps the children best shaped.
_CORNER_CHILDREN = [(0, 4, 5, 6), (4, 1, 7, 8), (5, 7, 2, 9), (6, 8, 9, 3)]
_OCTAHEDRON = {  # diagonal -> its four tetrahedra, around the diagonal's equator
    (4, 9): [(4, 9, 5, 6), (4, 9, 6, 8), (4, 9, 8, 7), (4, 9, 7, 5)],
    (5, 8): [(5, 8, 4, 6), (5, 8, 6, 9), (5, 8, 9, 7), (5, 8, 7, 4)],
    (6, 7): [(6, 7, 4, 5), (6, 7, 5, 9), (6, 7, 9, 8), (6, 7, 8, 4)],
}


def refine_uniform(points: np.ndarray, tets: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every tetrahedron split into eight at its edges' midpoints (shared by the
    tetrahedra around an edge). Returns the points (the old ones first), the cells,
    and per cell the index of the cell it came from.

    Why not FEniCSx's own refinement: it runs on the distributed mesh, where an edge
    that two ranks' cells share without sharing a face gets a midpoint on each rank,
    so the refined problem differed between one process and two. Refining the
    topology before it is distributed gives every rank the same mesh."""
    points = np.asarray(points, dtype=np.float64)
    tets = np.asarray(tets, dtype=np.int64)
    edges = np.sort(tets[:, _EDGE_PAIRS], axis=2).reshape(-1, 2)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mids = len(points) + inverse.reshape(-1, 6)
    nodes = np.hstack([tets, mids])                                  # (m, 10)
    out_points = np.vstack([points, 0.5 * (points[unique[:, 0]] + points[unique[:, 1]])])
    x = out_points[nodes]
    lengths = {d: np.linalg.norm(x[:, d[0]] - x[:, d[1]], axis=1) for d in _OCTAHEDRON}
    choice = np.argmin(np.column_stack([lengths[d] for d in _OCTAHEDRON]), axis=1)
    children = np.empty((len(tets), 8, 4), dtype=np.int64)
    children[:, :4] = nodes[:, np.array(_CORNER_CHILDREN)]
    for k, d in enumerate(_OCTAHEDRON):
        rows = choice == k
        children[rows, 4:] = nodes[rows][:, np.array(_OCTAHEDRON[d])]
    return out_points, children.reshape(-1, 4), np.repeat(np.arange(len(tets)), 8)


class SubMesh:
    """The FEniCSx mesh of the element's cells ``cells`` (indices into ``tets``), on
    the communicator ``comm``: ``mesh``, and ``cell_index`` (per local cell owned by
    this rank, its index into the element's tetrahedra)."""

    def __init__(self, points: np.ndarray, tets: np.ndarray, cells: np.ndarray, comm=None, merge=None):
        import dolfinx
        import ufl

        comm = comm if comm is not None else world()
        self.comm = comm
        cells = np.asarray(cells, dtype=np.int64)
        self.fan = None
        if merge is None:
            topo, vertex = split_pinches(tets[cells])
        else:
            # A periodic element: pinches are found on the torus (the element's points
            # identified with their copies across the faces, ``merge``), and each
            # mesh node keeps its own position; ``fan`` names, per mesh node, the
            # torus node it is a copy of (the periodic unknown).
            corners = tets[cells]
            torus, fan_vertex = split_pinches(merge[corners])
            key = torus.ravel() * len(points) + corners.ravel()
            nodes, inverse = np.unique(key, return_inverse=True)
            topo = inverse.reshape(-1, 4)
            vertex = nodes % len(points)
            self.fan = nodes // len(points)
            self.fan_vertex = fan_vertex  # per torus node, its representative element point
            self.torus_cells = torus  # the cells' corners as torus nodes
        if comm.rank == 0:
            x = np.asarray(points[vertex], dtype=np.float64)
        else:
            topo, x = np.zeros((0, 4), dtype=np.int64), np.zeros((0, 3), dtype=np.float64)
        domain = ufl.Mesh(ufl.VectorElement("Lagrange", ufl.tetrahedron, 1))
        # No ghost cells: the cell and exterior-facet integrals here do not need them
        # (and FEniCSx 0.5's shared-facet ghosting stalls on some of these meshes).
        self.mesh = dolfinx.mesh.create_mesh(comm, topo, x, domain, ghost_mode=dolfinx.mesh.GhostMode.none)
        # The distributed mesh must have the input's vertices, no more: a vertex that
        # two ranks hold and do not recognize as the same one cuts the mesh there
        # (a partition by coordinate bisection did that, 611 vertices too many on a
        # 59 000-cell mesh, and the flow dropped by 29 %). FEniCSx matches the ranks'
        # vertices through the faces between them, which every shared vertex has once
        # the pinches are split. A periodic element's mesh keeps the pinches that are
        # none on the torus, so a vertex there may come out twice; its unknowns are
        # the torus nodes, found from each copy's input index, which join the copies
        # again, so it is not checked.
        expected = comm.bcast(len(np.unique(topo)) if comm.rank == 0 else None, root=0)
        found = self.mesh.topology.index_map(0).size_global
        if merge is None and found != expected:
            raise RuntimeError(f"the mesh distributed over {comm.size} MPI processes has {found} vertices "
                               f"instead of {expected}: run on another number of processes")
        self.vertex = vertex  # per mesh input node, the element's point it copies
        owned = self.mesh.topology.index_map(3).size_local
        self.owned = owned
        self.cell_index = cells[np.asarray(self.mesh.topology.original_cell_index, dtype=np.int64)[:owned]]
        self.n_elements = len(tets)

    def sum(self, value: float) -> float:
        """A sum over ranks (FEniCSx assembles each rank's cells only)."""
        from mpi4py import MPI

        return self.comm.allreduce(float(value), op=MPI.SUM)

    def assemble(self, form) -> float:
        from dolfinx import fem

        return self.sum(fem.assemble_scalar(form))

    def gather_cells(self, values: np.ndarray, fill=np.nan) -> np.ndarray | None:
        """Per-local-cell values (owned cells first, shape (owned, ...)) as an array over
        all the element's tetrahedra on rank 0 (``fill`` where the mesh has no cell);
        None on the other ranks."""
        values = np.asarray(values)[: self.owned]
        parts = self.comm.gather((self.cell_index, values), root=0)
        if self.comm.rank != 0:
            return None
        out = np.full((self.n_elements,) + values.shape[1:], fill, dtype=np.result_type(values.dtype, np.float64)
                      if isinstance(fill, float) else values.dtype)
        for idx, vals in parts:
            out[idx] = vals
        return out
