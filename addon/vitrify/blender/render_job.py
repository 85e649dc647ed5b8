"""Render figures without holding the interface: a background Blender
(``render_main.py``, the same script ``vitrify render`` runs) renders cutaway.png and
section.png from the element's files, while the panel shows its progress and Esc
stops it. The user's scene is not touched at all: the figures' cameras, light and
settings exist only in the background Blender.

No ``bpy`` here: the operator passes Blender's executable in and polls the job from
the main thread.
"""

from __future__ import annotations

import glob
import os
import subprocess
import threading

FIGURES = ("cutaway.png", "section.png")


class RenderJob:
    """One background render of an element's folder. ``stage`` and ``fraction`` follow
    the figures as they are started; when ``done``, ``error`` says why it failed (None
    after success)."""

    def __init__(self, blender: str, folder: str, engine: str, resolution, samples: int, axis: str,
                 position_um: float, keep: str, transparent=False, legend=True, scale_bar=True, frame=True):
        script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "render_main.py")
        self.folder = folder
        self.cmd = [blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", script, "--",
                    folder, "--engine", engine, "--resolution", str(int(resolution[0])), str(int(resolution[1])),
                    "--samples", str(int(samples)), "--axis", axis, "--position", repr(float(position_um)),
                    "--keep", keep, "--no-blend"]
        self.cmd += [flag for flag, on in (("--transparent", transparent), ("--no-legend", not legend),
                                           ("--no-scale-bar", not scale_bar), ("--no-frame", not frame)) if on]
        self.stage, self.fraction = "starting Blender", 0.0
        self.done, self.error, self.cancelled = False, None, False
        self.times: dict = {}
        self._proc = None
        self._lines: list[str] = []
        self._lock = None

    def start(self) -> "RenderJob":
        from ..io.outputs import REPORT
        from ..io.run_folder import RunFolder

        # The folder's lock while Blender renders into it, as 'vitrify render' holds it.
        self._lock = RunFolder(self.folder, REPORT, option="output folder").lock_only()
        self._lock.__enter__()
        try:
            from ..processes import dies_with_parent

            self._proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                          preexec_fn=dies_with_parent(os.getpid()))
        except BaseException:
            self._release()
            raise
        self._reader = threading.Thread(target=self._read, name="vitrify-render-output", daemon=True)
        self._reader.start()
        return self

    def _read(self) -> None:
        for line in self._proc.stdout:
            self._lines.append(line.rstrip("\n"))
            if line.startswith("vitrify-render-progress: "):
                name = line.split(": ", 1)[1].strip()
                self.stage = f"rendering {name}"
                self.fraction = FIGURES.index(name) / len(FIGURES) if name in FIGURES else self.fraction

    def poll(self) -> bool:
        """Whether the job has ended (then ``error`` and ``times`` are set)."""
        if self.done or self._proc is None:
            return self.done
        code = self._proc.poll()
        if code is None:
            return False
        self._proc.wait()
        self._reader.join(timeout=10)  # every line read, the last one included
        import json

        result = [ln for ln in self._lines if ln.startswith("vitrify-render: ")]
        if self.cancelled:
            self.error = "cancelled"
        elif code != 0 or not result:
            tail = "\n".join(self._lines[-12:])
            self.error = f"Blender failed (exit {code}):\n{tail}"
        else:
            self.times = json.loads(result[-1][len("vitrify-render: "):])
            self.fraction = 1.0
        self._remove_partials()
        self._release()
        self.done = True
        return True

    def cancel(self, wait: bool = False) -> None:
        """Stop the background Blender (its half-written figure is removed; a figure
        finished before stays, whole); with ``wait``, until it has ended and the job
        is done."""
        if self._proc is not None and self._proc.poll() is None:
            self.cancelled = True
            self._proc.kill()
        if wait and self._proc is not None:
            self._proc.wait(timeout=30)
            self.poll()

    def _remove_partials(self) -> None:
        # Killed while writing: its temporary file (named with its process id) stays.
        pid = self._proc.pid
        for path in glob.glob(os.path.join(glob.escape(self.folder), f".*.{pid}-*.partial*")):
            try:
                os.unlink(path)
            except FileNotFoundError:
                pass

    def _release(self) -> None:
        if self._lock is not None:
            self._lock.__exit__(None, None, None)
            self._lock = None
