"""Operators: Generate (a modal operator running the pipeline in a worker thread;
synchronous under ``blender -b``, which has no event loop), Cancel, Cut, Uncut,
Section image, Render, Preview grains, and spec Load/Save. The state they share (the
running job, the elements' data) lives in ``session``.

All ``bpy`` calls stay on the main thread: the worker (``pipeline.jobs``) only runs
the native pipeline, writes the files and prepares arrays; the scene is built when it
is done, so a cancelled or failed run leaves the scene as it was.
"""

from __future__ import annotations

import os
import tempfile
import time

import bpy
from bl_operators.presets import AddPresetBase
from bpy_extras.io_utils import ExportHelper, ImportHelper

from .. import native
from ..errors import InputError
from . import session
from .session import active_element, element_data, report_error


def _output_dir(settings, root_for_unsaved: str, policy: str = "unused") -> str:
    """A new directory for this run's files: under the Output setting (relative to the
    saved .blend), or under the preferences' folder for unsaved files while the file
    is unsaved (those are removed again by the clean-up policy, ``session``)."""
    path = settings.output_dir
    unsaved = path.startswith("//") and not bpy.data.filepath
    root = root_for_unsaved if unsaved else bpy.path.abspath(path)
    os.makedirs(root, exist_ok=True)
    out = tempfile.mkdtemp(prefix=time.strftime("element-%Y%m%d-%H%M%S-"), dir=root)
    if unsaved:
        session.track_unsaved_run(out, policy)
    return out


def _stored_path(path: str) -> str:
    """Relative to the .blend when it is saved (the project can move), else absolute."""
    if bpy.data.filepath:
        try:
            return bpy.path.relpath(path)
        except ValueError:  # another drive: keep it absolute
            return path
    return path


def _discard(out_dir: str | None) -> None:
    """Remove the directory a failed or cancelled run created (it holds no complete
    output: report.json, written last, is what marks one)."""
    import shutil

    if out_dir and os.path.isdir(out_dir):
        shutil.rmtree(out_dir)


def _save_recovery_copy() -> str:
    """TetGen runs in its own process, but the rest of the native core runs in
    Blender's: before a run, unsaved work is copied to a recovery file, so that even a
    crash cannot lose it (File > Open the copy). The open file is not changed. One
    copy per session: the previous one is removed, and the last when Blender quits
    normally (after a crash it stays)."""
    name = os.path.splitext(os.path.basename(bpy.data.filepath))[0] or "untitled"
    stamp = time.strftime("%Y%m%d-%H%M%S")
    path = os.path.join(tempfile.gettempdir(), f"vitrify-recover-{name}-{stamp}-{os.getpid()}.blend")
    from ..io.staging import atomic_path

    # Without the thumbnail: drawing it is most of the copy's time in the window (the
    # main thread waits for it; 0.6 s of a 0.6 s stall under a software renderer).
    fp = bpy.context.preferences.filepaths
    preview = getattr(fp, "file_preview_type", None)
    try:
        if preview is not None:
            fp.file_preview_type = "NONE"
        session.writing_recovery_copy = True
        with atomic_path(path) as tmp:
            bpy.ops.wm.save_as_mainfile(filepath=tmp, copy=True, check_existing=False)
    finally:
        session.writing_recovery_copy = False
        if preview is not None:
            fp.file_preview_type = preview
    session.replace_recovery_copy(path)
    return path


def frame_element(context, coll) -> None:
    """Point every 3D view of the window at the new element (the view otherwise sits
    inside it, showing a flat wall): centred on its box, at a distance that shows it
    whole, with the near clipping plane below a hundredth of the element so that
    zooming in on a bridge does not clip it."""
    from .units import um_per_unit

    b = [x / um_per_unit(coll) for x in coll["vitrify_box_um"]]
    centre = [(b[i] + b[i + 3]) / 2 for i in range(3)]
    diag = sum((b[i + 3] - b[i]) ** 2 for i in range(3)) ** 0.5
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type != "VIEW_3D":
                continue
            space = area.spaces.active
            r3d = space.region_3d
            r3d.view_location = centre
            r3d.view_distance = 1.2 * diag
            space.clip_start = min(space.clip_start, diag / 100)
            area.tag_redraw()


