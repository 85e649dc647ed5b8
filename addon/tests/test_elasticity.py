"""Effective elasticity by finite elements (vitrify.analysis.elasticity, FEniCSx)
against closed forms: a homogeneous box returns its material's stiffness; a laminate
of grain and bond slabs returns the Voigt value along the layers (kinematic
conditions) and the Reuss value across them (static conditions), both exact for
linear elements whose faces follow the slabs; the kinematic stiffness exceeds the
static one; every static estimate lies inside the Hashin-Shtrikman bounds; pieces no
load reaches are dropped. And 'vitrify properties' end to end."""

import json

import numpy as np
import pytest

from conftest import run_cli

el = pytest.importorskip("vitrify.analysis.elasticity")
pytest.importorskip("dolfinx", reason="FEniCSx (python3-dolfinx) is installed by ./setup")

BOX = ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))


def cube_mesh(n: int):
    """The unit cube in n^3 cubes of six tetrahedra each; returns points, tets and
    the centre of each tetrahedron's cube."""
    g = np.linspace(0.0, 1.0, n + 1)
    pts = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)

    def idx(i, j, k):
        return (i * (n + 1) + j) * (n + 1) + k

    corners = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
    split = [(0, 1, 2, 6), (0, 2, 3, 6), (0, 3, 7, 6), (0, 7, 4, 6), (0, 4, 5, 6), (0, 5, 1, 6)]
    tets, centres = [], []
    for i in range(n):
        for j in range(n):
            for k in range(n):
                c = [idx(i + a, j + b, k + d) for a, b, d in corners]
                for t in split:
                    tets.append([c[q] for q in t])
                    centres.append(((i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n))
    return pts, np.array(tets), np.array(centres)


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


def test_a_piece_no_load_reaches_is_dropped(cube):
    """A block of grain in the middle of a void, with the rest of the box solid around
    the void: the block touches nothing, carries nothing and is left out."""
    pts, tets, centres = cube
    r = np.abs(centres - 0.5).max(axis=1)
    phase = np.where(r < 0.2, 0, np.where(r < 0.4, -1, 1))
    s = el.effective_stiffness(pts, tets, phase, [(887.0, 0.112), (70.0, 0.22)], BOX, "kinematic")
    assert s.dropped_cells == int(np.sum(r < 0.2))


def test_properties_command_writes_properties_json(tmp_path):
    spec = tmp_path / "coarse.toml"
    spec.write_text("seed = 3\n[element]\nsize_um = 100.0\n[grains]\nshape = \"octahedron\"\ncount = 40\n"
                    "size_um = 40.0\nvolume_fraction = 0.30\n[packing]\nrelax_sweeps = 10\n"
                    "[mesh]\nmax_tet_volume_um3 = 400.0\n")
    out = tmp_path / "run"
    assert run_cli("generate", str(spec), "-o", str(out), "-q").returncode == 0
    proc = run_cli("properties", str(out), "--boundary", "both")
    assert proc.returncode == 0, proc.stderr
    assert "INFO" not in proc.stderr  # the compiler's log stays quiet
    doc = json.loads((out / "properties.json").read_text())
    kin, stat = doc["elasticity"]["kinematic"], doc["elasticity"]["static"]
    assert kin["isotropic"]["E"] > stat["isotropic"]["E"] > 0
    assert stat["isotropic"]["E"] <= doc["hashin_shtrikman"]["E_upper"]
    assert doc["materials"]["grain"] == {"E_gpa": 887.0, "nu": 0.112}
    assert len(kin["C"]) == 6 and all(len(row) == 6 for row in kin["C"])
    bad = run_cli("properties", str(out), "--bond-E", "-5")
    assert bad.returncode == 2 and "--bond-E" in bad.stderr
