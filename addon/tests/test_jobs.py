"""The background job behind the Blender operator: results, errors and cancellation
in every stage, without Blender."""

import time

import pytest

from vitrify.pipeline import jobs
from vitrify import native, spec


@pytest.fixture(scope="module")
def small_spec():
    from conftest import SMALL_SPEC

    return spec.parse(SMALL_SPEC)


def test_job_produces_scene_data_and_files(small_spec, tmp_path):
    job = jobs.Job(small_spec, str(tmp_path)).start()
    assert job.wait(600)
    assert job.error is None
    assert (tmp_path / "report.json").exists()
    assert job.data.report["grains_in_box"] == len(set(job.data.grains.ids.tolist()))


@pytest.mark.parametrize("stage", ["grains", "packing", "mesh", "bond"])
def test_cancel_in_each_stage_ends_with_cancelled(small_spec, tmp_path, stage):
    job = jobs.Job(small_spec, str(tmp_path / "out"))
    seen = []
    original = job._progress

    def progress(s, f):
        seen.append(s)
        if s == stage and f > 0:
            job.cancel()
        return original(s, f)

    job._progress = progress
    job.start()
    assert job.wait(600)
    assert isinstance(job.error, native.load().Cancelled), job.error
    assert stage in seen
    assert not (tmp_path / "out" / "report.json").exists()  # nothing written


def test_cancel_while_tetgen_runs_kills_the_worker(small_spec):
    """The mesh stage polls while the worker runs: a cancel request during meshing
    ends the run without waiting for TetGen."""
    s = spec.validate(dict(small_spec, mesh={"max_tet_volume_um3": 0.5}))  # a long mesh
    job = jobs.Job(s)
    requested = []
    original = job._progress

    def progress(st, f):
        if st == "mesh" and 0 < f < 1 and not requested:
            requested.append(time.perf_counter())
            job.cancel()
        return original(st, f)

    job._progress = progress
    job.start()
    assert job.wait(600)
    assert isinstance(job.error, native.load().Cancelled)
    assert requested and job.data is None


def test_errors_reach_the_caller(small_spec):
    # No grain pair within the adjacency range: no bridge, refused by either bond model.
    bad = dict(small_spec, bond=dict(small_spec["bond"], adjacency_factor=[0.1, 0.1]))
    job = jobs.Job(spec.validate(bad)).start()
    assert job.wait(600)
    assert job.error is not None and job.data is None


def test_cancel_after_the_native_stages_still_cancels(small_spec, tmp_path, monkeypatch):
    """A cancel while the files are written (no progress callback there) is honoured:
    no scene data, a Cancelled error."""
    from vitrify.io import outputs

    job = jobs.Job(small_spec, str(tmp_path / "out"))
    real = outputs.write_outputs

    def write_then_cancel(result, out_dir):
        paths = real(result, out_dir)
        job.cancel()
        return paths

    monkeypatch.setattr(outputs, "write_outputs", write_then_cancel)
    job.start()
    assert job.wait(600)
    assert isinstance(job.error, native.load().Cancelled) and job.data is None


def test_report_has_the_total_time(small_spec, tmp_path):
    job = jobs.Job(small_spec, str(tmp_path)).start()
    assert job.wait(600) and job.error is None
    t = job.data.report["timings_s"]
    # The run's wall time plus writing: at least its longest stage (mesh and bond
    # overlap with the solid model) and the writing.
    assert t["total"] >= max(t["mesh"], t["bond"]) + t["write"] and "write" in t
    assert t["total"] >= t["grains"] + t["packing"] + t["cut"]


def _tetgen_workers() -> list[int]:
    """Running vitrify-tetgen processes that are children of this test process."""
    import os

    me, found = os.getpid(), []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                cmd = fh.read()
        except OSError:
            continue
        if int(fields[1]) == me and b"vitrify-tetgen" in cmd and fields[0] != "Z":
            found.append(int(pid))
    return found


@pytest.mark.parametrize("stage", ["mesh", "bond"])
def test_solid_model_cancel_stops_both_concurrent_stages(small_spec, tmp_path, stage):
    """With the solid model the mesh runs beside the bond: a cancel in either ends the
    run with Cancelled, writes nothing and leaves no TetGen worker running."""
    s = spec.validate(dict(small_spec, bond=dict(small_spec["bond"], model="solid"),
                           mesh={"max_tet_volume_um3": 2.0}))
    job = jobs.Job(s, str(tmp_path / "out"))
    seen = []
    original = job._progress

    def progress(st, f):
        seen.append(st)
        if st == stage and f > 0:
            job.cancel()
        return original(st, f)

    job._progress = progress
    job.start()
    assert job.wait(600)
    assert isinstance(job.error, native.load().Cancelled), job.error
    assert stage in seen
    assert not (tmp_path / "out" / "report.json").exists()
    assert _tetgen_workers() == []


def test_solid_model_bond_error_stops_the_mesh(small_spec):
    """An unreachable bond fraction (no grains close enough for a bridge) while the
    mesh runs: the spec error reaches the caller and the worker is gone."""
    s = spec.validate(dict(small_spec, bond=dict(small_spec["bond"], model="solid", adjacency_factor=[0.1, 0.1]),
                           mesh={"max_tet_volume_um3": 2.0}))
    job = jobs.Job(s).start()
    assert job.wait(600)
    assert isinstance(job.error, spec.SpecError) and "bond.volume_fraction" in str(job.error), job.error
    assert _tetgen_workers() == []


def test_solid_model_mesh_error_reaches_the_caller_not_cancelled(small_spec, monkeypatch):
    """A mesh failure while the bond runs beside it cancels the bond; the caller gets
    the mesh's error, not 'cancelled'."""
    from vitrify import pipeline

    nat = native.load()

    def failing_mesh(element, options, progress=None):
        import time as _t

        _t.sleep(0.2)
        raise nat.MeshingError("invalid PLC: test")

    monkeypatch.setattr(nat, "mesh_element", failing_mesh)
    s = spec.validate(dict(small_spec, bond=dict(small_spec["bond"], model="solid")))
    with pytest.raises(nat.MeshingError, match="invalid PLC: test"):
        pipeline.run(s)


def test_ctrl_c_while_the_mesh_finishes_cancels_it(monkeypatch):
    """An interrupt while the caller waits for the mesh thread sets the stop flag, waits
    for the thread to end and then goes on as KeyboardInterrupt."""
    import threading

    import importlib

    run_module = importlib.import_module("vitrify.pipeline.run")
    stop = threading.Event()
    worker = threading.Thread(target=lambda: stop.wait(5))
    worker.start()
    calls = []
    real_join = worker.join

    def join(timeout=None):
        if not calls:
            calls.append(1)
            raise KeyboardInterrupt
        return real_join(timeout)

    monkeypatch.setattr(worker, "join", join)
    with pytest.raises(KeyboardInterrupt):
        run_module._join(worker, stop)
    assert stop.is_set() and not worker.is_alive()
