import json
import os

import numpy as np
import pytest

from conftest import SMALL_SPEC, run_cli
from vitrify import native
from vitrify.io.ply import read_ply

ADDON = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # the folder holding the package


def test_paper_case_outputs(paper_run):
    report = json.loads((paper_run / "report.json").read_text())
    for key in ("spec", "seed", "grains_created", "grains_in_box", "grain_volume_fraction",
                "octant_grain_fractions", "timings_s", "version"):
        assert key in report, key
    assert report["seed"] == 1
    assert report["grains_created"] == 125
    assert abs(report["grain_volume_fraction"] - 0.40) < 0.002
    # The paper reports 111 grains after the cut with its layered packing (its method
    # here: 108 +- 4 over seeds 1-10); the random packing cuts more grains at the box
    # faces: 126 +- 3 (docs/packing.md).
    assert 115 <= report["grains_in_box"] <= 140
    assert report["packing"]["method"] == "monte_carlo"
    assert len(report["octant_grain_fractions"]) == 8
    assert np.mean(report["octant_grain_fractions"]) == pytest.approx(report["grain_volume_fraction"], abs=1e-9)
    for stage in ("grains", "packing", "cut", "mesh", "bond", "write", "total"):
        assert report["timings_s"][stage] >= 0
    # Bond (paper section 3): 20 % within the tolerance, in the few secant steps the
    # paper reports.
    assert abs(report["bond_volume_fraction"] - 0.20) < 0.001
    assert report["bond_converged"]
    assert len(report["bond_iterations"]) <= 6
    assert report["bond_iterations"][0]["factor"] == 0.5
    assert report["bridges"] > 0 and report["tetrahedra"] > 0
    assert report["pore_volume_fraction"] == pytest.approx(
        1 - report["grain_volume_fraction"] - report["bond_volume_fraction"], abs=1e-9)
    assert sum(report["bridges_per_grain"].values()) == report["grains_in_box"]
    assert sum(int(k) * v for k, v in report["bridges_per_grain"].items()) == 2 * report["bridges"]
    assert report["spec"]["grains"]["count"] == 125  # spec as applied, defaults filled in


def test_grains_ply_one_closed_component_per_grain(paper_run):
    report = json.loads((paper_run / "report.json").read_text())
    v, t, attrs = read_ply(str(paper_run / "grains.ply"))
    ids = attrs["grain_id"]
    unique = np.unique(ids)
    assert len(unique) == report["grains_in_box"]
    assert set(unique) <= set(range(125 + report["packing"]["images"]))  # images: ids from 125 on
    assert v.min() >= 0.0 and v.max() <= 160.0
    nat = native.load()
    total = 0.0
    for gid in unique:
        faces = t[ids == gid]
        used = np.unique(faces)
        remap = np.full(len(v), -1)
        remap[used] = np.arange(len(used))
        local_v, local_t = v[used], remap[faces]
        check = nat.check_mesh(local_v, local_t)
        assert check["ok"], (gid, check["problems"])
        total += nat.mass_properties(local_v, local_t)["volume"]
    # Volumes summed from the file reproduce the reported fraction.
    assert total / 160.0**3 == pytest.approx(report["grain_volume_fraction"], rel=1e-12)


OUTPUTS = ("grains.ply", "grains.json", "element.vtu", "bridges.ply", "bond.ply", "bond.png", "packing.png")


def test_same_seed_identical_bytes_any_thread_count(tmp_path):
    spec = tmp_path / "small.toml"
    spec.write_text(SMALL_SPEC)
    outs = []
    for name, threads in (("a", "1"), ("b", "2")):
        proc = run_cli("generate", str(spec), "-o", str(tmp_path / name), "--threads", threads, "-q")
        assert proc.returncode == 0, proc.stderr
        outs.append({f: (tmp_path / name / f).read_bytes() for f in OUTPUTS})
    assert outs[0] == outs[1]
    proc = run_cli("generate", str(spec), "-o", str(tmp_path / "d"), "--seed", "4", "-q")
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "d" / "grains.ply").read_bytes() != outs[0]["grains.ply"]


