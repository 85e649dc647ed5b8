"""The Python API for scripts in Blender (``blender -b --python script.py`` or the
Python console); docs/blender.md shows it in use.

    from vitrify.blender import api
    coll = api.generate({"grains": {"count": 40}}, output_dir="out/run1")
    api.cut(coll, axis="y", position_um=50.0)
    api.render_cutaway(coll, "out/run1/cutaway.png", engine="workbench")
    api.render_section(coll, "out/run1/section.png")

Every function works on an element's collection and takes lengths in micrometres.
Nothing here reads or changes the panel's fields unless asked (``fields_from_spec``,
``spec_from_fields``); errors are the command's (``vitrify.errors.InputError`` for a
bad spec, naming the key).
"""

from __future__ import annotations

import os

import bpy

from .. import spec as _spec

__all__ = ["generate", "cut", "uncut", "render_cutaway", "render_section", "elements", "output_dir", "report",
           "property_name", "fields_from_spec", "spec_from_fields", "load_spec"]


def load_spec(source=None, preset: str | None = None) -> dict:
    """A complete, validated spec: from a dict (missing keys take the defaults), a TOML
    file's path, a preset's name (``vitrify.spec.presets.PRESETS``), or the defaults."""
    if preset is not None:
        if source is not None:
            raise ValueError("give a spec or a preset, not both")
        from . import prefs
        from ..spec import presets

        return presets.preset(preset, prefs.data_dir(prefs.get()))
    if source is None:
        return _spec.default_spec()
    if isinstance(source, (str, os.PathLike)):
        return _spec.load(os.fspath(source))
    return _spec.validate(source)


def generate(source=None, *, preset: str | None = None, output_dir: str | None = None, scene=None,
             threads: int | None = None, progress=None) -> bpy.types.Collection:
    """Run the pipeline for a spec (see ``load_spec``) and build its element in
    ``scene`` (the current one). The run's files go to ``output_dir`` (a folder that
    does not exist yet; made with its parents, and kept), or else, as the panel's
    runs, to a new folder in ``//vitrify`` next to a saved .blend, or while the file is
    unsaved in the preferences' folder for runs (removed at quit by the clean-up
    policy unless a saved file uses it). ``progress(stage, fraction)`` is called from the worker thread; return
    False to cancel. Returns the element's collection; raises the run's error, the
    scene unchanged."""
    from ..pipeline.jobs import Job
    from . import prefs, session
    from .operators import finish_job

    scene = scene or bpy.context.scene
    spec = load_spec(source, preset)
    p = prefs.get()
    if session.job_running():  # before any folder is made for this run
        raise RuntimeError("a run is in progress in this Blender session; wait for it or cancel it")
    if output_dir is None:
        import tempfile
        import time

        # As the panel does: next to a saved .blend (kept), else in the folder for runs
        # of unsaved files (removed by the clean-up policy unless a saved file uses it).
        saved = bool(bpy.data.filepath)
        root = bpy.path.abspath("//vitrify") if saved else prefs.runs_root(p)
        os.makedirs(root, exist_ok=True)
        out = tempfile.mkdtemp(prefix=time.strftime("element-%Y%m%d-%H%M%S-"), dir=root)
        if not saved:
            session.track_unsaved_run(out, p.cleanup)
    else:
        out = os.path.abspath(os.fspath(output_dir))
        if os.path.lexists(out):
            # The run removes its folder again if it fails: it must be its own.
            raise FileExistsError(f"output_dir: {out} exists; give a folder that does not exist yet")
        os.makedirs(out)
    job = Job(spec, out, threads=p.threads if threads is None else threads, listener=progress)
    if session.start_job(job) is None:
        raise RuntimeError("a run is in progress in this Blender session; wait for it or cancel it")
    job.start()
    job.wait()
    return finish_job(job, scene)


def elements(scene=None) -> list:
    """The element collections of a scene, oldest first."""
    from .scene import elements as _elements

    return _elements(scene or bpy.context.scene)


