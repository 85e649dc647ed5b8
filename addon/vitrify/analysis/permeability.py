"""The Darcy permeability of an element's pores by finite elements (FEniCSx): steady
Stokes flow through the pore space under a pressure drop along each axis.

The problem, per axis j, on the pieces of pore space that span the box along j
(``transport.spanning_pieces``; pores closed off from either face carry no flow):

    -mu lap u + grad p = 0,  div u = 0   in the pores,
    u = 0                                 on the pore walls (grain and bond),
    (mu grad u - p I) n = -p0 n           on the faces x_j = lo_j (p0 = dp) and x_j = hi_j (p0 = 0),
    u . n = 0, no tangential traction      on the four other box faces (free slip).

The inlet and outlet are the natural ("do-nothing") condition of this form of the
viscous term, which a fully developed channel flow satisfies exactly. Free slip on the
side faces is a mirror plane: the element is one cell of its own mirrored copies, the
nearest to a wheel's interior a box can be without periodic faces (a no-slip sleeve,
as in a permeameter, would add walls that are not there). Darcy's law for the mean
(superficial) velocity over the whole box, <u>_i = -(K_ij / mu) dp/dx_j, gives one
column of K per axis: K_ij = mu <u_i> L_j / dp, in the square of the mesh's length
unit (um^2 here; 1 um^2 = 1e-12 m^2, about one darcy).

Discretization: Taylor-Hood elements (quadratic velocity, linear pressure), stable for
Stokes and exact for a Poiseuille profile between plates. Solver: MINRES with a
block-diagonal preconditioner (Elman, Silvester & Wathen, Finite Elements and Fast
Iterative Solvers, 2nd ed., 2014, ch. 4): on the velocity block an incomplete Cholesky
factorization per process (block Jacobi; MINRES needs a symmetric positive definite
preconditioner), on the pressure block Jacobi on the mass matrix scaled by 1/mu.
Measured on a 100 um element's pores (319 000 unknowns, one process, rtol 1e-5) with
the velocity block preconditioned by ILU(0): 1118 iterations in 64 s; by PETSc's GAMG:
492 in 91 s; by hypre's BoomerAMG: 215 in 234 s. Multigrid cuts the iterations but not
the time at these sizes. The count is set by the pressure mass matrix, a poor stand-in
for the Schur complement in the pores' narrow throats: a sphere in a box of
well-shaped tetrahedra takes 200.
PETSc options with the prefix ``vitrify_stokes_`` override the choices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import fe
from .transport import spanning_pieces

PREFIX = "vitrify_stokes_"
# MINRES's default relative residual: on the 100 um test element's pores (319 000
# unknowns) 1e-4 gives the diagonal of K to 1.2e-4 of the 1e-5 answer (itself within
# about 1e-4 of the 1e-8 one) and the off-diagonal terms to 1e-3 of themselves, in
# 56 % of the iterations (1549 against 2771 for the three axes): far below the
# discretization's change per halving of the tetrahedron volume (3-5 %).
RTOL = 1e-4


@dataclass
class Flow:
    """The flow under a pressure gradient along ``axis``."""

    axis: int
    k: np.ndarray            # (3,): K_i,axis for i = x, y, z (mesh length unit squared)
    cells: int               # pore cells in the problem (the pieces spanning the axis)
    unknowns: int            # velocity and pressure unknowns
    iterations: int


def permeability(points, tets, pore, box, axes=(0, 1, 2), rtol: float = RTOL, comm=None, refine: int = 0,
                 progress=None) -> list[Flow]:
    """The flow along each of ``axes`` through the cells ``pore`` (a mask over
    ``tets``) of the box ``box`` = (lo, hi) filled by the mesh; K = 0 (and no cells)
    along an axis the pores do not span. ``refine``: uniform refinements of the pore
    mesh (each splits every tetrahedron into eight; the geometry stays the same), for
    a check of the discretization. ``progress(axis)`` before each solve.

    ``rtol`` is MINRES's relative residual in the preconditioned norm (``RTOL``)."""
    with fe.quiet_compiler():
        points = np.asarray(points, dtype=np.float64)
        tets = np.asarray(tets, dtype=np.int64)
        lo, hi = np.asarray(box[0], float), np.asarray(box[1], float)
        tol = 1e-9 * float(np.max(hi - lo))
        cells_all = np.flatnonzero(np.asarray(pore, dtype=bool))
        out, meshes = [], []
        for axis in axes:
            cells = spanning_pieces(points, tets, cells_all, (lo, hi), axis, tol)
            if len(cells) == 0:
                out.append(Flow(axis, np.zeros(3), 0, 0, 0))
                continue
            sub = next((m for c, m in meshes if np.array_equal(c, cells)), None)
            if sub is None:
                sub = fe.SubMesh(points, tets, cells, comm)
                meshes.append((cells, sub))
            if progress is not None:
                progress(axis)
            out.append(_stokes(sub, lo, hi, axis, tol, rtol, refine))
        return out


