"""The add-on inside ``blender -b``: registration, generation, the cut, renders,
save and reopen, errors and cancellation. Each test starts from a factory reset
(conftest.py)."""

import json
import os
import sys

import bpy
import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SMALL_SPEC_PATH = os.path.join(ROOT, "addon", "tests", "data", "small.toml")


@pytest.fixture(scope="session")
def small_dir(tmp_path_factory):
    """The small element generated once, as 'vitrify generate' writes it."""
    from vitrify.io import outputs
    from vitrify import pipeline, spec

    out = tmp_path_factory.mktemp("small")
    outputs.write_outputs(pipeline.run(spec.load(SMALL_SPEC_PATH)), str(out))
    return str(out)


def counts():
    return (len(bpy.data.objects), len(bpy.data.collections), len(bpy.data.meshes), len(bpy.data.materials))


def build_from(directory):
    from vitrify.pipeline import scene_data
    from vitrify.blender import scene

    coll = scene.build_element(scene_data.from_directory(directory))
    coll["vitrify_output_dir"] = directory
    bpy.context.scene.vitrify_active = coll.name
    return coll


def face_ids(obj, name):
    ids = np.zeros(len(obj.data.polygons), dtype=np.int32)
    obj.data.attributes[name].data.foreach_get("value", ids)
    return ids


def test_native_module_loads_in_blenders_python():
    from vitrify import native

    assert native.load().__version__
    assert sys.version_info[:2] == (3, 11)


def test_register_and_unregister_cleanly():
    import addon_utils

    for _ in range(2):  # twice: unregister must leave nothing behind
        assert addon_utils.enable("vitrify", default_set=True, handle_error=None) is not None
        assert hasattr(bpy.types, "VITRIFY_PT_main") and hasattr(bpy.types, "VITRIFY_PT_spec_grains")
        for op in ("generate", "cancel", "cut", "uncut", "render", "load_spec", "save_spec", "preview_grains"):
            assert hasattr(bpy.ops.vitrify, op), op
        assert hasattr(bpy.types.Scene, "vitrify")
        addon_utils.disable("vitrify", default_set=True)
        assert not hasattr(bpy.types, "VITRIFY_PT_main")
        assert not hasattr(bpy.types, "VITRIFY_PT_spec_grains")
        assert not hasattr(bpy.types.Scene, "vitrify")


def test_every_spec_field_is_a_property_with_limits(addon):
    from vitrify import spec
    from vitrify.blender.props import VitrifySettings, prop_name, spec_from_props, unit_symbol

    s = bpy.context.scene.vitrify
    for key, f in spec.fields():
        rna = VitrifySettings.bl_rna.properties[prop_name(key)]
        assert f.doc.split()[0] in rna.description, key
        if f.unit:
            assert unit_symbol(f.unit) in rna.name, key
        if f.kind in ("int", "float") and f.minimum is not None:
            assert rna.hard_min == pytest.approx(max(f.minimum, -(2**31))), key
    assert spec_from_props(s) == spec.default_spec()  # the defaults are the schema's


def test_presets_and_toml_round_trip(addon, tmp_path):
    from vitrify.spec import presets
    from vitrify import spec
    from vitrify.blender.props import spec_from_props

    s = bpy.context.scene.vitrify
    assert s.preset_name == "Defaults" and spec_from_props(s) == spec.default_spec()
    for name in presets.PRESETS:
        s.preset = name
        assert spec_from_props(s) == presets.preset(name), name
        assert s.preset_name == presets.PRESETS[name][0]
    # The preset button's operator, as the popover calls it.
    assert bpy.ops.vitrify.apply_preset(name="quick") == {"FINISHED"}
    assert spec_from_props(s) == presets.preset("quick") and s.preset_name == "Small and quick"
    # An edit: the fields no longer hold the preset.
    s.s_grains__count = 41
    assert s.preset_name == "Custom"
    s.s_grains__count = 40
    # Load and save through the file browser's operators (ImportHelper, ExportHelper).
    path = str(tmp_path / "quick.toml")
    assert bpy.ops.vitrify.save_spec(filepath=path) == {"FINISHED"}
    assert spec.load(path) == presets.preset("quick")  # the file the command reads
    assert bpy.ops.vitrify.apply_preset(name="paper_left") == {"FINISHED"}
    assert bpy.ops.vitrify.load_spec(filepath=path) == {"FINISHED"}
    assert spec_from_props(s) == presets.preset("quick") and s.preset_name == "quick.toml"
    # A seed the panel cannot hold is refused with the reason; the fields stay.
    (tmp_path / "big.toml").write_text("seed = 1099511627776\n")
    with pytest.raises(RuntimeError, match="seed: 1099511627776 is above 2147483647"):
        bpy.ops.vitrify.load_spec(filepath=str(tmp_path / "big.toml"))
    assert spec_from_props(s) == presets.preset("quick")
    with pytest.raises(RuntimeError, match="preset: must be defaults or one of"):
        bpy.ops.vitrify.apply_preset(name="papr_left")


