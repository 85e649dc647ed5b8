"""Scene properties: every spec field as a Blender property (generated from the
schema in vitrify.spec, so the panel cannot drift from the command), plus the
section and render settings.

Mapping: bool, int, float and choices map to the same Blender types with the
schema's limits, unit (shown in the tooltip and label) and doc string; ranges
[min, max] to two-float vectors; element.size_um to three floats (a cube is three
equal edges); the alpha1 schedule, a list, to a comma-separated string. Exclusive
bounds (> 0) cannot be expressed as Blender limits; the spec check reports them.
"""

from __future__ import annotations

import bpy

from ..spec import presets
from ..spec import SpecError, fields, validate

PREFIX = "s_"  # property names: s_grains__count for grains.count


def prop_name(key: str) -> str:
    return PREFIX + key.replace(".", "__")


def _label(key: str, unit: str) -> str:
    name = key.split(".")[-1].replace("_um3", "").replace("_um2", "").replace("_um", "").replace("_deg", "")
    name = name.replace("_", " ").capitalize()
    return f"{name} ({unit})" if unit else name


def _property(key: str, f):
    doc = f"{f.doc} [{key}]"
    lo = {} if f.minimum is None else {"min": f.minimum}
    hi = {} if f.maximum is None else {"max": f.maximum}
    label = _label(key, f.unit)
    if f.kind == "bool":
        return bpy.props.BoolProperty(name=label, description=doc, default=f.default)
    if f.kind == "int":
        lim = {k: int(max(min(v, 2**31 - 1), -(2**31))) for k, v in {**lo, **hi}.items()}
        return bpy.props.IntProperty(name=label, description=doc, default=int(f.default), **lim)
    if f.kind == "float":
        return bpy.props.FloatProperty(name=label, description=doc, default=float(f.default), precision=4,
                                       **lo, **hi)
    if f.kind == "str":
        items = [(c, c, "") for c in f.choices]
        return bpy.props.EnumProperty(name=label, description=doc, items=items, default=f.default)
    if f.kind == "range":
        return bpy.props.FloatVectorProperty(name=label, description=doc, size=2, default=tuple(f.default),
                                             **lo, **hi)
    if f.kind == "size":
        d = f.default if isinstance(f.default, list) else [f.default] * 3
        return bpy.props.FloatVectorProperty(name=label, description=doc, size=3, default=tuple(d), min=0.0,
                                             **hi)
    if f.kind == "floats":
        return bpy.props.StringProperty(name=label, description=doc + " Comma-separated.",
                                        default=", ".join(f"{x:g}" for x in f.default))
    if f.kind in ("path", "paths"):
        more = " Several files: separate them with ';'." if f.kind == "paths" else ""
        return bpy.props.StringProperty(name=label, description=doc + more, default=f.default, subtype="FILE_PATH")
    if f.kind == "auto_float":
        return bpy.props.StringProperty(name=label, description=doc + " Type 'otsu' or a number.",
                                        default=str(f.default))
    raise AssertionError(f.kind)


def _path(text: str) -> str:
    """A path field's value: Blender's '//' (relative to the .blend) made absolute."""
    text = text.strip()
    return bpy.path.abspath(text) if text.startswith("//") else text


def _get(d: dict, key: str):
    for part in key.split("."):
        d = d[part]
    return d


def _put(d: dict, key: str, value) -> None:
    parts = key.split(".")
    for part in parts[:-1]:
        d = d.setdefault(part, {})
    d[parts[-1]] = value


def _decimal(x: float) -> float:
    """Blender stores float properties in single precision: 0.1 comes back as
    0.10000000149. Seven significant digits recover the decimal the user typed, so
    the panel and a TOML file with the same numbers give the same spec, and the same
    element."""
    return float(f"{x:.7g}")


