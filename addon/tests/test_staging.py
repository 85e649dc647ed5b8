"""What a failure at each step of writing leaves behind (io/staging.py): the folder
holds the old complete set, the new complete set, or no marker; never a marker beside
files of another run. Failures are raised exceptions and, in a child process, a
SIGKILL at each rename."""

import os
import signal
import stat
import subprocess
import sys

import pytest

from vitrify.io import staging
from vitrify.io.staging import STAGING_PREFIX, StagedSet, atomic_path, replace_folder, write_atomic
from vitrify.errors import InputError

ADDON = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FILES = ("a.dat", "b.dat", "c.dat")
MARKER = "report.json"


def write_set(out, tag, files=FILES):
    with StagedSet(str(out), MARKER, replaces=FILES) as s:
        for f in files:
            s.write_text(f, tag)
        s.write_text(MARKER, tag)
        return s.commit()


def state(out) -> str:
    """'old', 'new' or 'none' (no marker); fails on a marker beside another run's files."""
    marker = out / MARKER
    if not marker.exists():
        return "none"
    tag = marker.read_text()
    present = [f for f in FILES if (out / f).exists()]
    assert all((out / f).read_text() == tag for f in present), {f: (out / f).read_text() for f in present}
    assert tag == "new" or len(present) == len(FILES)
    return tag


def count_calls(monkeypatch, out):
    calls = []
    real_replace, real_remove = os.replace, os.remove
    monkeypatch.setattr(staging.os, "replace", lambda a, b: (calls.append("replace"), real_replace(a, b))[1])
    monkeypatch.setattr(staging.os, "remove", lambda a: (calls.append("remove"), real_remove(a))[1])
    write_set(out, "new")
    monkeypatch.undo()
    return len(calls)


def test_a_failure_at_each_step_of_the_commit_leaves_a_consistent_folder(tmp_path, monkeypatch):
    probe = tmp_path / "probe"
    write_set(probe, "old")
    steps = count_calls(monkeypatch, probe)
    assert steps == 1 + len(FILES) + 1  # the old marker removed, the files, the marker
    seen = set()
    for k in range(steps):
        out = tmp_path / f"crash{k}"
        write_set(out, "old")
        calls = [0]
        real_replace, real_remove = os.replace, os.remove

        def failing(real):
            def f(*a):
                calls[0] += 1
                if calls[0] == k + 1:
                    raise OSError(f"disk failure at step {k}")
                return real(*a)
            return f

        monkeypatch.setattr(staging.os, "replace", failing(real_replace))
        monkeypatch.setattr(staging.os, "remove", failing(real_remove))
        with pytest.raises(OSError, match=f"step {k}"):
            write_set(out, "new")
        monkeypatch.undo()
        seen.add(state(out))
        assert not [f for f in os.listdir(out) if f.startswith(STAGING_PREFIX)]  # cleaned up
        write_set(out, "new")  # the next run repairs it
        assert state(out) == "new"
    assert seen == {"old", "none"}


def test_a_failure_while_writing_leaves_the_old_set(tmp_path):
    write_set(tmp_path, "old")
    with pytest.raises(ZeroDivisionError):
        with StagedSet(str(tmp_path), MARKER) as s:
            s.write_text("a.dat", "new")
            1 / 0
    assert state(tmp_path) == "old"
    assert sorted(os.listdir(tmp_path)) == sorted([*FILES, MARKER])
    with StagedSet(str(tmp_path), MARKER) as s:
        s.write_text("a.dat", "new")
        with pytest.raises(RuntimeError, match="report.json was not written"):
            s.commit()
    assert state(tmp_path) == "old"
    with StagedSet(str(tmp_path), MARKER) as s:
        s.path("b.dat")  # named, never written
        s.write_text("a.dat", "new")
        s.write_text(MARKER, "new")
        with pytest.raises(RuntimeError, match="b.dat not written"):
            s.commit()
    assert state(tmp_path) == "old"


def test_files_of_an_older_set_not_rewritten_go_at_the_commit(tmp_path):
    write_set(tmp_path, "old")
    write_set(tmp_path, "new", files=("a.dat",))
    assert sorted(os.listdir(tmp_path)) == ["a.dat", MARKER]