def _stokes(sub, lo, hi, axis, tol, rtol, refine=0) -> Flow:
    from petsc4py import PETSc

    import dolfinx
    import ufl
    from dolfinx import fem
    from dolfinx.fem import petsc as fem_petsc

    msh = sub.mesh
    tdim = msh.topology.dim
    for _ in range(refine):
        msh.topology.create_entities(1)
        msh = dolfinx.mesh.refine(msh, redistribute=False)
    length, volume = float(hi[axis] - lo[axis]), float(np.prod(hi - lo))
    mu, dp = 1.0, length  # a unit mean gradient: K_i,axis = <u_i>
    V = fem.FunctionSpace(msh, ufl.VectorElement("Lagrange", msh.ufl_cell(), 2))
    Q = fem.FunctionSpace(msh, ("Lagrange", 1))
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    p, q = ufl.TrialFunction(Q), ufl.TestFunction(Q)

    # Facets: the walls are the pore region's exterior facets off the box faces.
    msh.topology.create_connectivity(tdim - 1, tdim)
    exterior = dolfinx.mesh.exterior_facet_indices(msh.topology)
    mid = dolfinx.mesh.compute_midpoints(msh, tdim - 1, exterior).T
    inlet = fe.on_plane(mid, axis, lo[axis], tol)
    outlet = fe.on_plane(mid, axis, hi[axis], tol)
    sides = [(k, fe.on_plane(mid, k, lo[k], tol) | fe.on_plane(mid, k, hi[k], tol)) for k in range(3) if k != axis]
    wall = ~(inlet | outlet | sides[0][1] | sides[1][1])
    order = np.argsort(exterior[inlet].tolist() + exterior[outlet].tolist())
    marked = np.concatenate([exterior[inlet], exterior[outlet]])[order].astype(np.int32)
    values = np.concatenate([np.full(inlet.sum(), 1, np.int32), np.full(outlet.sum(), 2, np.int32)])[order]
    tags = dolfinx.mesh.meshtags(msh, tdim - 1, marked, values)
    ds = ufl.Measure("ds", domain=msh, subdomain_data=tags)
    n = ufl.FacetNormal(msh)

    zero_v = fem.Function(V)
    bcs = [fem.dirichletbc(zero_v, fem.locate_dofs_topological(V, tdim - 1, exterior[wall]))]
    for k, on_side in sides:  # free slip: the normal component only
        Vk, _ = V.sub(k).collapse()
        zero_k = fem.Function(Vk)
        dofs = fem.locate_dofs_topological((V.sub(k), Vk), tdim - 1, exterior[on_side])
        bcs.append(fem.dirichletbc(zero_k, dofs, V.sub(k)))

    a = [[fem.form(mu * ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx), fem.form(-p * ufl.div(v) * ufl.dx)],
         [fem.form(-q * ufl.div(u) * ufl.dx), None]]
    mass = fem.form(p * q / mu * ufl.dx)
    L = [fem.form(-fem.Constant(msh, dp) * ufl.inner(n, v) * ds(1)),
         fem.form(fem.Constant(msh, 0.0) * q * ufl.dx)]

    A = fem_petsc.assemble_matrix_block(a, bcs=bcs)
    A.assemble()
    # The preconditioner's blocks are A's velocity block and the pressure mass matrix,
    # which takes the empty pressure block's place after setup: A is not assembled a
    # second time as a preconditioning matrix.
    M = fem_petsc.assemble_matrix(mass)
    M.assemble()
    b = fem_petsc.assemble_vector_block(L, a, bcs=bcs)

    solver = PETSc.KSP().create(sub.comm)
    solver.setOptionsPrefix(PREFIX)
    solver.setOperators(A, A)
    solver.setTolerances(rtol=rtol, atol=1e-30, max_it=20000)
    pc = solver.getPC()
    pc.setType("fieldsplit")
    nu = V.dofmap.index_map.size_local * V.dofmap.index_map_bs
    npr = Q.dofmap.index_map.size_local
    start = A.getOwnershipRange()[0]
    is_u = PETSc.IS().createStride(nu, start, 1, comm=sub.comm)
    is_u.setBlockSize(3)  # nodal 3x3 blocks, for a multigrid chosen through the options
    is_p = PETSc.IS().createStride(npr, start + nu, 1, comm=sub.comm)
    pc.setFieldSplitIS(("u", is_u), ("p", is_p))
    # Defaults for the splits, each overridable through PETSc's options database
    # (prefix vitrify_stokes_, e.g. in PETSC_OPTIONS) and set for this solver only.
    solver.setType("minres")
    pc.setFieldSplitType(PETSc.PC.CompositeType.ADDITIVE)
    defaults = {"fieldsplit_u_ksp_type": "preonly", "fieldsplit_u_pc_type": "bjacobi",
                "fieldsplit_u_sub_pc_type": "icc",
                "fieldsplit_p_ksp_type": "preonly", "fieldsplit_p_pc_type": "jacobi"}
    with fe.option_defaults(PREFIX, defaults):
        solver.setFromOptions()
        solver.setUp()  # the splits' solvers are made, and read their options, here
        ksp_u, ksp_p = pc.getFieldSplitSubKSP()
        ksp_p.setOperators(M, M)
        ksp_u.setUp()  # and block Jacobi's own solvers (the sub_ options) here

    x = A.createVecRight()
    solver.solve(b, x)
    uh = fem.Function(V)  # the velocity; K needs nothing of the pressure
    xa = x.getArray(readonly=True)
    uh.x.array[:nu] = xa[:nu]
    if solver.getConvergedReason() <= 0:
        raise RuntimeError(f"Stokes flow along {'xyz'[axis]}: the solver did not converge "
                           f"(reason {solver.getConvergedReason()})")
    uh.x.scatter_forward()
    mean = np.array([sub.assemble(fem.form(uh[i] * ufl.dx)) for i in range(3)]) / volume
    unknowns = (V.dofmap.index_map.size_global * V.dofmap.index_map_bs + Q.dofmap.index_map.size_global)
    return Flow(axis, mu * mean * length / dp, int(sub.sum(sub.owned)), int(unknowns),
                int(solver.getIterationNumber()))
