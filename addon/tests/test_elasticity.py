"""Effective elasticity by finite elements (vitrify.analysis.elasticity, FEniCSx)
against closed forms: a homogeneous box returns its material's stiffness; a laminate
of grain and bond slabs returns the Voigt value along the layers (kinematic
conditions) and the Reuss value across them (static conditions), both exact for
linear elements whose faces follow the slabs; the kinematic stiffness exceeds the
static one; every static estimate lies inside the Hashin-Shtrikman bounds; a dilute
sphere matches Eshelby's result; a cube with a pore at its centre has cubic symmetry;
pieces no load reaches are dropped and pieces that touch at a vertex or an edge are
apart; the stress field of a uniaxial load is exact where the solution is known. And
'vitrify properties' end to end, in serial and on two MPI ranks."""

import json

import numpy as np
import pytest

from conftest import run_cli
from fe_meshes import BOX, cube_mesh, sphere_in_cube, tet_volumes

el = pytest.importorskip("vitrify.analysis.elasticity")
pytest.importorskip("dolfinx", reason="FEniCSx (python3-dolfinx) is installed by ./setup")
from vitrify.analysis import fe  # noqa: E402

GRAIN, BOND = (887.0, 0.112), (70.0, 0.22)


def bulk_shear(E, nu):
    return E / (3 * (1 - 2 * nu)), E / (2 * (1 + nu))


@pytest.fixture(scope="module")
def cube():
    return cube_mesh(6)


@pytest.mark.parametrize("boundary", ["kinematic", "static"])
def test_a_homogeneous_box_returns_its_materials_stiffness(cube, boundary):
    pts, tets, _ = cube
    s = el.effective_stiffness(pts, tets, np.zeros(len(tets), int), [(887.0, 0.112)], BOX, boundary, rtol=1e-12)
    ref = el.isotropic_stiffness(887.0, 0.112)
    assert np.abs(s.C - ref).max() <= 1e-6 * 887.0
    iso = s.isotropic()
    assert iso["E"] == pytest.approx(887.0, rel=1e-6) and iso["nu"] == pytest.approx(0.112, rel=1e-6)
    assert abs(iso["anisotropy_index"]) < 1e-6
    assert s.dropped_cells == 0


def test_a_laminate_gives_voigt_along_and_reuss_across_its_layers(cube):
    """Slabs normal to x, half grain and half bond, Poisson's ratio 0: uniform strain
    along the layers (y) is the kinematic solution, so C_yy = f1 E1 + f2 E2; uniform
    stress across them (x) is the static solution, so 1/S_xx = 1/(f1/E1 + f2/E2)."""
    pts, tets, centres = cube
    phase = (centres[:, 0] > 0.5).astype(int)
    moduli = [(887.0, 0.0), (70.0, 0.0)]
    kin = el.effective_stiffness(pts, tets, phase, moduli, BOX, "kinematic", rtol=1e-12)
    stat = el.effective_stiffness(pts, tets, phase, moduli, BOX, "static", rtol=1e-12)
    voigt, reuss = 0.5 * 887.0 + 0.5 * 70.0, 1.0 / (0.5 / 887.0 + 0.5 / 70.0)
    assert kin.C[1, 1] == pytest.approx(voigt, rel=1e-6)
    assert kin.C[2, 2] == pytest.approx(voigt, rel=1e-6)
    assert 1.0 / np.linalg.inv(stat.C)[0, 0] == pytest.approx(reuss, rel=1e-6)
    # Across the layers the kinematic value is stiffer than Reuss (its faces are held).
    assert 1.0 / np.linalg.inv(kin.C)[0, 0] > reuss * 1.01


@pytest.mark.parametrize("degree", [1, 2])
def test_periodic_conditions_on_closed_forms(cube, degree):
    """The structured cube's opposite faces match node for node, so it is a periodic
    element: homogeneous, it returns its material; as a laminate (normal x, nu = 0)
    it returns Voigt along the layers and Reuss across them, both exactly, since
    periodic conditions are the laminate's own. With quadratic elements the edges'
    nodes on opposite faces are matched too."""
    pts, tets, centres = cube
    s = el.effective_stiffness(pts, tets, np.zeros(len(tets), int), [GRAIN], BOX, "periodic", rtol=1e-12,
                               degree=degree)
    assert np.abs(s.C - el.isotropic_stiffness(*GRAIN)).max() <= 1e-6 * GRAIN[0]
    phase = (centres[:, 0] > 0.5).astype(int)
    s = el.effective_stiffness(pts, tets, phase, [(887.0, 0.0), (70.0, 0.0)], BOX, "periodic", rtol=1e-12,
                               degree=degree)
    assert s.C[1, 1] == pytest.approx(0.5 * 887.0 + 0.5 * 70.0, rel=1e-6)
    assert 1.0 / np.linalg.inv(s.C)[0, 0] == pytest.approx(1.0 / (0.5 / 887.0 + 0.5 / 70.0), rel=1e-6)