def test_packing_figure_and_randomness_in_the_report(paper_run):
    """packing.png beside the report, and the report's randomness of the default
    (Monte Carlo) packing: no layers along any axis."""
    from PIL import Image

    img = Image.open(paper_run / "packing.png")
    assert img.format == "PNG" and img.size == (1200, 350)
    m = json.loads((paper_run / "report.json").read_text())["randomness"]
    ax = m["structure_factor_along_axes"]
    assert all(a < b for a, b in zip(ax["largest"], ax["random_99th_percentile"])), ax
    assert len(m["pair_correlation"]["r_um"]) == len(m["pair_correlation"]["g"]) > 20
    assert 0.0 <= m["orientation"]["p_value"] <= 1.0 and m["centres"] > 40


def test_bond_figure_beside_the_report(paper_run):
    """bond.png is a PNG of two panels whose bars are the report's numbers: the
    bridges-per-grain bars are its histogram, the neck bars count every bridge."""
    from PIL import Image

    from vitrify.io import figures

    img = Image.open(paper_run / "bond.png")
    assert img.format == "PNG" and img.size == (840, 340)
    report = json.loads((paper_run / "report.json").read_text())
    seen = {}

    # Re-draw from a stand-in of the run with the report's numbers and read the bars back.
    import matplotlib.figure

    saved = matplotlib.figure.Figure.savefig

    def capture(fig, *a, **k):
        left, right = fig.axes
        seen["per_grain"] = {int(round(p.get_x() + p.get_width() / 2)): int(p.get_height()) for p in left.patches}
        seen["necks"] = int(sum(p.get_height() for p in right.patches))
        return saved(fig, *a, **k)

    class Run:
        spec = report["spec"]

        class bond:
            bridges = [type("B", (), {"neck_radius_um": 1.0 + 0.01 * k})() for k in range(report["bridges"])]
            iterations = []

        @staticmethod
        def bridges_per_grain():
            return report["bridges_per_grain"]

        @staticmethod
        def bond_fraction():
            return report["bond_volume_fraction"]

    matplotlib.figure.Figure.savefig = capture
    try:
        png = figures.bond_figure_png(Run)
    finally:
        matplotlib.figure.Figure.savefig = saved
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    want = {int(k): v for k, v in report["bridges_per_grain"].items()}
    assert {k: v for k, v in seen["per_grain"].items() if v} == want
    assert seen["necks"] == report["bridges"]


def test_meshio_reads_every_output_and_volumes_add_up(paper_run):
    import meshio

    report = json.loads((paper_run / "report.json").read_text())
    m = meshio.read(str(paper_run / "element.vtu"))
    p, t = m.points, m.cells_dict["tetra"]
    a = p[t[:, 0]]
    vol = np.abs(np.einsum("ij,ij->i", p[t[:, 1]] - a, np.cross(p[t[:, 2]] - a, p[t[:, 3]] - a))) / 6
    region = m.cell_data_dict["region"]["tetra"]
    grain_id = m.cell_data_dict["grain_id"]["tetra"]
    bridge_id = m.cell_data_dict["bridge_id"]["tetra"]
    box = 160.0 ** 3
    assert len(t) == report["tetrahedra"]
    assert vol.sum() == pytest.approx(box, rel=1e-9)  # the regions fill the box
    # The grain region is the clipped grains, exactly; ids and regions agree.
    clipped = sum(g["volume_in_box_um3"] for g in json.loads((paper_run / "grains.json").read_text())["grains"])
    assert vol[region == 1].sum() == pytest.approx(clipped, rel=1e-9)
    assert np.array_equal(region == 1, grain_id >= 0)
    assert np.array_equal(region == 2, bridge_id >= 0)
    # The default (solid) bond: the cells whose centres lie in the solid are the bond
    # region, their volume the report's mesh fraction, close to the solid's exact one.
    assert report["bond"]["model"] == "solid"
    assert vol[region == 2].sum() / box == pytest.approx(report["mesh_bond_volume_fraction"], rel=1e-9)
    assert report["mesh_bond_volume_fraction"] == pytest.approx(report["bond_volume_fraction"], rel=0.03)
    assert set(np.unique(bridge_id)) <= set(range(-1, report["bridges"]))
    bridges = meshio.read(str(paper_run / "bridges.ply"))
    assert len(bridges.cells_dict["triangle"]) == 960 * report["bridges"]  # N_r = 30: 960 faces each
    bond = meshio.read(str(paper_run / "bond.ply"))
    assert len(bond.cells_dict["triangle"]) > 0
    assert set(np.unique(bond.cell_data["bridge_id"][0])) <= set(range(report["bridges"]))
    grains = meshio.read(str(paper_run / "grains.ply"))
    assert set(np.unique(grains.cell_data["grain_id"][0])) <= set(range(125 + report["packing"]["images"]))


