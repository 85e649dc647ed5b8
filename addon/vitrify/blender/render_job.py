"""Work that runs beside the interface in a child process, polled from the main thread:
the figures' render (a background Blender running ``render_main.py``, the same script
``vitrify render`` runs) and the properties of an element (``vitrify properties``).
The user's scene is not touched: the figures' cameras, light and settings exist only
in the background Blender, and the properties are read from the file it writes.

No ``bpy`` here: the operators pass Blender's executable in and poll the jobs from the
main thread.
"""

from __future__ import annotations

import glob
import json
import os
import subprocess
import sys
import threading

FIGURES = ("cutaway.png", "section.png")


class BackgroundJob:
    """One child process working on an element's folder. ``stage`` and ``fraction``
    follow its output; when ``done``, ``error`` says why it failed (None after
    success). ``lock``: hold the folder's lock for the child (a child that takes the
    lock itself runs without)."""

    what = "the job"
    # Seconds between asking the child to stop (SIGTERM: it removes what it staged)
    # and killing it; 0 kills at once.
    grace = 0.0

    def __init__(self, cmd: list[str], folder: str, lock: bool, env: dict | None = None):
        self.cmd, self.folder, self._locks, self._env = cmd, folder, lock, env
        self.stage, self.fraction = "starting", 0.0
        self.done, self.error, self.cancelled = False, None, False
        self._proc = None
        self._lines: list[str] = []
        self._lock = None

    def start(self):
        from ..io.outputs import REPORT
        from ..io.run_folder import RunFolder

        if self._locks:
            self._lock = RunFolder(self.folder, REPORT, option="output folder").lock_only()
            self._lock.__enter__()
        try:
            from ..processes import dies_with_parent

            # Universal newlines: a progress line ended by a carriage return is a line.
            self._proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                          env=self._env, preexec_fn=dies_with_parent(os.getpid()))
        except BaseException:
            self._release()
            raise
        self._reader = threading.Thread(target=self._read, name="vitrify-job-output", daemon=True)
        self._reader.start()
        return self

    def _read(self) -> None:
        for line in self._proc.stdout:
            line = line.rstrip("\n")
            self._lines.append(line)
            self.progress_line(line)

    def progress_line(self, line: str) -> None:
        """Update ``stage`` and ``fraction`` from a line of the child's output."""

    def finish(self, lines: list[str]) -> None:
        """Read the result after a successful exit (raise ValueError if missing)."""

    def poll(self) -> bool:
        """Whether the job has ended (then ``error`` is set, or the result read)."""
        if self.done or self._proc is None:
            return self.done
        code = self._proc.poll()
        if code is None:
            return False
        self._proc.wait()
        self._reader.join(timeout=10)  # every line read, the last one included
        if self.cancelled:
            self.error = "cancelled"
        else:
            try:
                if code != 0:
                    raise ValueError(f"exit {code}")
                self.finish(self._lines)
                self.fraction = 1.0
            except ValueError as exc:
                tail = "\n".join(self._lines[-12:])
                self.error = f"{self.what} failed ({exc}):\n{tail}"
        self.cleanup()
        self._release()
        self.done = True
        return True

    def cancel(self, wait: bool = False) -> None:
        """Stop the child; with ``wait``, until it has ended and the job is done."""
        if self._proc is not None and self._proc.poll() is None:
            self.cancelled = True
            if self.grace > 0:
                self._proc.terminate()
                try:
                    self._proc.wait(timeout=self.grace)
                except subprocess.TimeoutExpired:
                    self._proc.kill()
            else:
                self._proc.kill()
        if wait and self._proc is not None:
            self._proc.wait(timeout=30)
            self.poll()

    def cleanup(self) -> None:
        """After the child has ended: remove what a killed child left half-written."""

    def _release(self) -> None:
        if self._lock is not None:
            self._lock.__exit__(None, None, None)
            self._lock = None