@pytest.mark.parametrize("degree", [1, 2])
def test_a_cubic_lattice_of_pores(degree):
    """A pore of 11 % at the centre of a periodic cell is a simple cubic lattice of
    pores. The structured tetrahedra are symmetric under permutations of the axes, so
    the stiffness is cubic to the solver's tolerance; the solid's straight columns
    along the cube axes make it stiffest along them, Zener's ratio
    A = 2 C44 / (C11 - C12) below 1 (as for simple cubic arrays of voids; Heitkam et
    al., arXiv:1611.03419, 2016). Periodic conditions lie between static and
    kinematic ones in every direction (Huet's hierarchy), with linear and with
    quadratic elements. The multigrid keeps its rate: at most 40 iterations to 1e-11
    (22-27 measured; conjugate gradients converge with a weakened preconditioner
    too, only more slowly)."""
    pts, tets, centres = cube_mesh(8)
    phase = np.where(np.linalg.norm(centres - 0.5, axis=1) < 0.3, -1, 0)
    runs = {kind: el.effective_stiffness(pts, tets, phase, [BOND], BOX, kind, rtol=1e-11, degree=degree)
            for kind in ("periodic", "kinematic", "static")}
    assert max(max(s.iterations) for s in runs.values()) <= 40
    C = {kind: s.C for kind, s in runs.items()}
    p = C["periodic"]
    c11, c12, c44 = np.diag(p)[:3], p[[0, 0, 1], [1, 2, 2]], np.diag(p)[3:]
    for group in (c11, c12, c44):
        assert np.ptp(group) <= 1e-8 * group.mean()
    zener = 2 * c44.mean() / (c11.mean() - c12.mean())
    assert 0.9 < zener < 0.99
    assert np.linalg.eigvalsh(C["kinematic"] - p).min() > 0 and np.linalg.eigvalsh(p - C["static"]).min() > 0


@pytest.fixture(scope="module")
def porous(cube):
    """Random grain, bond and pore cubes (a third each)."""
    pts, tets, centres = cube
    rng = np.random.default_rng(7)
    cube_phase = rng.integers(-1, 2, size=6 ** 3)
    phase = np.repeat(cube_phase, 6)
    moduli = [(887.0, 0.112), (70.0, 0.22)]
    return pts, tets, phase, moduli


def test_kinematic_bounds_static_from_above_and_both_stay_physical(porous):
    pts, tets, phase, moduli = porous
    kin = el.effective_stiffness(pts, tets, phase, moduli, BOX, "kinematic")
    stat = el.effective_stiffness(pts, tets, phase, moduli, BOX, "static")
    assert np.linalg.eigvalsh(kin.C - stat.C).min() > 0  # kinematic stiffer in every direction
    assert np.linalg.eigvalsh(stat.C).min() > 0
    f = [np.mean(phase == 0), np.mean(phase == 1), np.mean(phase == -1)]
    hs = el.hashin_shtrikman(f, moduli + [(0.0, 0.0)])
    iso = stat.isotropic()
    assert 0 < iso["K"] <= hs["K_upper"] and 0 < iso["G"] <= hs["G_upper"]
    assert kin.dropped_cells >= 0 and stat.dropped_cells >= kin.dropped_cells


def test_hashin_shtrikman_of_known_cases():
    # One phase: both bounds are its moduli.
    hs = el.hashin_shtrikman([1.0], [(100.0, 0.25)])
    assert hs["K_upper"] == pytest.approx(100 / 1.5) and hs["K_lower"] == pytest.approx(100 / 1.5)
    assert hs["E_upper"] == pytest.approx(100.0) and hs["E_lower"] == pytest.approx(100.0)
    # Equal shear moduli: the bulk bounds meet (Hill, J. Mech. Phys. Solids 11, 357, 1963).
    g = 30.0
    moduli = [(9 * k * g / (3 * k + g), (3 * k - 2 * g) / (2 * (3 * k + g))) for k in (50.0, 150.0)]
    hs = el.hashin_shtrikman([0.4, 0.6], moduli)
    assert hs["K_upper"] == pytest.approx(hs["K_lower"], rel=1e-12)
    assert hs["K_upper"] == pytest.approx(1 / (0.4 / (50 + 40) + 0.6 / (150 + 40)) - 40, rel=1e-12)
    # With a void the lower bounds are zero; a porous upper bound below the solid's.
    hs = el.hashin_shtrikman([0.5, 0.5], [(100.0, 0.25), (0.0, 0.0)])
    assert hs["K_lower"] == 0 and hs["G_lower"] == 0 and 0 < hs["E_upper"] < 100 * 0.5 + 1e-9