def test_users_own_presets_through_blenders_preset_machinery(addon):
    """+ in the preset popover saves the fields as a preset file in Blender's user
    presets folder; choosing it runs the file (script.execute_preset) and fills the
    fields again; - removes it."""
    from vitrify.spec import presets
    from vitrify.blender.props import spec_from_props

    s = bpy.context.scene.vitrify
    s.preset = "quick"
    s.s_grains__count = 37
    name = "vitrify test preset"
    assert bpy.ops.vitrify.preset_add(name=name) == {"FINISHED"}
    path = bpy.utils.preset_find(name, "vitrify", display_name=True)
    assert path and os.path.isfile(path)
    try:
        saved = spec_from_props(s)
        s.preset = "paper_left"
        assert bpy.ops.script.execute_preset(filepath=path, menu_idname="VITRIFY_PT_presets") == {"FINISHED"}
        assert spec_from_props(s) == saved
        assert s.preset_name == bpy.path.display_name(os.path.basename(path), title_case=False)
        assert bpy.ops.vitrify.preset_add(name=bpy.types.VITRIFY_PT_presets.bl_label, remove_active=True) == \
            {"FINISHED"}
        assert not os.path.exists(path)
    finally:
        if os.path.exists(path):
            os.remove(path)
    assert saved["grains"]["count"] == 37 and presets.preset("quick")["grains"]["count"] == 40


def test_panel_shows_the_fields_that_apply(addon):
    from vitrify.blender import panel

    s = bpy.context.scene.vitrify
    shown = lambda: {k for k, _ in __import__("vitrify").spec.fields() if panel.applies(k, s)}  # noqa: E731
    s.s_grains__source = "convex"
    assert "grains.shape" in shown() and not any(k.startswith("grains.ct.") for k in shown())
    assert "grains.meshes" not in shown()
    s.s_grains__source = "ct"
    assert {"grains.ct.volume", "grains.ct.voxel_size_um"} <= shown() and "grains.shape" not in shown()
    s.s_grains__source = "meshes"
    assert "grains.meshes" in shown() and "grains.randomization.stretch" not in shown()
    s.s_packing__method = "paper"
    assert "packing.compact_toward" in shown() and "packing.stickiness" not in shown()
    assert "packing.plane_axis" not in shown()
    s.s_packing__compact_toward = "plane"
    assert "packing.plane_axis" in shown()
    s.s_packing__method = "monte_carlo"
    # Moot but set: still shown (the spec check may refuse it), until back to its default.
    assert "packing.compact_toward" in shown()
    s.s_packing__compact_toward = "center"
    assert "packing.compact_toward" not in shown() and "packing.contacts" in shown()
    s.s_packing__contacts = "jammed"
    s.s_packing__method = "paper"
    assert "packing.contacts" in shown()  # refused with the paper's method: in sight
    s.s_packing__contacts, s.s_packing__method = "none", "monte_carlo"
    s.s_bond__model = "paper"
    assert "bond.attachment.width" not in shown()
    # Vectors by component, ranges by end.
    assert [r[0] for r in panel.rows("element.size_um")] == ["Size X", "Y", "Z"]
    assert [r[0] for r in panel.rows("bond.adjacency_factor")] == ["R min", "Max"]
    assert panel.rows("mesh.max_tet_volume_um3")[0][2] == "µm³"


