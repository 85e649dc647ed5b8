import os
import sys

import bpy
import pytest

# The same small element as the Python tier.
SMALL_SPEC_PATH = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "addon", "tests", "data",
                               "small.toml")



def test_native_module_loads_in_blenders_python():
    from vitrify import native

    nat = native.load()
    assert nat.__version__
    assert sys.version_info[:2] == (3, 11)


def test_register_and_unregister_cleanly():
    import addon_utils

    for _ in range(2):  # twice: unregister must leave nothing behind
        assert addon_utils.enable("vitrify", default_set=True, handle_error=None) is not None
        assert hasattr(bpy.types, "VITRIFY_PT_main")
        assert hasattr(bpy.ops.vitrify, "generate")
        assert hasattr(bpy.types.Scene, "vitrify_spec_path")
        addon_utils.disable("vitrify", default_set=True)
        assert not hasattr(bpy.types, "VITRIFY_PT_main")
        assert not hasattr(bpy.types.Scene, "vitrify_spec_path")


def test_generate_headless_builds_grains_with_ids(addon):
    spec = SMALL_SPEC_PATH
    bpy.context.scene.vitrify_spec_path = spec
    assert bpy.ops.vitrify.generate() == {"FINISHED"}
    obj = bpy.data.objects["Grains"]
    mesh = obj.data
    ids = [0] * len(mesh.polygons)
    mesh.attributes["grain_id"].data.foreach_get("value", ids)
    faces = [0] * len(mesh.polygons)
    mesh.attributes["box_face"].data.foreach_get("value", faces)
    assert set(faces) <= {-1, 0, 1, 2, 3, 4, 5} and -1 in faces

    from vitrify import pipeline, spec as specmod

    result = pipeline.run(specmod.load(str(spec)))  # same spec and seed, plain pipeline
    assert sorted(set(ids)) == [g.id for g in result.element.grains]
    assert len(mesh.polygons) == sum(len(g.triangles) for g in result.element.grains)
    assert obj["vitrify_grain_volume_fraction"] == pytest.approx(0.30, abs=0.002)


def test_bad_spec_reports_error_and_leaves_scene_unchanged(addon, tmp_path):
    spec = tmp_path / "bad.toml"
    spec.write_text("[grains]\ncount = -3\n")
    bpy.context.scene.vitrify_spec_path = str(spec)
    before = (len(bpy.data.objects), len(bpy.data.collections), len(bpy.data.meshes))
    with pytest.raises(RuntimeError, match="grains.count"):
        bpy.ops.vitrify.generate()
    assert (len(bpy.data.objects), len(bpy.data.collections), len(bpy.data.meshes)) == before