def test_a_dilute_sphere_matches_eshelby():
    """A grain sphere in bond at 1.4 % (quadratic elements, TetGen's mesh of the
    sphere's facets): the change of the bulk and shear moduli per unit fraction,
    (K - K_m) / f, against the dilute limit of Eshelby's solution,
    dK/df = (K_i - K_m)(3 K_m + 4 G_m) / (3 K_i + 4 G_m) and
    dG/df = (G_i - G_m)(G_m + z) / (G_i + z), z = G_m (9 K_m + 8 G_m) / (6 (K_m + 2 G_m))
    (Mura, Micromechanics of Defects in Solids, 1987). Both bulk slopes are within
    2 % of it, and bracket the composite-sphere assemblage's value at this fraction
    (Hashin's exact bulk modulus, the lower Hashin-Shtrikman bound; 1.1 % above the
    dilute slope at 1.4 %). The static and kinematic shear slopes bracket the dilute
    one and their mean is within 2 % of it."""
    pts, tets, inside = sphere_in_cube(0.15, 3, 5e-4)
    f = tet_volumes(pts, tets)[inside].sum()
    assert f == pytest.approx(4 / 3 * np.pi * 0.15 ** 3, rel=0.02)
    (ki, gi), (km, gm) = bulk_shear(*GRAIN), bulk_shear(*BOND)
    zeta = gm * (9 * km + 8 * gm) / (6 * (km + 2 * gm))
    dk, dg = (ki - km) * (3 * km + 4 * gm) / (3 * ki + 4 * gm), (gi - gm) * (gm + zeta) / (gi + zeta)
    phase = np.where(inside, 0, 1)
    k_slope, g_slope = {}, {}
    for kind in ("kinematic", "static"):
        iso = el.effective_stiffness(pts, tets, phase, [GRAIN, BOND], BOX, kind, rtol=1e-10, degree=2).isotropic()
        k_slope[kind], g_slope[kind] = (iso["K"] - km) / f, (iso["G"] - gm) / f
    hashin = (ki - km) / (1 + (1 - f) * (ki - km) / (km + 4 * gm / 3))
    assert k_slope["static"] <= hashin <= k_slope["kinematic"]
    assert k_slope["static"] == pytest.approx(dk, rel=0.02) and k_slope["kinematic"] == pytest.approx(dk, rel=0.02)
    assert g_slope["static"] <= dg <= g_slope["kinematic"]
    assert (g_slope["static"] + g_slope["kinematic"]) / 2 == pytest.approx(dg, rel=0.02)


@pytest.mark.parametrize("boundary", ["kinematic", "static"])
def test_a_cube_with_a_central_pore_has_cubic_symmetry(boundary):
    """A spherical pore of 20 % at the centre of a cube: C11 = C22 = C33,
    C12 = C13 = C23, C44 = C55 = C66 and no normal-shear coupling, to the mesh's
    asymmetry (TetGen's tetrahedra are not symmetric), on an isotropic solid."""
    pts, tets, inside = sphere_in_cube(0.36, 3, 1e-3)
    C = el.effective_stiffness(pts, tets, np.where(inside, -1, 0), [BOND], BOX, boundary, rtol=1e-10).C
    c11, c12, c44 = np.diag(C)[:3], C[[0, 0, 1], [1, 2, 2]], np.diag(C)[3:]
    for group in (c11, c12, c44):
        assert np.ptp(group) <= 0.005 * group.mean()
    assert np.abs(C[:3, 3:]).max() <= 0.002 * c11.mean() and np.abs(C[3:, 3:] - np.diag(c44)).max() <= 0.002 * c11.mean()
    # Softer than the solid, and stiffer than a solid of the pore's fraction less.
    assert c11.mean() < el.isotropic_stiffness(*BOND)[0, 0]


