"""Effective elasticity of an element by finite elements (FEniCSx): the 6x6 stiffness
of the element's tetrahedral mesh from six load cases, with kinematic or static
uniform boundary conditions, and its isotropic estimates.

The solid is the grain and bond cells (pores are void: they carry nothing); each
phase is isotropic linear elastic (E, nu). Linear (or quadratic) Lagrange elements on
the element's own tetrahedra; conjugate gradients with algebraic multigrid (PETSc
GAMG, the rigid body modes as its near null space; for quadratic elements through a
p-multigrid level, ``fe.cg_p_multigrid``).

- **Kinematic** (KUBC): u = eps . x on the box faces, one case per unit strain;
  ``C[:, k]`` is the volume average of the stress over the box (pores count as zero
  stress). An upper bound of the element's stiffness (Huet, J. Mech. Phys. Solids 38,
  813, 1990; Hazanov & Huet, J. Mech. Phys. Solids 42, 1995, 1994).
- **Static** (SUBC): traction sigma . n on the solid's part of the box faces, one
  case per unit stress; ``C`` maps the box's mean strain (from the faces'
  displacements) to its mean stress (the volume average, pores at zero): a lower
  bound where the faces are all solid. On a porous box the prescribed tractions need
  not balance (more solid on one face than on the opposite one); their unbalanced
  part is projected out of the load vector along the rigid-body modes (a
  self-equilibrated load is left; the projection is in the nodal inner product, so
  the removed part is spread by node, not as a uniform body force), and a face's
  pore parts are taken to move as its solid parts do on average, after the
  solution's mean rotation is removed.

Cells of solid that no load reaches (a grain held by nothing, or, with static
conditions, any piece but the one that touches the box faces most) are left out and
reported: they would make the problem singular and carry no load.

Voigt notation throughout: (11, 22, 33, 23, 13, 12), engineering shear strains.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from . import fe

VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))
BOUNDARIES = ("kinematic", "static", "periodic")


@dataclass
class Stiffness:
    """An element's effective stiffness by one kind of boundary conditions."""

    boundary: str                  # "kinematic" or "static"
    C: np.ndarray                  # (6, 6), the moduli's unit (GPa when E is in GPa)
    solid_cells: int               # cells in the problem
    dropped_cells: int             # solid cells left out (no load reaches them)
    iterations: list = field(default_factory=list)  # CG iterations per load case
    cell_stress: np.ndarray | None = None  # (M, 6) under a unit uniaxial mean stress, if asked
    load_stress: dict = field(default_factory=dict)  # name -> (mean stress (6,), cell stress (M, 6))

    def isotropic(self) -> dict:
        return isotropic_estimates(self.C)


def isotropic_estimates(C: np.ndarray) -> dict:
    """Voigt, Reuss and Hill averages of a stiffness (bulk K, shear G) and the Hill E
    and nu, with the universal anisotropy index A^U = 5 G_V/G_R + K_V/K_R - 6 (0 for an
    isotropic stiffness; Ranganathan & Ostoja-Starzewski, Phys. Rev. Lett. 101,
    055504, 2008)."""
    C = np.asarray(C, dtype=float)
    S = np.linalg.inv(C)
    kv = (C[0, 0] + C[1, 1] + C[2, 2] + 2 * (C[0, 1] + C[0, 2] + C[1, 2])) / 9
    gv = (C[0, 0] + C[1, 1] + C[2, 2] - (C[0, 1] + C[0, 2] + C[1, 2]) + 3 * (C[3, 3] + C[4, 4] + C[5, 5])) / 15
    kr = 1 / (S[0, 0] + S[1, 1] + S[2, 2] + 2 * (S[0, 1] + S[0, 2] + S[1, 2]))
    gr = 15 / (4 * (S[0, 0] + S[1, 1] + S[2, 2]) - 4 * (S[0, 1] + S[0, 2] + S[1, 2]) + 3 * (S[3, 3] + S[4, 4] + S[5, 5]))
    k, g = (kv + kr) / 2, (gv + gr) / 2
    return {"K_voigt": kv, "G_voigt": gv, "K_reuss": kr, "G_reuss": gr, "K": k, "G": g,
            "E": 9 * k * g / (3 * k + g), "nu": (3 * k - 2 * g) / (2 * (3 * k + g)),
            "anisotropy_index": 5 * gv / gr + kv / kr - 6}


