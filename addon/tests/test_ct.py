"""CT grains: volume readers, segmentation of a synthetic volume with known
particles (two of them touching), and the grain library (closed, manifold, no
self-intersections, volume within 3 % of the voxels, bounded distance to the
marching-cubes surface)."""

import json
import os

import numpy as np
import pytest

from vitrify import native
from vitrify.ct import grain_library, segment, volume
from vitrify.errors import InputError
from vitrify.io.staging import STAGING_PREFIX

VOXEL = 2.0  # um

SPHERES = [((20, 20, 20), 7.0), ((20, 20, 60), 6.0), ((45, 40, 34), 7.0), ((45, 40, 47.5), 7.0)]  # last two touch
CUBES = [((50, 15, 15), 12), ((18, 55, 55), 10)]


@pytest.fixture(scope="module")
def phantom():
    rng = np.random.default_rng(4)
    shape = (70, 70, 80)
    z, y, x = np.indices(shape)
    truth = []
    vol = np.zeros(shape, bool)
    for (cz, cy, cx), r in SPHERES:
        m = (z - cz) ** 2 + (y - cy) ** 2 + (x - cx) ** 2 <= r * r
        vol |= m
        truth.append(("sphere", (cz, cy, cx), int(m.sum())))
    for (cz, cy, cx), a in CUBES:
        m = (abs(z - cz) < a / 2) & (abs(y - cy) < a / 2) & (abs(x - cx) < a / 2)
        vol |= m
        truth.append(("cube", (cz, cy, cx), int(m.sum())))
    grey = np.where(vol, 200, 60).astype(np.float32) + rng.normal(0, 8, shape)
    return np.clip(grey, 0, 255).astype(np.uint8), truth


def test_otsu_separates_two_levels():
    v = np.concatenate([np.full(1000, 50), np.full(500, 200)])
    assert 50 <= segment.otsu(v) < 200


def test_segmentation_finds_known_particles_and_splits_the_touching_pair(phantom):
    grey, truth = phantom
    s = segment.segment(grey, segment.SegmentOptions(specimen_mask="none", h_voxels=2.0))
    assert s.counts["components"] == len(truth) - 1  # the touching spheres are one component
    assert s.n == len(truth), s.counts  # and are split
    sizes = np.bincount(s.labels.ravel())
    for kind, centre, voxels in truth:
        label = s.labels[tuple(int(round(c)) for c in centre)]
        assert label > 0, (kind, centre)
        assert sizes[label] == pytest.approx(voxels, rel=0.08), (kind, centre)
    # The touching pair: two labels of about equal size.
    a = s.labels[45, 40, 34]
    b = s.labels[45, 40, 48]
    assert a != b and a > 0 and b > 0


def test_library_grains_are_valid_and_keep_their_volume(phantom, tmp_path):
    grey, truth = phantom
    s = segment.segment(grey, segment.SegmentOptions(specimen_mask="none", h_voxels=2.0))
    grains = grain_library.build_library(s.labels, VOXEL, target_faces=300)
    assert len(grains) == len(truth)
    nat = native.load()
    for g in grains:
        c = nat.check_mesh(g.vertices, g.triangles)
        assert c["ok"], c["problems"]
        assert g.volume_um3 == pytest.approx(g.voxel_volume_um3, rel=0.03)
        assert len(g.triangles) < g.faces_before
    # Hausdorff distance between the decimated and the marching-cubes surface, both
    # ways, with the surfaces sampled densely (the sampling adds at most a fraction
    # of a triangle): within a voxel.
    from scipy.spatial import cKDTree

    def samples(v, t, n=8):
        w = np.array([(i, j, n - i - j) for i in range(n + 1) for j in range(n + 1 - i)], float) / n
        return np.einsum("sk,tkd->tsd", w, v[t]).reshape(-1, 3)

    for g in grains:
        dv, dt, _, (mv, mt) = grain_library.grain_surface(s.labels == g.label, VOXEL, 300, keep_marching_cubes=True)
        a, b = samples(dv, dt), samples(mv, mt, 2)
        hausdorff = max(cKDTree(b).query(a)[0].max(), cKDTree(a).query(b)[0].max())
        assert hausdorff < VOXEL, (g.label, hausdorff)
    folder = grain_library.write_library(grains, str(tmp_path / "lib"), "phantom", VOXEL)
    index = json.load(open(os.path.join(folder, "index.json")))
    assert len(index["grains"]) == len(truth)
    for e in index["grains"]:
        assert os.path.exists(os.path.join(folder, e["file"]))
        for key in ("volume_um3", "bounding_sphere", "principal_axes", "voxels"):
            assert key in e
    assert not [f for f in os.listdir(tmp_path) if f.startswith(STAGING_PREFIX)]


