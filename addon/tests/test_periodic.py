"""Periodic elements ([element] periodic = true): the box is the packing's periodic
cell. Opposite mesh faces carry the same triangles (checked on the tetrahedra's
boundary faces, independently of the writer's node pairs), moving the packing through
its cell leaves the grain fraction and the bond's volume unchanged (and a cut that is
not periodic does not: the test can fail), no grains overlap across the faces (the
independent NumPy check), and the spec refuses what cannot be periodic."""

import importlib

import numpy as np
import pytest

from conftest import run_cli
from overlap import overlapping_pairs, posed_meshes
from vitrify import spec
from vitrify.native import load
from vitrify.pipeline.params import bond_params
from vitrify.spec import SpecError

run = importlib.import_module("vitrify.pipeline.run")
native = load()

BOX = ((0.0, 0.0, 0.0), (160.0, 160.0, 160.0))


@pytest.fixture(scope="module")
def result():
    return run.run(spec.validate({"seed": 1, "element": {"periodic": True}}))


def boundary_triangles(points, tets, axis, value):
    """The tetrahedra's boundary faces on the plane points[:, axis] == value, each as
    the sorted tuple of its corners' in-plane coordinates."""
    faces = np.sort(np.concatenate([tets[:, [0, 1, 2]], tets[:, [0, 1, 3]], tets[:, [0, 2, 3]], tets[:, [1, 2, 3]]]),
                    axis=1)
    unique, count = np.unique(faces, axis=0, return_counts=True)
    boundary = unique[count == 1]
    on = boundary[np.all(points[boundary][:, :, axis] == value, axis=1)]
    others = [a for a in range(3) if a != axis]
    return {tuple(sorted(tuple(points[v][others]) for v in f)) for f in on}


def test_opposite_faces_have_the_same_triangles(result):
    points, tets = np.asarray(result.mesh.points), np.asarray(result.mesh.tets)
    for axis in range(3):
        low = boundary_triangles(points, tets, axis, 0.0)
        high = boundary_triangles(points, tets, axis, 160.0)
        assert len(low) > 1000  # refined: triangles of about the tetrahedra's size
        assert low == high
    # The box faces are covered exactly: their triangles' areas sum to the face.
    faces = np.sort(np.concatenate([tets[:, [0, 1, 2]], tets[:, [0, 1, 3]], tets[:, [0, 2, 3]], tets[:, [1, 2, 3]]]),
                    axis=1)
    unique, count = np.unique(faces, axis=0, return_counts=True)
    tri = points[unique[count == 1]]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    assert area == pytest.approx(6 * 160.0**2, rel=1e-12)


def test_node_pairs_in_the_file_are_copies(result):
    points = np.asarray(result.mesh.points)
    partners = result.periodic_partners()
    for k, axis in enumerate("xyz"):
        p = partners[f"periodic_{axis}"]
        high = np.flatnonzero(p >= 0)
        assert np.array_equal(high, np.flatnonzero(points[:, k] == 160.0))
        shifted = points[high].copy()
        shifted[:, k] = 0.0
        assert np.array_equal(points[p[high]], shifted)
    report = result.report()
    assert report["periodic"]["node_pairs"] == {a: int((partners[f"periodic_{a}"] >= 0).sum()) for a in "xyz"}


def test_mesh_is_usable_for_finite_elements(result):
    points, tets = np.asarray(result.mesh.points), np.asarray(result.mesh.tets)
    p = points[tets]
    volume = np.abs(np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))) / 6
    assert volume.sum() == pytest.approx(160.0**3, rel=1e-12)
    edges = np.stack([np.linalg.norm(p[:, i] - p[:, j], axis=1) for i, j in
                      [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]], axis=1)
    quality = 6 * np.sqrt(2) * volume / edges.max(axis=1) ** 3  # 1 for a regular tetrahedron
    assert quality.min() > 1e-3  # 4.9e-3 (not periodic: 3.4e-3)
    assert np.percentile(quality, 1) > 0.05  # 0.108 (0.092)
    # The surfaces are refined as finely as the tetrahedra need: few exceed the bound.
    bound = result.spec["mesh"]["max_tet_volume_um3"]
    assert volume[volume > bound].sum() / volume.sum() < 0.02  # 0.2 %
    # No long box-face triangles: the faces' edges are split to the spacing too.
    spacing = 0.7 * (6 * np.sqrt(2) * bound) ** (1 / 3)
    faces = np.sort(np.concatenate([tets[:, [0, 1, 2]], tets[:, [0, 1, 3]], tets[:, [0, 2, 3]], tets[:, [1, 2, 3]]]),
                    axis=1)
    unique, count = np.unique(faces, axis=0, return_counts=True)
    tri = points[unique[count == 1]]
    longest = max(np.linalg.norm(tri[:, i] - tri[:, j], axis=1).max() for i, j in ((0, 1), (1, 2), (0, 2)))
    assert longest < 2.0 * spacing  # 7.3 um against the spacing 3.9 um
    # Grain regions hold the clipped grains' volume (the mesh stage checks it to 1e-8).
    assert result.mesh.grain_region_error < 1e-8