def isotropic_stiffness(E: float, nu: float) -> np.ndarray:
    """The 6x6 stiffness of an isotropic material."""
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    C = np.zeros((6, 6))
    C[:3, :3] = lam
    C[range(3), range(3)] += 2 * mu
    C[range(3, 6), range(3, 6)] = mu
    return C


def hashin_shtrikman(fractions, moduli) -> dict:
    """Hashin-Shtrikman bounds on the bulk and shear moduli of an isotropic mixture of
    isotropic phases (fractions summing to 1; moduli (E, nu), void as (0, 0)), in
    Walpole's form (J. Mech. Phys. Solids 14, 151, 1966; Berryman, Rock Physics
    Handbook, 1995): K = Lambda(G_ext), G = Gamma(zeta(K_ext, G_ext)), with
    Lambda(z) = [sum f_i / (K_i + 4z/3)]^-1 - 4z/3, Gamma(z) = [sum f_i / (G_i + z)]^-1 - z,
    zeta(K, G) = G (9K + 8G) / (6 (K + 2G)); upper with the stiffest phase's moduli,
    lower with the softest's (0 with a void)."""
    f = np.asarray(fractions, dtype=float)
    K = np.array([E / (3 * (1 - 2 * nu)) if E else 0.0 for E, nu in moduli])
    G = np.array([E / (2 * (1 + nu)) if E else 0.0 for E, nu in moduli])

    def lam(z):
        with np.errstate(divide="ignore"):
            terms = np.where(f > 0, f / (K + 4 * z / 3), 0.0)
        return 1 / terms.sum() - 4 * z / 3 if np.all(np.isfinite(terms)) else 0.0

    def gam(z):
        with np.errstate(divide="ignore"):
            terms = np.where(f > 0, f / (G + z), 0.0)
        return 1 / terms.sum() - z if np.all(np.isfinite(terms)) else 0.0

    def zeta(k, g):
        return g * (9 * k + 8 * g) / (6 * (k + 2 * g)) if k + 2 * g > 0 else 0.0

    present = f > 0
    kmax, gmax, kmin, gmin = K[present].max(), G[present].max(), K[present].min(), G[present].min()
    out = {"K_upper": lam(gmax), "G_upper": gam(zeta(kmax, gmax)),
           "K_lower": lam(gmin) if gmin > 0 else 0.0, "G_lower": gam(zeta(kmin, gmin)) if gmin > 0 else 0.0}
    for side in ("upper", "lower"):
        k, g = out[f"K_{side}"], out[f"G_{side}"]
        out[f"E_{side}"] = 9 * k * g / (3 * k + g) if 3 * k + g > 0 else 0.0
    return out


def _kept_cells(points, tets, phase, box, boundary, tol):
    """The solid cells in the problem: the pieces (connected through faces) that reach
    the box faces; with static conditions only the piece that reaches them most."""
    lo, hi = box
    solid = np.flatnonzero(phase >= 0)
    comp = fe.face_components(tets[solid])
    on_face = fe.faces_on(points, tets[solid], fe.on_box(points.T, lo, hi, tol))
    touches = np.bincount(comp[on_face], minlength=comp.max() + 1 if len(comp) else 0)
    if not touches.any():
        raise InputError(f"--boundary {boundary}: no solid reaches the box faces, so the element carries no load")
    keep = touches > 0 if boundary == "kinematic" else (np.arange(len(touches)) == int(np.argmax(touches)))
    return solid, solid[keep[comp]]


def _kept_cells_periodic(tets, phase, merge):
    """A periodic element's solid cells in the problem: the largest piece connected
    through faces on the torus (the others float: nothing holds them)."""
    solid = np.flatnonzero(phase >= 0)
    if len(solid) == 0:
        raise InputError("--boundary periodic: the element has no solid, so it carries no load")
    comp = fe.face_components(merge[tets[solid]])
    return solid, solid[comp == int(np.argmax(np.bincount(comp)))]


