"""The longest stall of Blender's main thread during a Generate in a real window:

    xvfb-run -a -s "-screen 0 1280x1024x24" blender --factory-startup --enable-event-simulate \
        --python scripts/ui_stalls.py -- OUT.json [PRESET]

A timer asks to run every 20 ms and records how late each call is (the time the
event loop could not serve it: the main thread busy, or waiting for Python's GIL while
the run's worker thread holds it). The run is the modal Generate the panel starts, on
PRESET (default: the defaults, the paper's left element), through to the element in the
scene. The window first idles for $VITRIFY_STALL_IDLE seconds (10), to show what it
costs without a run. OUT.json gets the longest stall while idle, during the run (up to
and including building the scene) and in the redraws after it, the stalls over 0.1 s
with the run's stage at the time and the run thread's line, and the stage times.
"""

import json
import os
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "addon"))

import addon_utils  # noqa: E402
import bpy  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:]
OUT = args[0]
PRESET = args[1] if len(args) > 1 else "defaults"
INTERVAL = 0.02
IDLE = float(os.environ.get("VITRIFY_STALL_IDLE", "10"))  # seconds the window idles before the run
samples: list[tuple[float, float, str]] = []  # (time since start, lateness, stage)
where: dict[int, str] = {}  # sample index: the run thread's line after a stall
state = {"expected": None, "t0": time.perf_counter(), "phase": "start"}


def job():
    from vitrify.blender.session import running_job

    return running_job()


def tick():
    now = time.perf_counter()
    if state["expected"] is not None:
        j = job()
        stage = state["phase"] if j is None or j.done else j.stage
        late = now - state["expected"]
        samples.append((now - state["t0"], late, stage))
        if late > 0.1 and j is not None and not j.done:
            # Where the run's thread is now: after a stall caused by it holding the GIL,
            # the line that held it (or the next).
            import traceback

            frame = sys._current_frames().get(j._thread.ident)
            where[len(samples) - 1] = traceback.format_stack(frame)[-1].strip() if frame else ""
    state["expected"] = now + INTERVAL
    return INTERVAL


def finish(error=None):
    big = [(round(t, 2), round(late, 3), stage, where.get(i, "")) for i, (t, late, stage) in enumerate(samples)
           if late > 0.1]
    j = job()
    start = state.get("idle_samples", 0)
    run = [x for x in samples[start:] if x[2] != "built"]
    out = {"preset": PRESET, "interval_s": INTERVAL, "samples": len(samples),
           "longest_stall_idle_s": max((late for _, late, _ in samples[:start]), default=None),
           "longest_stall_s": max((late for _, late, _ in run), default=None),
           "longest_stall_after_build_s": max((late for _, late, st in samples[start:] if st == "built"),
                                              default=None),
           "stalls_over_0.1_s": big, "error": error,
           "run_s": (j.finished - j.started) if j is not None and j.done else None,
           "report_timings_s": j.data.report.get("timings_s") if j is not None and j.data is not None else None}
    with open(OUT, "w", encoding="utf-8") as fh:
        json.dump(out, fh, indent=1)
    bpy.ops.wm.quit_blender()


def driver():
    try:
        win = bpy.context.window_manager.windows[0]
        area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
        if state["phase"] == "start":
            win.event_simulate(type="ESC", value="PRESS")  # the splash screen (before the run: Esc cancels it)
            win.event_simulate(type="ESC", value="RELEASE")
            state["phase"] = "splash closed"
            return 0.5
        if state["phase"] == "splash closed":
            area.spaces.active.show_region_ui = True
            state["phase"] = "idle"
            state["idle_from"] = time.perf_counter()
            return 0.1
        if state["phase"] == "idle":
            # The window idle first, for what it costs without a run (first draws, shader
            # compilation): reported apart from the run.
            if time.perf_counter() - state["idle_from"] < IDLE:
                return 0.1
            state["idle_samples"] = len(samples)
            bpy.context.scene.vitrify.preset = PRESET
            bpy.context.scene.vitrify.output_dir = os.path.join(os.path.dirname(os.path.abspath(OUT)), "runs")
            with bpy.context.temp_override(window=win, area=area):
                bpy.ops.vitrify.generate("INVOKE_DEFAULT")
            state["phase"] = "running"
            return 0.1
        j = job()
        if state["phase"] == "running" and j is not None and j.done and (
                j.error is not None or any("vitrify_element" in c for c in bpy.data.collections)):
            # Built: the element is in the scene (the build runs in steps after the job
            # is done, and its stalls count as the run's).
            state["phase"] = "built"
            state["built_at"] = time.perf_counter()
            return 0.1
        if state["phase"] == "built" and time.perf_counter() - state["built_at"] > 2.0:  # redraws after the build
            finish(repr(j.error) if j.error else None)
            return None
        if time.perf_counter() - state["t0"] > 1800:
            finish("timeout")
            return None
        return 0.1
    except Exception:  # noqa: BLE001 - recorded, then Blender quits
        import traceback

        finish(traceback.format_exc())
        return None


addon_utils.enable("vitrify", default_set=True, handle_error=None)
bpy.app.timers.register(tick, first_interval=0.5)
bpy.app.timers.register(driver, first_interval=1.0)