def _redraw_sidebars(context) -> None:
    """Redraw the 3D views' sidebars (where the panel shows a run's progress), not the
    views themselves: redrawing a large scene can take longer than a timer's turn."""
    for area in context.screen.areas:
        if area.type == "VIEW_3D":
            for region in area.regions:
                if region.type == "UI":
                    region.tag_redraw()


def finish_job(job, scene, coll=None):
    """The scene from a finished job (main thread): the element's collection (built
    here, or ``coll`` when the caller built it in steps), remembered by the session;
    or the job's error raised (the scene unchanged)."""
    from . import prefs
    from .scene import build_element
    from .units import use_micrometres

    if job.cancelled:
        _discard(job.out_dir)
        raise native.load().Cancelled("cancelled")
    if job.error is not None:
        _discard(job.out_dir)
        raise job.error
    if coll is None:
        coll = build_element(job.data, scene=scene)
    if job.out_dir:
        coll["vitrify_output_dir"] = _stored_path(job.out_dir)
    session.remember(coll, job.data)
    scene.vitrify_active = coll.name
    scene.vitrify.section_position_um = middle_of(job.data.box, scene.vitrify.section_axis)
    if prefs.get().set_scene_units:
        use_micrometres(scene)
    return coll


def _finish(operator, context, job, coll=None) -> set:
    """Turn a finished job into the scene (main thread), or a report."""
    if job.cancelled or isinstance(job.error, native.load().Cancelled):
        _discard(job.out_dir)
        operator.report({"WARNING"}, "Vitrify: cancelled; the scene is unchanged")
        return {"CANCELLED"}
    if job.error is not None:
        _discard(job.out_dir)
        report_error(operator, "", job.error)
        return {"CANCELLED"}
    try:
        coll = finish_job(job, context.scene, coll)
    except Exception as exc:
        report_error(operator, "building the scene failed", exc)
        return {"CANCELLED"}
    if not bpy.app.background and context.window_manager is not None:
        frame_element(context, coll)
    r = job.data.report
    operator.report({"INFO"}, f"Vitrify: {r['grains_in_box']} grains, grain {r['grain_volume_fraction']:.4f}, "
                              f"bond {r['bond_volume_fraction']:.4f} in {len(r['bond_iterations'])} iterations, "
                              f"{r['bridges']} bridges, {job.finished - job.started:.1f} s")
    return {"FINISHED"}


