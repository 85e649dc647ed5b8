import os
import subprocess
import sys

import pytest

ADDON = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ADDON not in sys.path:
    sys.path.insert(0, ADDON)


def run_cli(*args, cwd=None):
    """Run the vitrify command in a fresh interpreter; returns CompletedProcess."""
    env = dict(os.environ, PYTHONPATH=ADDON)
    return subprocess.run([sys.executable, "-m", "vitrify", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=600)


@pytest.fixture(scope="session")
def paper_run(tmp_path_factory):
    """The built-in default (the paper's first element), generated once per session."""
    out = tmp_path_factory.mktemp("paper")
    proc = run_cli("generate", "-o", str(out), "-q")
    assert proc.returncode == 0, proc.stderr
    return out


# A small, fast element shared with the Blender tier.
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "small.toml"), encoding="utf-8") as _fh:
    SMALL_SPEC = _fh.read()


@pytest.fixture(scope="session")
def small_result():
    """The small element's pipeline result, computed once per session."""
    from vitrify import pipeline, spec

    return pipeline.run(spec.parse(SMALL_SPEC))
