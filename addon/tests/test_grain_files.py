"""Grain meshes from files: readers, the documented repairs, clear errors, and the
sweep over the 160 defect meshes of ../shared/data/defect-meshes/."""

import glob
import os
import struct

import numpy as np
import pytest

from vitrify import native
from vitrify.io.grain_files import GrainFileError, load_grain_mesh

# The shared real data lives beside the project (../shared/data, its README); a
# checkout without it cannot run the sweep, and says so rather than passing.
DEFECTS = os.environ.get("VITRIFY_SHARED_DATA", os.path.join(
    os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))), "shared", "data"))
DEFECTS = os.path.join(DEFECTS, "defect-meshes")
needs_data = pytest.mark.skipif(not os.path.isdir(DEFECTS), reason=f"shared data not found at {DEFECTS} "
                                "(set VITRIFY_SHARED_DATA)")

CUBE_V = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
CUBE_T = np.array([[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4],
                   [2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]])


def volume(v, t):
    return np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum() / 6


def write_binary_stl(path, v, t):
    with open(path, "wb") as fh:
        fh.write(b"\0" * 80 + struct.pack("<I", len(t)))
        for tri in t:
            fh.write(struct.pack("<3f", 0, 0, 0) + v[tri].astype("<f4").tobytes() + b"\0\0")


def write_ascii_stl(path, v, t):
    with open(path, "w") as fh:
        fh.write("solid cube\n")
        for tri in t:
            fh.write(" facet normal 0 0 0\n  outer loop\n")
            for p in v[tri]:
                fh.write(f"   vertex {p[0]:.9g} {p[1]:.9g} {p[2]:.9g}\n")
            fh.write("  endloop\n endfacet\n")
        fh.write("endsolid cube\n")


def independent_check(g):
    c = native.load().check_mesh(g.vertices, g.triangles)
    assert c["ok"], c["problems"]
    assert volume(g.vertices, g.triangles) > 0


@pytest.mark.parametrize("writer", [write_binary_stl, write_ascii_stl])
def test_stl_triangle_soup_is_welded_into_the_cube(tmp_path, writer):
    p = tmp_path / "cube.stl"
    writer(p, CUBE_V, CUBE_T)
    g = load_grain_mesh(str(p))
    independent_check(g)
    assert len(g.vertices) == 8 and volume(g.vertices, g.triangles) == pytest.approx(1.0, rel=1e-12)
    assert any("merged 28 duplicate vertices" in a for a in g.repairs)


def test_orientation_is_made_consistent_and_outward(tmp_path):
    t = CUBE_T.copy()
    t[::3] = t[::3, ::-1]  # every third triangle flipped
    p = tmp_path / "mixed.stl"
    write_binary_stl(p, CUBE_V, t)
    g = load_grain_mesh(str(p))
    independent_check(g)
    assert volume(g.vertices, g.triangles) == pytest.approx(1.0, rel=1e-12)
    write_binary_stl(p, CUBE_V, CUBE_T[:, ::-1])  # all inward
    g = load_grain_mesh(str(p))
    assert any("face outward" in a for a in g.repairs)
    assert volume(g.vertices, g.triangles) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("missing", [[3], [2, 3]])  # a triangular and a square hole
def test_small_holes_are_closed(tmp_path, missing):
    p = tmp_path / "open.stl"
    write_binary_stl(p, CUBE_V, np.delete(CUBE_T, missing, axis=0))
    g = load_grain_mesh(str(p))
    independent_check(g)
    assert volume(g.vertices, g.triangles) == pytest.approx(1.0, rel=1e-12)
    assert any("filled 1 small holes" in a for a in g.repairs)


def prism(n):
    """An n-gon prism without its top cap: a hole of n edges."""
    a = 2 * np.pi * np.arange(n) / n
    v = np.concatenate([np.stack([np.cos(a), np.sin(a), np.zeros(n)], 1), np.stack([np.cos(a), np.sin(a), np.ones(n)], 1),
                        [[0, 0, 0]]])
    t = []
    for i in range(n):
        j = (i + 1) % n
        t += [[i, j, n + j], [i, n + j, n + i], [2 * n, j, i]]
    return v, np.array(t)