class VITRIFY_OT_generate(bpy.types.Operator):
    """Generate a structure element from the panel's fields"""

    bl_idname = "vitrify.generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}

    _timer = None
    _shown = None  # the stage and percent last shown
    _build = None  # the scene being built in steps (scene.build_steps)


    @classmethod
    def poll(cls, context):
        if session.job_running():
            cls.poll_message_set("A run is in progress (Cancel stops it)")
            return False
        return True

    def _start(self, context):
        from ..pipeline.jobs import Job
        from . import prefs
        from .props import spec_from_props

        job = session.running_job()
        if job is not None and not job.done:
            self.report({"ERROR"}, "Vitrify: a run is already in progress")
            return None
        try:
            native.load()
            spec = spec_from_props(context.scene.vitrify)
        except native.NativeModuleError as exc:
            self.report({"ERROR"}, str(exc))
            return None
        except InputError as exc:
            report_error(self, "", exc)
            return None
        try:
            if not bpy.app.background and bpy.data.is_dirty:
                self.report({"INFO"}, f"Vitrify: unsaved work copied to {_save_recovery_copy()}")
            p = prefs.get(context)
            out_dir = _output_dir(context.scene.vitrify, prefs.runs_root(p), p.cleanup)
        except (OSError, RuntimeError) as exc:
            self.report({"ERROR"}, f"Vitrify: cannot start: {exc} (check the Output directory, or save first)")
            return None
        return session.start_job(Job(spec, out_dir, threads=prefs.run_threads(p)))

    def execute(self, context):
        job = self._start(context)
        if job is None:
            return {"CANCELLED"}
        job.start()
        job.wait()
        return _finish(self, context, job)

    def invoke(self, context, event):
        if bpy.app.background:  # no event loop: run synchronously
            return self.execute(context)
        job = self._start(context)
        if job is None:
            return {"CANCELLED"}
        job.start()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        wm.progress_begin(0, 100)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        job = session.running_job()
        if event.type == "ESC":
            if self._build is not None:
                # The run is complete and its files are written: Esc during the scene's
                # build stops the build (what was made goes) and keeps the files.
                self._build.close()
                self._build = None
                self._cleanup(context)
                self.report({"WARNING"}, f"Vitrify: scene not built (cancelled); the run's files are in "
                                         f"{job.out_dir}")
                return {"CANCELLED"}
            job.cancel()
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if self._build is not None:
            # The scene is built one object per turn of the event loop (the largest,
            # the bridges, takes 0.3 s), so that the interface is never held for the
            # whole build.
            try:
                next(self._build)
                return {"RUNNING_MODAL"}
            except StopIteration as done:
                coll = done.value
            except Exception as exc:  # noqa: BLE001 - reported like a failed build
                self._build = None
                self._cleanup(context)
                report_error(self, "building the scene failed", exc)  # the run's files stay, complete
                return {"CANCELLED"}
            self._build = None
            self._cleanup(context)
            return _finish(self, context, job, coll)
        wm = context.window_manager
        shown = (job.stage, int(100 * job.fraction))
        if shown != self._shown:
            # Only what changed is redrawn: the status text and the sidebar.
            self._shown = shown
            wm.progress_update(shown[1])
            context.workspace.status_text_set(f"Vitrify: {job.stage} {shown[1]} % (Esc to cancel)")
            _redraw_sidebars(context)
        if not job.done:
            return {"RUNNING_MODAL"}
        if not job.cancelled and job.error is None:
            from .scene import build_steps

            context.workspace.status_text_set("Vitrify: building the scene (Esc to cancel)")
            self._build = build_steps(job.data, scene=context.scene)
            return {"RUNNING_MODAL"}
        self._cleanup(context)
        return _finish(self, context, job)

    def _cleanup(self, context):
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)

    def cancel(self, context):
        """Blender ends the modal operator (another file loaded, Blender quitting):
        stop the run and clear the timer, the progress and the status text."""
        if self._build is not None:
            self._build.close()
            self._build = None
        session.stop_job(wait=False)
        self._cleanup(context)


class VITRIFY_OT_cancel(bpy.types.Operator):
    """Stop the running generation; the scene stays as it was"""

    bl_idname = "vitrify.cancel"
    bl_label = "Cancel"


    @classmethod
    def poll(cls, context):
        job = session.running_job()
        if job is None or job.done:
            cls.poll_message_set("No run in progress")
            return False
        return True

    def execute(self, context):
        job = session.running_job()
        if job is None or job.done:
            return {"CANCELLED"}
        job.cancel()
        return {"FINISHED"}


def _plane_position(data, s) -> float:
    """The panel's section plane in um: its position along the axis, the coordinate
    ``vitrify section --position`` and ``vitrify render --position`` take. A position
    outside the element is refused by the cut with the element's range."""
    return float(s.section_position_um)


def middle_of(box, axis: str) -> float:
    """The element's mid-plane along ``axis`` (um)."""
    a = "xyz".index(axis)
    return 0.5 * (float(box[0][a]) + float(box[1][a]))


def _has_element(cls, context) -> bool:
    """poll() of the operators that act on an element: greyed out, with the reason,
    while the scene has none."""
    if active_element(context) is None:
        cls.poll_message_set("No element in the scene: generate one first")
        return False
    return True


