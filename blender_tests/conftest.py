import os
import sys

import bpy
import pytest

ADDON = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "addon")
if ADDON not in sys.path:
    sys.path.insert(0, ADDON)


@pytest.fixture(autouse=True)
def factory_reset():
    """Every test starts from Blender's factory settings, with the add-on disabled."""
    import addon_utils

    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon_utils.disable("vitrify", default_set=True)
    yield
    addon_utils.disable("vitrify", default_set=True)


@pytest.fixture
def addon():
    import addon_utils

    mod = addon_utils.enable("vitrify", default_set=True, handle_error=None)
    assert mod is not None, "the vitrify add-on failed to enable"
    return mod
