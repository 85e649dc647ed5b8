"""Scenarios that need Blender's event loop (the modal Generate, Cancel), run in a
Blender with a UI under a virtual display by test_ui.py:

    xvfb-run -a blender --factory-startup --enable-event-simulate --python blender_tests/ui_scenarios.py -- \
        OUT.json SPEC.toml

Timers drive the scenarios one after the other and the results go to OUT.json; the
test asserts on them. Blender quits at the end (or after a timeout).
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
OUT, SPEC = args[0], args[1]
results = {"errors": []}
t_start = time.perf_counter()


def finish():
    with open(OUT, "w", encoding="utf-8") as fh:
        json.dump(results, fh, indent=1)
    bpy.ops.wm.quit_blender()


def view3d():
    win = bpy.context.window_manager.windows[0]
    area = next(a for a in win.screen.areas if a.type == "VIEW_3D")
    return win, area


def counts():
    return [len(bpy.data.objects), len(bpy.data.collections), len(bpy.data.meshes)]


def job():
    from vitrify.blender.session import running_job

    return running_job()


class Scenario:
    """generate: a modal run to the end; cancel: a modal run cancelled while it runs."""

    def __init__(self):
        self.steps = [self.close_splash, self.open_sidebar, self.measure_labels, self.start_generate, self.wait_generate, self.screenshot,
                      self.start_render, self.wait_render, self.start_render_cancel, self.cancel_render,
                      self.wait_render_cancelled, self.start_cancel, self.wait_running,
                      self.wait_cancelled]
        self.i = 0

    def __call__(self):
        try:
            if time.perf_counter() - t_start > 300:
                results["errors"].append(f"timeout in step {self.i}")
                finish()
                return None
            if self.steps[self.i]():
                self.i += 1
                if self.i == len(self.steps):
                    finish()
                    return None
        except Exception as exc:  # recorded for the test, which fails on it
            import traceback

            results["errors"].append(traceback.format_exc())
            finish()
            return None
        return 0.05

    def invoke(self):
        win, area = view3d()
        with bpy.context.temp_override(window=win, area=area):
            return sorted(bpy.ops.vitrify.generate("INVOKE_DEFAULT"))

    def close_splash(self):
        """The splash screen would cover the view in the screenshot: Esc closes it (the
        run is not going yet, so Esc cancels nothing)."""
        win = bpy.context.window_manager.windows[0]
        win.event_simulate(type="ESC", value="PRESS")
        win.event_simulate(type="ESC", value="RELEASE")
        return True

    def open_sidebar(self):
        _, area = view3d()
        area.spaces.active.show_region_ui = True
        return True

    def measure_labels(self):
        """The sidebar at its default width (a turn after it opened) and the drawn
        width of every label the panels show, for each grain source, packing method
        and bond model (measured with Blender's font module at the UI's scale)."""
        import blf

        from vitrify.blender import panel
        from vitrify.blender.props import prop_name

        _, area = view3d()
        region = next(r for r in area.regions if r.type == "UI")
        if region.width <= 1:
            return False
        scale = bpy.context.preferences.system.ui_scale
        blf.size(0, 11 * scale)
        s = bpy.context.scene.vitrify
        texts = {"label": set(), "checkbox": set()}
        for source in ("convex", "ct", "meshes"):
            for method in ("monte_carlo", "paper"):
                for model in ("solid", "paper"):
                    setattr(s, prop_name("grains.source"), source)
                    setattr(s, prop_name("packing.method"), method)
                    setattr(s, prop_name("bond.model"), model)
                    setattr(s, prop_name("packing.compact_toward"), "plane")
                    for where, labels in panel.drawn_labels(s).items():
                        texts[where] |= set(labels)
        # The other panels' labels in property-split columns.
        texts["label"] |= {"Preset", "Output", "Axis", "Position µm", "Keep", "Pixel µm", "Engine", "Resolution",
                           "Samples"}
        results["sidebar"] = {"width": region.width, "ui_scale": scale,
                              "widths": {w: {t: blf.dimensions(0, t)[0] for t in sorted(ts)}
                                         for w, ts in texts.items()}}
        s.preset = "defaults"
        return True

    def start_generate(self):
        s = bpy.context.scene.vitrify
        bpy.ops.vitrify.load_spec(filepath=SPEC)
        s.output_dir = os.path.join(os.path.dirname(OUT), "runs")
        results["before_generate"] = counts()
        results["generate_invoke"] = self.invoke()
        results["generate_running_after_invoke"] = not job().done  # returned before the run ended
        return True

    def wait_generate(self):
        j = job()
        if not j.done or j.data is None and j.error is None:
            return False
        if any(c.name.startswith("Vitrify element") for c in bpy.data.collections):
            results["generate_stages"] = sorted({s for s, _ in j.reported})
            results["generate_fractions"] = len({f for _, f in j.reported})
            results["after_generate"] = counts()
            results["generate_error"] = repr(j.error) if j.error else None
            results["collections"] = sorted(c.name for c in bpy.data.collections)
            _, area = view3d()
            r3d = area.spaces.active.region_3d
            coll = next(c for c in bpy.data.collections if "vitrify_element" in c)
            results["view"] = {"location": list(r3d.view_location), "distance": r3d.view_distance,
                               "clip_start": area.spaces.active.clip_start, "box_um": list(coll["vitrify_box_um"])}
            return True
        return False

    def screenshot(self):
        """The window after Generate (a turn later, once the view has redrawn)."""
        if not hasattr(self, "shot_wait"):
            self.shot_wait = 0
        self.shot_wait += 1
        if self.shot_wait < 4:
            return False
        win, area = view3d()
        path = os.path.join(os.path.dirname(OUT), "after_generate.png")
        with bpy.context.temp_override(window=win, area=area):
            bpy.ops.screen.screenshot_area(filepath=path)
        results["screenshot"] = path
        return True

    def start_render(self):
        """Render figures from the panel: a background Blender, the scene untouched."""
        win, area = view3d()
        s = bpy.context.scene.vitrify
        s.render_engine, s.render_size = "workbench", (160, 120)
        with bpy.context.temp_override(window=win, area=area):
            bpy.ops.vitrify.cut()
            results["render_invoke"] = sorted(bpy.ops.vitrify.render("INVOKE_DEFAULT"))
        from vitrify.blender.session import render_job

        results["render_running_after_invoke"] = not render_job().done  # returned before the render ended
        results["render_objects_during"] = sorted(o.name for o in bpy.data.objects)
        return True

    def wait_render(self):
        from vitrify.blender.session import render_job

        job = render_job()
        if not job.done:
            return False
        if not hasattr(self, "render_turn"):  # one more turn for the modal handler to finish
            self.render_turn = True
            return False
        results["render_error"] = job.error
        results["render_folder"] = job.folder
        results["render_objects_after"] = sorted(o.name for o in bpy.data.objects)
        results["render_images"] = sorted(i.name for i in bpy.data.images if i.name.startswith("Vitrify"))
        return True

    def start_render_cancel(self):
        win, area = view3d()
        for name in ("cutaway.png", "section.png"):
            os.unlink(os.path.join(results["render_folder"], name))
        with bpy.context.temp_override(window=win, area=area):
            bpy.ops.vitrify.render("INVOKE_DEFAULT")
        return True

    def cancel_render(self):
        from vitrify.blender.session import render_job

        job = render_job()
        if job.done:
            return True
        if job.stage.startswith("rendering"):  # Blender is up and rendering: stop it now
            job.cancel()
            return True
        return False

    def wait_render_cancelled(self):
        from vitrify.blender.session import render_job

        job = render_job()
        if not job.done:
            return False
        results["render_cancel_error"] = job.error
        results["render_cancel_files"] = sorted(os.listdir(results["render_folder"]))
        return True

    def start_cancel(self):
        results["before_cancel"] = counts()
        results["cancel_invoke"] = self.invoke()
        return True

    def wait_running(self):
        """Cancel at the first event-loop turn that finds the run going, in whatever
        stage that is (the run takes seconds, a turn 50 ms); that each stage stops on
        a cancel is tested without the event loop (addon/tests/test_jobs.py)."""
        j = job()
        if not j.done:
            win, area = view3d()
            self.t_cancel = time.perf_counter()
            results["cancel_stage"] = j.stage
            with bpy.context.temp_override(window=win, area=area):
                results["cancel_op"] = sorted(bpy.ops.vitrify.cancel())
            return True
        return True  # finished before any turn saw it: the test fails on the missing keys

    def wait_cancelled(self):
        j = job()
        if not j.done:
            return False
        # One more event-loop turn for the modal handler to finish.
        if not hasattr(self, "t_done"):
            self.t_done = time.perf_counter()
            return False
        results["cancel_seconds"] = j.finished - self.t_cancel
        results["cancel_error"] = type(j.error).__name__ if j.error else None
        results["after_cancel"] = counts()
        return True


addon_utils.enable("vitrify", default_set=True, handle_error=None)
bpy.app.timers.register(Scenario(), first_interval=1.0)
