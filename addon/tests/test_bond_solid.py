"""The solid bond model (bond.model = "solid"): defined without the mesh, so the same
bridges and the same bond at any mesh resolution; its exact volume is the report's
bond fraction."""

import copy

import numpy as np
import pytest

from vitrify.pipeline import run
from vitrify.spec import SpecError, default_spec, validate


def _small(model="solid", tet=40.0, bond=0.20):
    spec = default_spec()
    spec["bond"]["volume_fraction"] = bond
    spec["element"]["size_um"] = 110.0
    spec["grains"]["count"] = 40
    spec["mesh"]["max_tet_volume_um3"] = tet
    spec["bond"]["model"] = model
    return validate(spec)


@pytest.fixture(scope="module")
def two_meshes():
    return run(_small(tet=40.0)), run(_small(tet=20.0))


def test_same_bridges_and_bond_at_two_mesh_resolutions(two_meshes):
    coarse, fine = two_meshes
    assert coarse.mesh.num_tets < 0.8 * fine.mesh.num_tets  # the meshes differ
    a, b = coarse.bond, fine.bond
    assert [(x.grain_i, x.grain_j) for x in a.bridges] == [(x.grain_i, x.grain_j) for x in b.bridges]
    assert len(a.bridges) > 20
    # The iteration sees only the solid: the same factors and volumes, bit for bit.
    assert [(i.factor, i.bond_volume_fraction) for i in a.iterations] == \
        [(i.factor, i.bond_volume_fraction) for i in b.iterations]
    for x, y in zip(a.measures, b.measures):
        assert x.volume_um3 == y.volume_um3 and x.neck_radius_um == y.neck_radius_um
    spec = coarse.spec["bond"]
    report = coarse.report()
    assert abs(report["bond_volume_fraction"] - spec["volume_fraction"]) < spec["tolerance"]
    assert report["bond"]["model"] == "solid"
    assert len(report["bond"]["per_bridge"]) == len(a.bridges)


def test_per_bridge_volumes_add_up(two_meshes):
    coarse, _ = two_meshes
    b = coarse.bond
    own = sum(m.volume_um3 for m in b.measures)
    bodies = sum(m.body_volume_um3 for m in b.measures)
    # Bridges overlap a little, so the union is at most the sum of their own solids,
    # and the bodies are part of it.
    assert b.body_volume <= b.bond_volume <= own * (1 + 1e-12)
    assert b.body_volume <= bodies * (1 + 1e-12)
    for m in b.measures:
        assert 0 <= m.body_volume_um3 <= m.volume_um3 * (1 + 1e-12) + 1e-9
        assert m.neck_radius_um > 0 and m.length_um > 0


def test_mesh_labels_approximate_the_solid(two_meshes):
    # The mesh is labelled by cell centres, so its bond volume converges to the
    # solid's as the mesh is refined but is not equal to it.
    coarse, fine = two_meshes
    exact = coarse.bond.bond_volume
    errs = [abs(r.region_volumes()["bond"] - exact) / exact for r in (coarse, fine)]
    assert errs[0] < 0.05 and errs[1] < 0.05


def test_bond_ply_is_the_solids_surface(two_meshes, tmp_path):
    """bond.ply is the solid's own surface: meshio reads it, it encloses exactly the
    solid's volume (divergence theorem; the mesh plays no part), its faces on grains
    carry their grain, and the same at both mesh resolutions."""
    import meshio

    from vitrify.io.outputs import write_outputs
    from vitrify.pipeline import scene_data

    coarse, fine = two_meshes
    write_outputs(coarse, str(tmp_path / "c"))
    m = meshio.read(str(tmp_path / "c" / "bond.ply"))
    tri = m.cells_dict["triangle"]
    p = m.points
    vol = np.einsum("ij,ij->i", p[tri[:, 0]], np.cross(p[tri[:, 1]], p[tri[:, 2]])).sum() / 6
    assert vol == pytest.approx(coarse.bond.bond_volume, rel=1e-9)
    grain = m.cell_data["grain_id"][0]
    in_box = {g.id for g in coarse.element.grains}
    assert set(np.unique(grain[grain >= 0]).tolist()) <= in_box | {g.id for g in coarse.grains}
    assert 0 < (grain >= 0).sum() < len(grain)
    # Inside the box.
    lo, hi = coarse.element.box
    assert (p >= np.array(lo) - 1e-9).all() and (p <= np.array(hi) + 1e-9).all()
    # Mesh-independent, like the bond.
    a, b = coarse.bond_surface, fine.bond_surface
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    # The scene shows its part off the grains, from the result and from the files alike.
    mem = scene_data.from_result(coarse).bond_surface
    disk = scene_data.from_directory(str(tmp_path / "c")).bond_surface
    assert len(mem.triangles) == (grain < 0).sum() == len(disk.triangles)
    assert np.allclose(mem.vertices[mem.triangles], disk.vertices[disk.triangles], rtol=0, atol=1e-9)


def test_paper_model_is_unchanged_by_the_new_keys():
    spec = _small(model="paper", bond=0.3)
    solid_keys = copy.deepcopy(spec)
    solid_keys["bond"]["attachment"]["width"] = 3.0  # the paper's model does not read it
    a, b = run(spec), run(validate(solid_keys))
    assert np.array_equal(a.bond.cell_bridge, b.bond.cell_bridge)


def test_bad_model_is_refused_with_the_key():
    spec = default_spec()
    spec["bond"]["model"] = "voxels"
    with pytest.raises(SpecError, match="bond.model"):
        validate(spec)