def effective_stiffness(points, tets, phase, moduli, box, boundary: str = "kinematic", rtol: float = 1e-9,
                        progress=None, stress_axis: int | None = None, comm=None, degree: int = 1,
                        loads: dict | None = None) -> Stiffness:
    """The stiffness of the box ``box`` = (lo, hi) filled by the mesh (``points`` (N, 3),
    ``tets`` (M, 4)), each cell of phase ``phase[i]`` (an index into ``moduli``, a
    list of (E, nu); negative for void). ``progress(case, of)`` after each load case.

    With ``stress_axis`` (0, 1 or 2), also the stress in every cell under a uniaxial
    mean stress of 1 along that axis (the load cases combined so that the box's mean
    stress is exactly that): ``Stiffness.cell_stress``, (M, 6) in Voigt order, NaN in
    cells outside the problem (pores, dropped pieces); on rank 0 only under MPI.
    ``loads``: more mean stresses, by name, each a function of the stiffness C (a
    load that depends on the element's own moduli, as the spin's does) returning the
    mean stress (6,) in Voigt order; their cell stresses in ``Stiffness.load_stress``.

    ``degree`` 2 uses quadratic elements on the same tetrahedra (about seven times the
    unknowns): linear ones lock in the bond's thin necks, and overestimate E."""
    if boundary not in BOUNDARIES:
        raise ValueError(f"boundary: must be one of {', '.join(BOUNDARIES)}, got {boundary!r}")
    with fe.quiet_compiler():
        return _effective_stiffness(points, tets, phase, moduli, box, boundary, rtol, progress, stress_axis, comm,
                                    degree, loads or {})