def _element_or_report(op, context):
    """The active element, or None after telling the user there is none."""
    coll = active_element(context)
    if coll is None:
        op.report({"ERROR"}, "Vitrify: no element in the scene; generate one first")
    return coll


class VITRIFY_OT_cut(bpy.types.Operator):
    """Cut the element open by the section plane, with closed caps coloured by region"""

    bl_idname = "vitrify.cut"
    bl_label = "Cut open"
    bl_options = {"REGISTER", "UNDO"}


    @classmethod
    def poll(cls, context):
        return _has_element(cls, context)

    def execute(self, context):
        from ..analysis.plane_cut import SectionError
        from .cutaway import make_cutaway

        coll = _element_or_report(self, context)
        if coll is None:
            return {"CANCELLED"}
        s = context.scene.vitrify
        try:
            data = element_data(coll)
            make_cutaway(coll, data, s.section_axis, _plane_position(data, s), s.section_keep)
        except (SectionError, OSError, ValueError, KeyError) as exc:  # bad plane, missing or damaged files
            report_error(self, f"cannot cut {coll.name}", exc)
            return {"CANCELLED"}
        return {"FINISHED"}


class VITRIFY_OT_section_image(bpy.types.Operator):
    """Make the section image of the element at the section plane (grains grey, bond
    black, pores white), load it as the image 'Vitrify section' and show its statistics"""

    bl_idname = "vitrify.section_image"
    bl_label = "Section image"
    bl_options = {"REGISTER"}


    @classmethod
    def poll(cls, context):
        return _has_element(cls, context)

    def execute(self, context):
        import json
        import os
        import tempfile

        from ..analysis import sections as sc
        from ..analysis.plane_cut import SectionError

        coll = _element_or_report(self, context)
        if coll is None:
            return {"CANCELLED"}
        s = context.scene.vitrify
        try:
            data = element_data(coll)
            t = data.tets
            # Kept strictly inside the box: a section needs tetrahedra on both sides.
            im = sc.section_image(t.points, t.tets, t.region, t.grain_id, s.section_axis,
                                  _plane_position(data, s), s.section_pixel_um, t.bridge_id)
            stats = sc.section_statistics(im)
        except (SectionError, OSError, ValueError, KeyError) as exc:
            report_error(self, f"no section image of {coll.name}", exc)
            return {"CANCELLED"}
        out = bpy.path.abspath(coll.get("vitrify_output_dir", "")) or tempfile.mkdtemp(prefix="vitrify-section-")
        folder = os.path.join(out, "sections")
        os.makedirs(folder, exist_ok=True)
        path = os.path.join(folder, f"blender_{s.section_axis}.png")
        from PIL import Image as PILImage

        from ..io.staging import atomic_path

        with atomic_path(path) as tmp:
            PILImage.fromarray(im.grey()).save(tmp)
        name = "Vitrify section"
        old = bpy.data.images.get(name)
        if old is not None:
            bpy.data.images.remove(old)
        img = bpy.data.images.load(path)
        img.name = name
        summary = {k: v for k, v in stats.items() if not isinstance(v, dict) or "values" not in v}
        summary.update({k: {kk: vv for kk, vv in v.items() if kk != "values"} for k, v in stats.items()
                        if isinstance(v, dict) and "values" in v})
        summary.update(axis=s.section_axis, position_um=im.position, pixel_um=im.pixel_um, image=path)
        coll["vitrify_section_stats"] = json.dumps(summary)
        # Show it where an image editor is open (there is none under blender -b).
        for area in getattr(context.screen, "areas", []) if context.screen else []:
            if area.type == "IMAGE_EDITOR":
                area.spaces.active.image = img
        f = stats["area_fractions"]
        self.report({"INFO"}, f"Vitrify: section at {im.position:.1f} um: grain {f['grain']:.3f}, bond "
                              f"{f['bond']:.3f}, pore {f['pore']:.3f}, {stats['grains_per_mm2']:.0f} grains/mm^2")
        return {"FINISHED"}


