"""A corpus of bad inputs (specs, meshes, volumes, images, JSON, tampered outputs,
output paths): each gets exit status 2, one line that names the file or key and
says what is wrong, no traceback, and ends well within a bound (the subprocess's
timeout: a hang fails the test instead of stalling the tier)."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import ADDON, SMALL_SPEC, run_cli

BOUND_S = 300  # generous: a loaded CI machine; a hang would take hours


def vitrify(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=ADDON)
    return subprocess.run([sys.executable, "-m", "vitrify", *args], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=BOUND_S)


def assert_refused(proc, *needles):
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr, proc.stderr
    assert lines and lines[-1].startswith("vitrify: invalid input: "), proc.stderr
    for n in needles:
        assert n in lines[-1], (n, proc.stderr)


@pytest.fixture(scope="module")
def element(tmp_path_factory):
    """A small generated element to tamper with."""
    out = tmp_path_factory.mktemp("el") / "run"
    spec = out.parent / "small.toml"
    spec.write_text(SMALL_SPEC)
    proc = run_cli("generate", str(spec), "-o", str(out), "-q")
    assert proc.returncode == 0, proc.stderr
    return out


# -- specs --------------------------------------------------------------------------

def test_spec_paths_that_are_not_files(tmp_path):
    fifo = tmp_path / "spec.toml"
    os.mkfifo(fifo)
    assert_refused(vitrify("generate", str(fifo), "-o", str(tmp_path / "o")), str(fifo), "FIFO")
    assert_refused(vitrify("generate", "/dev/zero", "-o", str(tmp_path / "o")), "/dev/zero", "character device")
    assert_refused(vitrify("generate", str(tmp_path), "-o", str(tmp_path / "o")), "is a folder")
    big = tmp_path / "big.toml"
    with open(big, "wb") as fh:
        fh.truncate(2 * 1024 * 1024)
    assert_refused(vitrify("generate", str(big), "-o", str(tmp_path / "o")), str(big), "more than")
    assert not (tmp_path / "o").exists()  # nothing made for a refused run


@pytest.mark.parametrize("text,key", [
    ("a = " + "[" * 3000 + "]" * 3000 + "\n", "nested too deeply"),
    ("[mesh]\nmax_tet_volume_um3 = 1e-6\n", "mesh.max_tet_volume_um3"),
    ("[mesh]\nmax_grain_face_area_um2 = 1e-6\n", "mesh.max_grain_face_area_um2"),
    ("[grains]\ncount = 100000\n", "grains.count"),
    ("[element]\nsize_um = 100000\n", "mesh.max_tet_volume_um3"),
    (b"\xff\xfe[grains]\n", "not UTF-8"),
], ids=["deep", "tiny-tets", "tiny-faces", "count", "huge-box", "not-utf8"])
def test_specs_that_cannot_run_are_refused_at_once(tmp_path, text, key):
    path = tmp_path / "s.toml"
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    proc = vitrify("generate", str(path), "-o", str(tmp_path / "o"))
    assert_refused(proc, key)
    if key.startswith("mesh."):
        assert "tetrahedra" in proc.stderr and "GB" in proc.stderr  # the numbers


def test_a_memory_bound_of_the_users_own(tmp_path):
    proc = vitrify("generate", "-o", str(tmp_path / "o"), "--max-memory-gb", "0.2")
    assert_refused(proc, "mesh.max_tet_volume_um3", "0.2 GB allowed")


# -- output folders -------------------------------------------------------------------

def test_output_folders_that_are_not_the_runs_own(tmp_path, element):
    foreign = tmp_path / "theirs"
    foreign.mkdir()
    (foreign / "report.json").write_text('{"their": "report"}\n')
    (foreign / "element.vtu").write_text("their mesh\n")
    assert_refused(vitrify("generate", "-o", str(foreign)), str(foreign), "not a Vitrify output", "--force")
    assert (foreign / "report.json").read_text() == '{"their": "report"}\n'
    for system in ("/", "/usr", "/tmp", os.path.expanduser("~")):
        assert_refused(vitrify("generate", "-o", system), "system or home folder")
    f = tmp_path / "file"
    f.write_text("x")
    assert_refused(vitrify("generate", "-o", str(f)), "not a directory")
    # the spec itself as the output folder's name, and a spec folder as the output
    spec = tmp_path / "s.toml"
    spec.write_text(SMALL_SPEC)
    assert_refused(vitrify("generate", str(spec), "-o", str(spec)), "is the input")
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    shutil.copy(os.path.join(ADDON, "tests", "data", "small.toml"), meshes / "x.txt")
    (tmp_path / "m.toml").write_text(f'[grains]\nsource = "meshes"\nmeshes = "{meshes}"\n')
    assert_refused(vitrify("generate", str(tmp_path / "m.toml"), "-o", str(meshes)), "is the input")


def test_force_writes_beside_the_users_files(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me\n")
    spec = tmp_path / "s.toml"
    spec.write_text(SMALL_SPEC)
    proc = vitrify("generate", str(spec), "-o", str(out), "-q", "--force")
    assert proc.returncode == 0, proc.stderr
    assert (out / "notes.txt").read_text() == "keep me\n"
    assert (out / "report.json").is_file()


def test_a_new_element_drops_the_old_ones_sections_and_compare_sees_stale_ones(tmp_path, element):
    run = tmp_path / "run"
    shutil.copytree(element, run)
    assert vitrify("section", str(run)).returncode == 0
    sections = run / "sections"
    kept = tmp_path / "sections_of_the_first"
    shutil.copytree(sections, kept)
    spec = tmp_path / "s.toml"
    spec.write_text(SMALL_SPEC)
    proc = vitrify("generate", str(spec), "-o", str(run), "-q", "--seed", "9")
    assert proc.returncode == 0, proc.stderr
    assert not sections.exists()  # derived from the old element: gone with it
    shutil.copytree(kept, sections)  # put back by hand: compare must notice
    real = tmp_path / "real.json"
    real.write_text(json.dumps({"images": []}))
    assert_refused(vitrify("compare", str(run), str(real), "-o", str(tmp_path / "r.html")),
                   "was not made from the element beside it")


def test_outputs_that_are_inputs(tmp_path):
    from PIL import Image

    img = tmp_path / "a.png"
    Image.fromarray(np.full((64, 64), 100, np.uint8)).save(img)
    before = img.read_bytes()
    assert_refused(vitrify("analyze-image", str(img), "--pixel-um", "1", "-o", str(img)), "is one of the images")
    assert img.read_bytes() == before
    stats = tmp_path / "s.json"
    stats.write_text(json.dumps({"images": [{"area_fractions": {}}]}))
    assert_refused(vitrify("compare", str(stats), str(stats), "-o", str(stats)), str(stats))


def test_twin_output_checked_before_the_work(tmp_path):
    f = tmp_path / "exists"
    f.write_text("x")
    proc = vitrify("twin", os.path.join(ADDON, "tests", "data"), "--voxel-um", "1", "-o", str(f))
    assert_refused(proc, str(f), "not a directory")


# -- files that are not what they say -------------------------------------------------

@pytest.mark.parametrize("header,needle", [
    ("sizes: -5 10 10", "must be positive"),
    ("sizes: 1099511627776 1099511627776 1000000", "voxels would need"),
    ("sizes: a b c", "whole numbers"),
    ("sizes: 4 4", "dimension 2"),
    ("sizes: 4 4 4\nbyte skip: x", "byte skip"),
    ("sizes: 4 4 4\nencoding: gzip", "encoding"),
], ids=["negative", "exbibytes", "letters", "2d", "byte-skip", "gzip"])
def test_malformed_nrrd_headers(tmp_path, header, needle):
    p = tmp_path / "v.nrrd"
    p.write_bytes(f"NRRD0004\ntype: uchar\ndimension: 3\n{header}\n\n".encode() + b"\0" * 64)
    assert_refused(vitrify("twin", str(p), "--voxel-um", "1", "-o", str(tmp_path / "t")), str(p), needle)


def test_volumes_and_images_that_are_not_files(tmp_path):
    fifo = tmp_path / "slice.png"
    os.mkfifo(fifo)
    assert_refused(vitrify("analyze-image", str(fifo), "--pixel-um", "1", "-o", str(tmp_path / "o.json")), "FIFO")
    npy = tmp_path / "v.npy"
    np.save(npy, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    assert_refused(vitrify("twin", str(npy), "--voxel-um", "1", "-o", str(tmp_path / "t")), str(npy), "Python objects")
    junk = tmp_path / "j.tif"
    junk.write_bytes(b"II*\0" + os.urandom(200))
    assert_refused(vitrify("twin", str(junk), "--voxel-um", "1", "-o", str(tmp_path / "t")), str(junk))


def test_sixteen_bit_png_is_read_at_its_depth(tmp_path):
    """A 16-bit image and its 8-bit copy (value // 256) are the same structure: the
    phase fractions agree (they differed as 0.985 against 0.088 when the reader
    clipped 16 bits to 8)."""
    from PIL import Image

    rng = np.random.default_rng(3)
    a = np.full((240, 240), 8000.0)
    a[:, 80:160] = 30000.0  # bond band
    a[60:180, 160:220] = 52000.0  # grain block
    a[20:60, 20:60] = 52000.0
    a = (a + rng.normal(0, 600, a.shape)).clip(0, 65535).astype(np.uint16)
    Image.fromarray(a).save(tmp_path / "g16.png")
    Image.fromarray((a // 256).astype(np.uint8)).save(tmp_path / "g8.png")
    fr = {}
    for name in ("g16", "g8"):
        proc = vitrify("analyze-image", str(tmp_path / f"{name}.png"), "--pixel-um", "1", "--mask", "none",
                       "-o", str(tmp_path / f"{name}.json"))
        assert proc.returncode == 0, proc.stderr
        fr[name] = json.loads((tmp_path / f"{name}.json").read_text())["area_fractions"]
    for phase in ("grain", "bond", "pore"):
        assert fr["g16"][phase]["mean"] == pytest.approx(fr["g8"][phase]["mean"], abs=0.002)
    assert fr["g16"]["grain"]["mean"] == pytest.approx((120 * 60 + 40 * 40) / 240 ** 2, abs=0.01)


def test_grain_meshes_sized_before_decoding_and_symlink_loops(tmp_path):
    big = tmp_path / "junk.stl"
    with open(big, "wb") as fh:
        fh.truncate(2 * 1024 ** 3)  # sparse: 2 GB that take no disk
    proc = vitrify("check-mesh", str(big))
    assert proc.returncode == 2 and "more than the 134217728 allowed" in proc.stdout, proc.stdout
    loop = tmp_path / "loop" / "a"
    loop.mkdir(parents=True)
    shutil.copy(os.path.join(ADDON, "tests", "data", "small.toml"), loop / "not_a_mesh.txt")
    (loop / "g.stl").write_text("solid x\nendsolid x\n")
    os.symlink("..", loop / "up")
    os.symlink(".", loop / "self")
    proc = vitrify("check-mesh", str(tmp_path / "loop"))
    assert proc.returncode == 2
    assert proc.stdout.count("g.stl") == 1, proc.stdout  # each real file once


# -- JSON and tampered outputs --------------------------------------------------------

@pytest.mark.parametrize("content,needle", [
    ("[1, 2, 3]", "not a 'vitrify section' sections.json"),
    ('{"sections": [{"statistics": 5}]}', "not a 'vitrify section' sections.json"),
    ("[" * 100000 + "]" * 100000, "not JSON"),
    ("{not json", "not JSON"),
    (b"\xff\xfe\x00", "not UTF-8"),
    ('{"sections": []}', "no sections"),
], ids=["list", "wrong-types", "deep", "broken", "not-utf8", "empty"])
def test_compare_refuses_malformed_json(tmp_path, content, needle):
    model = tmp_path / "model.json"
    (model.write_bytes if isinstance(content, bytes) else model.write_text)(content)
    real = tmp_path / "real.json"
    real.write_text('{"images": []}')
    assert_refused(vitrify("compare", str(model), str(real), "-o", str(tmp_path / "r.html")), str(model), needle)


def test_tampered_element_files(tmp_path, element):
    from vitrify.io.vtu import read_vtu, vtu_bytes

    run = tmp_path / "run"
    shutil.copytree(element, run)
    points, tets, cells = read_vtu(str(run / "element.vtu"))
    (run / "element.vtu").write_bytes(vtu_bytes(points, tets, {"region": cells["region"]}))
    assert_refused(vitrify("section", str(run)), "element.vtu", "no cell data grain_id")
    (run / "element.vtu").write_bytes(b"<VTKFile>" + os.urandom(1000))
    assert_refused(vitrify("section", str(run)), "element.vtu")
    shutil.copy(element / "element.vtu", run / "element.vtu")
    (run / "grains.ply").write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\n" + os.urandom(300))
    proc = vitrify("render", str(run), "--engine", "workbench")
    assert_refused(proc, "grains.ply")
    assert "Blender" not in proc.stderr  # refused before Blender starts


# -- a second round: what a hostile review found -------------------------------------

def test_a_folder_with_a_versioned_report_is_still_the_users(tmp_path):
    u = tmp_path / "u"
    (u / "sections").mkdir(parents=True)
    (u / "report.json").write_text('{"version": "2.1"}\n')
    (u / "cutaway.png").write_text("their picture\n")
    (u / "sections" / "mine.csv").write_text("1,2\n")
    (u / "notes.txt").write_text("notes\n")
    spec = tmp_path / "s.toml"
    spec.write_text(SMALL_SPEC)
    assert_refused(vitrify("generate", str(spec), "-o", str(u), "-q"), "not a Vitrify output")
    assert (u / "report.json").read_text() == '{"version": "2.1"}\n'
    proc = vitrify("generate", str(spec), "-o", str(u), "-q", "--force")
    assert proc.returncode == 0, proc.stderr
    # --force replaces the set's own names only: renders and sections of theirs stay
    assert (u / "cutaway.png").read_text() == "their picture\n"
    assert (u / "sections" / "mine.csv").read_text() == "1,2\n"
    assert (u / "notes.txt").read_text() == "notes\n"


def test_special_files_where_outputs_go(tmp_path, element):
    import stat

    from PIL import Image

    img = tmp_path / "a.png"
    Image.fromarray(np.full((64, 64), 100, np.uint8)).save(img)
    assert_refused(vitrify("analyze-image", str(img), "--pixel-um", "1", "-o", "/dev/null"), "/dev/null")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    os.symlink("/dev/zero", tmp_path / "zero.json")
    assert_refused(vitrify("analyze-image", str(img), "--pixel-um", "1", "-o", str(tmp_path / "zero.json")),
                   "character device")
    assert_refused(vitrify("analyze-image", str(img), "--pixel-um", "1", "-o", str(tmp_path / "no" / "o.json")),
                   "no such folder")
    # A FIFO where a folder's marker would be: refused at once, not read forever.
    fifo_dir = tmp_path / "fifo"
    fifo_dir.mkdir()
    os.mkfifo(fifo_dir / "report.json")
    (fifo_dir / "user.txt").write_text("x")
    assert_refused(vitrify("generate", "-o", str(fifo_dir)), "not a Vitrify output")
    run = tmp_path / "run"
    shutil.copytree(element, run)
    os.remove(run / "report.json")
    os.mkfifo(run / "report.json")
    assert_refused(vitrify("render", str(run)), "report.json", "FIFO")


@pytest.mark.parametrize("args,needle", [
    (["--h", "nan"], "--h"), (["--h", "0"], "--h"), (["--h", "-1"], "--h"),
    (["--pixel-um", "inf"], "--pixel-um"), (["--pixel-um", "1e-300"], "--pixel-um"),
    (["--pixel-um", "1e300"], "--pixel-um"), (["--thresholds", "nan", "5"], "--thresholds"),
], ids=["h-nan", "h-0", "h-negative", "pixel-inf", "pixel-tiny", "pixel-huge", "threshold-nan"])
def test_analysis_options_out_of_range(tmp_path, args, needle):
    from PIL import Image

    img = tmp_path / "a.png"
    Image.fromarray(np.tile(np.arange(64, dtype=np.uint8) * 4, (64, 1))).save(img)
    base = {"--pixel-um": "1"}
    given = dict(zip(args[::2], args[1::2])) if args[0] != "--thresholds" else {}
    cmd = ["analyze-image", str(img), "-o", str(tmp_path / "o.json")]
    for k, v in {**base, **given}.items():
        cmd += [k, v]
    if args[0] == "--thresholds":
        cmd += args
    assert_refused(vitrify(*cmd), needle)


def test_command_options_out_of_range(tmp_path, element):
    assert_refused(vitrify("generate", "-o", str(tmp_path / "o"), "--threads", str(10 ** 20)), "--threads")
    assert_refused(vitrify("section", str(element), "--random", "2", "--seed", "-1"), "--seed")
    assert_refused(vitrify("section", str(element), "--random", "100000000"), "--random")
    assert_refused(vitrify("twin", str(tmp_path), "--voxel-um", "1e-300", "-o", str(tmp_path / "t")), "--voxel-um")
    assert_refused(vitrify("twin", str(tmp_path), "--voxel-um", "1", "--in-box", str(10 ** 9),
                           "-o", str(tmp_path / "t")), "--in-box")
    assert not (tmp_path / "o").exists() and not (tmp_path / "t").exists()


@pytest.mark.parametrize("text,key", [
    ("seed = " + "9" * 400 + "\n", "seed"),
    ("[grains]\nsize_um = " + "9" * 400 + "\n", "grains.size_um"),
    ('[grains]\nsource = "meshes"\nmeshes = "a\\u0000b"\n', "grains.meshes"),
    ('[grains.ct]\nsplit_h_voxels = 0.0\n', "grains.ct.split_h_voxels"),
], ids=["long-int", "long-int-float", "nul-path", "h-zero"])
def test_spec_values_that_broke_the_checks(tmp_path, text, key):
    path = tmp_path / "s.toml"
    path.write_text(text)
    proc = vitrify("spec", str(path))
    assert_refused(proc, key)
    assert len(proc.stderr) < 400  # a 400-digit number is not repeated back


def test_float_and_wide_tiffs(tmp_path):
    import tifffile

    from vitrify.analysis.images import ImageError
    from vitrify.io.images import read_grey

    a = np.arange(64 * 64, dtype=np.uint32).reshape(64, 64) * 1_000_000  # above 2^31
    tifffile.imwrite(tmp_path / "u32.tif", a)
    assert (read_grey(str(tmp_path / "u32.tif")) == a).all()  # not wrapped to negative int32
    f = np.ones((32, 32), np.float64)
    tifffile.imwrite(tmp_path / "f64.tif", f)
    assert read_grey(str(tmp_path / "f64.tif")).dtype == np.float64
    f[3, 4] = np.nan
    tifffile.imwrite(tmp_path / "nan.tif", f.astype(np.float32))
    with pytest.raises(ImageError, match="NaN or infinite"):
        read_grey(str(tmp_path / "nan.tif"), "image", ImageError)
    with tifffile.TiffWriter(tmp_path / "pages.tif") as tw:
        for _ in range(3):
            tw.write(np.zeros((16, 16), np.uint8), photometric="minisblack")
    assert_refused(vitrify("analyze-image", str(tmp_path / "pages.tif"), "--pixel-um", "1",
                           "-o", str(tmp_path / "o.json")), "3 pages")
    np.save(tmp_path / "strings.npy", np.full((4, 4, 4), "abc"))
    assert_refused(vitrify("twin", str(tmp_path / "strings.npy"), "--voxel-um", "1", "-o", str(tmp_path / "t")),
                   "not grey values")


def test_meshes_that_were_slow_to_refuse(tmp_path):
    obj = tmp_path / "ring.obj"
    n = 20000
    obj.write_text("".join(f"v {np.cos(k):.6f} {np.sin(k):.6f} 0\n" for k in range(n)) +
                   "f " + " ".join(str(k + 1) for k in range(n)) + "\n")
    proc = vitrify("check-mesh", str(obj))
    assert proc.returncode == 2 and "a face of 20000 vertices" in proc.stdout, proc.stdout
    ply = tmp_path / "empty_rows.ply"
    ply.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                    b"property float z\nelement face 3000000\nproperty list uchar int vertex_indices\nend_header\n"
                    + bytes(3000000))
    proc = vitrify("check-mesh", str(ply))
    assert proc.returncode == 2 and "a face of 0 vertices" in proc.stdout, proc.stdout


def test_element_files_that_are_not_elements(tmp_path, element):
    from vitrify.io.vtu import read_vtu, vtu_bytes

    run = tmp_path / "run"
    shutil.copytree(element, run)
    points, tets, cells = read_vtu(str(element / "element.vtu"))
    for t in (tets[:0], np.column_stack([tets[:, 0], tets[:, 0], tets[:, 2], tets[:, 3]])):
        (run / "element.vtu").write_bytes(vtu_bytes(points, t, {k: v[:len(t)] for k, v in cells.items()}))
        assert_refused(vitrify("section", str(run)), "element.vtu", "not an element")


@pytest.mark.parametrize("edit,needle", [
    (lambda r: r.__setitem__("pixel_um", "abc"), "pixel_um"),
    (lambda r: r.__setitem__("min_section_area_um2", {"x": 1}), "min_section_area_um2"),
    (lambda r: r["gap_um"].__setitem__("values", [float("nan")]), "gap_um.values"),
    (lambda r: r["gap_um"].__setitem__("values", [1e308, -1e308, 5]), "gap_um.values"),
], ids=["pixel-string", "area-table", "values-nan", "values-huge"])
def test_compare_statistics_with_bad_numbers_keep_the_old_report(tmp_path, element, edit, needle):
    from PIL import Image

    rng = np.random.default_rng(1)
    a = np.full((128, 128), 30, np.uint8)
    for _ in range(12):
        r, c = rng.integers(10, 118, 2)
        a[r - 6:r + 6, c - 6:c + 6] = 220
    a[::7, :] = np.maximum(a[::7, :], 120)
    Image.fromarray(a).save(tmp_path / "a.png")
    good = tmp_path / "good.json"
    proc = vitrify("analyze-image", str(tmp_path / "a.png"), "--pixel-um", "1", "--mask", "none", "-o", str(good))
    assert proc.returncode == 0, proc.stderr
    run = tmp_path / "run"
    shutil.copytree(element, run)
    assert vitrify("section", str(run)).returncode == 0
    report = tmp_path / "r.html"
    proc = vitrify("compare", str(run), str(good), "-o", str(report))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(good.read_text())
    doc.setdefault("images")[0].setdefault("gap_um", {"values": [1.0]})
    edit(doc["images"][0])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    assert_refused(vitrify("compare", str(run), str(bad), "-o", str(report)), str(bad), needle)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before  # the old report kept


def test_a_second_cut_by_fewer_planes_leaves_no_old_images(tmp_path, element):
    run = tmp_path / "run"
    shutil.copytree(element, run)
    assert vitrify("section", str(run), "--random", "3").returncode == 0
    assert vitrify("section", str(run)).returncode == 0
    assert sorted(os.listdir(run / "sections")) == ["section_00.png", "section_00_ids.png", "sections.json"]


def test_an_output_folder_under_new_folders_is_made(tmp_path):
    """The README's `vitrify generate -o out/paper` in a fresh folder: both made."""
    spec = tmp_path / "s.toml"
    spec.write_text(SMALL_SPEC)
    proc = vitrify("generate", str(spec), "-o", "out/paper", "-q", cwd=str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out" / "paper" / "report.json").is_file()


def test_long_output_names(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(SMALL_SPEC)
    out = tmp_path / ("L" * 250)
    proc = vitrify("generate", str(spec), "-o", str(out), "-q")
    assert proc.returncode == 0, proc.stderr
    assert (out / "report.json").is_file()


def test_grain_library_folders(tmp_path):
    """A library folder of the user's files is refused before the extraction; a
    broken or endless index.json is named, not a JSONDecodeError or RecursionError."""
    theirs = tmp_path / "lib"
    theirs.mkdir()
    (theirs / "notes.txt").write_text("x")
    vol = tmp_path / "v.npy"
    np.save(vol, np.zeros((8, 8, 8), np.uint8))
    spec = tmp_path / "ct.toml"
    spec.write_text(f'[grains]\nsource = "ct"\n[grains.ct]\nvolume = "{vol}"\nvoxel_size_um = 1.0\n'
                    f'library = "{theirs}"\n')
    assert_refused(vitrify("generate", str(spec), "-o", str(tmp_path / "o")), "not a grain library")
    assert (theirs / "notes.txt").read_text() == "x"
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    for text in ("{broken", '{"grains":' + "[" * 100000 + "]" * 100000 + "}"):
        (meshes / "index.json").write_text(text)
        spec.write_text(f'[grains]\nsource = "meshes"\nmeshes = "{meshes}"\n')
        assert_refused(vitrify("generate", str(spec), "-o", str(tmp_path / "o")), "grains.meshes",
                       "not a grain library index")