def test_grains_overlap_nowhere_across_the_faces(result):
    grains, packing = result.grains, result.packing
    meshes = posed_meshes(grains, packing)
    # Every grain and image whose bounds reach into the box (a few reach in by their
    # bounds only and are not in the element), grains and images across the faces.
    assert overlapping_pairs(meshes) == []


def shifted_fractions(result, shift, periodic=True):
    """Grain fraction and the solid bond's fraction at the paper's first neck factor
    (f = 1/2, before the iteration moves it) for the packing moved through its cell."""
    n = len(result.grains) - len(result.packing.image_of)
    originals = native.GrainList(list(result.grains)[:n])
    packing = native.periodic_images(originals, result.packing, shift, BOX)
    grains = native.with_images(originals, packing)
    element = native.cut_element(grains, packing, BOX, 0, periodic)
    params = bond_params(result.spec, native)
    params.max_iterations = 2
    bond = native.make_solid_bond(element, grains, packing, params, result.spec["seed"], 0)
    assert bond.iterations[0].factor == 0.5
    return element.grain_fraction, bond.iterations[0].bond_volume_fraction


def test_moving_the_cell_changes_no_fraction(result):
    grain0, bond0 = shifted_fractions(result, (0.0, 0.0, 0.0))
    assert grain0 == pytest.approx(0.40, abs=1e-12)
    for shift in [(40.0, 0.0, 0.0), (53.3, 17.1, 101.7), (-80.0, 80.0, 33.0)]:
        grain, bond = shifted_fractions(result, shift)
        assert grain == pytest.approx(grain0, abs=1e-12)
        assert bond == pytest.approx(bond0, rel=1e-9)
    # The same cuts without the periodic bond miss the bridges to the grains beyond the
    # faces and keep others cut off at them: the fraction then moves with the cell.
    moved = [abs(bond0 - shifted_fractions(result, s, periodic=False)[1]) for s in [(40.0, 0.0, 0.0), (53.3, 17.1, 101.7)]]
    assert min(moved) > 5e-4


def test_report_and_summary_say_periodic(result):
    report = result.report()
    assert report["periodic"]["grains"] == len(result.grains) - len(result.packing.image_of)
    assert 0.99 < report["periodic"]["grain_scale"] < 1.01
    assert report["grain_volume_fraction"] == pytest.approx(0.40, abs=1e-9)
    assert abs(report["bond_volume_fraction"] - 0.20) < report["spec"]["bond"]["tolerance"]
    # Bridges to images outside the box name grains of grains.json.
    ids = {g.id for g in result.grains}
    assert all(b.grain_i in ids and b.grain_j in ids for b in result.bond.bridges)


@pytest.mark.parametrize("given, key, words", [
    ({"packing": {"method": "paper"}}, "element.periodic", "monte_carlo"),
    ({"bond": {"model": "paper"}}, "element.periodic", "solid"),
])
def test_spec_refuses_what_cannot_be_periodic(given, key, words):
    with pytest.raises(SpecError) as err:
        spec.validate({"element": {"periodic": True}, **given})
    assert err.value.key == key and words in str(err.value)


def test_too_few_grains_names_the_count():
    s = spec.validate({"element": {"periodic": True}, "grains": {"count": 30}})
    with pytest.raises(SpecError) as err:
        run.build_element(s)
    assert err.value.key == "grains.count" and "holds about" in str(err.value)


def test_cell_narrower_than_a_grain_names_the_size():
    s = spec.validate({"element": {"periodic": True, "size_um": 50.0}, "grains": {"count": 5}})
    with pytest.raises(SpecError) as err:
        run.build_element(s)
    assert err.value.key == "element.size_um"


SMALL_PERIODIC = """seed = 4
[element]
periodic = true
size_um = 100.0
[grains]
shape = "octahedron"
count = 60
size_um = 40.0
volume_fraction = 0.30
"""


def test_same_seed_identical_bytes_any_thread_count(tmp_path):
    spec_file = tmp_path / "periodic.toml"
    spec_file.write_text(SMALL_PERIODIC)
    outs = []
    for name, threads in (("a", "1"), ("b", "2")):
        proc = run_cli("generate", str(spec_file), "-o", str(tmp_path / name), "--threads", threads, "-q")
        assert proc.returncode == 0, proc.stderr
        outs.append({f: (tmp_path / name / f).read_bytes() for f in
                     ("grains.ply", "grains.json", "element.vtu", "bridges.ply", "bond.ply")})
    assert outs[0] == outs[1]
    import meshio

    mesh = meshio.read(tmp_path / "a" / "element.vtu")
    assert set(mesh.point_data) == {"periodic_x", "periodic_y", "periodic_z"}