class VITRIFY_OT_uncut(bpy.types.Operator):
    """Remove the cut and show the whole element"""

    bl_idname = "vitrify.uncut"
    bl_label = "Uncut"
    bl_options = {"REGISTER", "UNDO"}


    @classmethod
    def poll(cls, context):
        return _has_element(cls, context)

    def execute(self, context):
        from .cutaway import remove_cutaway

        coll = active_element(context)
        if coll is None:
            return {"CANCELLED"}
        remove_cutaway(coll)
        return {"FINISHED"}


def _figure_options(s) -> dict:
    return {"transparent": s.render_transparent, "legend": s.render_legend, "scale_bar": s.render_scale_bar}


class _WatchesJob:
    """The modal part of an operator whose work runs in a child process (a
    render_job.BackgroundJob): its stage in the status bar, Esc stops it, and
    ``_done(context, job)`` when it has ended. Subclasses give ``_job()`` and
    ``_status_prefix``."""

    _timer = None
    _status_prefix = ""

    def modal(self, context, event):
        job = self._job()
        if event.type == "ESC":
            job.cancel()
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if not job.poll():
            if job.stage != getattr(self, "_shown", None):
                self._shown = job.stage
                context.workspace.status_text_set(f"Vitrify: {self._status_prefix}{job.stage} (Esc to cancel)")
                _redraw_sidebars(context)
            return {"RUNNING_MODAL"}
        self._end(context)
        return self._done(context, job)

    def _end(self, context):
        if self._timer is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None
        if context.workspace is not None:
            context.workspace.status_text_set(None)

    def cancel(self, context):
        """Blender ends the modal operator (another file, quitting): stop the job."""
        job = self._job()
        if job is not None:
            job.cancel(wait=True)
        self._end(context)


class VITRIFY_OT_render(_WatchesJob, bpy.types.Operator):
    """Render cutaway.png and section.png of the cut element into its output directory
    (in a background Blender: the interface stays free, Esc stops it)"""

    bl_idname = "vitrify.render"
    bl_label = "Render figures"

    @classmethod
    def poll(cls, context):
        if not _has_element(cls, context):
            return False
        if not any("vitrify_cutaway" in c for c in active_element(context).children):
            cls.poll_message_set("Cut the element open first")
            return False
        if session.render_running():
            cls.poll_message_set("Figures are being rendered (Esc stops it)")
            return False
        return True

    def _target(self, context):
        coll = active_element(context)
        if coll is None or not any("vitrify_cutaway" in c for c in coll.children):
            self.report({"ERROR"}, "Vitrify: cut an element open first")
            return None, None
        out = bpy.path.abspath(coll.get("vitrify_output_dir", "")) or tempfile.mkdtemp(prefix="vitrify-render-")
        return coll, out

    def execute(self, context):
        """In the foreground (``blender -b`` and scripts): the figures of the element in
        this scene, its render settings put back and the rig removed after."""
        from .render import preserved_render_settings, render_cutaway, render_section

        coll, out = self._target(context)
        if coll is None:
            return {"CANCELLED"}
        s = context.scene.vitrify
        size = tuple(s.render_size)
        try:
            with preserved_render_settings(context.scene):
                t1 = render_cutaway(coll, os.path.join(out, "cutaway.png"), s.render_engine, size, s.render_samples,
                                    **_figure_options(s))
                t2 = render_section(coll, os.path.join(out, "section.png"), s.render_engine, size, s.render_samples,
                                    transparent=s.render_transparent)
        except (OSError, RuntimeError, ValueError) as exc:
            report_error(self, "rendering failed", exc)
            return {"CANCELLED"}
        self.report({"INFO"}, f"Vitrify: wrote cutaway.png ({t1:.1f} s) and section.png ({t2:.1f} s) to {out}")
        return {"FINISHED"}

    def invoke(self, context, event):
        if bpy.app.background:  # no event loop: in the foreground
            return self.execute(context)
        import json

        from .render_job import RenderJob

        coll, out = self._target(context)
        if coll is None:
            return {"CANCELLED"}
        from .cutaway import cutaway_of

        info = json.loads(cutaway_of(coll)["vitrify_cutaway"])
        s = context.scene.vitrify
        try:
            job = RenderJob(bpy.app.binary_path, out, s.render_engine, tuple(s.render_size), s.render_samples,
                            info["axis"], info["position_um"], info["keep"], **_figure_options(s)).start()
        except (InputError, OSError) as exc:
            report_error(self, "cannot render", exc)
            return {"CANCELLED"}
        session.start_render_job(job)
        self._coll_name = coll.name
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.2, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _job(self):
        return session.render_job()

    def _done(self, context, job):
        if job.cancelled:
            self.report({"WARNING"}, "Vitrify: rendering cancelled")
            return {"CANCELLED"}
        if job.error:
            self.report({"ERROR"}, f"Vitrify: rendering failed: {job.error}")
            return {"CANCELLED"}
        for name in ("cutaway.png", "section.png"):  # shown in the Image Editor as 'Vitrify cutaway', ...
            label = "Vitrify " + name[:-4]
            old = bpy.data.images.get(label)
            if old is not None:
                bpy.data.images.remove(old)
            img = bpy.data.images.load(os.path.join(job.folder, name))
            img.name = label
        t = job.times
        self.report({"INFO"}, f"Vitrify: wrote cutaway.png ({t.get('cutaway.png', 0):.1f} s) and section.png "
                              f"({t.get('section.png', 0):.1f} s) to {job.folder}")
        return {"FINISHED"}



