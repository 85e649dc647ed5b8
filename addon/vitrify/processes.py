"""Child processes that cannot outlive their caller (the layer of process rules; no
imports from the package)."""

from __future__ import annotations

import os


def dies_with_parent(parent: int):
    """A ``preexec_fn`` for a child process (a background Blender): the kernel sends
    it SIGKILL when the process ``parent`` ends, so a ``kill -9`` of ``vitrify render``
    or of the Blender that started a render leaves nothing rendering on, as the TetGen
    worker does for itself."""
    def setup():
        import ctypes
        import signal

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        if os.getppid() != parent:  # gone before the request took effect
            os._exit(1)
    return setup


def die_with_parent() -> None:
    """The same rule for this process, set from inside it: a rank that an MPI launcher
    started (the launcher may be killed with ``kill -9`` and cannot pass it on)."""
    import ctypes
    import signal

    parent = os.getppid()
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:
        os._exit(1)


def mpi_launcher(n: int) -> list[str] | None:
    """The command prefix that starts ``n`` MPI processes (the ``mpiexec`` on PATH),
    or None without one. Open MPI refuses root unless told, and counts slots by cores."""
    import shutil
    import subprocess

    launcher = shutil.which("mpiexec")
    if launcher is None:
        return None
    version = subprocess.run([launcher, "--version"], capture_output=True, text=True).stdout
    extra = ["--allow-run-as-root", "--oversubscribe"] if "Open MPI" in version or "OpenRTE" in version else []
    return [launcher, *extra, "-n", str(n)]


def without_mpi_environment(env: dict) -> dict:
    """``env`` without this process's own MPI variables: a process that has started
    MPI as a singleton carries its PMIx server's address, which new ranks must not join."""
    return {k: v for k, v in env.items() if not k.startswith(("OMPI_", "PMIX_", "PMI_", "OPAL_", "PRTE_"))}
