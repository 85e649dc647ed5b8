"""Grains from mesh files and CT volumes through the pipeline (grains.source =
'meshes' | 'ct'): spec keys, drawing with the seed, rescaling, non-convex packing
checked pair by pair by brute force, determinism, and the CT library cache."""

import json
import os

import numpy as np
import pytest

from vitrify.pipeline import grain_sources
from vitrify import native, pipeline, spec
from vitrify.io.ply import ply_bytes
from vitrify.spec import SpecError


def lumpy(r, amp, phase, rings=10, segments=14):
    """A closed, non-convex lumpy sphere (as the C++ fixture): radius modulated by
    1 + amp sin(3 theta) cos(2 phi + phase)."""
    v = [(0.0, 0.0, 1.0)]
    for i in range(1, rings):
        th = np.pi * i / rings
        for j in range(segments):
            ph = 2 * np.pi * j / segments
            v.append((np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)))
    v.append((0.0, 0.0, -1.0))
    v = np.array(v)
    th = np.arccos(np.clip(v[:, 2], -1, 1))
    ph = np.arctan2(v[:, 1], v[:, 0])
    v = v * (r * (1 + amp * np.sin(3 * th) * np.cos(2 * ph + phase)))[:, None]
    south = len(v) - 1
    ring = lambda i, j: 1 + (i - 1) * segments + (j % segments)  # noqa: E731
    t = [(0, ring(1, j), ring(1, j + 1)) for j in range(segments)]
    for i in range(1, rings - 1):
        for j in range(segments):
            t += [(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)), (ring(i, j), ring(i + 1, j + 1), ring(i, j + 1))]
    t += [(south, ring(rings - 1, j + 1), ring(rings - 1, j)) for j in range(segments)]
    return v, np.array(t)


@pytest.fixture(scope="module")
def grain_folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("lumpy")
    for k in range(6):
        v, t = lumpy(1.0 + 0.1 * k, 0.3, 0.9 * k)
        (d / f"g{k}.ply").write_bytes(ply_bytes(v, t, {}, "lumpy test grain"))
    return str(d)


def meshes_spec(folder, **over):
    s = {"seed": 4, "element": {"size_um": 90.0},
         "grains": {"source": "meshes", "meshes": folder, "count": 12, "size_um": 36.0, "volume_fraction": 0.25},
         "packing": {"relax_sweeps": 5, "min_gap_um": 1.0},
         "bond": {"volume_fraction": 0.10}}
    for k, v in over.items():
        s[k].update(v)
    return spec.validate(s)


def test_spec_keys_name_what_is_missing():
    with pytest.raises(SpecError) as e:
        spec.validate({"grains": {"source": "meshes"}})
    assert e.value.key == "grains.meshes"
    with pytest.raises(SpecError) as e:
        spec.validate({"grains": {"source": "ct", "ct": {"volume": "x"}}})
    assert e.value.key == "grains.ct.voxel_size_um"
    with pytest.raises(SpecError) as e:
        spec.validate({"grains": {"source": "stones"}})
    assert "convex, meshes, ct" in str(e.value)
    with pytest.raises(SpecError) as e:
        spec.validate({"grains": {"ct": {"threshold": "high"}}})
    assert e.value.key == "grains.ct.threshold"


def test_relative_paths_are_relative_to_the_spec_file(tmp_path):
    (tmp_path / "sub").mkdir()
    f = tmp_path / "sub" / "s.toml"
    f.write_text('[grains]\nsource = "meshes"\nmeshes = "../grains"\n')
    assert spec.load(str(f))["grains"]["meshes"] == str(tmp_path / "grains")


def test_bad_folder_and_bad_file_are_named(tmp_path, grain_folder):
    with pytest.raises(SpecError, match="no such file or folder"):
        grain_sources.library_files(str(tmp_path / "nothing"))
    with pytest.raises(SpecError, match="no grain files"):
        grain_sources.library_files(str(tmp_path))
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "a.stl").write_bytes(b"solid x\nendsolid x\n")
    s = meshes_spec(str(bad))
    with pytest.raises(SpecError) as e:
        grain_sources.library_grains(s, native.load())
    assert "a.stl" in str(e.value)