@pytest.mark.parametrize("spec_text, message", [
    (None, "no such file"),
    ("[bond]\nvolume_fraction = 0.6\n", "bond.volume_fraction: must be below the pore fraction"),
    ("[bond]\ntolerance = 0.0\n", "bond.tolerance: must be > 0"),
    ("[bond.growth]\nalpha1_deg = [30, 200]\n", "bond.growth.alpha1_deg[1]: must be > 0 and <= 180"),
    ("[bond.growth]\nalpha2_deg = -5\n", "bond.growth.alpha2_deg: must be >= 0"),
    ("[mesh]\nmax_tet_volume_um3 = 0\n", "mesh.max_tet_volume_um3: must be > 0"),
    ("[grains]\nsize_um = -5.0\n", "grains.size_um: must be > 0"),
    ("[grains]\nsize_umm = 5.0\n", "grains.size_umm: unknown key"),
    ("[grains]\nvolume_fraction = 0.9\n[bond]\nvolume_fraction = 0.05\n", "grains.volume_fraction: grain volume fraction 0.900"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, spec_text, message):
    path = tmp_path / "spec.toml"
    if spec_text is not None:
        path.write_text(spec_text)
    out = tmp_path / "out"
    proc = run_cli("generate", str(path), "-o", str(out), "-q")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("vitrify: invalid input: ")
    assert message in lines[0]
    assert "Traceback" not in proc.stderr
    assert not (out / "report.json").exists()


def test_failed_run_leaves_previous_outputs_untouched(tmp_path):
    spec = tmp_path / "small.toml"
    spec.write_text(SMALL_SPEC)
    out = tmp_path / "out"
    assert run_cli("generate", str(spec), "-o", str(out), "-q").returncode == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    bad = tmp_path / "bad.toml"
    bad.write_text(SMALL_SPEC.replace("volume_fraction = 0.30", "volume_fraction = 0.65"))
    assert run_cli("generate", str(bad), "-o", str(out), "-q").returncode == 2
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after == before  # nothing lost, no staging directory left behind


def test_help_describes_every_option():
    top = run_cli("--help")
    assert top.returncode == 0 and "generate" in top.stdout and "spec" in top.stdout
    gen = run_cli("generate", "--help")
    assert gen.returncode == 0
    for option in ("SPEC.toml", "--output", "--seed", "--threads", "--quiet", "report.json"):
        assert option in gen.stdout, option
    assert run_cli("--version").stdout.startswith("vitrify ")


def test_spec_command_prints_applied_spec(tmp_path):
    proc = run_cli("spec")
    assert proc.returncode == 0
    from vitrify import spec as specmod

    assert specmod.parse(proc.stdout) == specmod.default_spec()


def test_no_command_is_an_error():
    proc = run_cli()
    assert proc.returncode == 2


def test_grains_json_and_box_faces(paper_run):
    grains = json.loads((paper_run / "grains.json").read_text())["grains"]
    report = json.loads((paper_run / "report.json").read_text())
    assert len(grains) == 125 + report["packing"]["images"]
    assert sum("image_of" in g for g in grains) == report["packing"]["images"]
    assert sum(g["in_box"] for g in grains) == report["grains_in_box"]
    total = sum(g["volume_in_box_um3"] for g in grains)
    assert total / 160.0**3 == pytest.approx(report["grain_volume_fraction"], rel=1e-12)
    for g in grains:
        r = np.array(g["rotation"])
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)
    # Cap triangles carry their box face and lie exactly on it.
    v, t, attrs = read_ply(str(paper_run / "grains.ply"))
    faces = attrs["box_face"]
    assert set(np.unique(faces)) <= {-1, 0, 1, 2, 3, 4, 5}
    for face in range(6):
        tri = t[faces == face]
        assert len(tri), face  # a dense element touches all six faces
        axis, value = face // 2, (0.0 if face % 2 == 0 else 160.0)
        assert np.all(v[tri.ravel(), axis] == value)
    surface = t[faces == -1]
    off_faces = np.ones(len(surface), bool)
    for axis in range(3):
        for value in (0.0, 160.0):
            off_faces &= ~np.all(v[surface][:, :, axis] == value, axis=1)
    assert off_faces.all()  # no grain-surface triangle lies in a box face


def test_bad_output_directory_exits_2_before_running(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    proc = run_cli("generate", "-o", str(target), "-q")
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"vitrify: invalid input: --output {target}: exists and is not a directory"


def test_usage_errors_are_one_line():
    proc = run_cli("generate", "--bogus", "-o", "x")
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "unrecognized arguments: --bogus" in proc.stderr


def test_render_writes_figures_and_blend(tmp_path):
    """vitrify render end to end on the small element (Workbench, tiny images)."""
    spec = tmp_path / "small.toml"
    spec.write_text(SMALL_SPEC)
    out = tmp_path / "run"
    assert run_cli("generate", str(spec), "-o", str(out), "-q").returncode == 0
    proc = run_cli("render", str(out), "--engine", "workbench", "--resolution", "80", "60", "-q")
    assert proc.returncode == 0, proc.stderr
    from PIL import Image

    for name in ("cutaway.png", "section.png"):
        with Image.open(out / name) as im:
            assert im.size == (80, 60)
            assert len(set(im.convert("L").getdata())) > 10, name  # not uniform
    assert (out / "element.blend").stat().st_size > 0
    assert not list(out.glob("*.partial*")), "no half-written outputs left"
    # element.blend finds its element's files relative to itself: the folder moved
    # whole, the element still cuts; the scene shows true micrometres and holds no
    # render rig.
    import shutil
    import subprocess

    moved = tmp_path / "moved"
    shutil.move(str(out), str(moved))
    check = ("import bpy, json; c = next(c for c in bpy.data.collections if 'vitrify_element' in c); "
             "import sys; sys.path.insert(0, %r); "
             "from vitrify.blender import cutaway, units; from vitrify.pipeline import scene_data; "
             "d = scene_data.from_directory(bpy.path.abspath(c['vitrify_output_dir'])); "
             "cutaway.make_cutaway(c, d, 'x', 50.0); "
             "print('CHECK', json.dumps([c['vitrify_output_dir'], units.shows_true_lengths(bpy.context.scene), "
             "[o.name for o in bpy.data.objects if o.type in ('CAMERA', 'LIGHT')]]))") % ADDON
    proc = subprocess.run(["blender", "-b", "--factory-startup", str(moved / "element.blend"), "--python-exit-code", "1",
                           "--python-expr", check], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    line = next(x for x in proc.stdout.splitlines() if x.startswith("CHECK "))
    assert json.loads(line[6:]) == ["//", True, []]


@pytest.mark.parametrize("args,message", [
    (["--resolution", "8", "8"], "--resolution"),
    (["--samples", "0"], "--samples"),
    (["--position", "500"], "--position"),
    (["--engine", "luxcore"], "invalid choice"),
    (["--field", "stress"], "run 'vitrify properties"),
    (["--field", "stress", "--resolution", "120", "60"], "--resolution: with --field stress"),
])
def test_render_bad_arguments_exit_2(paper_run, args, message):
    proc = run_cli("render", str(paper_run), *args)
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_render_of_an_incomplete_directory_exits_2(tmp_path):
    proc = run_cli("render", str(tmp_path))
    assert proc.returncode == 2
    assert "not a complete 'vitrify generate' output" in proc.stderr