def test_pieces_that_touch_at_a_vertex_or_an_edge_are_split():
    # Two tetrahedra sharing one vertex, then one edge, then a face.
    new, vertex = fe.split_pinches(np.array([[0, 1, 2, 3], [3, 4, 5, 6]]))
    assert len(vertex) == 8 and sorted(vertex.tolist()) == [0, 1, 2, 3, 3, 4, 5, 6]
    new, vertex = fe.split_pinches(np.array([[0, 1, 2, 3], [0, 1, 4, 5]]))
    assert len(vertex) == 8
    new, vertex = fe.split_pinches(np.array([[0, 1, 2, 3], [1, 2, 3, 4]]))
    assert len(vertex) == 5 and np.array_equal(vertex[new], np.array([[0, 1, 2, 3], [1, 2, 3, 4]]))
    # A vertex with two fans of face-connected cells around it (two cubes of the
    # structured mesh meeting at a corner) gets one copy per fan.
    pts, tets, centres = cube_mesh(2)
    diagonal = np.all(centres < 0.5, axis=1) | np.all(centres > 0.5, axis=1)
    new, vertex = fe.split_pinches(tets[diagonal])
    assert len(vertex) == len(np.unique(tets[diagonal])) + 1
    # Apart, the two blocks carry nothing between them: under kinematic conditions
    # each is held by its own box faces, and the element's stiffness is the sum of
    # the two blocks' stiffnesses computed alone.
    pts, tets, centres = cube_mesh(4)
    a, b = np.all(centres < 0.5, axis=1), np.all(centres > 0.5, axis=1)

    def stiffness(solid):
        return el.effective_stiffness(pts, tets, np.where(solid, 0, -1), [BOND], BOX, "kinematic", rtol=1e-12).C

    assert np.abs(stiffness(a | b) - stiffness(a) - stiffness(b)).max() < 1e-8 * BOND[0]


@pytest.mark.parametrize("boundary", ["kinematic", "static"])
def test_a_homogeneous_box_under_uniaxial_stress_has_it_in_every_cell(cube, boundary):
    pts, tets, _ = cube
    s = el.effective_stiffness(pts, tets, np.zeros(len(tets), int), [GRAIN], BOX, boundary, rtol=1e-12, stress_axis=2)
    assert np.abs(s.cell_stress - [0, 0, 1, 0, 0, 0]).max() < 1e-8


@pytest.mark.parametrize("boundary", ["kinematic", "static"])
def test_a_homogeneous_box_under_a_load_of_its_own_moduli_has_it_in_every_cell(cube, boundary):
    # A mean stress that depends on the computed stiffness (as the spin's does on the
    # element's Poisson's ratio): the load sees the box's own C, and every cell of a
    # homogeneous box carries it, beside the uniaxial one.
    pts, tets, _ = cube
    seen = []

    def load(C):
        seen.append(np.array(C))
        return np.array([3.0, 0.0, -2.0, 0.0, 0.5, 0.0]) * el.isotropic_estimates(C)["nu"]

    s = el.effective_stiffness(pts, tets, np.zeros(len(tets), int), [GRAIN], BOX, boundary, rtol=1e-12,
                               stress_axis=2, loads={"own": load})
    assert len(seen) == 1 and np.allclose(seen[0], s.C)
    target, cells = s.load_stress["own"]
    assert np.allclose(target, np.array([3.0, 0.0, -2.0, 0.0, 0.5, 0.0]) * GRAIN[1], rtol=1e-6)
    assert np.abs(cells - target).max() < 1e-8 and np.abs(s.cell_stress - [0, 0, 1, 0, 0, 0]).max() < 1e-8


def test_a_laminates_stresses_follow_series_and_parallel(cube):
    """Slabs normal to x, Poisson's ratio 0. Loaded across the layers (static), every
    cell carries the applied stress; loaded along them (kinematic, uniform strain),
    each phase carries E_i / (f1 E1 + f2 E2) of it."""
    pts, tets, centres = cube
    phase = (centres[:, 0] > 0.5).astype(int)
    moduli = [(887.0, 0.0), (70.0, 0.0)]
    across = el.effective_stiffness(pts, tets, phase, moduli, BOX, "static", rtol=1e-12, stress_axis=0)
    assert np.abs(across.cell_stress - [1, 0, 0, 0, 0, 0]).max() < 1e-7
    along = el.effective_stiffness(pts, tets, phase, moduli, BOX, "kinematic", rtol=1e-12, stress_axis=1)
    share = np.array([887.0, 70.0]) / (0.5 * 887.0 + 0.5 * 70.0)
    expected = np.zeros((len(tets), 6))
    expected[:, 1] = share[phase]
    assert np.abs(along.cell_stress - expected).max() < 1e-7