def test_draw_and_rescale(grain_folder):
    nat = native.load()
    s = meshes_spec(grain_folder)
    grains, summary = grain_sources.library_grains(s, nat)
    assert len(grains) == 12 and summary["library_grains"] == 6 and summary["distinct_grains_drawn"] == 6
    assert all(not g.convex and g.shape == "mesh" for g in grains)
    mean = np.mean([g.size for g in grains])
    assert mean == pytest.approx(0.9204482076268573 * 36.0, rel=1e-9)
    # Without replacement while the library lasts: the first six draws are all different.
    assert len(set(summary["files"][:6])) == 6


class Staged:
    """Grains, packing and box cut of a spec (the stages before the mesh)."""

    def __init__(self, s):
        nat = native.load()
        self.grains, _ = grain_sources.library_grains(s, nat)
        params = pipeline.packing_params(s, nat)
        self.packing = nat.pack_grains(self.grains, params, s["seed"])
        if len(self.packing.image_of):  # Monte Carlo: images across the periodic cell
            self.grains = nat.with_images(self.grains, self.packing)
        self.element = nat.cut_element(self.grains, self.packing, params.box)


@pytest.fixture(scope="module")
def staged(grain_folder):
    return Staged(meshes_spec(grain_folder))


def test_non_convex_packing_meets_the_fraction_and_keeps_the_gap(staged):
    r = staged
    # The box cut's clipper and the packing's in-box volumes of these lumpy grains
    # differ by up to about 2e-6 of the box (1.6e-6 with the Monte Carlo packing's 18
    # images here, 1.7e-7 with the paper's method); convex grains agree to 1e-9.
    assert r.element.grain_fraction == pytest.approx(0.25, abs=5e-6)
    # Independent check: brute-force triangle distances between every pair of
    # posed grains whose bounding spheres come within the gap, at least the gap.
    nat = native.load()
    rot, tr = r.packing.rotations, r.packing.translations
    world = [(np.asarray(g.vertices) @ rot[i].T + tr[i], np.asarray(g.triangles)) for i, g in enumerate(r.grains)]
    closest, pairs = np.inf, 0
    for i in range(len(world)):
        for j in range(i + 1, len(world)):
            ci, ri = r.grains[i].bounding_sphere
            cj, rj = r.grains[j].bounding_sphere
            if np.linalg.norm((rot[i] @ ci + tr[i]) - (rot[j] @ cj + tr[j])) > ri + rj + 1.0:
                continue
            pairs += 1
            closest = min(closest, nat.mesh_surface_distance(*world[i], *world[j]))
    assert pairs > 0 and closest >= 1.0 * (1 - 1e-9)
    # Every box-cut grain is a valid closed mesh (caps of non-convex cuts included).
    for g in r.element.grains:
        assert nat.check_mesh(g.vertices, g.triangles)["ok"], g.id


def test_same_seed_same_arrangement(staged, grain_folder):
    again = Staged(meshes_spec(grain_folder))
    assert np.array_equal(again.packing.translations, staged.packing.translations)
    assert np.array_equal(again.packing.rotations, staged.packing.rotations)
    assert [g.volume for g in again.element.grains] == [g.volume for g in staged.element.grains]


def test_ct_library_is_extracted_once_and_reused(tmp_path, monkeypatch):
    # Two cubes and a sphere in a noisy volume (the segmentation itself is tested in test_ct.py).
    z, y, x = np.indices((40, 40, 60))
    vol = ((abs(z - 12) < 6) & (abs(y - 12) < 6) & (abs(x - 12) < 6)) | \
          ((z - 25) ** 2 + (y - 25) ** 2 + (x - 40) ** 2 <= 64) | \
          ((abs(z - 25) < 5) & (abs(y - 12) < 5) & (abs(x - 45) < 5))
    grey = np.where(vol, 200, 60).astype(np.uint8)
    np.save(tmp_path / "v.npy", grey)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    ct = spec.validate({"grains": {"source": "ct", "ct": {"volume": str(tmp_path / "v.npy"), "voxel_size_um": 2.0,
                                                           "min_voxels": 50, "specimen_mask": "none"}}})["grains"]["ct"]
    folder, info = grain_sources.ct_library(ct)
    assert not info["reused"] and info["grains"] == 3
    assert folder.startswith(str(tmp_path / "cache"))
    with open(os.path.join(folder, "index.json")) as fh:
        index = json.load(fh)
    assert index["extraction"]["voxel_size_um"] == 2.0 and index["counts"]["valid surfaces"] == 3
    folder2, info2 = grain_sources.ct_library(ct)
    assert folder2 == folder and info2["reused"]
    # Other options are another library.
    ct3 = dict(ct, faces=200)
    assert grain_sources.library_folder(ct3) != folder