CHILD = r"""
import os, signal, sys
sys.path.insert(0, sys.argv[1])
from vitrify.io import staging
out, k = sys.argv[2], int(sys.argv[3])
calls = [0]
real = os.replace
def replace(a, b):
    calls[0] += 1
    if calls[0] == k:
        os.kill(os.getpid(), signal.SIGKILL)
    return real(a, b)
staging.os.replace = replace
with staging.StagedSet(out, "report.json", replaces=("a.dat", "b.dat", "c.dat")) as s:
    for f in ("a.dat", "b.dat", "c.dat", "report.json"):
        s.write_text(f, "new")
    s.commit()
"""


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_kill_9_at_each_rename(tmp_path, k):
    write_set(tmp_path, "old")
    proc = subprocess.run([sys.executable, "-c", CHILD, ADDON, str(tmp_path), str(k)], capture_output=True)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert state(tmp_path) == "none"  # the old marker went first; the new one comes last
    left = [f for f in os.listdir(tmp_path) if f not in FILES]
    assert len(left) == 1 and left[0].startswith(STAGING_PREFIX)  # hidden, never mistaken for output
    write_set(tmp_path, "new")
    assert state(tmp_path) == "new"


def test_atomic_path_replaces_on_success_and_keeps_the_old_file_on_failure(tmp_path):
    dest = tmp_path / "out.png"
    write_atomic(str(dest), b"old")
    with pytest.raises(KeyError):
        with atomic_path(str(dest)) as tmp:
            assert tmp.endswith(".png") and os.path.basename(tmp).startswith(".")
            with open(tmp, "wb") as fh:
                fh.write(b"half")
            raise KeyError("writer failed")
    assert dest.read_bytes() == b"old"
    with pytest.raises(RuntimeError, match="nothing was written"):
        with atomic_path(str(dest)):
            pass
    with pytest.raises(InputError, match="nosuchdir/out.json: no such folder"):
        write_atomic(str(tmp_path / "nosuchdir" / "out.json"), "x")  # the user's path, not a temporary one
    write_atomic(str(dest), "new")
    assert dest.read_bytes() == b"new"
    assert os.listdir(tmp_path) == ["out.png"]
    # The permissions any new file gets (not a private temporary file's 0600).
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(dest.stat().st_mode) == 0o666 & ~umask


def test_replace_folder_is_the_old_or_the_new_whole(tmp_path, monkeypatch):
    folder = tmp_path / "lib"
    folder.mkdir()
    (folder / "x").write_text("old")
    staged = tmp_path / ".staged"
    staged.mkdir()
    (staged / "x").write_text("new")
    real = os.replace
    calls = [0]

    def fail_second(a, b):
        calls[0] += 1
        if calls[0] == 2:
            raise OSError("disk failure")
        return real(a, b)

    monkeypatch.setattr(staging.os, "replace", fail_second)
    with pytest.raises(OSError):
        replace_folder(str(staged), str(folder))
    monkeypatch.undo()
    assert (folder / "x").read_text() == "old"  # the old one put back
    assert sorted(os.listdir(tmp_path)) == [".staged", "lib"]
    replace_folder(str(staged), str(folder))
    assert (folder / "x").read_text() == "new"
    assert os.listdir(tmp_path) == ["lib"]


def test_atomic_writes_never_replace_a_device_fifo_or_folder(tmp_path):
    """A rename over /dev/null would turn it into a regular file (it did, as root):
    a destination that is not a regular file is refused, and a symlink to a file
    has its file replaced, the link kept."""
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for dest in ("/dev/null", str(fifo), str(tmp_path)):
        with pytest.raises(InputError, match="give the name of a file"):
            write_atomic(dest, "x")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    target = tmp_path / "target.json"
    target.write_text("old")
    link = tmp_path / "link.json"
    os.symlink(target.name, link)
    write_atomic(str(link), "new")
    assert os.path.islink(link) and target.read_text() == "new"
    with pytest.raises(InputError, match="longer than 255 bytes"):
        write_atomic(str(tmp_path / ("x" * 300)), "x")
    write_atomic(str(tmp_path / ("y" * 250)), "long name, short temporary name")