def spec_from_props(p) -> dict:
    """The validated spec the panel shows; a SpecError names the field."""
    out: dict = {}
    for key, f in fields():
        v = getattr(p, prop_name(key))
        if f.kind == "size":
            v = [_decimal(x) for x in v]
            v = v[0] if v[0] == v[1] == v[2] else v
        elif f.kind == "range":
            v = [_decimal(x) for x in v]
        elif f.kind == "floats":
            text = v.strip()
            try:
                v = [float(x) for x in text.replace(";", ",").split(",") if x.strip()] if text else []
            except ValueError:
                raise SpecError(key, f"expected comma-separated numbers, got {text!r}") from None
        elif f.kind == "float":
            v = _decimal(v)
        elif f.kind == "path":
            v = _path(v)
        elif f.kind == "paths":
            parts = [_path(x) for x in v.split(";") if x.strip()]
            v = parts if len(parts) > 1 else (parts[0] if parts else "")
        elif f.kind == "auto_float":
            text = v.strip()
            if text != "otsu":
                try:
                    v = float(text)
                except ValueError:
                    raise SpecError(key, f"expected 'otsu' or a number, got {text!r}") from None
            else:
                v = text
        _put(out, key, v)
    return validate(out)


SEED_MAX = 2**31 - 1  # an IntProperty is 32-bit


def props_from_spec(p, spec: dict) -> None:
    spec = validate(spec)
    if spec["seed"] > SEED_MAX:
        raise SpecError("seed", f"{spec['seed']} is above {SEED_MAX}, the largest the panel holds; run this spec "
                                "with 'vitrify generate'")
    for key, f in fields():
        v = _get(spec, key)
        if f.kind == "size":
            v = v if isinstance(v, list) else [v] * 3
        elif f.kind == "floats":
            v = ", ".join(f"{x:g}" for x in v)
        elif f.kind == "paths":
            v = "; ".join(v) if isinstance(v, list) else v
        elif f.kind == "auto_float":
            v = v if v == "otsu" else f"{v:g}"
        setattr(p, prop_name(key), v)


def _apply_preset(self, context):
    if self.preset != "custom":
        from . import prefs

        props_from_spec(self, presets.preset(self.preset, prefs.data_dir(prefs.get(context))))


def _settings_class():
    ann = {prop_name(key): _property(key, f) for key, f in fields()}
    ann["preset"] = bpy.props.EnumProperty(
        name="Preset", description="Fill every field from a preset",
        items=[("custom", "Custom", "Keep the fields as they are")] +
              [(k, label, "") for k, (label, _) in presets.PRESETS.items()],
        default="custom", update=_apply_preset)
    ann["spec_path"] = bpy.props.StringProperty(name="Spec file", subtype="FILE_PATH",
                                                description="TOML spec to load into or save from the fields")
    ann["output_dir"] = bpy.props.StringProperty(
        name="Output", subtype="DIR_PATH", default="//vitrify",
        description="Directory for the run's files (element.vtu, PLY, report.json), as 'vitrify generate' "
                    "writes them; relative to the .blend (a temporary directory while it is unsaved)")
    ann["section_axis"] = bpy.props.EnumProperty(name="Axis", items=[(a, a, f"Plane normal to {a}") for a in "xyz"],
                                                 default="y", description="Normal of the section plane")
    ann["section_position_um"] = bpy.props.FloatProperty(
        name="Position (µm)", default=80.0, precision=2,
        description="Coordinate of the section plane along the axis, micrometres (as 'vitrify section "
                    "--position'); set to the middle of each new element")
    ann["section_pixel_um"] = bpy.props.FloatProperty(
        name="Pixel", default=0.5, min=0.05, max=100.0, unit="NONE",
        description="Pixel size of the section image, micrometres")
    ann["section_keep"] = bpy.props.EnumProperty(name="Keep", items=[("below", "Below", "Keep the lower part"),
                                                                     ("above", "Above", "Keep the upper part")],
                                                 default="below", description="Side of the plane to keep")
    ann["render_engine"] = bpy.props.EnumProperty(name="Engine", items=[("cycles", "Cycles", "CPU, denoising off"),
                                                                        ("eevee", "EEVEE", "Real-time, headless by EGL"),
                                                                        ("workbench", "Workbench", "")],
                                                  default="workbench")
    ann["render_size"] = bpy.props.IntVectorProperty(name="Resolution", size=2, default=(1280, 960), min=16,
                                                     max=16384)
    ann["render_samples"] = bpy.props.IntProperty(name="Samples", default=32, min=1, max=65536)
    return type("VitrifySettings", (bpy.types.PropertyGroup,), {"__annotations__": ann})


VitrifySettings = _settings_class()


def register():
    bpy.utils.register_class(VitrifySettings)
    bpy.types.Scene.vitrify = bpy.props.PointerProperty(type=VitrifySettings)


def unregister():
    del bpy.types.Scene.vitrify
    bpy.utils.unregister_class(VitrifySettings)