def test_a_piece_no_load_reaches_is_dropped(cube):
    """A block of grain in the middle of a void, with the rest of the box solid around
    the void: the block touches nothing, carries nothing and is left out."""
    pts, tets, centres = cube
    r = np.abs(centres - 0.5).max(axis=1)
    phase = np.where(r < 0.2, 0, np.where(r < 0.4, -1, 1))
    s = el.effective_stiffness(pts, tets, phase, [(887.0, 0.112), (70.0, 0.22)], BOX, "kinematic")
    assert s.dropped_cells == int(np.sum(r < 0.2))


def _processes_on(folder) -> list[int]:
    """Processes whose command line names ``folder``."""
    import os

    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                if str(folder).encode() in fh.read():
                    found.append(int(pid))
        except OSError:
            pass
    return found


def _kill_mid_run_leaves_nothing_running(out):
    """kill -9 of 'vitrify properties --mpi 2' once its ranks are solving: the ranks
    and the launcher go too, and the last complete properties.json stays."""
    import os
    import signal
    import subprocess
    import sys
    import time

    before = (out / "properties.json").read_bytes()
    env = dict(os.environ, PYTHONPATH=str(__import__("pathlib").Path(__file__).resolve().parents[1]))
    proc = subprocess.Popen([sys.executable, "-m", "vitrify", "properties", str(out), "--mpi", "2"], env=env,
                            stderr=subprocess.PIPE, text=True)
    for line in proc.stderr:  # universal newlines: each progress update is a line
        if "load case 1/6" in line:
            break
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 60
    while _processes_on(out) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _processes_on(out)
    assert (out / "properties.json").read_bytes() == before


def _render_stress_field(out):
    """'vitrify render --field stress': both figures of the asked size, the cut faces
    in the diverging scale's reds or blues, a colour bar in the strip at the right."""
    from PIL import Image

    from vitrify.io.annotate import colour_bar_width

    proc = run_cli("render", str(out), "--field", "stress", "--engine", "workbench", "--resolution", "320", "240",
                   "-q")
    assert proc.returncode == 0, proc.stderr
    assert not (out / "cutaway.png").exists()  # the stress figures only
    for name in ("cutaway_stress.png", "section_stress.png"):
        with Image.open(out / name) as im:
            assert im.size == (320, 240)
            rgb = np.asarray(im.convert("RGB"), dtype=int)
        r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
        tinted = ((r - b > 60) & (r - g > 40)) | ((b - r > 60) & (b - g > 10))
        split = 320 - colour_bar_width(320, 240)
        body, strip = tinted[:, :split], tinted[:, split:]
        assert body.mean() > 0.01, name     # the element coloured by the field
        assert strip.sum() > 100, name      # the colour bar


def coarse_element(tmp_path):
    """A coarse 100 um element of 40 octahedra (30 % grain), generated into tmp_path/run."""
    spec = tmp_path / "coarse.toml"
    spec.write_text("seed = 3\n[element]\nsize_um = 100.0\n[grains]\nshape = \"octahedron\"\ncount = 40\n"
                    "size_um = 40.0\nvolume_fraction = 0.30\n[packing]\nrelax_sweeps = 10\n"
                    "[mesh]\nmax_tet_volume_um3 = 400.0\n")
    out = tmp_path / "run"
    assert run_cli("generate", str(spec), "-o", str(out), "-q").returncode == 0
    return out


