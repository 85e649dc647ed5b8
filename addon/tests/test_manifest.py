"""The extension manifest against Blender's documented rules for extensions (the
manual's "How to Create Extensions" and the checks of Blender's extension tool,
``blender_ext.py``, which ``blender --command extension validate`` runs): required
keys, identifier and version forms, terse texts of at most 64 characters ending in a
letter, digit or closing bracket, known tags, permissions and platforms. And that it
agrees with ``bl_info``."""

import ast
import os
import re
import tomllib

import pytest

ADDON = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "vitrify")
MANIFEST = os.path.join(ADDON, "blender_manifest.toml")

SEMVER = re.compile(r"^(0|[1-9]\d*)\.(0|[1-9]\d*)\.(0|[1-9]\d*)(?:-[0-9A-Za-z.-]+)?(?:\+[0-9A-Za-z.-]+)?$")
ADDON_TAGS = {"3D View", "Add Curve", "Add Mesh", "Animation", "Bake", "Camera", "Compositing", "Development",
              "Game Engine", "Geometry Nodes", "Grease Pencil", "Import-Export", "Lighting", "Material", "Mesh",
              "Modeling", "Node", "Object", "Paint", "Pipeline", "Physics", "Render", "Rigging", "Scene", "Sculpt",
              "Sequencer", "System", "Text Editor", "Tracking", "User Interface", "UV"}
PERMISSIONS = {"files", "network", "clipboard", "camera", "microphone"}
PLATFORMS = {"windows-x64", "windows-arm64", "macos-x64", "macos-arm64", "linux-x64"}
REQUIRED = ("schema_version", "id", "version", "name", "tagline", "maintainer", "type", "license",
            "blender_version_min")


def terse_error(text):
    """Blender's rule for a tagline or a permission's reason (None when it holds)."""
    if len(text) > 64:
        return f"longer than 64 characters ({len(text)})"
    if not text.strip() or text != text.strip():
        return "empty, or leading/trailing white space"
    if re.search(r"[\x00-\x1f\x7f-\x9f]", text):
        return "control characters"
    if not (text[-1].isalnum() or text[-1] in ")]}"):
        return "ends with punctuation"
    return None


def blender_version_error(text):
    if not all(p.isdigit() for p in text.split(".")) or text.count(".") != 2:
        return f"not three numbers separated by '.': {text!r}"
    return None


@pytest.fixture(scope="module")
def manifest():
    with open(MANIFEST, "rb") as fh:
        return tomllib.load(fh)


def test_the_rules_reject_what_blender_rejects():
    assert terse_error("Read spec files; write the element's files (VTU, PLY, JSON) and rendered figures")
    assert terse_error("Ends with a full stop.")
    assert terse_error(" padded") and terse_error("")
    assert terse_error("Formats (VTU, PLY)") is None
    assert blender_version_error("4.2") and blender_version_error("4.2.x") and not blender_version_error("4.2.0")
    assert not SEMVER.match("0.1") and SEMVER.match("0.1.0")


def test_manifest_follows_blenders_extension_rules(manifest):
    m = manifest
    for key in REQUIRED:
        assert key in m, key
    assert m["schema_version"] == "1.0.0"
    ident = m["id"]
    assert ident.isidentifier() and "__" not in ident and not ident.startswith("_") and not ident.endswith("_")
    assert SEMVER.match(m["version"])
    assert m["type"] == "add-on"
    for key in ("name", "maintainer"):
        assert m[key].strip() == m[key] and m[key]
    assert terse_error(m["tagline"]) is None, terse_error(m["tagline"])
    assert m["license"] and all(x.startswith("SPDX:") for x in m["license"])
    assert blender_version_error(m["blender_version_min"]) is None
    assert tuple(map(int, m["blender_version_min"].split("."))) >= (4, 2, 0)  # extensions begin with 4.2
    if "blender_version_max" in m:
        assert blender_version_error(m["blender_version_max"]) is None
        assert tuple(map(int, m["blender_version_max"].split("."))) > tuple(map(int, m["blender_version_min"].split(".")))
    assert set(m.get("tags", [])) <= ADDON_TAGS
    assert set(m.get("platforms", [])) <= PLATFORMS and m.get("platforms")
    assert isinstance(m.get("permissions", {}), dict)
    for key, reason in m.get("permissions", {}).items():
        assert key in PERMISSIONS, key
        assert terse_error(reason) is None, f"permissions.{key}: {terse_error(reason)}"
    if "website" in m:
        assert m["website"].startswith(("http://", "https://")) and ".invalid" not in m["website"]
    for wheel in m.get("wheels", []):
        assert wheel.endswith(".whl") and os.path.isfile(os.path.join(ADDON, wheel)), wheel


def test_manifest_agrees_with_bl_info(manifest):
    with open(os.path.join(ADDON, "__init__.py"), encoding="utf-8") as fh:
        tree = ast.parse(fh.read())
    info = next(ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign)
                and any(getattr(t, "id", "") == "bl_info" for t in n.targets))
    assert ".".join(map(str, info["version"])) == manifest["version"]
    assert info["name"] == manifest["name"]
    # The native module targets CPython 3.11, which Blender 3.4 on Debian 12 runs.
    assert info["blender"] == (3, 4, 0)