class RenderJob(BackgroundJob):
    """One background render of an element's folder: ``times`` per figure when done."""

    what = "Blender"

    def __init__(self, blender: str, folder: str, engine: str, resolution, samples: int, axis: str,
                 position_um: float, keep: str, transparent=False, legend=True, scale_bar=True, frame=True):
        script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "render_main.py")
        cmd = [blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", script, "--",
               folder, "--engine", engine, "--resolution", str(int(resolution[0])), str(int(resolution[1])),
               "--samples", str(int(samples)), "--axis", axis, "--position", repr(float(position_um)),
               "--keep", keep, "--no-blend"]
        cmd += [flag for flag, on in (("--transparent", transparent), ("--no-legend", not legend),
                                      ("--no-scale-bar", not scale_bar), ("--no-frame", not frame)) if on]
        # The folder's lock while Blender renders into it, as 'vitrify render' holds it.
        super().__init__(cmd, folder, lock=True)
        self.stage = "starting Blender"
        self.times: dict = {}

    def progress_line(self, line: str) -> None:
        if line.startswith("vitrify-render-progress: "):
            name = line.split(": ", 1)[1].strip()
            self.stage = f"rendering {name}"
            self.fraction = FIGURES.index(name) / len(FIGURES) if name in FIGURES else self.fraction

    def finish(self, lines: list[str]) -> None:
        result = [ln for ln in lines if ln.startswith("vitrify-render: ")]
        if not result:
            raise ValueError("no result line")
        self.times = json.loads(result[-1][len("vitrify-render: "):])

    def cleanup(self) -> None:
        # Killed while writing: its temporary file (named with its process id) stays.
        pid = self._proc.pid
        for path in glob.glob(os.path.join(glob.escape(self.folder), f".*.{pid}-*.partial*")):
            try:
                os.unlink(path)
            except FileNotFoundError:
                pass


class PropertiesJob(BackgroundJob):
    """``vitrify properties`` on an element's folder (on ``ranks`` MPI processes):
    ``result``, the properties.json it wrote, when done. The command holds the folder's
    lock itself and writes properties.json last, so a cancelled job leaves the old
    file or none."""

    what = "vitrify properties"
    grace = 10.0
    # Steps in the command's progress: six load cases per kind of conditions, three axes.
    STEPS = {"kinematic": 0, "static": 6, "periodic": 12, "transport": 18, "stokes": 20}

    def __init__(self, folder: str, ranks: int = 1, python: str | None = None, permeability: bool = False):
        package = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        python = python or _python()
        cmd = [python, "-m", "vitrify", "properties", folder]
        if ranks > 1:
            cmd += ["--mpi", str(int(ranks))]
        if permeability:
            cmd.append("--permeability")
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([os.path.dirname(package)] + ([env["PYTHONPATH"]]
                                                                          if env.get("PYTHONPATH") else []))
        super().__init__(cmd, folder, lock=False, env=env)
        self.total = 23 if permeability else 20
        self.stage = "starting the solver"
        self.result: dict = {}

    def progress_line(self, line: str) -> None:
        import re

        m = re.search(r"\] (kinematic|static|periodic) load case (\d)/6", line)
        if m:
            self.stage = f"{m.group(1)} load case {m.group(2)}/6"
            self.fraction = min(0.95, (self.STEPS[m.group(1)] + int(m.group(2))) / self.total)
        m = re.search(r"\] (formation factor|thermal conductivity)", line)
        if m:
            self.stage = m.group(1)
            self.fraction = min(0.95, (self.STEPS["transport"] + (m.group(1) == "thermal conductivity")) / self.total)
        m = re.search(r"\] Stokes flow along ([xyz])", line)
        if m:
            self.stage = f"Stokes flow along {m.group(1)}"
            self.fraction = min(0.95, (self.STEPS["stokes"] + "xyz".index(m.group(1))) / self.total)

    def finish(self, lines: list[str]) -> None:
        try:
            with open(os.path.join(self.folder, "properties.json"), encoding="utf-8") as fh:
                self.result = json.load(fh)
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"properties.json not readable: {exc}") from None


def _python() -> str:
    """The Python that runs the vitrify command beside Blender: Debian's Blender embeds
    the system Python 3.11, whose executable has the FEniCSx packages. Blender's
    ``sys.executable`` is only a guess from PATH (a pyenv shim, say, without them)."""
    for exe in ("/usr/bin/python3.11", "/usr/bin/python3"):
        if os.access(exe, os.X_OK):
            return exe
    return sys.executable