def _effective_stiffness(points, tets, phase, moduli, box, boundary, rtol, progress, stress_axis, comm,
                         degree, loads) -> Stiffness:
    from petsc4py import PETSc

    import dolfinx
    import ufl
    from dolfinx import fem
    from dolfinx.fem import petsc as fem_petsc

    points = np.asarray(points, dtype=np.float64)
    tets = np.asarray(tets, dtype=np.int64)
    phase = np.asarray(phase, dtype=np.int64)
    lo, hi = np.asarray(box[0], float), np.asarray(box[1], float)
    size = float(np.max(hi - lo))
    tol = 1e-9 * size
    volume = float(np.prod(hi - lo))
    centre = (lo + hi) / 2

    if boundary == "periodic":
        merge = fe.periodic_merge(points, (lo, hi))
        solid, kept = _kept_cells_periodic(tets, phase, merge)
        sub = fe.SubMesh(points, tets, kept, comm, merge=merge)
    else:
        solid, kept = _kept_cells(points, tets, phase, (lo, hi), boundary, tol)
        sub = fe.SubMesh(points, tets, kept, comm)
    msh = sub.mesh
    cell_phase = phase[sub.cell_index]
    Q = fem.FunctionSpace(msh, ("DG", 0))
    lam, mu = fem.Function(Q), fem.Function(Q)
    E = np.array([m[0] for m in moduli], dtype=float)
    nu = np.array([m[1] for m in moduli], dtype=float)
    # Owned cells here; ghost cells (none with the default partition) from their owners.
    lam.x.array[:sub.owned] = (E * nu / ((1 + nu) * (1 - 2 * nu)))[cell_phase]
    mu.x.array[:sub.owned] = (E / (2 * (1 + nu)))[cell_phase]
    lam.x.scatter_forward()
    mu.x.scatter_forward()

    if degree not in (1, 2):
        raise ValueError(f"degree: must be 1 or 2, got {degree!r}")
    V = fem.VectorFunctionSpace(msh, ("Lagrange", degree))
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)

    def eps(w):
        return ufl.sym(ufl.grad(w))

    def sigma(w):
        return 2 * mu * eps(w) + lam * ufl.tr(eps(w)) * ufl.Identity(3)

    a = fem.form(ufl.inner(sigma(u), eps(v)) * ufl.dx)
    zero_form = fem.form(ufl.inner(fem.Constant(msh, np.zeros(3)), v) * ufl.dx)

    # Rigid-body modes: GAMG's near null space, and with static conditions the null
    # space itself.
    def rigid_modes(V=V, zero_form=zero_form):
        coords = V.tabulate_dof_coordinates()[:, :3]
        n = V.dofmap.index_map.size_local
        basis = []
        c = coords[:n] - centre
        for k in range(6):
            vec = np.zeros((n, 3))
            if k < 3:
                vec[:, k] = 1.0
            else:
                i, j = [(1, 2), (0, 2), (0, 1)][k - 3]
                vec[:, i], vec[:, j] = -c[:, j], c[:, i]
            pv = fem_petsc.create_vector(zero_form)
            pv.array[:] = vec.ravel()
            basis.append(pv)
        dolfinx.la.orthonormalize(basis)
        return PETSc.NullSpace().create(vectors=basis, comm=sub.comm)

    modes = rigid_modes()
    bcs = []
    if boundary == "kinematic":
        boundary_dofs = fem.locate_dofs_geometrical(V, lambda p: fe.on_box(p, lo, hi, tol))
        ud = fem.Function(V)
        bcs = [fem.dirichletbc(ud, boundary_dofs)]
    else:
        # The six box faces, tagged 1-6 (x lo, x hi, y lo, ...).
        found, values = [], []
        for k in range(3):
            for side, plane in enumerate((lo[k], hi[k])):
                f = dolfinx.mesh.locate_entities_boundary(msh, 2, lambda p, k=k, c=plane: fe.on_plane(p, k, c, tol))
                found.append(f)
                values.append(np.full(len(f), 2 * k + side + 1, dtype=np.int32))
        facets = np.concatenate(found)
        order = np.argsort(facets)
        tags = dolfinx.mesh.meshtags(msh, 2, facets[order], np.concatenate(values)[order])
        ds = ufl.Measure("ds", domain=msh, subdomain_data=tags)
        load = fem.Constant(msh, np.zeros((3, 3)))
        n_out = ufl.FacetNormal(msh)
        L_form = fem.form(sum(ufl.inner(ufl.dot(load, n_out), v) * ds(t) for t in range(1, 7)))
        face_area = [float(np.prod(np.delete(hi - lo, k))) for k in range(3) for _ in (0, 1)]
        solid_area = [sub.assemble(fem.form(fem.Constant(msh, 1.0) * ds(t))) for t in range(1, 7)]
        if min(solid_area) <= 0:
            raise InputError("--boundary static: a box face has no solid on it (use kinematic conditions)")
    A = fem_petsc.assemble_matrix(a, bcs=bcs)
    A.assemble()
    if boundary == "periodic":
        # u = eps . x + w with w periodic: w = P w_r, where P copies each torus node's
        # unknowns to all its mesh nodes (the node-for-node matching faces), and
        # P^T A P w_r = -P^T A (eps . x). The reduced operator's null space is the
        # three translations (rotations are not periodic).
        P, translations, near = _restriction(V, sub, points, (lo, hi))
        A_full, A = A, A.PtAP(P)
        A.setBlockSize(3)  # a node's three unknowns together, for GAMG's aggregation
        A.setNullSpace(translations)
        A.setNearNullSpace(near)
    else:
        A.setNearNullSpace(modes)
        if boundary == "static":
            A.setNullSpace(modes)
    threshold = 0.0 if boundary == "kinematic" else 0.01
    if degree == 1:
        solver = fe.cg_amg(A, sub.comm, rtol, threshold=threshold)
    else:
        coarse = _linear_level(V, sub, sigma, eps, boundary, (lo, hi), tol, rigid_modes, points,
                               P if boundary == "periodic" else None)
        solver = fe.cg_p_multigrid(A, *coarse, sub.comm, rtol, threshold=threshold)

    solutions, iterations = [], []
    for k, (i, j) in enumerate(VOIGT):
        unit = np.zeros((3, 3))
        if boundary == "kinematic":
            unit[i, j] = unit[j, i] = 1.0 if i == j else 0.5  # engineering shear strain 1
            ud.interpolate(lambda p, e=unit: e @ p[:3])
            b = fem_petsc.create_vector(zero_form)
            with b.localForm() as bl:
                bl.set(0.0)
            fem_petsc.apply_lifting(b, [a], bcs=[bcs])
            b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            fem_petsc.set_bc(b, bcs)
        elif boundary == "static":
            unit[i, j] = unit[j, i] = 1.0
            load.value[:] = unit
            b = fem_petsc.assemble_vector(L_form)
            b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            modes.remove(b)  # the unbalanced part of the tractions (see the module docstring)
        else:
            unit[i, j] = unit[j, i] = 1.0 if i == j else 0.5
            affine = fem.Function(V)
            affine.interpolate(lambda p, e=unit: e @ p[:3])
            full = A_full.createVecLeft()
            A_full.mult(affine.vector, full)
            full.scale(-1.0)
            b = P.createVecRight()
            P.multTranspose(full, b)
            translations.remove(b)
        w = fem.Function(V)
        if boundary == "periodic":
            reduced = A.createVecRight()
            solver.solve(b, reduced)
            P.mult(reduced, w.vector)
            w.vector.axpy(1.0, affine.vector)
        else:
            solver.solve(b, w.vector)
        w.x.scatter_forward()
        if solver.getConvergedReason() <= 0:
            raise RuntimeError(f"elasticity: the solver did not converge in load case {k + 1} "
                               f"(reason {solver.getConvergedReason()})")
        iterations.append(int(solver.getIterationNumber()))
        solutions.append(w)
        if progress is not None:
            progress(k + 1, 6)

    # The averages' forms compiled once, on one function the solutions are copied into.
    w_all = fem.Function(V)
    sw = sigma(w_all)
    stress_forms = [fem.form(sw[i, j] * ufl.dx) for i, j in VOIGT]

    def mean_stress(w):
        w_all.x.array[:] = w.x.array
        return np.array([sub.assemble(f) for f in stress_forms]) / volume

    stress = np.column_stack([mean_stress(w) for w in solutions])
    if boundary in ("kinematic", "periodic"):
        C = stress  # the mean strain is the prescribed one
    else:
        # The box's mean stress (pores at zero) and mean strain per load case; the
        # strain from the faces' displacements, (1/V) sum_faces int sym(u n) dA, where
        # a face's pore parts are taken to move as its solid parts do on average (each
        # face's integral scaled by its area over its solid area: exact where the face
        # is all solid).
        strain_forms = [[fem.form((w_all[i] * n_out[j] + w_all[j] * n_out[i]) / 2 * ds(t)) for t in range(1, 7)]
                        for i, j in VOIGT]
        # The solution's mean rotation, removed before the face integrals: with the
        # faces' pore parts filled in by the solid parts' mean (the scaling below), a
        # rigid rotation would otherwise contribute strain, and which rotation the
        # solver returns is arbitrary.
        grad = ufl.grad(w_all)
        rot_forms = [fem.form((grad[j, i] - grad[i, j]) / 2 * ufl.dx) for i, j in ((1, 2), (2, 0), (0, 1))]
        solid_volume = sub.assemble(fem.form(fem.Constant(msh, 1.0) * ufl.dx))
        rigid = fem.Function(V)
        strain = np.zeros((6, 6))
        for k, w in enumerate(solutions):
            w_all.x.array[:] = w.x.array
            omega = np.array([sub.assemble(f) for f in rot_forms]) / solid_volume
            rigid.interpolate(lambda p, om=omega: np.cross(om, (p[:3].T - centre)).T)
            w_all.x.array[:] = w.x.array - rigid.x.array
            for r, (i, j) in enumerate(VOIGT):
                total = sum(sub.assemble(strain_forms[r][t]) * face_area[t] / solid_area[t] for t in range(6))
                strain[r, k] = total / volume * (1.0 if i == j else 2.0)  # engineering shear
        C = stress @ np.linalg.inv(strain)
    C = 0.5 * (C + C.T)
    result = Stiffness(boundary, C, len(kept), len(solid) - len(kept), iterations)
    targets = {name: np.asarray(load(C), dtype=float) for name, load in loads.items()}
    if stress_axis is not None:
        targets[None] = np.eye(6)[stress_axis]  # the unit uniaxial mean stress
    if targets:
        centroid = np.array([[0.25, 0.25, 0.25]])
        expr = fem.Expression(ufl.as_vector([sw[i, j] for i, j in VOIGT]), centroid)
    for name, target in targets.items():
        # The combination of the six cases whose mean stress is the target (linear
        # elasticity: the cell stresses combine as the cases do).
        coef = np.linalg.solve(stress, target)
        w_all.x.array[:] = sum(c * w.x.array for c, w in zip(coef, solutions))
        local = expr.eval(np.arange(sub.owned, dtype=np.int32)).reshape(sub.owned, 6)
        if name is None:
            result.cell_stress = sub.gather_cells(local)
        else:
            result.load_stress[name] = (target, sub.gather_cells(local))
    return result