def test_what_cannot_be_repaired_is_a_clear_error(tmp_path):
    p = tmp_path / "prism.stl"
    write_binary_stl(p, *prism(12))
    with pytest.raises(GrainFileError, match="1 holes too large to fill .up to 12 edges") as e:
        load_grain_mesh(str(p))
    assert str(p) in str(e.value)
    two = np.concatenate([CUBE_V, CUBE_V + 3.0])
    p2 = tmp_path / "two.stl"
    write_binary_stl(p2, two, np.concatenate([CUBE_T, CUBE_T + 8]))
    with pytest.raises(GrainFileError, match="2 separate pieces"):
        load_grain_mesh(str(p2))
    for name, content, message in (("x.stl", b"hello", "not an STL file"), ("x.obj", b"v 0 0 0\n", "no faces"),
                                   ("x.ply", b"nope", "not a PLY file"), ("x.off", b"", "unknown file type")):
        q = tmp_path / name
        q.write_bytes(content)
        with pytest.raises(GrainFileError, match=message):
            load_grain_mesh(str(q))
    with pytest.raises(GrainFileError, match="no such file"):
        load_grain_mesh(str(tmp_path / "missing.stl"))


def test_obj_and_ply_readers(tmp_path):
    quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    obj = tmp_path / "cube.obj"
    obj.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in CUBE_V) +
                   "".join("f " + " ".join(f"{i + 1}/1" for i in q) + "\n" for q in quads))
    ascii_ply = tmp_path / "cube_ascii.ply"
    ascii_ply.write_text("ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
                         "element face 6\nproperty list uchar int vertex_indices\nend_header\n" +
                         "".join(f"{x} {y} {z}\n" for x, y, z in CUBE_V) + "".join(f"4 {' '.join(map(str, q))}\n" for q in quads))
    bin_ply = tmp_path / "cube_bin.ply"
    with open(bin_ply, "wb") as fh:
        fh.write(b"ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty double x\nproperty double y\n"
                 b"property double z\nelement face 6\nproperty list uchar int vertex_indices\nproperty int grain_id\n"
                 b"end_header\n")
        fh.write(CUBE_V.astype("<f8").tobytes())
        for q in quads:
            fh.write(struct.pack("<B4i", 4, *q) + struct.pack("<i", 7))
    for p in (obj, ascii_ply, bin_ply):
        g = load_grain_mesh(str(p))
        independent_check(g)
        assert volume(g.vertices, g.triangles) == pytest.approx(1.0, rel=1e-12), p.name


@needs_data
def test_defect_mesh_sweep_gives_a_grain_or_a_clear_error():
    """All 160 files: a valid grain (independently checked) or a GrainFileError that
    names the file and its reasons. Never a crash or a hang (each file is a few ms)."""
    files = sorted(glob.glob(os.path.join(DEFECTS, "*", "*.stl")))
    assert len(files) == 160, DEFECTS
    valid = {}
    for path in files:
        cat = os.path.basename(os.path.dirname(path))
        try:
            g = load_grain_mesh(path)
        except GrainFileError as exc:
            assert exc.reasons and path in str(exc)
            valid.setdefault(cat, []).append(False)
            continue
        independent_check(g)
        valid.setdefault(cat, []).append(True)
    assert all(valid["clean"])
    for cat in ("fragmented", "multiple_components", "self_intersecting", "non_manifold"):
        assert not all(valid[cat]), cat  # their defects are found


def test_check_mesh_command(tmp_path):
    from conftest import run_cli

    good = tmp_path / "cube.stl"
    write_binary_stl(good, CUBE_V, CUBE_T)
    two = tmp_path / "two.stl"
    write_binary_stl(two, np.concatenate([CUBE_V, CUBE_V + 3.0]), np.concatenate([CUBE_T, CUBE_T + 8]))
    proc = run_cli("check-mesh", str(good))
    assert proc.returncode == 0 and "ok, 12 triangles" in proc.stdout, proc.stderr
    proc = run_cli("check-mesh", str(tmp_path))
    assert proc.returncode == 2 and "separate pieces" in proc.stdout
    assert "1 of 2 files are valid grains" in proc.stderr
    proc = run_cli("check-mesh", str(tmp_path / "nothing"))
    assert proc.returncode == 2 and "no such file" in proc.stdout


def test_huge_indices_and_unreadable_files_are_clear_errors(tmp_path):
    p = tmp_path / "big.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n")
    with pytest.raises(GrainFileError, match="cannot read it|refers to vertex"):
        load_grain_mesh(str(p))
    d = tmp_path / "dir.stl"
    d.mkdir()
    with pytest.raises(GrainFileError, match="is a folder, not a file"):
        load_grain_mesh(str(d))


def test_binary_stl_with_trailing_padding(tmp_path):
    p = tmp_path / "padded.stl"
    write_binary_stl(p, CUBE_V, CUBE_T)
    with open(p, "ab") as fh:
        fh.write(b"\0" * 7)
    g = load_grain_mesh(str(p))
    assert volume(g.vertices, g.triangles) == pytest.approx(1.0, rel=1e-12)
