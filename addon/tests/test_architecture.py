"""The add-on's structure holds: no import cycles, ``bpy`` only in ``blender/``, data
flowing one way between the subpackages, no private names imported across modules
(architecture.py states the rules). The checker is shown to catch each kind of
violation on a small package made for it."""

import os
import textwrap

import architecture

ADDON = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_the_add_on_keeps_its_structure():
    assert architecture.problems(ADDON) == []


def write(root, files: dict[str, str]) -> str:
    for rel, text in files.items():
        path = os.path.join(root, "pkg", rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(textwrap.dedent(text))
    return str(root)


def test_a_clean_package_passes(tmp_path):
    root = write(tmp_path, {
        "__init__.py": "__version__ = '1'\ndef register():\n    from .blender import go\n",
        "errors.py": "class InputError(ValueError):\n    pass\n",
        "spec/__init__.py": "from ..errors import InputError\n",
        "pipeline/__init__.py": "from .. import __version__\nfrom ..spec import InputError\n",
        "blender/__init__.py": "import bpy\nfrom ..pipeline import InputError\ndef go():\n    pass\n",
    })
    assert architecture.problems(root, "pkg") == []


def test_each_kind_of_violation_is_found(tmp_path):
    root = write(tmp_path, {
        "__init__.py": "",
        "native.py": "from . import _native\n",
        "io/__init__.py": "",
        "io/ply.py": "def f():\n    from ..io import vtu\n    from ..pipeline import run\n",   # pipeline is later
        "io/vtu.py": "from . import ply\n",                                               # ply <-> vtu
        "pipeline/__init__.py": "",
        "pipeline/run.py": "import bpy\nfrom ..io.ply import _helper\nfrom .._native import x\n",
    })
    found = architecture.problems(root, "pkg")
    assert any("io/ply.py" in p and "io imports pipeline; it may import only errors, faults, files, native" in p for p in found), found
    assert any(p.startswith("import cycle:") and "pkg.io.ply" in p and "pkg.io.vtu" in p for p in found), found
    assert any("pipeline/run.py:1: imports bpy outside blender/" in p for p in found), found
    assert any("pipeline/run.py:2: imports the private name _helper" in p for p in found), found
    assert any("pipeline/run.py:3: imports the compiled core directly" in p for p in found), found
    assert not any(p.startswith("pkg/native.py") for p in found), found  # the loader may
    assert len(found) == 5, found


def test_what_goes_around_the_layers_is_found(tmp_path):
    root = write(tmp_path, {
        "__init__.py": "from .pipeline import run\n",
        "errors.py": "",
        "io/__init__.py": "from .. import run\nfrom . import _impl\n",             # a re-export; a private module
        "io/_impl.py": "",
        "pipeline/__init__.py": "def run():\n    pass\n",
        "util.py": "import importlib\nimportlib.import_module('pkg.pipeline')\nimport blf\n",
    })
    found = architecture.problems(root, "pkg")
    assert any("io/__init__.py:1: imports run from the root package" in p for p in found), found
    assert any("io/__init__.py:2: imports the private module pkg.io._impl" in p for p in found), found
    assert any("util.py: util belongs to no layer" in p for p in found), found
    assert any("util.py:2: imports dynamically" in p for p in found), found
    assert any("util.py:3: imports blf outside blender/" in p for p in found), found
    assert len(found) == 5, found