def test_properties_command_writes_properties_json(tmp_path):
    meshio = pytest.importorskip("meshio")
    out = coarse_element(tmp_path)
    proc = run_cli("properties", str(out), "--boundary", "both", "--permeability", "--flow-rtol", "1e-10")
    assert proc.returncode == 0, proc.stderr
    assert "INFO" not in proc.stderr  # the compiler's log stays quiet
    doc = assert_inside_hashin_shtrikman(out)
    kin, stat = doc["elasticity"]["kinematic"], doc["elasticity"]["static"]
    assert kin["isotropic"]["E"] > stat["isotropic"]["E"] > 0
    assert doc["materials"]["grain"] == {"E_gpa": 887.0, "nu": 0.112, "k_w_mk": 240.0}
    assert len(kin["C"]) == 6 and all(len(row) == 6 for row in kin["C"])
    # Bridge stresses: one entry per bridge with bond in the solution, the mean below the peak.
    b = doc["bridge_stress"]
    assert b["boundary"] == "static" and b["axis"] == "z" and b["bridges"] == len(b["per_bridge"]["bridge_id"]) > 0
    t = b["per_bridge"]["tension"]
    assert all(m <= p + 1e-9 for m, p in zip(t["p95"], t["peak"]))
    mesh = meshio.read(out / "stress.vtu")
    cd = {k: v[0] for k, v in mesh.cell_data.items()}
    assert cd["stress"].shape == (len(mesh.cells[0].data), 6)
    solid = cd["region"] > 0
    assert np.isnan(cd["max_principal"][~solid]).all() and np.isfinite(cd["max_principal"][solid]).mean() > 0.9
    assert (out / "bridge_stress.png").stat().st_size > 0
    # Transport: the thermal conductivity inside its bounds, a tortuosity of at least 1.
    tr = doc["transport"]
    for k in tr["thermal_conductivity_w_mk"]:
        assert tr["thermal_conductivity_bounds_w_mk"]["hashin_shtrikman_lower"] <= k
        assert k <= tr["thermal_conductivity_bounds_w_mk"]["hashin_shtrikman_upper"]
    assert all(p and tau >= 1.0 for p, tau in zip(tr["pores_percolate"], tr["tortuosity"]))
    # The permeability: positive along each axis, the main flow along the pressure
    # gradient, in the tensor's diagonal.
    K = np.array(tr["permeability_um2"], dtype=float)
    assert np.all(np.diag(K) > 0) and tr["permeability_diagonal_um2"] == list(np.diag(K))
    assert np.all(np.abs(K - np.diag(np.diag(K))).max(axis=0) < np.diag(K))
    _render_stress_field(out)
    # The same on two MPI ranks, to the solver's tolerance; a staging folder a killed
    # run left is cleared.
    serial = doc
    (out / ".vitrify-partial-killed").mkdir()
    proc = run_cli("properties", str(out), "--mpi", "2", "--rtol", "1e-10", "--permeability")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((out / "properties.json").read_text())
    assert doc["mpi_ranks"] == 2
    for kind in ("kinematic", "static"):
        C1, C2 = np.array(serial["elasticity"][kind]["C"]), np.array(doc["elasticity"][kind]["C"])
        assert np.abs(C1 - C2).max() <= 1e-6 * np.abs(C1).max()
    assert np.allclose(serial["transport"]["formation_factor"], doc["transport"]["formation_factor"], rtol=1e-6)
    assert doc["transport"]["stokes"]["rtol"] == 1e-4  # the default on the second run
    K1, K2 = (np.array(d["transport"]["permeability_um2"], dtype=float) for d in (serial, doc))
    assert np.abs(K1 - K2).max() <= 1e-3 * np.abs(np.diag(K1)).max()
    assert not list(out.glob(".vitrify-partial-*"))
    bad = run_cli("properties", str(out), "--bond-E", "-5")
    assert bad.returncode == 2 and "--bond-E" in bad.stderr
    _kill_mid_run_leaves_nothing_running(out)
    bad = run_cli("properties", str(out), "--mpi", "0")
    assert bad.returncode == 2 and "--mpi" in bad.stderr
    for flag, value in (("--flow-refine", "1"), ("--flow-rtol", "1e-4")):  # even the default, when given
        bad = run_cli("properties", str(out), flag, value)
        assert bad.returncode == 2 and "only --permeability" in bad.stderr, flag
    bad = run_cli("properties", str(out), "--permeability", "--flow-rtol", "0.5")
    assert bad.returncode == 2 and "--flow-rtol: must be in" in bad.stderr
    bad = run_cli("properties", str(out), "--permeability", "--no-transport")
    assert bad.returncode == 2 and "--permeability" in bad.stderr
    bad = run_cli("properties", str(out), "--boundary", "periodic")
    assert bad.returncode == 2 and "--boundary periodic" in bad.stderr and "periodic = true" in bad.stderr