def output_dir(coll) -> str:
    """The absolute folder of an element's files (element.vtu, report.json, ...)."""
    return bpy.path.abspath(coll["vitrify_output_dir"])


def report(coll) -> dict:
    """The element's report.json, as a dict."""
    from .scene import element_report

    return element_report(coll)


def cut(coll, axis: str = "y", position_um: float | None = None, keep: str = "below") -> bpy.types.Collection:
    """Cut the element open by the plane normal to ``axis`` at ``position_um`` (the
    middle of the element when None), keeping the side ``keep``; returns the
    cutaway's collection."""
    from .cutaway import make_cutaway
    from .operators import middle_of
    from .session import element_data

    data = element_data(coll)
    if axis not in ("x", "y", "z"):
        raise ValueError(f"axis: must be one of x, y, z, got {axis!r}")
    pos = middle_of(data.box, axis) if position_um is None else float(position_um)
    return make_cutaway(coll, data, axis, pos, keep)


def uncut(coll) -> None:
    """Remove the element's cutaway."""
    from .cutaway import remove_cutaway

    remove_cutaway(coll)


def colour_by_stress(coll):
    """Colour the element's cutaway by the largest principal stress per tetrahedron
    (the stress.vtu that 'vitrify properties' wrote into its output folder); returns
    the colour scale to pass as ``colour_bar`` to the renders. Cut again to get the
    region colours back."""
    from .cutaway import colour_by_stress as _colour

    return _colour(coll, output_dir(coll))


def render_cutaway(coll, path: str, engine: str = "workbench", resolution=(1280, 960), samples: int = 32,
                   scene=None, transparent: bool = False, legend: bool = True, scale_bar: bool = True,
                   colour_bar=None) -> float:
    """Render the cut element in 3D to ``path`` (PNG), with a legend and a scale bar
    on the cut face unless turned off (with ``colour_bar``, from colour_by_stress, a
    colour bar in the legend's place); the scene's render settings are put back and
    the cameras and light removed afterwards. Returns the seconds the render took."""
    from .render import preserved_render_settings
    from .render import render_cutaway as _render

    scene = scene or bpy.context.scene
    with preserved_render_settings(scene):
        return _render(coll, os.fspath(path), engine, tuple(resolution), samples, scene=scene,
                       transparent=transparent, legend=legend, scale_bar=scale_bar, colour_bar=colour_bar)


def render_section(coll, path: str, resolution=(1280, 960), scene=None, transparent: bool = False,
                   frame: bool = True, colour_bar=None) -> float:
    """Render the 2D structure cut at the cutaway's plane to ``path`` (PNG, grains
    grey, bond black, pores white or transparent, with a scale bar and a frame on the
    element's edge; Workbench). With ``colour_bar`` (from colour_by_stress) the cut
    faces show the stress, pores grey, drawn by EEVEE."""
    from .render import preserved_render_settings
    from .render import render_section as _render

    scene = scene or bpy.context.scene
    with preserved_render_settings(scene):
        return _render(coll, os.fspath(path), "workbench", tuple(resolution), 1, scene=scene,
                       transparent=transparent, frame=frame, colour_bar=colour_bar)


def property_name(key: str) -> str:
    """The panel's property (on ``scene.vitrify``) that holds a spec key, for example
    ``property_name("grains.count") == "s_grains__count"``."""
    from .props import prop_name

    if key not in dict(_spec.fields()):
        raise KeyError(f"{key}: not a spec key (see docs/spec.md)")
    return prop_name(key)


def fields_from_spec(source=None, scene=None) -> None:
    """Fill the panel's fields of ``scene`` from a spec (see ``load_spec``)."""
    from .props import props_from_spec

    s = (scene or bpy.context.scene).vitrify
    props_from_spec(s, load_spec(source))
    s.preset = "custom"


def spec_from_fields(scene=None) -> dict:
    """The spec the panel's fields of ``scene`` hold (validated)."""
    from .props import spec_from_props

    return spec_from_props((scene or bpy.context.scene).vitrify)
