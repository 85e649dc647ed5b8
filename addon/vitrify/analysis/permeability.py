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
Iterative Solvers, 2nd ed., 2014, ch. 4): on each velocity component an incomplete
Cholesky factorization per process (block Jacobi; MINRES needs a symmetric positive
definite preconditioner), on the pressure Jacobi on the mass matrix scaled by 1/mu.
The system is assembled per velocity component with the fixed unknowns removed
(``_Operators``). What sets the iteration count: on the paper's element, the velocity
solved almost exactly inside each step takes a third of the iterations; the rest is
the pressure mass matrix, a poor stand-in for the Schur complement in the pores'
narrow throats (a sphere in a box of well-shaped tetrahedra takes 200). Multigrid on
the velocity (GAMG, BoomerAMG, or a p-multigrid through linear elements, which has
no unknowns in a throat one tetrahedron wide) cut the iterations less than it cost.
PETSc options with the prefix ``vitrify_stokes_`` override the choices (splits ``u0``,
``u1``, ``u2`` and ``p``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import fe
from .transport import spanning_pieces

PREFIX = "vitrify_stokes_"
# MINRES's default relative residual: on the 100 um test element's pores (319 000
# unknowns with the fixed ones) 1e-4 gives the diagonal of K to 1.2e-4 of the 1e-5 answer (itself within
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
    unknowns: int            # the solved system's: free velocity unknowns and the pressure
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
        pieces = [spanning_pieces(points, tets, cells_all, (lo, hi), axis, tol) for axis in axes]
        out = [Flow(axis, np.zeros(3), 0, 0, 0) if len(cells) == 0 else None for axis, cells in zip(axes, pieces)]
        for i in range(len(axes)):
            if out[i] is not None:
                continue
            # The axes whose spanning pieces are the same share one set of operators,
            # which is let go before the next set is made.
            if progress is not None:
                progress(axes[i])
            sub_points, sub_tets = points, tets[pieces[i]]
            for _ in range(refine):
                sub_points, sub_tets, _ = fe.refine_uniform(sub_points, sub_tets)
            sub = fe.SubMesh(sub_points, sub_tets, np.arange(len(sub_tets)), comm)
            ops = _Operators(sub, lo, hi, tol, len(pieces[i]))
            for j in range(i, len(axes)):
                if out[j] is None and np.array_equal(pieces[j], pieces[i]):
                    if progress is not None and j > i:
                        progress(axes[j])
                    out[j] = ops.flow(axes[j], rtol)
            del ops
        return out


@dataclass
class _Free:
    """One velocity component's unknowns that are not fixed, on this rank."""

    index_set: object   # PETSc IS of their global indices
    owned: np.ndarray   # their local indices (all owned)


class _Operators:
    """The Stokes problem's pieces that do not depend on the axis, on one pore mesh,
    all without boundary conditions: the P2 Laplacian of one velocity component (the
    same for the three), the divergence coupling per component, the pressure mass
    matrix, and the integral of each velocity basis function (for the mean velocity).

    Why per component: the viscous term mu grad u : grad v does not couple the
    components, and assembling it on a vector space stores every node pair as a full
    3x3 block, two thirds of it zeros that each matrix product and each incomplete
    factorization would read (on the paper's element 77 % of the assembled block
    system was zeros). The axis enters only through which unknowns are fixed (walls,
    and the normal component on the side faces), and those are removed from the
    system (``flow``) rather than kept as identity rows."""

    def __init__(self, sub, lo, hi, tol, cells):
        from petsc4py import PETSc

        import dolfinx
        import ufl
        from dolfinx import fem
        from dolfinx.fem import petsc as fem_petsc

        msh = sub.mesh
        tdim = msh.topology.dim
        self.sub, self.lo, self.hi, self.mu = sub, lo, hi, 1.0
        self.cells = cells  # the element's tetrahedra in the problem (before any refinement)
        S = fem.FunctionSpace(msh, ("Lagrange", 2))  # one velocity component
        Q = fem.FunctionSpace(msh, ("Lagrange", 1))
        self.S, self.Q = S, Q
        u, v = ufl.TrialFunction(S), ufl.TestFunction(S)
        p, q = ufl.TrialFunction(Q), ufl.TestFunction(Q)

        msh.topology.create_connectivity(tdim - 1, tdim)
        exterior = dolfinx.mesh.exterior_facet_indices(msh.topology)
        mid = dolfinx.mesh.compute_midpoints(msh, tdim - 1, exterior).T
        # The facets on each box face; the walls are the exterior facets on none.
        self.faces = [(fe.on_plane(mid, k, lo[k], tol), fe.on_plane(mid, k, hi[k], tol)) for k in range(3)]
        on_face = np.zeros(len(exterior), dtype=bool)
        for low, high in self.faces:
            on_face |= low | high
        self.exterior, self.tdim = exterior, tdim
        self.wall_dofs = fem.locate_dofs_topological(S, tdim - 1, exterior[~on_face])

        mu = self.mu
        self.laplacian = fem_petsc.assemble_matrix(fem.form(mu * ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx))
        self.laplacian.assemble()
        self.grad, self.div = [], []  # -p d(v_c)/dx_c (rows: velocity) and its transpose
        for c in range(3):
            g = fem_petsc.assemble_matrix(fem.form(-p * v.dx(c) * ufl.dx))
            g.assemble()
            d = fem_petsc.assemble_matrix(fem.form(-q * u.dx(c) * ufl.dx))
            d.assemble()
            self.grad.append(g)
            self.div.append(d)
        self.mass = fem_petsc.assemble_matrix(fem.form(p * q / mu * ufl.dx))
        self.mass.assemble()
        w = fem_petsc.assemble_vector(fem.form(v * ufl.dx))  # the integral of each basis function
        w.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        self.weights = w
        self.v, self.n, self.msh = v, ufl.FacetNormal(msh), msh

    def _free(self, fixed_local):
        """The owned unknowns of one velocity component that are not fixed. The fixed
        ones are marked at their owners through a vector's assembly, so the result
        does not depend on whether every rank that owns a wall node also sees a wall
        facet at it (FEniCSx's search shares them too)."""
        from petsc4py import PETSc

        imap = self.S.dofmap.index_map
        mark = self.weights.duplicate()
        mark.set(0.0)
        mark.setValues(imap.local_to_global(np.asarray(fixed_local, dtype=np.int32)).astype(PETSc.IntType),
                       np.ones(len(fixed_local)), addv=PETSc.InsertMode.INSERT_VALUES)
        mark.assemble()
        owned = np.flatnonzero(mark.getArray(readonly=True) == 0.0)
        start = imap.local_range[0]
        return _Free(PETSc.IS().createGeneral((start + owned).astype(PETSc.IntType), comm=self.sub.comm), owned)

    def flow(self, axis: int, rtol: float) -> Flow:
        from petsc4py import PETSc

        import dolfinx
        import ufl
        from dolfinx import fem
        from dolfinx.fem import petsc as fem_petsc

        sub, lo, hi, mu = self.sub, self.lo, self.hi, self.mu
        length, volume = float(hi[axis] - lo[axis]), float(np.prod(hi - lo))
        dp = length  # a unit mean gradient: K_i,axis = <u_i>
        comm = sub.comm
        # Per component: fixed on the walls, and on the side faces normal to it (free
        # slip); the inlet and outlet faces carry the natural condition.
        free = []
        for c in range(3):
            fixed = [self.wall_dofs]
            if c != axis:
                side = self.faces[c][0] | self.faces[c][1]
                fixed.append(fem.locate_dofs_topological(self.S, self.tdim - 1, self.exterior[side]))
            free.append(self._free(np.unique(np.concatenate(fixed))))
        pressure = PETSc.IS().createStride(self.Q.dofmap.index_map.size_local,
                                           self.Q.dofmap.index_map.local_range[0], 1, comm=comm)

        # The system on the free unknowns: [[L_c, 0, 0, G_c], ..., [D_0, D_1, D_2, 0]].
        lap = [self.laplacian.createSubMatrix(f.index_set, f.index_set) for f in free]
        grad = [self.grad[c].createSubMatrix(free[c].index_set, pressure) for c in range(3)]
        div = [self.div[c].createSubMatrix(pressure, free[c].index_set) for c in range(3)]
        blocks = [[lap[0], None, None, grad[0]], [None, lap[1], None, grad[1]],
                  [None, None, lap[2], grad[2]], [div[0], div[1], div[2], None]]
        A = PETSc.Mat().createNest(blocks, comm=comm)
        A.assemble()
        # The preconditioner: the velocity blocks and the pressure mass matrix scaled
        # by 1/mu (a spectral stand-in for the Schur complement), block-diagonally.
        P = PETSc.Mat().createNest([[lap[0], None, None, None], [None, lap[1], None, None],
                                    [None, None, lap[2], None], [None, None, None, self.mass]], comm=comm)
        P.assemble()

        # The pressure drop: the traction -p0 n on the inlet face x_axis = lo.
        tags = dolfinx.mesh.meshtags(self.msh, self.tdim - 1, np.sort(self.exterior[self.faces[axis][0]]).astype(np.int32),
                                     np.ones(int(self.faces[axis][0].sum()), dtype=np.int32))
        ds = ufl.Measure("ds", domain=self.msh, subdomain_data=tags)
        x, b = A.createVecs()  # plain vectors; the nest's index sets name the blocks in them
        b.set(0.0)
        rows, _ = A.getNestISs()
        for c in range(3):
            bc = fem_petsc.assemble_vector(fem.form(-fem.Constant(self.msh, dp) * self.n[c] * self.v * ds(1)))
            bc.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            part = b.getSubVector(rows[c])
            part.setArray(bc.getArray(readonly=True)[free[c].owned])
            b.restoreSubVector(rows[c], part)

        solver = PETSc.KSP().create(comm)
        solver.setOptionsPrefix(PREFIX)
        solver.setOperators(A, P)
        solver.setTolerances(rtol=rtol, atol=1e-30, max_it=20000)
        solver.setType("minres")
        pc = solver.getPC()
        pc.setType("fieldsplit")
        pc.setFieldSplitIS(*[(name, rows[i]) for i, name in enumerate(("u0", "u1", "u2", "p"))])
        pc.setFieldSplitType(PETSc.PC.CompositeType.ADDITIVE)
        # Defaults for the splits, each overridable through PETSc's options database
        # (prefix vitrify_stokes_, e.g. in PETSC_OPTIONS) and set for this solver only.
        defaults = {"fieldsplit_p_ksp_type": "preonly", "fieldsplit_p_pc_type": "jacobi"}
        for name in ("u0", "u1", "u2"):
            defaults.update({f"fieldsplit_{name}_ksp_type": "preonly", f"fieldsplit_{name}_pc_type": "bjacobi",
                             f"fieldsplit_{name}_sub_pc_type": "icc"})
        with fe.option_defaults(PREFIX, defaults):
            solver.setFromOptions()
            solver.setUp()  # the splits' solvers are made, and read their options, here
            for ksp in pc.getFieldSplitSubKSP():
                ksp.setUp()  # and block Jacobi's own solvers (the sub_ options) here
        solver.solve(b, x)
        if solver.getConvergedReason() <= 0:
            raise RuntimeError(f"Stokes flow along {'xyz'[axis]}: the solver did not converge "
                               f"(reason {solver.getConvergedReason()})")
        # The mean velocity: the integral of each component is the dot product of its
        # free values with the basis functions' integrals (K needs nothing of the pressure).
        weights = self.weights.getArray(readonly=True)
        mean = np.zeros(3)
        for c in range(3):
            part = x.getSubVector(rows[c])
            mean[c] = sub.sum(np.dot(weights[free[c].owned], part.getArray(readonly=True))) / volume
            x.restoreSubVector(rows[c], part)
        unknowns = sum(f.index_set.getSize() for f in free) + pressure.getSize()
        return Flow(axis, mu * mean * length / dp, int(self.cells), int(unknowns),
                    int(solver.getIterationNumber()))

