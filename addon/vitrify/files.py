"""Input files read as what they are: a regular file of a sensible size, opened
without blocking (a FIFO or a device given as a file is refused, not read until
memory runs out or forever), with errors that name the file."""

from __future__ import annotations

import hashlib
import os
import stat

from .errors import InputError

# Text inputs (specs, statistics JSON, headers) are small; this bounds what a wrong
# path (a disk image, /dev/zero) can make Vitrify read.
MAX_TEXT_BYTES = 64 * 1024 * 1024


def describe_mode(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def machine_memory() -> float:
    """This machine's memory in bytes (infinite where the system does not say)."""
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return float("inf")


# Share of the machine's memory one run may plan to use (the TetGen worker's own
# ceiling is three quarters of it too).
MEMORY_SHARE = 0.75


def check_regular(path: str, what: str, max_bytes: int | None = None,
                  error: type[InputError] = InputError) -> int:
    """The size of ``path`` if it is a regular file (after symlinks) of at most
    ``max_bytes``; otherwise an ``error`` naming it."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise error(f"{what} {path}: no such file") from None
    except OSError as exc:
        raise error(f"{what} {path}: cannot read it ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{what} {path}: is {describe_mode(st.st_mode)}, not a file")
    if max_bytes is not None and st.st_size > max_bytes:
        raise error(f"{what} {path}: {st.st_size} bytes, more than the {max_bytes} allowed for it")
    return st.st_size


def read_small_bytes(path: str, what: str, max_bytes: int = MAX_TEXT_BYTES) -> bytes:
    """All of a regular file of at most ``max_bytes``."""
    check_regular(path, what, max_bytes)
    try:
        # O_NONBLOCK: a FIFO put in the file's place after the check does not block.
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as exc:
        raise InputError(f"{what} {path}: cannot read it ({exc.strerror})") from None
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise InputError(f"{what} {path}: not a regular file")
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise InputError(f"{what} {path}: more than the {max_bytes} bytes allowed for it")
    return data


def read_small_text(path: str, what: str, max_bytes: int = MAX_TEXT_BYTES) -> str:
    data = read_small_bytes(path, what, max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{what} {path}: not UTF-8 text") from None


def sha256_file(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def files_under(folder: str, suffixes: tuple[str, ...]) -> list[str]:
    """The files below ``folder`` (recursively, following symlinks) whose names end
    in one of ``suffixes``, each real file once and each real folder entered once, so
    that a symlink loop ends the walk instead of repeating it without end."""
    seen_dirs: set[tuple[int, int]] = set()
    seen_files: set[tuple[int, int]] = set()
    out = []
    for root, dirs, names in os.walk(folder, followlinks=True):
        try:
            st = os.stat(root)
        except OSError:
            dirs[:] = []
            continue
        if (st.st_dev, st.st_ino) in seen_dirs:
            dirs[:] = []
            continue
        seen_dirs.add((st.st_dev, st.st_ino))
        dirs.sort()
        for name in sorted(names):
            if not name.lower().endswith(suffixes):
                continue
            path = os.path.join(root, name)
            try:
                fst = os.stat(path)
            except OSError:
                out.append(path)  # a broken link: its reader says so
                continue
            if (fst.st_dev, fst.st_ino) not in seen_files:
                seen_files.add((fst.st_dev, fst.st_ino))
                out.append(path)
    return out
