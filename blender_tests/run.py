"""Entry point for the Blender tier: ``blender -b --factory-startup --python-exit-code 1
--python blender_tests/run.py -- [pytest args]``. Runs pytest inside Blender's Python
and exits Blender with pytest's status."""

import os
import sys

import pytest

here = os.path.dirname(os.path.abspath(__file__))
args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
code = int(pytest.main([here, "-p", "no:cacheprovider", *args]))
if code != 0:
    raise SystemExit(code)
