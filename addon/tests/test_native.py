import numpy as np
import pytest

from vitrify import native


def test_native_module_matches_package():
    nat = native.load()
    import vitrify

    assert nat.__version__ == vitrify.__version__


def test_diagnosis_names_the_fix(monkeypatch, tmp_path):
    monkeypatch.setattr(native, "_HERE", str(tmp_path))
    assert "not built" in native.diagnose() and "./setup" in native.diagnose()
    (tmp_path / "_native.cpython-39-x86_64-linux-gnu.so").write_bytes(b"")
    msg = native.diagnose()
    assert "another Python" in msg and "cpython-39" in msg


def test_geometry_bindings_validate_input():
    nat = native.load()
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        nat.convex_hull(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="out of range"):
        nat.check_mesh(np.zeros((3, 3)), np.array([[0, 1, 5]]))
    v, t = nat.platonic_solid("hexahedron")
    assert nat.mass_properties(v, t)["volume"] == pytest.approx((2 / np.sqrt(3)) ** 3)


def test_progress_callback_can_cancel():
    nat = native.load()
    from vitrify import pipeline, spec

    s = spec.default_spec()
    calls = []

    def progress(stage, fraction):
        calls.append(stage)
        return stage != "packing"

    with pytest.raises(nat.Cancelled):
        pipeline.run(s, progress=progress)
    assert "packing" in calls