def test_generate_creates_the_element_with_counts_of_the_report(addon, tmp_path):
    s = bpy.context.scene.vitrify
    s.preset = "quick"
    s.output_dir = str(tmp_path)
    assert bpy.ops.vitrify.generate() == {"FINISHED"}
    coll = bpy.data.collections[bpy.context.scene.vitrify_active]
    report = json.loads(coll["vitrify_report"])
    names = sorted(o.name for o in coll.objects)
    assert names == ["Bond", "Box", "Grains"]
    # The uncut bridges in their own sub-collection, out of the view until ticked.
    (sub,) = coll.children
    assert [o.name for o in sub.objects] == ["Bond bridges"]
    assert not bpy.data.objects["Bond bridges"].visible_get()
    assert all(bpy.data.objects[n].visible_get() for n in ("Grains", "Bond"))
    grains, bridges, bond = (bpy.data.objects[n] for n in ("Grains", "Bond bridges", "Bond"))
    assert len(set(face_ids(grains, "grain_id"))) == report["grains_in_box"] == grains["vitrify_grains_in_box"]
    assert len(set(face_ids(bridges, "bridge_id"))) == report["bridges"]
    assert len(bridges.data.polygons) == 960 * report["bridges"]
    assert set(face_ids(bond, "bridge_id")) <= set(range(report["bridges"]))
    assert json.loads(coll["vitrify_spec"]) == report["spec"]
    # Volumes: per grain (custom property and face attribute) and per bridge.
    vols = dict(zip(grains["vitrify_grain_ids"], grains["vitrify_grain_volumes_um3"]))
    assert sorted(vols) == sorted(set(face_ids(grains, "grain_id")))
    box = coll["vitrify_box_um"]
    vbox = (box[3] - box[0]) * (box[4] - box[1]) * (box[5] - box[2])
    assert sum(vols.values()) / vbox == pytest.approx(report["grain_volume_fraction"], rel=1e-9)
    # The solid bond (the default): each bridge's own solid, overlaps counted in each
    # bridge, so at least the bond's volume in all.
    per_bridge = [b["volume_um3"] for b in report["bond"]["per_bridge"]]
    assert list(bond["vitrify_bond_volumes_um3"]) == pytest.approx(per_bridge, rel=1e-15)
    assert sum(per_bridge) / vbox >= report["bond_volume_fraction"] * (1 - 1e-12)
    assert "grain_volume_um3" in grains.data.attributes and "bond_volume_um3" in bond.data.attributes
    assert grains.active_material.name == "Vitrify CBN grain" and bond.active_material.name == "Vitrify bond"
    # The run's files are where the collection says, as 'vitrify generate' writes them.
    assert os.path.exists(os.path.join(coll["vitrify_output_dir"], "report.json"))


def test_section_image_button_makes_the_image_and_its_statistics(addon, tmp_path):
    from vitrify.analysis import sections as sc
    from vitrify.blender.session import active_element, element_data

    s = bpy.context.scene.vitrify
    s.preset = "quick"
    s.output_dir = str(tmp_path)
    assert bpy.ops.vitrify.generate() == {"FINISHED"}
    assert s.section_position_um == 50.0  # set to the new element's middle
    s.section_axis, s.section_pixel_um = "z", 1.0
    assert bpy.ops.vitrify.section_image() == {"FINISHED"}
    img = bpy.data.images["Vitrify section"]
    assert tuple(img.size) == (100, 100)  # the quick preset's 100 um at 1 um pixels
    coll = active_element(bpy.context)
    st = json.loads(coll["vitrify_section_stats"])
    t = element_data(coll).tets
    ref = sc.section_statistics(sc.section_image(t.points, t.tets, t.region, t.grain_id, "z", 50.0, 1.0, t.bridge_id))
    assert st["area_fractions"] == pytest.approx(ref["area_fractions"])
    assert st["grains_per_mm2"] == pytest.approx(ref["grains_per_mm2"])
    assert os.path.exists(st["image"])
    assert bpy.ops.vitrify.section_image() == {"FINISHED"}  # a second image replaces the first
    assert len([i for i in bpy.data.images if i.name.startswith("Vitrify section")]) == 1


def test_cut_produces_closed_caps(addon, small_dir):
    import bmesh

    coll = build_from(small_dir)
    s = bpy.context.scene.vitrify
    s.section_axis, s.section_position_um, s.section_keep = "z", 43.0, "below"
    assert bpy.ops.vitrify.cut() == {"FINISHED"}
    cut = next(c for c in coll.children if "vitrify_cutaway" in c)
    plane = json.loads(cut["vitrify_cutaway"])["plane_um"]
    for name in ("Grains (cut)", "Bond (cut)"):
        obj = bpy.data.objects[name]
        bm = bmesh.new()
        bm.from_mesh(obj.data)
        if name == "Grains (cut)":  # closed: every edge on exactly two faces
            assert all(len(e.link_faces) == 2 for e in bm.edges), name
        # (The bond shows no faces against grains, so it is closed together with the
        # grains; its own closed surface is tested in test_section.py.)
        caps = [f for f in bm.faces if f.material_index == 1]
        assert caps, name
        assert all(abs(v.co.z * 1e3 - plane) < 1e-3 for f in caps for v in f.verts), name  # 1 unit = 1 mm
        bm.free()
    assert all(o.hide_render for o in coll.objects if o.name in ("Grains", "Bond", "Bond bridges"))
    assert bpy.ops.vitrify.uncut() == {"FINISHED"}
    assert not any("vitrify_cutaway" in c for c in coll.children)
    assert not bpy.data.objects["Grains"].hide_render


