"""Named pause points for fault-injection tests.

With ``VITRIFY_PAUSE_AT`` set to a comma-separated list of point names, a run that
reaches one of them prints ``vitrify-paused NAME PID`` on stderr and waits there (up
to ten minutes), so that a test can kill it (``kill -9``) at exactly that point and
check what it leaves. The points: each pipeline stage once it is under way (``grains``,
``packing``, ``cut``, ``mesh`` (the TetGen worker running), ``bond``), and inside an
output folder's commit (``commit``: the set staged, the old one in place; ``exchange``:
the old folder's other files linked into the new, just before the switch;
``committed``: just after it, the old set not yet removed). Unset, a pause point
costs one dictionary lookup.
"""

from __future__ import annotations

import os
import sys
import threading

_seen: set[str] = set()
_release = threading.Event()


def release() -> None:
    """End every wait at a pause point (a signal that stops the run: the thread
    paused, which may hold a lock the stopping thread needs, goes on and sees the
    stop at its next progress call)."""
    _release.set()


def pause_point(name: str) -> None:
    wanted = os.environ.get("VITRIFY_PAUSE_AT")
    if not wanted or name in _seen or name not in wanted.split(","):
        return
    _seen.add(name)
    sys.stderr.write(f"vitrify-paused {name} {os.getpid()}\n")
    sys.stderr.flush()
    _release.wait(600.0)
