"""Outputs that appear complete or not at all.

Two forms, used by every writer in Vitrify:

- ``StagedSet``: a set of files written into a hidden staging folder inside the
  output folder and committed by renames: the old set's marker file is removed
  first, the other files are moved in, the new marker is moved in last. A folder
  with a marker therefore always holds a complete, consistent set; a failure before
  the commit leaves the old set untouched; a failure during it leaves no marker.
- ``atomic_path`` / ``write_atomic``: one file written under a hidden temporary name
  beside its destination and renamed over it, so a reader never sees half a file.

Renames within one folder are atomic on POSIX file systems (``os.replace``). After a
``kill -9`` a hidden staging folder or temporary file may remain; it never carries a
marker or the destination's name, so it is never mistaken for output.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import stat
import tempfile
from contextlib import contextmanager
from typing import Iterable, Iterator

STAGING_PREFIX = ".vitrify-partial-"


class FileSet:
    """Files written into one folder by plain name (what a staged set is made of)."""

    def __init__(self, folder: str):
        self.staging = folder
        self.names: list[str] = []

    def path(self, name: str) -> str:
        """Where to write ``name`` (a plain file name) before the commit."""
        if os.sep in name or name in ("", ".", ".."):
            raise ValueError(f"a staged file is a plain file name, got {name!r}")
        if name not in self.names:
            self.names.append(name)
        return os.path.join(self.staging, name)

    def write_bytes(self, name: str, data: bytes) -> None:
        with open(self.path(name), "wb") as fh:
            fh.write(data)

    def write_text(self, name: str, text: str) -> None:
        with open(self.path(name), "w", encoding="utf-8") as fh:
            fh.write(text)

    def write_json(self, name: str, doc, indent: int = 1) -> None:
        self.write_text(name, json.dumps(doc, indent=indent) + "\n")


class StagedSet(FileSet):
    """Files staged in ``out_dir`` (created if needed) and committed with ``marker``
    last. Use as a context manager: the staging folder is removed on exit, committed
    or not.

    ``replaces`` names files of an older set that go at the commit even when this set
    does not rewrite them (so no stale file stays beside the new marker)."""

    def __init__(self, out_dir: str, marker: str, replaces: Iterable[str] = ()):
        self.out_dir, self.marker = out_dir, marker
        self.replaces = list(replaces)
        os.makedirs(out_dir, exist_ok=True)
        super().__init__(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=out_dir))

    def commit(self) -> dict[str, str]:
        """Move the staged files into place, the marker last; returns name -> path."""
        if self.marker not in self.names:
            raise RuntimeError(f"{self.marker} was not written: nothing is committed")
        # Everything must be there before anything of the old set goes.
        missing = [n for n in self.names if not os.path.isfile(os.path.join(self.staging, n))]
        if missing:
            raise RuntimeError(f"{', '.join(missing)} not written: nothing is committed")
        final = os.path.join(self.out_dir, self.marker)
        if os.path.exists(final):
            os.remove(final)
        for name in self.replaces:
            old = os.path.join(self.out_dir, name)
            if name not in self.names and os.path.isfile(old):
                os.remove(old)
        paths = {}
        for name in [n for n in self.names if n != self.marker] + [self.marker]:
            paths[name] = os.path.join(self.out_dir, name)
            os.replace(os.path.join(self.staging, name), paths[name])
        return paths

    def close(self) -> None:
        shutil.rmtree(self.staging, ignore_errors=True)

    def __enter__(self) -> "StagedSet":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def checked_destination(path: str) -> None:
    """An InputError unless ``path`` can take a new file: its folder exists, and it is
    absent or a regular file (never a device such as /dev/null, a FIFO or a folder,
    which a rename would replace)."""
    from ..errors import InputError
    from ..files import describe_mode

    real = os.path.realpath(path)
    if not os.path.isdir(os.path.dirname(real)):  # say so with the user's path
        raise InputError(f"{path}: no such folder for the file ({os.path.dirname(real)})")
    if os.path.lexists(real):
        mode = os.stat(real).st_mode
        if not stat.S_ISREG(mode):
            raise InputError(f"{path}: is {describe_mode(mode)}: give the name of a file to write")
    if len(os.path.basename(real).encode()) > 255:
        raise InputError(f"{path}: the file name is longer than 255 bytes")


@contextmanager
def atomic_path(path: str) -> Iterator[str]:
    """A temporary path beside ``path`` (hidden, same extension, for writers that go
    by it) to write to; renamed onto ``path`` when the block ends without an error,
    removed when it raises."""
    checked_destination(path)
    # Through a symlink to a file: the file it names is replaced (the link stays).
    folder, base = os.path.split(os.path.realpath(path))
    stem, ext = os.path.splitext(base)
    # Not mkstemp: its file is private (0600); the writer creates this one, so the
    # result has the permissions any new file gets. The stem shortened: the name
    # stays within 255 bytes.
    tmp = os.path.join(folder, f".{stem[:100]}.{os.getpid()}-{secrets.token_hex(4)}.partial{ext}")
    try:
        yield tmp
        if not os.path.exists(tmp):
            raise RuntimeError(f"nothing was written to {tmp}")
        os.replace(tmp, os.path.join(folder, base))
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_atomic(path: str, data: bytes | str) -> None:
    """Write ``data`` to ``path`` so that ``path`` is the old file or the new one,
    never a part of either."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data.encode("utf-8") if isinstance(data, str) else data)


def replace_folder(staged: str, folder: str) -> None:
    """Put the finished folder ``staged`` at ``folder``, replacing an older one: the
    old one is renamed aside first and back if the new one cannot be put in place, so
    ``folder`` is the old or the new whole (absent only for the instant between the
    two renames, or after a SIGKILL in it: then the old one is in a hidden folder).
    """
    parent = os.path.dirname(os.path.abspath(folder))
    if not os.path.exists(folder):
        os.replace(staged, folder)
        return
    old = tempfile.mkdtemp(prefix=STAGING_PREFIX + "old-", dir=parent)
    aside = os.path.join(old, "previous")
    os.replace(folder, aside)
    try:
        os.replace(staged, folder)
    except BaseException:
        os.replace(aside, folder)  # the old one back: never no folder after a failure
        os.rmdir(old)
        raise
    shutil.rmtree(old, ignore_errors=True)