@pytest.mark.parametrize("engine", ["workbench", "cycles", "eevee"])
def test_renders_write_pngs_of_the_requested_size(addon, small_dir, tmp_path, engine):
    from vitrify.blender import cutaway, render

    coll = build_from(small_dir)
    from vitrify.pipeline import scene_data

    cutaway.make_cutaway(coll, scene_data.from_directory(small_dir), "y", 50.0, "below")
    for fn, name in ((render.render_cutaway, "cutaway.png"), (render.render_section, "section.png")):
        path = str(tmp_path / name)
        fn(coll, path, engine, (96, 72), 4)
        img = bpy.data.images.load(path)
        assert tuple(img.size) == (96, 72)
        px = np.array(img.pixels[:]).reshape(72, 96, 4)[..., :3]
        assert px.std() > 0.05, f"{name} is uniform"
        if name == "section.png":  # grains grey, bond black, pores white: all three present
            grey = (px.min(axis=-1) > 0.2) & (px.max(axis=-1) < 0.85) & (np.ptp(px, axis=-1) < 0.03)
            black = px.max(axis=-1) < 0.05
            white = px.min(axis=-1) > 0.95
            assert grey.mean() > 0.05 and black.mean() > 0.01 and white.mean() > 0.05
        bpy.data.images.remove(img)


