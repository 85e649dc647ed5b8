"""A pipeline run in a worker thread, for the Blender add-on's modal operator (no
``bpy`` here: the Blender layer polls the job from the main thread and builds the
scene there, since bpy may only be used on the main thread).

The native stages release the GIL and call the progress callback often (the mesh
stage about every 0.1 s while TetGen runs in its own process), so a cancel request is
seen within a fraction of a second and the run ends with ``Cancelled``.
"""

from __future__ import annotations

import threading
import time


class Job:
    """Run the stages for a validated spec, write the outputs to ``out_dir`` (when
    given) and prepare the scene data. Poll ``done``; then ``error`` or ``data``."""

    def __init__(self, spec: dict, out_dir: str | None = None, threads: int = 0, listener=None):
        """``listener(stage, fraction)``, if given, is called from the worker thread at
        each progress report; returning False cancels the run."""
        self.spec, self.out_dir, self.threads = spec, out_dir, threads
        self._listener = listener
        self.stage, self.fraction = "start", 0.0
        # Every progress value the run reported, at 1 % resolution: what a progress bar
        # could have shown, recorded by the job itself (not sampled by a poller).
        self.reported: list[tuple[str, float]] = []
        self.data = None
        self.error: BaseException | None = None
        self.done = False
        self.started = self.finished = 0.0
        self._cancel = threading.Event()
        self._thread = threading.Thread(target=self._run, name="vitrify-job", daemon=True)

    def start(self) -> "Job":
        self.started = time.perf_counter()
        self._thread.start()
        return self

    def cancel(self) -> None:
        self._cancel.set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        self._thread.join(timeout)
        return self.done

    def _check(self) -> None:
        """Between steps that take no progress callback: stop if cancelled."""
        if self._cancel.is_set():
            raise _cancelled()

    def _progress(self, stage: str, fraction: float) -> bool:
        self.stage, self.fraction = stage, fraction
        step = (stage, round(fraction, 2))
        if not self.reported or self.reported[-1] != step:
            self.reported.append(step)
        if self._listener is not None and self._listener(stage, fraction) is False:
            self._cancel.set()
        return not self._cancel.is_set()

    def _run(self) -> None:
        from . import scene_data
        from ..io.outputs import write_outputs
        from .run import run

        try:
            result = run(self.spec, progress=self._progress, threads=self.threads)
            self._check()
            self.stage, self.fraction = "write", 0.0
            report = None
            if self.out_dir:
                import json

                paths = write_outputs(result, self.out_dir)
                with open(paths["report.json"], encoding="utf-8") as fh:
                    report = json.load(fh)  # with the write and total times
            self._check()
            self.stage = "scene"
            data = scene_data.from_result(result)
            if report is not None:
                data.report = report
            self._check()
            self.data = data
        except BaseException as exc:  # handed to the main thread, which reports it
            self.error = exc
            self.data = None
        finally:
            self.finished = time.perf_counter()
            self.done = True


def _cancelled():
    from ..native import load

    return load().Cancelled("cancelled by the caller")