def _linear_level(V, sub, sigma, eps, boundary, box, tol, rigid_modes, points, P=None):
    """The linear-element problem under a quadratic one, for its p-multigrid: the
    stiffness on the same tetrahedra and the interpolation from linear to quadratic
    unknowns.

    - Kinematic conditions: the interpolation's columns of the Dirichlet nodes are
      zero (and with them its rows of the quadratic Dirichlet nodes: a face's edge
      nodes interpolate from the face's vertices only), so that coarse corrections
      never touch the prescribed values (the fine operator's rows there are the
      identity, on another scale than the stiffness).
    - Periodic conditions (``P``, the quadratic restriction): both levels are the
      reduced (torus) problems, and the interpolation is the mean over each torus
      node's copies of the interpolated periodic function (the copies agree)."""
    import dolfinx
    import ufl
    from dolfinx import fem
    from dolfinx.fem import petsc as fem_petsc

    lo, hi = box
    msh = V.mesh
    V1 = fem.VectorFunctionSpace(msh, ("Lagrange", 1))
    u1, v1 = ufl.TrialFunction(V1), ufl.TestFunction(V1)
    interpolation = dolfinx.cpp.fem.petsc.interpolation_matrix(V1._cpp_object, V._cpp_object)
    interpolation.assemble()
    bcs1 = []
    if boundary == "kinematic":
        fixed = fem.locate_dofs_geometrical(V1, lambda p: fe.on_box(p, lo, hi, tol))
        bcs1 = [fem.dirichletbc(fem.Function(V1), fixed)]
        keep = interpolation.createVecRight()
        keep.set(1.0)
        keep.array[fe.blocked(fixed, V1.dofmap.index_map.size_local)] = 0.0
        interpolation.diagonalScale(None, keep)
    A1 = fem_petsc.assemble_matrix(fem.form(ufl.inner(sigma(u1), eps(v1)) * ufl.dx), bcs=bcs1)
    A1.assemble()
    if P is not None:
        P1, translations, near = _restriction(V1, sub, points, box)
        A1 = A1.PtAP(P1)
        A1.setBlockSize(3)
        A1.setNullSpace(translations)
        A1.setNearNullSpace(near)
        reduced = P.transposeMatMult(interpolation.matMult(P1))
        copies = P.createVecRight()
        ones = P.createVecLeft()
        ones.set(1.0)
        P.multTranspose(ones, copies)
        copies.reciprocal()
        reduced.diagonalScale(copies, None)
        return A1, reduced
    modes1 = rigid_modes(V1, fem.form(ufl.inner(fem.Constant(msh, np.zeros(3)), v1) * ufl.dx))
    A1.setNearNullSpace(modes1)
    if boundary == "static":
        A1.setNullSpace(modes1)
    return A1, interpolation