def test_saved_file_reopens_with_objects_materials_and_spec(addon, small_dir, tmp_path):
    coll = build_from(small_dir)
    spec, coll_name = coll["vitrify_spec"], coll.name
    names = sorted(o.name for o in bpy.data.objects)
    path = str(tmp_path / "element.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert "Grains" not in bpy.data.objects
    bpy.ops.wm.open_mainfile(filepath=path)
    assert sorted(o.name for o in bpy.data.objects) == names
    assert bpy.data.collections[coll_name]["vitrify_spec"] == spec
    assert bpy.data.objects["Grains"].active_material.name == "Vitrify CBN grain"
    assert bpy.data.materials["Vitrify bond"].node_tree is not None


def test_invalid_spec_leaves_the_scene_unchanged_and_reports(addon):
    s = bpy.context.scene.vitrify
    s.s_bond__volume_fraction = 0.65  # above the pore fraction 0.6
    before = counts()
    with pytest.raises(RuntimeError, match="bond.volume_fraction"):
        bpy.ops.vitrify.generate()
    assert counts() == before


def test_cancelled_run_leaves_the_scene_as_it_was(addon, monkeypatch):
    from vitrify.pipeline import jobs

    original = jobs.Job._progress

    def cancel_in_mesh(self, stage, fraction):
        if stage == "mesh":
            self.cancel()
        return original(self, stage, fraction)

    monkeypatch.setattr(jobs.Job, "_progress", cancel_in_mesh)
    s = bpy.context.scene.vitrify
    s.preset = "quick"
    before = counts()
    assert bpy.ops.vitrify.generate() == {"CANCELLED"}
    assert counts() == before


def test_recovery_copy_keeps_unsaved_work(addon, tmp_path, monkeypatch):
    """Before a run, unsaved work is copied aside (a crash in the native core cannot
    lose it); the open file itself is unchanged."""
    import tempfile

    from vitrify.blender import operators

    monkeypatch.setattr(tempfile, "gettempdir", lambda: str(tmp_path))
    bpy.ops.mesh.primitive_cube_add()
    path = operators._save_recovery_copy()
    assert os.path.exists(path) and bpy.data.filepath == ""


def test_native_mismatch_gives_a_message_not_a_traceback(monkeypatch):
    """A native module built for another Python: the add-on still loads, the panel's
    status says what to do, and Generate reports it instead of raising inside."""
    import addon_utils

    from vitrify import native

    def broken():
        raise native.NativeModuleError("The Vitrify native module was built for another Python "
                                       "(_native.cpython-310-x86_64-linux-gnu.so): rebuild with ./setup")

    monkeypatch.setattr(native, "load", broken)
    assert addon_utils.enable("vitrify", default_set=True, handle_error=None) is not None
    from vitrify.blender import session

    assert "rebuild with ./setup" in session.native_status
    before = counts()
    with pytest.raises(RuntimeError, match="rebuild with ./setup"):
        bpy.ops.vitrify.generate()
    assert counts() == before


def test_preview_grains_from_a_mesh_folder(addon, tmp_path):
    from vitrify import native
    from vitrify.blender.props import prop_name
    from vitrify.io.ply import ply_bytes

    nat = native.load()
    v, t = nat.platonic_solid("icosahedron")
    for k in range(5):
        (tmp_path / f"g{k}.ply").write_bytes(ply_bytes(np.asarray(v) * (1 + 0.1 * k), np.asarray(t), {}, "test"))
    s = bpy.context.scene.vitrify
    setattr(s, prop_name("grains.source"), "meshes")
    setattr(s, prop_name("grains.meshes"), str(tmp_path))
    setattr(s, prop_name("grains.count"), 8)
    setattr(s, prop_name("grains.size_um"), 50.0)
    for _ in range(2):  # a second preview replaces the first
        assert bpy.ops.vitrify.preview_grains(limit=6) == {"FINISHED"}
        coll = bpy.data.collections["Vitrify grain preview"]
        assert len(coll.objects) == 6
    files = [ob["file"] for ob in coll.objects]
    assert len(set(files[:5])) == 5  # without replacement while the library lasts
    sizes = [ob["size_um"] for ob in coll.objects]
    assert all(ob.data.polygons[0].loop_total == 3 and len(ob.data.polygons) == 20 for ob in coll.objects)
    assert max(sizes) / min(sizes) == pytest.approx(1.4, rel=1e-6)  # the library's own size spread is kept
    assert len([m for m in bpy.data.meshes if m.users == 0]) == 0


def test_generate_with_non_convex_grains_from_a_mesh_folder(addon, tmp_path):
    from vitrify import native
    from vitrify.blender.props import prop_name
    from vitrify.io.ply import ply_bytes

    nat = native.load()
    v, t = nat.platonic_solid("icosahedron")
    v = np.asarray(v, float)
    r = np.linalg.norm(v[0])
    for k in range(4):  # one vertex pushed below its neighbours' ring: a dent
        d = v.copy()
        d[k] *= 0.3
        (tmp_path / f"dent{k}.ply").write_bytes(ply_bytes(d * (1 + 0.05 * k) / r, np.asarray(t), {}, "test"))
    s = bpy.context.scene.vitrify
    s.preset = "quick"
    setattr(s, prop_name("grains.source"), "meshes")
    setattr(s, prop_name("grains.meshes"), str(tmp_path))
    s.output_dir = str(tmp_path / "out")
    assert bpy.ops.vitrify.generate() == {"FINISHED"}
    coll = bpy.data.collections[bpy.context.scene.vitrify_active]
    report = json.loads(coll["vitrify_report"])
    assert report["grains"]["source"] == "meshes" and report["grains"]["non_convex"] == report["grains_created"]
    assert report["grain_volume_fraction"] == pytest.approx(0.30, abs=1e-3)
    assert len(set(face_ids(bpy.data.objects["Grains"], "grain_id"))) == report["grains_in_box"]


def test_preview_needs_an_extracted_ct_library(addon, tmp_path):
    from vitrify.blender.props import prop_name

    np.save(tmp_path / "v.npy", np.zeros((4, 4, 4), np.uint8))
    s = bpy.context.scene.vitrify
    setattr(s, prop_name("grains.source"), "ct")
    setattr(s, prop_name("grains.ct.volume"), str(tmp_path / "v.npy"))
    setattr(s, prop_name("grains.ct.voxel_size_um"), 10.0)
    setattr(s, prop_name("grains.ct.library"), str(tmp_path / "lib"))
    with pytest.raises(RuntimeError, match="not extracted yet"):
        bpy.ops.vitrify.preview_grains()
    assert "Vitrify grain preview" not in bpy.data.collections


def test_solid_bond_scene_shows_the_solids_surface(addon, tmp_path):
    """With bond.model = "solid" the Bond object is the solid's surface off the grains
    (from bond.ply, not the cells), and its per-bridge volumes are the exact ones."""
    from vitrify.io import outputs
    from vitrify import pipeline, spec
    from vitrify.io.ply import read_ply

    s = spec.load(SMALL_SPEC_PATH)
    s["bond"]["model"] = "solid"
    out = str(tmp_path / "solid")
    outputs.write_outputs(pipeline.run(spec.validate(s)), out)
    coll = build_from(out)
    report = json.loads(open(os.path.join(out, "report.json")).read())
    bond = bpy.data.objects["Bond"]
    _, t, a = read_ply(os.path.join(out, "bond.ply"))
    assert len(bond.data.polygons) == int((a["grain_id"] < 0).sum()) > 0
    assert set(face_ids(bond, "bridge_id")) <= set(range(report["bridges"]))
    box = coll["vitrify_box_um"]
    vbox = (box[3] - box[0]) * (box[4] - box[1]) * (box[5] - box[2])
    assert sum(bond["vitrify_bond_volumes_um3"]) >= report["bond_volume_fraction"] * vbox * (1 - 1e-12)
    assert [b["volume_um3"] for b in report["bond"]["per_bridge"]] == list(bond["vitrify_bond_volumes_um3"])


def test_operators_poll_what_they_need(addon, small_dir):
    """Buttons that need an element (or a cut, or a run) are greyed out without one,
    with the reason as their tooltip, instead of failing when pressed."""
    ops = bpy.ops.vitrify
    assert ops.generate.poll()
    for op in (ops.cut, ops.section_image, ops.uncut, ops.render, ops.cancel, ops.properties):
        assert not op.poll(), op
    build_from(small_dir)
    assert ops.cut.poll() and ops.section_image.poll() and ops.uncut.poll()
    assert not ops.render.poll()  # not cut open yet
    assert ops.cut() == {"FINISHED"}
    assert ops.render.poll()
    assert not ops.cancel.poll()  # no run


def _colour_by_stress_through_the_api(coll, tmp_path):
    """api.colour_by_stress colours every face of the cutaway by its tetrahedron's
    largest principal stress (stress.vtu), and the renders take its colour bar; the
    render settings it changes (EEVEE for the section) are put back."""
    from vitrify.blender import api
    from vitrify.io.annotate import colour_bar_width
    from vitrify.io.vtu import read_vtu
    from PIL import Image

    sub = api.cut(coll, axis="y")
    scale = api.colour_by_stress(coll)
    _, _, cells = read_vtu(os.path.join(api.output_dir(coll), "stress.vtu"))
    obj = next(o for o in sub.objects if o.name.startswith("Bond (cut)"))
    tet = face_ids(obj, "tet")
    colours = np.zeros(4 * len(obj.data.loops), dtype=np.float32)
    obj.data.color_attributes["vitrify_field"].data.foreach_get("color", colours)
    expected = scale.linear_rgba(cells["max_principal"][tet])
    assert np.allclose(colours.reshape(-1, 3, 4)[:, 0], expected, atol=1e-6)
    scene = bpy.context.scene
    engine = scene.render.engine
    for fn, name in ((api.render_cutaway, "stress_cut.png"), (api.render_section, "stress_sec.png")):
        fn(coll, str(tmp_path / name), resolution=(320, 240), colour_bar=scale)
        with Image.open(tmp_path / name) as im:
            assert im.size == (320, 240)
            strip = np.asarray(im.convert("RGB"), dtype=int)[:, 320 - colour_bar_width(320, 240):]
        assert (np.abs(strip - scale.colour_at(1.0)).sum(axis=2) < 40).sum() > 10, name  # the colour bar
    assert scene.render.engine == engine


def test_properties_button_computes_and_shows_the_moduli(addon, small_dir, tmp_path):
    """The Properties button runs 'vitrify properties' on the element's folder (here in
    the foreground, as blender -b runs it) and keeps what the panel shows on the
    element; the E it shows is the one in properties.json."""
    import shutil

    pytest.importorskip("dolfinx")
    folder = str(tmp_path / "element")
    shutil.copytree(small_dir, folder)
    coll = build_from(folder)
    bpy.context.scene.vitrify.properties_permeability = True
    assert bpy.ops.vitrify.properties.poll()
    assert bpy.ops.vitrify.properties() == {"FINISHED"}
    with open(os.path.join(folder, "properties.json"), encoding="utf-8") as fh:
        doc = json.load(fh)
    shown = json.loads(coll["vitrify_properties"])
    assert shown["E"]["kinematic"] == doc["elasticity"]["kinematic"]["isotropic"]["E"]
    assert 0 < shown["E"]["static"] < shown["E"]["kinematic"]
    assert len(shown["thermal_conductivity_w_mk"]) == 3
    assert shown["permeability_um2"] == doc["transport"]["permeability_diagonal_um2"]
    assert all(k is None or k > 0 for k in shown["permeability_um2"])
    assert os.path.isfile(os.path.join(folder, "stress.vtu"))
    _colour_by_stress_through_the_api(coll, tmp_path)
    # The button is greyed out where the element's folder has gone.
    shutil.rmtree(folder)
    assert not bpy.ops.vitrify.properties.poll()


def test_lengths_read_true_micrometres_and_the_scene_units_stay_the_users(addon, tmp_path):
    """1 Blender unit = 1 mm: the element's coordinates are its micrometres / 1000, so a
    scene set to millimetre units (scale 0.001) shows true values, and Blender's own
    unit parser turns '100 um' into the box's edge. Generate leaves the scene's unit
    settings alone unless the preference asks; the panel's button sets them."""
    from vitrify.blender import prefs, units

    us = bpy.context.scene.unit_settings
    us.system, us.scale_length, us.length_unit = "IMPERIAL", 1.0, "INCHES"  # the user's choice
    s = bpy.context.scene.vitrify
    s.preset, s.output_dir = "quick", str(tmp_path)
    assert bpy.ops.vitrify.generate() == {"FINISHED"}
    assert (us.system, us.scale_length, us.length_unit) == ("IMPERIAL", 1.0, "INCHES")
    box = bpy.data.objects["Box"]
    assert tuple(box.dimensions) == pytest.approx((0.1, 0.1, 0.1), rel=1e-6)  # the 100 um cube in mm
    assert not units.shows_true_lengths(bpy.context.scene)
    assert bpy.ops.vitrify.use_micrometres() == {"FINISHED"}
    assert (us.system, us.scale_length, us.length_unit) == ("METRIC", pytest.approx(1e-3), "MICROMETERS")
    assert units.shows_true_lengths(bpy.context.scene)
    # What a user types in a field, parsed by Blender with the scene's scale, is the
    # box's edge; and the edge is shown as 0.1 mm (the interface shows it in um).
    typed = bpy.utils.units.to_value("METRIC", "LENGTH", "100um") / us.scale_length
    assert typed == pytest.approx(box.dimensions.x, rel=1e-6)
    assert units.length_text(bpy.context.scene, box.dimensions.x) == "0.1 mm"
    grains = bpy.data.objects["Grains"]
    assert max(grains.dimensions) <= 0.1 * (1 + 1e-6)  # grains cut by the box: inside it
    assert not bpy.ops.vitrify.use_micrometres.poll()  # already so: greyed out
    # The preference: Generate sets the units itself.
    bpy.ops.wm.read_homefile(use_empty=True)  # another file; the add-on stays enabled
    s = bpy.context.scene.vitrify
    prefs.get().set_scene_units = True
    try:
        s.preset, s.output_dir = "quick", str(tmp_path)
        assert bpy.ops.vitrify.generate() == {"FINISHED"}
        assert units.shows_true_lengths(bpy.context.scene)
    finally:
        prefs.get().set_scene_units = False


def test_preferences_threads_data_folder_and_clean_up(addon, tmp_path, monkeypatch):
    """The preferences: runs of an unsaved file go to their folder and are removed when
    another file is opened (policy 'unused') unless a saved file uses them; the data
    folder is where presets find the CT stack; the threads reach the run."""
    from vitrify.blender import prefs
    from vitrify.pipeline import jobs
    from vitrify.spec import presets

    p = prefs.get()
    p.output_root = str(tmp_path / "runs")
    seen = []
    real = jobs.Job.__init__

    def spy(self, spec, out_dir=None, threads=0, listener=None):
        seen.append(threads)
        real(self, spec, out_dir, threads, listener)

    monkeypatch.setattr(jobs.Job, "__init__", spy)
    try:
        p.threads = 1
        s = bpy.context.scene.vitrify
        s.preset = "quick"  # output_dir stays '//vitrify': unsaved, so the runs folder
        assert bpy.ops.vitrify.generate() == {"FINISHED"}
        assert seen == [1]
        first = bpy.path.abspath(bpy.data.collections[bpy.context.scene.vitrify_active]["vitrify_output_dir"])
        assert os.path.dirname(first) == str(tmp_path / "runs") and os.path.isdir(first)
        bpy.ops.wm.read_homefile(use_empty=True)  # another file: the unsaved run goes
        assert not os.path.exists(first)
        # Saved after Generate: the run is the saved file's and stays.
        s = bpy.context.scene.vitrify
        s.preset = "quick"
        assert bpy.ops.vitrify.generate() == {"FINISHED"}
        second = bpy.path.abspath(bpy.data.collections[bpy.context.scene.vitrify_active]["vitrify_output_dir"])
        bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "kept.blend"))
        bpy.ops.wm.read_homefile(use_empty=True)
        assert os.path.isdir(second)
        # The policy 'keep' keeps every run.
        p.cleanup = "keep"
        s = bpy.context.scene.vitrify
        s.preset = "quick"
        assert bpy.ops.vitrify.generate() == {"FINISHED"}
        third = bpy.path.abspath(bpy.data.collections[bpy.context.scene.vitrify_active]["vitrify_output_dir"])
        bpy.ops.wm.read_homefile(use_empty=True)
        assert os.path.isdir(third)
        # 'Keep' still holds at Blender's exit after the add-on was disabled (the
        # preferences gone): the exit clean-up uses the policy last read.
        s = bpy.context.scene.vitrify
        s.preset = "quick"
        assert bpy.ops.vitrify.generate() == {"FINISHED"}
        fourth = bpy.path.abspath(bpy.data.collections[bpy.context.scene.vitrify_active]["vitrify_output_dir"])
        import addon_utils
        import vitrify.blender as vb

        addon_utils.disable("vitrify", default_set=True)
        vb._at_exit()
        assert os.path.isdir(fourth)
        addon_utils.enable("vitrify", default_set=True, handle_error=None)
        p = prefs.get()
        # The data folder: the CT preset's stack is looked for there.
        p.data_dir = str(tmp_path / "data")
        bpy.context.scene.vitrify.preset = "paper_right_ct"
        got = bpy.context.scene.vitrify.s_grains__ct__volume
        assert got.startswith(str(tmp_path / "data")), got
        assert presets.preset("paper_right_ct", str(tmp_path / "data"))["grains"]["ct"]["volume"] == got
    finally:
        p.output_root, p.threads, p.cleanup, p.data_dir = "", 0, "unused", ""