def test_properties_under_the_wheels_spin(tmp_path):
    """--spin: the bridges' stresses in MPa under the rotating disc's stresses at the
    element's depth. The mean stress is the disc's closed form with the element's own
    density and Poisson's ratio, the cell stresses average to it over the box, and
    the uniaxial results do not change."""
    meshio = pytest.importorskip("meshio")
    out = coarse_element(tmp_path)
    common = ("properties", str(out), "--boundary", "kinematic", "--no-transport", "--rtol", "1e-10")
    assert run_cli(*common).returncode == 0
    plain = json.loads((out / "properties.json").read_text())
    proc = run_cli(*common, "--spin", "80", "--wheel-diameter", "300", "--wheel-bore", "76.2", "--depth", "50")
    assert proc.returncode == 0, proc.stderr
    assert "under the spin at 80 m/s (300 mm wheel" in proc.stderr
    doc = json.loads((out / "properties.json").read_text())
    assert doc["bridge_stress"] == plain["bridge_stress"] and doc["elasticity"] == plain["elasticity"]
    sp = doc["bridge_stress_spin"]
    grain, bond, _ = (doc["phase_fractions"][k] for k in ("grain", "bond", "pore"))
    rho, nu = 3480.0 * grain + 2400.0 * bond, doc["elasticity"]["kinematic"]["isotropic"]["nu"]
    assert sp["density_kg_m3"] == pytest.approx(rho) and sp["nu"] == pytest.approx(nu)
    # The annular disc (Timoshenko & Goodier, sec. 32) at r = b - 50 um.
    a, b, omega = 0.0381, 0.15, 80.0 / 0.15
    r = b - 50e-6
    k = (3 + nu) / 8 * rho * omega ** 2
    radial = k * (b * b + a * a - a * a * b * b / r ** 2 - r * r) / 1e6
    hoop = k * (b * b + a * a + a * a * b * b / r ** 2 - (1 + 3 * nu) / (3 + nu) * r * r) / 1e6
    assert np.allclose(sp["mean_stress_mpa"], [hoop, 0, radial, 0, 0, 0], rtol=1e-7, atol=1e-9 * hoop)
    assert 0.5 < hoop < 5 and sp["bridges"] == doc["bridge_stress"]["bridges"]
    assert sp["summary"]["tension"]["mean"]["max"] > 0
    # Kinematic conditions: the cells' stresses average to the mean stress over the box.
    m = meshio.read(out / "stress.vtu")
    cells = m.cells_dict["tetra"]
    vol = tet_volumes(m.points, cells)
    vtk = np.asarray(m.cell_data_dict["spin_stress"]["tetra"])  # xx, yy, zz, xy, yz, xz
    solved = np.all(np.isfinite(vtk), axis=1)
    mean = (vtk[solved] * vol[solved, None]).sum(axis=0) / vol.sum()
    assert np.allclose(mean[[0, 1, 2]], [hoop, 0, radial], atol=1e-6 * hoop)
    assert "max_principal" in m.cell_data_dict and "spin_max_principal" in m.cell_data_dict
    assert (out / "bridge_stress_spin.png").stat().st_size > 0
    assert run_cli(*common).returncode == 0  # without --spin its figure goes with the rest of the old set
    assert not (out / "bridge_stress_spin.png").exists() and "bridge_stress_spin" not in json.loads(
        (out / "properties.json").read_text())
    # Bad values name their option.
    for args, flag in ((("--wheel-bore", "50"), "--wheel-bore"), (("--spin", "0"), "--spin"),
                       (("--spin", "400"), "--spin"), (("--spin", "60", "--wheel-bore", "400"), "--wheel-bore"),
                       (("--spin", "60", "--depth", "1e9"), "--depth"), (("--spin", "nan"), "--spin"),
                       (("--spin", "60", "--wheel-diameter", "inf"), "--wheel-diameter"),
                       (("--spin", "60", "--wheel-diameter", "50"), "the default bore (127 mm)"),
                       (("--spin", "60", "--depth", "-1"), "--depth")):
        bad = run_cli("properties", str(out), *args)
        assert bad.returncode == 2 and flag in bad.stderr, (args, bad.stderr)