# The reference tetrahedron's edges in FEniCSx's (Basix's) numbering: a quadratic
# element's nodes 4-9 sit on them in this order.
EDGES = ((2, 3), (1, 3), (1, 2), (0, 3), (0, 2), (0, 1))


def _torus_nodes(V, sub, points, box):
    """Per local node of ``V`` (owned, then ghosts), the torus node it is a copy of,
    the number of torus nodes, and each torus node's position (its representative
    point; an edge's midpoint by the minimum image across the faces). Linear
    elements: the vertices' torus nodes. Quadratic ones: the edges' nodes follow, one
    per torus edge (the pair of torus vertices: on a mesh whose edges are much
    shorter than the box, no two torus vertices share two edges)."""
    msh = sub.mesh
    imap = V.dofmap.index_map
    per_cell = V.dofmap.dof_layout.num_dofs
    dofs = np.asarray(V.dofmap.list.array).reshape(-1, per_cell)
    geometry = np.asarray(msh.geometry.dofmap.array).reshape(-1, 4)
    fan = sub.fan[np.asarray(msh.geometry.input_global_indices, dtype=np.int64)[geometry]]
    n = len(sub.fan_vertex)
    torus = np.full(imap.size_local + imap.num_ghosts, -1, dtype=np.int64)
    torus[dofs[:, :4]] = fan  # the vertex nodes come first, in the geometry's order
    where = points[sub.fan_vertex]
    if per_cell == 10:
        def key(corners, a, b):
            return np.minimum(corners[:, a], corners[:, b]) * n + np.maximum(corners[:, a], corners[:, b])

        edges = np.unique(np.concatenate([key(sub.torus_cells, a, b) for a, b in EDGES]))
        for e, (a, b) in enumerate(EDGES):
            torus[dofs[:, 4 + e]] = n + np.searchsorted(edges, key(fan, a, b))
        # The layout assumed above, checked against the nodes' positions (on every
        # rank together: one rank raising alone would leave the others waiting).
        x = V.tabulate_dof_coordinates()[:, :3]
        corner = msh.geometry.x[geometry][:, :, :3]
        mid = np.stack([(corner[:, a] + corner[:, b]) / 2 for a, b in EDGES], axis=1)
        atol = 1e-9 * float(np.max(box[1] - box[0]))
        ok = np.allclose(x[dofs[:, :4]], corner, rtol=0, atol=atol) and np.allclose(x[dofs[:, 4:]], mid, rtol=0,
                                                                                       atol=atol)
        from mpi4py import MPI

        if not sub.comm.allreduce(ok, op=MPI.LAND):
            raise RuntimeError("elasticity: the quadratic element's nodes are not in the expected order")
        size = np.asarray(box[1], float) - np.asarray(box[0], float)
        pa, pb = where[edges // n], where[edges % n]
        d = pb - pa
        where = np.concatenate([where, pa + (d - size * np.round(d / size)) / 2])
        n += len(edges)
    elif per_cell != 4:
        raise ValueError(f"periodic conditions: degree 1 or 2 only, got {per_cell} nodes per cell")
    return torus, n, where


def _restriction(V, sub, points, box):
    """The periodic restriction P (mesh node unknowns x torus node unknowns, one 1 per
    row), the translations (the reduced problem's null space) and the rigid-body modes
    at the torus nodes' representatives (GAMG's near null space: rotations hold away
    from the faces)."""
    from petsc4py import PETSc

    comm = sub.comm
    owned, bs = V.dofmap.index_map.size_local, V.dofmap.index_map_bs
    torus, n_torus, where = _torus_nodes(V, sub, points, box)
    rows = bs * owned
    cols = (bs * torus[:owned, None] + np.arange(bs)).ravel().astype(PETSc.IntType)
    indptr = np.arange(rows + 1, dtype=PETSc.IntType)
    # Columns split by whole torus nodes, so a node's three unknowns stay on one rank.
    local = n_torus // comm.size + (comm.rank < n_torus % comm.size)
    P = PETSc.Mat().createAIJ(((rows, PETSc.DETERMINE), (bs * local, bs * n_torus)),
                              csr=(indptr, cols, np.ones(rows)), comm=comm)
    P.assemble()
    x = P.createVecRight()
    r0, r1 = x.getOwnershipRange()
    g = np.arange(r0, r1)
    centre = (np.asarray(box[0], float) + np.asarray(box[1], float)) / 2
    comp, c = g % bs, where[g // bs] - centre
    vectors = []
    for k in range(6):
        vec = x.duplicate()
        if k < 3:
            vec.array[:] = (comp == k).astype(float)
        else:
            i, j = [(1, 2), (0, 2), (0, 1)][k - 3]
            vec.array[:] = np.where(comp == i, -c[:, j], np.where(comp == j, c[:, i], 0.0))
        vectors.append(vec)
    import dolfinx

    dolfinx.la.orthonormalize(vectors)
    translations = PETSc.NullSpace().create(vectors=vectors[:3], comm=comm)
    near = PETSc.NullSpace().create(vectors=vectors, comm=comm)
    return P, translations, near