def test_the_documented_headless_script_runs(addon, tmp_path):
    """docs/examples/headless.py, the script docs/blender.md shows, run as a user runs
    it (its output folder and spec from the command line)."""
    import runpy

    script = os.path.join(ROOT, "docs", "examples", "headless.py")
    out = tmp_path / "run"
    argv = sys.argv
    sys.argv = ["blender", "--", str(out), SMALL_SPEC_PATH]
    try:
        g = runpy.run_path(script, run_name="__main__")
    finally:
        sys.argv = argv
    coll = g["coll"]
    from vitrify.blender import api

    assert api.output_dir(coll) == str(out)
    r = api.report(coll)
    for name in ("element.vtu", "report.json", "cutaway.png", "section.png"):
        assert (out / name).is_file(), name
    img = bpy.data.images.load(str(out / "section.png"))
    assert tuple(img.size) == (640, 480)
    assert r["grains_in_box"] == len(set(face_ids(bpy.data.objects["Grains"], "grain_id")))
    # The render settings are the user's again, and the rig is gone.
    assert bpy.context.scene.render.resolution_x == 1920
    assert api.property_name("grains.count") == "s_grains__count"
    with pytest.raises(KeyError, match="not a spec key"):
        api.property_name("grains.cont")
    with pytest.raises(FileExistsError, match="output_dir"):
        api.generate(SMALL_SPEC_PATH, output_dir=str(out))