def test_volume_readers_round_trip(tmp_path, phantom):
    grey, _ = phantom
    np.save(tmp_path / "v.npy", grey)
    (tmp_path / "v.raw").write_bytes(grey.tobytes())
    z, y, x = grey.shape
    (tmp_path / "v.nhdr").write_text(f"NRRD0004\ntype: uint8\ndimension: 3\nsizes: {x} {y} {z}\nencoding: raw\n"
                                     f"data file: v.raw\n\n")
    import tifffile
    from PIL import Image

    tifffile.imwrite(tmp_path / "v.tif", grey)
    (tmp_path / "slices").mkdir()
    for k in range(z):
        Image.fromarray(grey[k]).save(tmp_path / "slices" / f"s{k}.png")  # natural order: s2 before s10
    for p in ("v.npy", "v.nhdr", "v.tif", "slices"):
        v = volume.read_volume(str(tmp_path / p), VOXEL)
        assert np.array_equal(np.asarray(v.data), grey), p
    with pytest.raises(volume.VolumeError, match="voxel_size_um"):
        volume.read_volume(str(tmp_path / "v.npy"), 0)
    with pytest.raises(volume.VolumeError, match="no such file"):
        volume.read_volume(str(tmp_path / "missing.npy"), 1.0)


def test_sixteen_bit_slices_and_bad_slices(tmp_path):
    import tifffile

    d = tmp_path / "s16"
    d.mkdir()
    data = (np.arange(3 * 16 * 16).reshape(3, 16, 16) * 40).astype(">u2")
    for k in range(3):
        tifffile.imwrite(d / f"z{k}.tif", data[k])
    v = volume.read_volume(str(d), 1.0)
    assert np.array_equal(np.asarray(v.data).astype(np.int64), data.astype(np.int64))  # not cut to 8 bits
    (d / "z3.tif").write_bytes(b"not an image")
    with pytest.raises(volume.VolumeError, match="z3.tif: not an image PIL can read|z3.tif: cannot read it"):
        volume.read_volume(str(d), 1.0)


def test_nrrd_crlf_and_byte_skip(tmp_path, phantom):
    grey, _ = phantom
    z, y, x = grey.shape
    head = f"NRRD0004\r\ntype: uint8\r\ndimension: 3\r\nsizes: {x} {y} {z}\r\nencoding: raw\r\n\r\n".encode()
    (tmp_path / "a.nrrd").write_bytes(head + grey.tobytes())
    assert np.array_equal(np.asarray(volume.read_volume(str(tmp_path / "a.nrrd"), 1.0).data), grey)
    (tmp_path / "b.raw").write_bytes(b"\0" * 16 + grey.tobytes())
    (tmp_path / "b.nhdr").write_text(f"NRRD0004\ntype: uint8\ndimension: 3\nsizes: {x} {y} {z}\nencoding: raw\n"
                                     "byte skip: 16\ndata file: b.raw\n\n")
    assert np.array_equal(np.asarray(volume.read_volume(str(tmp_path / "b.nhdr"), 1.0).data), grey)


def test_thin_grains_survive_the_split_and_crops_need_no_air():
    vol = np.full((30, 40, 40), 60, np.uint8)
    vol[10:12, 5:35, 5:35] = 200   # a plate two voxels thick: no h-maximum at h = 2
    vol[18:24, 15:21, 15:21] = 200  # a cube
    s = segment.segment(vol, segment.SegmentOptions(specimen_mask="none", h_voxels=2.0))
    assert s.n == 2, s.counts
    # Two grey levels look like a specimen in air to "auto"; it says what to do
    # instead of finding nothing.
    with pytest.raises(ValueError, match="specimen_mask = 'none'"):
        segment.segment(vol, segment.SegmentOptions(specimen_mask="auto", h_voxels=2.0))
    with pytest.raises(ValueError, match="no specimen"):
        segment.segment(np.zeros((8, 8, 8), np.uint8), segment.SegmentOptions())


def test_library_refuses_to_replace_other_files(tmp_path):
    d = tmp_path / "results"
    d.mkdir()
    (d / "notes.txt").write_text("keep me")
    with pytest.raises(InputError, match="not a grain library"):
        grain_library.write_library([], str(d), "x", 1.0)
    assert (d / "notes.txt").exists()