PROPERTIES_SUMMARY = "vitrify_properties"  # on the element's collection: what the panel shows


def properties_summary(doc: dict) -> dict:
    """What the panel shows of a properties.json: E and nu per kind of boundary
    conditions, and the transport per axis."""
    out = {"E": {k: v["isotropic"]["E"] for k, v in doc.get("elasticity", {}).items()},
           "nu": {k: v["isotropic"]["nu"] for k, v in doc.get("elasticity", {}).items()}}
    t = doc.get("transport")
    if t:
        out["formation_factor"] = t["formation_factor"]
        out["thermal_conductivity_w_mk"] = t["thermal_conductivity_w_mk"]
        out["pores_percolate"] = t["pores_percolate"]
        if "permeability_diagonal_um2" in t:
            out["permeability_um2"] = t["permeability_diagonal_um2"]
    return out


class VITRIFY_OT_properties(_WatchesJob, bpy.types.Operator):
    """Compute the element's elastic moduli, bridge stresses and transport by finite
    elements ('vitrify properties' in a child process: the interface stays free, Esc
    stops it); writes properties.json, stress.vtu and bridge_stress.png into the
    element's output directory"""

    bl_idname = "vitrify.properties"
    bl_label = "Properties"
    _status_prefix = "properties, "

    @classmethod
    def poll(cls, context):
        if not _has_element(cls, context):
            return False
        folder = bpy.path.abspath(active_element(context).get("vitrify_output_dir", ""))
        if not folder or not os.path.isfile(os.path.join(folder, "element.vtu")):
            cls.poll_message_set("The element's output directory (element.vtu) is not there")
            return False
        if session.properties_running():
            cls.poll_message_set("The properties are being computed (Esc stops it)")
            return False
        return True

    def _start(self, context):
        from . import prefs
        from .render_job import PropertiesJob

        coll = active_element(context)
        folder = bpy.path.abspath(coll.get("vitrify_output_dir", ""))
        import shutil

        # One MPI process per thread the preferences give a run, where there is an MPI.
        ranks = prefs.run_threads(prefs.get(context)) if shutil.which("mpiexec") else 1
        job = PropertiesJob(folder, ranks=ranks, permeability=context.scene.vitrify.properties_permeability)
        if session.start_properties_job(job) is None:
            raise InputError("the properties of an element are being computed already")
        try:
            job.start()
        except BaseException:
            job.done = True  # never started: not a running job
            raise
        self._coll_name = coll.name
        return job

    def _finish(self, context, job):
        if job.cancelled:
            self.report({"WARNING"}, "Vitrify: properties cancelled")
            return {"CANCELLED"}
        if job.error:
            self.report({"ERROR"}, f"Vitrify: {job.error}")
            return {"CANCELLED"}
        import json

        coll = bpy.data.collections.get(self._coll_name)
        summary = properties_summary(job.result)
        if coll is not None:
            coll[PROPERTIES_SUMMARY] = json.dumps(summary)
        e = ", ".join(f"{k} {v:.1f}" for k, v in summary["E"].items())
        self.report({"INFO"}, f"Vitrify: E (GPa) {e}; properties.json in {job.folder}")
        _redraw_sidebars(context)
        return {"FINISHED"}

    def execute(self, context):
        """In the foreground (``blender -b`` and scripts): wait for the result."""
        import time

        try:
            job = self._start(context)
        except (InputError, OSError) as exc:
            report_error(self, "cannot compute the properties", exc)
            return {"CANCELLED"}
        while not job.poll():
            time.sleep(0.2)
        return self._finish(context, job)

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        try:
            self._start(context)
        except (InputError, OSError) as exc:
            report_error(self, "cannot compute the properties", exc)
            return {"CANCELLED"}
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.5, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _job(self):
        return session.properties_job()

    def _done(self, context, job):
        return self._finish(context, job)