def test_the_scene_built_in_steps_leaves_nothing_when_abandoned(addon, small_dir):
    """The interface builds the scene one object per event-loop turn; a cancel during
    the build (the generator closed) removes what was made."""
    from vitrify.pipeline import scene_data
    from vitrify.blender import scene

    data = scene_data.from_directory(small_dir)
    before = counts()
    steps = scene.build_steps(data)
    next(steps)
    next(steps)
    assert counts() != before  # objects made, not linked yet
    steps.close()
    assert counts() == before
    steps = scene.build_steps(data)
    with pytest.raises(StopIteration) as done:
        while True:
            next(steps)
    coll = done.value.value
    assert coll is not None and sorted(o.name for o in coll.all_objects) == ["Bond", "Bond bridges", "Box", "Grains"]


def test_figures_legend_scale_bar_frame_and_transparency(addon, small_dir, tmp_path):
    """The cutaway's legend (its swatches in the cut faces' colours) and scale bar, the
    section's frame on the element's edge, and transparent backgrounds."""
    from PIL import Image

    from vitrify.blender import api, materials
    from vitrify.blender.render import _legend

    coll = build_from(small_dir)
    api.cut(coll, axis="y")
    plain, marked = str(tmp_path / "plain.png"), str(tmp_path / "marked.png")
    api.render_cutaway(coll, plain, resolution=(320, 240), legend=False, scale_bar=False)
    api.render_cutaway(coll, marked, resolution=(320, 240))
    a = np.asarray(Image.open(plain).convert("RGB"), dtype=int)
    b = np.asarray(Image.open(marked).convert("RGB"), dtype=int)
    changed = np.abs(a - b).sum(axis=-1) > 30
    assert changed[:60, :120].mean() > 0.2  # the legend, top left
    assert changed[-50:, :140].mean() > 0.1  # the scale bar, bottom left
    assert changed[60:-50, 140:].mean() < 0.01  # the element itself untouched
    grain = np.array(_legend()[0][1])
    assert (np.abs(b[:60, :120] - grain).sum(axis=-1) < 6).sum() > 20  # a swatch of the grain caps' colour
    assert materials.GRAIN_CAP_VIEW  # the swatch is that colour, in sRGB
    # The section's frame: the rows just outside the element are black along its width.
    dark = {}
    for frame in (True, False):
        sec = str(tmp_path / f"section_{frame}.png")
        api.render_section(coll, sec, resolution=(320, 240), frame=frame)
        dark[frame] = (np.asarray(Image.open(sec).convert("L"), dtype=int) < 40).mean(axis=1)
    gained = dark[True] - dark[False]  # per row: the share of pixels the frame made dark
    top = gained[: len(gained) // 2]
    assert top.max() > 0.4  # the frame's top edge: a dark line across the element's width
    assert (top > 0.4).sum() <= 4  # a line, not a band
    # Transparent: PNGs with alpha, clear where there is no element (the pores and the
    # world), opaque on the element.
    for fn, name in ((api.render_cutaway, "t_cut.png"), (api.render_section, "t_sec.png")):
        path = str(tmp_path / name)
        fn(coll, path, resolution=(160, 120), transparent=True)
        with Image.open(path) as im:
            assert im.mode == "RGBA", name
            alpha = np.asarray(im)[..., 3]
        assert (alpha == 0).mean() > 0.05 and (alpha == 255).mean() > 0.05, name
