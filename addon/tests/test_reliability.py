"""Fault injection: a run killed (SIGKILL) at each named pause point
(``vitrify.faults``), two runs into one folder, a disk that fills; after each, the
output folder holds the earlier complete set or the new complete set, no process of
the run is left, and no temporary folder outlives the next run."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import ADDON, SMALL_SPEC, run_cli

SET = ("grains.ply", "grains.json", "element.vtu", "bridges.ply", "bond.ply", "bond.png", "packing.png",
       "report.json")


def digest(folder, timings: bool = True) -> dict:
    """The set's file hashes; without ``timings`` report.json's run times are zeroed
    (the one part two runs of one spec and seed do not share)."""
    out = {}
    for f in SET:
        with open(os.path.join(folder, f), "rb") as fh:
            data = fh.read()
        if f == "report.json" and not timings:
            doc = json.loads(data)
            doc["timings_s"] = {k: 0.0 for k in doc["timings_s"]}
            data = json.dumps(doc).encode()
        out[f] = hashlib.sha256(data).hexdigest()
    return out


def start(args, tmp, pause=None, env_extra=None):
    env = dict(os.environ, PYTHONPATH=ADDON, TMPDIR=str(tmp))
    if pause:
        env["VITRIFY_PAUSE_AT"] = pause
    env.update(env_extra or {})
    return subprocess.Popen([sys.executable, "-m", "vitrify", *args], stderr=subprocess.PIPE, text=True, env=env)


def wait_paused(proc, name) -> None:
    """Read stderr until the run says it waits at ``name`` (it waits ten minutes)."""
    for line in proc.stderr:
        if line.startswith(f"vitrify-paused {name} "):
            return
    raise AssertionError(f"the run ended (exit {proc.wait()}) without reaching the pause point {name}")


def processes_mentioning(text: str) -> list[str]:
    """Live processes whose command line mentions ``text`` (zombies have none)."""
    out = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                cmd = fh.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if text in cmd:
            out.append(f"{pid}: {cmd}")
    return out


def no_process_left(tmp) -> list[str]:
    """The run's TetGen worker gets SIGKILL from the kernel when the run dies; give
    the kernel a moment (a poll, not a timed assertion: it ends as soon as none is
    left)."""
    for _ in range(200):
        left = processes_mentioning(str(tmp) + "/vitrify-tetgen-")
        if not left:
            return []
        time.sleep(0.05)
    return left


@pytest.fixture(scope="module")
def old_set(tmp_path_factory):
    """A complete earlier run (seed 3) to be overwritten by the killed ones (seed 4)."""
    base = tmp_path_factory.mktemp("old")
    spec = base / "small.toml"
    spec.write_text(SMALL_SPEC)
    out = base / "set"
    proc = run_cli("generate", str(spec), "-o", str(out), "-q")
    assert proc.returncode == 0, proc.stderr
    return spec, out, digest(out)


def copy_set(src, dst):
    import shutil

    shutil.copytree(src, dst)


@pytest.mark.parametrize("point", ["grains", "packing", "cut", "mesh", "bond", "commit", "exchange", "committed"])
def test_kill_at_each_point_leaves_a_whole_set_and_nothing_running(point, old_set, tmp_path):
    spec, old, old_digest = old_set
    out = tmp_path / "run"
    copy_set(old, out)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc = start(["generate", str(spec), "-o", str(out), "-q", "--seed", "4"], tmp, pause=point)
    wait_paused(proc, point)
    if point == "mesh":  # the TetGen worker is running: the case that leaked it
        assert processes_mentioning(str(tmp) + "/vitrify-tetgen-"), "no TetGen worker at the mesh pause point"
    proc.kill()
    proc.wait()
    proc.stderr.close()
    assert no_process_left(tmp) == []
    got = digest(out)
    if point == "committed":  # killed after the switch: the new set, whole
        new = tmp_path / "new"
        proc2 = run_cli("generate", str(spec), "-o", str(new), "-q", "--seed", "4")
        assert proc2.returncode == 0, proc2.stderr
        assert digest(out, timings=False) == digest(new, timings=False)
    else:
        assert got == old_digest, f"killed at {point}: the earlier set changed"
    # The next run into the folder finishes and leaves no staging or temporary folder.
    proc3 = start(["generate", str(spec), "-o", str(out), "-q", "--seed", "5"], tmp)
    _, err = proc3.communicate(timeout=600)
    assert proc3.returncode == 0, err
    assert sorted(os.listdir(tmp_path)) == sorted(["run", "tmp"] + (["new"] if point == "committed" else [])), \
        os.listdir(tmp_path)
    assert os.listdir(tmp) == []
    assert sorted(os.listdir(out)) == sorted(SET + (".vitrify",))


def test_sigterm_stops_the_run_cleanly(old_set, tmp_path):
    spec, old, old_digest = old_set
    out = tmp_path / "run"
    copy_set(old, out)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc = start(["generate", str(spec), "-o", str(out), "-q", "--seed", "4"], tmp, pause="mesh")
    wait_paused(proc, "mesh")
    proc.send_signal(signal.SIGTERM)
    # The pause point waits in Python, so the signal is seen at once; the run then
    # unwinds: worker killed, its folder and the staging removed.
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "stopped by signal 15" in err
    assert no_process_left(tmp) == []
    assert os.listdir(tmp) == []
    assert digest(out) == old_digest
    assert sorted(os.listdir(tmp_path)) == ["run", "tmp"]


def test_two_runs_into_one_folder(old_set, tmp_path):
    spec, _, _ = old_set
    out = tmp_path / "run"
    first = start(["generate", str(spec), "-o", str(out), "-q"], tmp_path, pause="packing")
    try:
        wait_paused(first, "packing")
        second = run_cli("generate", str(spec), "-o", str(out), "-q")
        assert second.returncode == 2
        assert "another vitrify run is writing to it" in second.stderr
        # section takes the same lock
        sec = run_cli("section", str(out))
        assert sec.returncode == 2
    finally:
        first.kill()
        first.wait()
        first.stderr.close()
    # The first one's lock went with it.
    again = run_cli("generate", str(spec), "-o", str(out), "-q")
    assert again.returncode == 0, again.stderr


def _tmpfs(path, size: str) -> bool:
    path.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True)
    return r.returncode == 0


def test_a_disk_that_fills_keeps_the_earlier_set(old_set, tmp_path):
    """The earlier set (about 13 MB) fills most of a 20 MB tmpfs; the new run cannot
    stage its set beside it. Where mounting is not allowed, a file-size limit
    (RLIMIT_FSIZE: writes past it fail with EFBIG) stands in for the full disk."""
    spec, old, old_digest = old_set
    disk = tmp_path / "disk"
    mounted = _tmpfs(disk, "20m")
    try:
        out = disk / "run"
        copy_set(old, out)
        env = dict(os.environ, PYTHONPATH=ADDON)
        limit = None
        if not mounted:
            import resource

            def limit():
                resource.setrlimit(resource.RLIMIT_FSIZE, (1_000_000, 1_000_000))
        proc = subprocess.run([sys.executable, "-m", "vitrify", "generate", str(spec), "-o", str(out), "-q",
                               "--seed", "4"], capture_output=True, text=True, env=env, preexec_fn=limit,
                              timeout=600)
        assert proc.returncode == 1, proc.stderr
        assert "Traceback" not in proc.stderr
        assert "No space left" in proc.stderr or "File too large" in proc.stderr, proc.stderr
        assert digest(out) == old_digest
        assert sorted(os.listdir(disk)) == ["run"]
    finally:
        if mounted:
            subprocess.run(["umount", str(disk)], check=True)


def test_kill_during_render_leaves_no_blender(old_set, tmp_path):
    import shutil

    if not (os.environ.get("VITRIFY_BLENDER") or shutil.which("blender")):
        pytest.skip("no Blender on this machine")
    _, old, _ = old_set
    run = tmp_path / "run"
    copy_set(old, run)
    # Cycles with many samples: a render of minutes, so that Blender ending by itself
    # is not what the test sees.
    proc = start(["render", str(run), "--engine", "cycles", "--samples", "4096", "--resolution", "640", "480",
                  "-q"], tmp_path)
    try:
        for _ in range(6000):  # until Blender runs (a poll: it ends as soon as it does; 5 min at most)
            if processes_mentioning(str(run) + " --engine"):
                break
            assert proc.poll() is None, proc.stderr.read()
            time.sleep(0.05)
        assert processes_mentioning(str(run) + " --engine"), "Blender never started"
    finally:
        proc.kill()
        proc.wait()
        proc.stderr.close()
    for _ in range(400):
        if not processes_mentioning(str(run) + " --engine"):
            break
        time.sleep(0.05)
    assert processes_mentioning(str(run) + " --engine") == []


def test_a_switch_by_two_renames_killed_between_them_is_recovered(old_set, tmp_path, monkeypatch):
    """On a file system without RENAME_EXCHANGE the switch is two renames; killed
    between them, the folder is absent and the earlier set waits in the -old sibling:
    the next run puts it back before anything (it used to sweep both sets away)."""
    from vitrify.io import outputs, run_folder

    _, old, old_digest = old_set
    out = tmp_path / "run"
    copy_set(old, out)
    folder = outputs.run_folder(str(out))
    folder.open()
    folder.stage()
    aside = folder.staging + "-old"
    os.replace(out, aside)  # the first rename, then the kill
    os.close(folder.fd)  # the process is gone: its locks with it, nothing more of it runs
    os.close(folder.staging_fd)
    folder.fd = folder.staging_fd = folder.staging = None
    again = outputs.run_folder(str(out)).open()
    try:
        assert digest(out) == old_digest
        assert not os.path.exists(aside)
    finally:
        again.close()
    monkeypatch.setattr(run_folder, "_exchange", lambda a, b: False)  # the two-rename path itself
    spec = tmp_path / "s.toml"
    spec.write_text(SMALL_SPEC)
    from vitrify import pipeline
    from vitrify import spec as specmod

    outputs.write_outputs(pipeline.run(specmod.load(str(spec))), str(out))
    assert sorted(os.listdir(tmp_path)) == ["run", "s.toml"]  # the new set in place, no sibling left
    assert digest(out, timings=False)["element.vtu"] == old_digest["element.vtu"]  # same spec and seed


def test_section_never_replaces_a_users_sections_folder(old_set, tmp_path):
    _, old, _ = old_set
    run = tmp_path / "run"
    copy_set(old, run)
    (run / "sections").mkdir()
    (run / "sections" / "lab_notes.txt").write_text("mine\n")
    proc = run_cli("section", str(run))
    assert proc.returncode == 2 and "not Vitrify's sections" in proc.stderr, proc.stderr
    assert (run / "sections" / "lab_notes.txt").read_text() == "mine\n"


def test_locks_are_released_when_the_checks_fail(tmp_path):
    """A refused folder leaves no lock behind in a process that goes on (Blender,
    a sweep's worker): the next open of a good folder of the same name works."""
    from vitrify.errors import InputError
    from vitrify.io import outputs

    out = tmp_path / "run"
    out.mkdir()
    (out / "theirs.txt").write_text("x")
    with pytest.raises(InputError, match="not a Vitrify output"):
        outputs.run_folder(str(out)).open()
    os.remove(out / "theirs.txt")
    f = outputs.run_folder(str(out)).open()
    f.close()