class VITRIFY_OT_use_micrometres(bpy.types.Operator):
    """Set the scene's units so that lengths read true micrometres: metric, 1 unit = 1 mm
    (the elements' unit), lengths shown in µm"""

    bl_idname = "vitrify.use_micrometres"
    bl_label = "Show µm"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        from .units import shows_true_lengths

        if context.scene is None:
            return False
        if shows_true_lengths(context.scene) and context.scene.unit_settings.length_unit == "MICROMETERS":
            cls.poll_message_set("The scene shows micrometres already")
            return False
        return True

    def execute(self, context):
        from .units import use_micrometres

        use_micrometres(context.scene)
        return {"FINISHED"}


class VITRIFY_OT_load_spec(bpy.types.Operator, ImportHelper):
    """Load a spec file (TOML, as the vitrify command reads it) into the fields"""

    bl_idname = "vitrify.load_spec"
    bl_label = "Load spec"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".toml"
    filter_glob: bpy.props.StringProperty(default="*.toml", options={"HIDDEN"})

    def execute(self, context):
        from ..spec import load
        from .props import props_from_spec

        path = bpy.path.abspath(self.filepath)
        try:
            spec = load(path)
            props_from_spec(context.scene.vitrify, spec, os.path.basename(path))
        except (InputError, OSError) as exc:
            report_error(self, path, exc)
            return {"CANCELLED"}
        context.scene.vitrify.preset = "custom"
        return {"FINISHED"}


class VITRIFY_OT_save_spec(bpy.types.Operator, ExportHelper):
    """Save the fields as a spec file (TOML) for the vitrify command"""

    bl_idname = "vitrify.save_spec"
    bl_label = "Save spec"

    filename_ext = ".toml"
    filter_glob: bpy.props.StringProperty(default="*.toml", options={"HIDDEN"})

    def execute(self, context):
        from ..io.staging import write_atomic
        from ..spec import to_toml
        from .props import spec_from_props

        path = bpy.path.abspath(self.filepath)
        try:
            write_atomic(path, to_toml(spec_from_props(context.scene.vitrify)))
        except InputError as exc:  # the fields hold an invalid spec: named by its key
            report_error(self, "", exc)
            return {"CANCELLED"}
        except OSError as exc:
            report_error(self, path, exc)
            return {"CANCELLED"}
        self.report({"INFO"}, f"Vitrify: spec saved to {path}")
        return {"FINISHED"}