def test_properties_of_a_periodic_element_in_serial_and_on_two_ranks(tmp_path):
    """A periodic element gets periodic conditions by default, between the static and
    the kinematic values; two MPI ranks give the same stiffness to the solver's
    tolerance; a box element refuses --boundary periodic with exit status 2."""
    spec = tmp_path / "periodic.toml"
    spec.write_text("seed = 2\n[element]\nsize_um = 100.0\nperiodic = true\n[grains]\nshape = \"hexahedron\"\n"
                    "count = 30\nsize_um = 40.0\nvolume_fraction = 0.40\n[mesh]\nmax_tet_volume_um3 = 400.0\n")
    out = tmp_path / "run"
    assert run_cli("generate", str(spec), "-o", str(out), "-q").returncode == 0
    proc = run_cli("properties", str(out), "--no-transport", "--rtol", "1e-10")
    assert proc.returncode == 0, proc.stderr
    doc = assert_inside_hashin_shtrikman(out)
    e = {k: doc["elasticity"][k]["isotropic"]["E"] for k in ("kinematic", "static", "periodic")}
    assert e["static"] < e["periodic"] < e["kinematic"]
    assert doc["bridge_stress"]["boundary"] == "periodic" and "transport" not in doc
    proc = run_cli("properties", str(out), "--boundary", "periodic", "--mpi", "2", "--rtol", "1e-10")
    assert proc.returncode == 0, proc.stderr
    two = json.loads((out / "properties.json").read_text())
    C1, C2 = np.array(doc["elasticity"]["periodic"]["C"]), np.array(two["elasticity"]["periodic"]["C"])
    assert np.abs(C1 - C2).max() <= 1e-6 * np.abs(C1).max()
    assert list(two["elasticity"]) == ["periodic"]
    # Quadratic elements: the same on two ranks, and softer than linear ones (which
    # lock in the bond's thin necks).
    quadratic = []
    for ranks in ("1", "2"):
        proc = run_cli("properties", str(out), "--boundary", "periodic", "--degree", "2", "--no-transport",
                       "--mpi", ranks, "--rtol", "1e-10")
        assert proc.returncode == 0, proc.stderr
        quadratic.append(json.loads((out / "properties.json").read_text())["elasticity"]["periodic"])
    Q1, Q2 = (np.array(q["C"]) for q in quadratic)
    assert np.abs(Q1 - Q2).max() <= 1e-6 * np.abs(Q1).max()
    assert quadratic[0]["isotropic"]["E"] < 0.97 * e["periodic"]


def assert_inside_hashin_shtrikman(folder):
    """Every kind's isotropic E, K and G in properties.json lies inside the
    Hashin-Shtrikman bounds of the element's own phase fractions (recomputed here
    from element.vtu's cell volumes)."""
    from vitrify.io.regions import REGION_BOND, REGION_GRAIN, REGION_PORE, tet_regions
    from vitrify.io.vtu import read_vtu

    doc = json.loads((folder / "properties.json").read_text())
    points, tets, cells = read_vtu(str(folder / "element.vtu"))
    region, volume = tet_regions(cells["grain_id"], cells["bridge_id"]), tet_volumes(points, tets)
    f = [volume[region == r].sum() / volume.sum() for r in (REGION_GRAIN, REGION_BOND, REGION_PORE)]
    m = doc["materials"]
    hs = el.hashin_shtrikman(f, [(m["grain"]["E_gpa"], m["grain"]["nu"]), (m["bond"]["E_gpa"], m["bond"]["nu"]),
                                 (0.0, 0.0)])
    for key, value in hs.items():
        assert doc["hashin_shtrikman"][key] == pytest.approx(value, rel=1e-6, abs=1e-9), key
    for kind, result in doc["elasticity"].items():
        for modulus in ("E", "K", "G"):
            value = result["isotropic"][modulus]
            assert hs[f"{modulus}_lower"] < value <= hs[f"{modulus}_upper"], (kind, modulus, value, hs)
    return doc


@pytest.mark.parametrize("spec, boundary", [
    # The paper's left element (the defaults) on a coarser mesh; kinematic conditions,
    # the upper of the bounds the conditions give (the others lie below it).
    ("[mesh]\nmax_tet_volume_um3 = 200.0\n", "kinematic"),
    # Mixed shapes, denser, less bond.
    ("seed = 5\n[element]\nsize_um = 100.0\n[grains]\nshape = \"mixed\"\ncount = 30\nsize_um = 40.0\n"
     "volume_fraction = 0.50\n[bond]\nvolume_fraction = 0.15\n[mesh]\nmax_tet_volume_um3 = 400.0\n", "both"),
], ids=["paper", "mixed-dense"])
def test_every_modulus_lies_inside_the_hashin_shtrikman_bounds(tmp_path, spec, boundary):
    """With the octahedra of the properties test and the periodic cubes below, four
    elements."""
    path = tmp_path / "spec.toml"
    path.write_text(spec)
    out = tmp_path / "run"
    proc = run_cli("generate", str(path), "-o", str(out), "-q")
    assert proc.returncode == 0, proc.stderr
    proc = run_cli("properties", str(out), "--no-transport", "--mpi", "2", "--boundary", boundary)
    assert proc.returncode == 0, proc.stderr
    doc = assert_inside_hashin_shtrikman(out)
    assert len(doc["elasticity"]) == {"kinematic": 1, "both": 2}[boundary]
