"""Scene data from memory and from a generate directory agree; the VTU reader and the
neighbour reconstruction against the native mesh."""

import numpy as np
import pytest

from conftest import SMALL_SPEC, run_cli
from vitrify.pipeline import scene_data
from vitrify.errors import InputError


@pytest.fixture(scope="module")
def small_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("small")
    spec = out / "small.toml"
    spec.write_text(SMALL_SPEC)
    proc = run_cli("generate", str(spec), "-o", str(out / "run"), "-q")
    assert proc.returncode == 0, proc.stderr
    return out / "run"


def test_directory_and_memory_agree(small_dir, small_result):
    a = scene_data.from_directory(str(small_dir))
    b = scene_data.from_result(small_result)
    assert np.allclose(np.array(a.box), np.array(b.box), rtol=0, atol=1e-12)
    for name in ("grains", "bridges"):
        sa, sb = getattr(a, name), getattr(b, name)
        assert np.array_equal(sa.vertices, sb.vertices), name  # 17 digits: exact
        assert np.array_equal(sa.triangles, sb.triangles) and np.array_equal(sa.ids, sb.ids), name
    assert np.array_equal(a.tets.points, b.tets.points) and np.array_equal(a.tets.tets, b.tets.tets)
    assert np.array_equal(a.tets.grain_id, b.tets.grain_id) and np.array_equal(a.tets.bridge_id, b.tets.bridge_id)
    # Neighbours rebuilt from the tetrahedra equal TetGen's.
    assert np.array_equal(a.tets.neighbours, b.tets.neighbours)
    assert a.report["bridges"] == len(np.unique(a.bridges.ids)) == b.report["bridges"]
    assert a.spec == b.spec
    assert a.grain_volume == pytest.approx(b.grain_volume, rel=1e-12)
    assert set(a.grain_volume) == set(np.unique(a.grains.ids).tolist())
    bond = a.bond_volume()
    assert len(bond) == a.report["bridges"]
    assert np.array_equal(bond, b.bond_volume())
    # Solid model: each bridge's own solid; where bridges overlap the overlap counts in
    # each, so they sum to at least the bond's volume.
    assert np.array_equal(bond, [x["volume_um3"] for x in a.report["bond"]["per_bridge"]])
    vbox = np.prod(np.subtract(a.box[1], a.box[0]))
    assert bond.sum() / vbox >= a.report["bond_volume_fraction"] * (1 - 1e-12)


def test_incomplete_directory_is_a_clear_error(tmp_path, small_dir):
    with pytest.raises(InputError, match="no such directory"):
        scene_data.from_directory(str(tmp_path / "nothing"))
    (tmp_path / "grains.ply").write_text("ply\n")
    with pytest.raises(InputError, match="missing report.json"):
        scene_data.from_directory(str(tmp_path))


def test_vtu_reader_refuses_other_files(tmp_path):
    from vitrify.io.vtu import read_vtu

    p = tmp_path / "x.vtu"
    p.write_text('<?xml version="1.0"?><VTKFile type="UnstructuredGrid"></VTKFile>')
    with pytest.raises(ValueError, match="not a Vitrify element.vtu"):
        read_vtu(str(p))