class VITRIFY_OT_apply_preset(bpy.types.Operator):
    """Fill every field from a built-in preset"""

    bl_idname = "vitrify.apply_preset"
    bl_label = "Apply preset"
    bl_options = {"REGISTER", "UNDO"}

    name: bpy.props.StringProperty(name="Preset", description="A key of the built-in presets, or 'defaults'")

    def execute(self, context):
        from ..spec import presets
        from .props import apply_preset

        if self.name != "defaults" and self.name not in presets.PRESETS:
            self.report({"ERROR"}, f"Vitrify: preset: must be defaults or one of {', '.join(presets.PRESETS)}, "
                                   f"got {self.name!r}")
            return {"CANCELLED"}
        try:
            apply_preset(context.scene.vitrify, self.name, context)
        except InputError as exc:
            report_error(self, "", exc)
            return {"CANCELLED"}
        return {"FINISHED"}


PRESET_SUBDIR = "vitrify"  # the user's presets: <Blender's user scripts>/presets/vitrify/*.py


class VITRIFY_OT_preset_add(AddPresetBase, bpy.types.Operator):
    """Save the fields as a preset of your own (or remove the chosen one)"""

    bl_idname = "vitrify.preset_add"
    bl_label = "Add Vitrify preset"
    preset_menu = "VITRIFY_PT_presets"
    preset_subdir = PRESET_SUBDIR
    preset_defines = ["s = bpy.context.scene.vitrify"]

    @property
    def preset_values(self):
        from ..spec import fields
        from .props import prop_name

        return ["s." + prop_name(key) for key, _ in fields()]


class VITRIFY_OT_preview_grains(bpy.types.Operator):
    """Show the first grains the current fields would draw (from the grain files or the
    CT library), scaled as in the element, side by side"""

    bl_idname = "vitrify.preview_grains"
    bl_label = "Preview grains"
    bl_options = {"REGISTER", "UNDO"}

    limit: bpy.props.IntProperty(name="At most", default=25, min=1, max=400)

    def execute(self, context):
        from ..pipeline.grain_sources import preview
        from .props import spec_from_props
        from .scene import mesh_object

        try:
            nat = native.load()
            grains = preview(spec_from_props(context.scene.vitrify), nat, self.limit)
        except (native.NativeModuleError, InputError) as exc:
            report_error(self, "no preview", exc)
            return {"CANCELLED"}
        name = "Vitrify grain preview"
        old = bpy.data.collections.get(name)
        if old is not None:  # one preview at a time: the new one replaces it
            for ob in list(old.objects):
                mesh = ob.data
                bpy.data.objects.remove(ob)
                if mesh is not None and mesh.users == 0:
                    bpy.data.meshes.remove(mesh)
            bpy.data.collections.remove(old)
        coll = bpy.data.collections.new(name)
        context.scene.collection.children.link(coll)
        for g in grains:
            ob = mesh_object(g["name"], g["vertices"], g["triangles"])
            ob["size_um"] = g["size_um"]
            ob["convex"] = g["convex"]
            if g["file"]:
                ob["file"] = g["file"]
            coll.objects.link(ob)
        self.report({"INFO"}, f"Vitrify: {len(grains)} grains previewed in '{name}'")
        return {"FINISHED"}


classes = (VITRIFY_OT_preview_grains, VITRIFY_OT_generate, VITRIFY_OT_cancel, VITRIFY_OT_cut, VITRIFY_OT_uncut,
           VITRIFY_OT_section_image, VITRIFY_OT_render, VITRIFY_OT_properties, VITRIFY_OT_use_micrometres,
           VITRIFY_OT_load_spec, VITRIFY_OT_save_spec, VITRIFY_OT_apply_preset, VITRIFY_OT_preset_add)
