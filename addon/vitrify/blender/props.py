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


# Units as the panel shows them, beside the value.
UNIT_SYMBOLS = {"um": "µm", "um^3": "µm³", "um^2": "µm²", "deg": "°", "voxels": "vox", "GPa": "GPa",
                "W/(m K)": "W/mK"}
# Labels that fit the label column of a sidebar at its default width (the full key and
# its documentation are the tooltip); keys not listed use their last part.
SHORT_LABELS = {
    "element.size_um": "Size", "grains.size_spread": "Size spread", "grains.volume_fraction": "Fraction",
    "grains.ct.volume": "CT volume", "grains.ct.voxel_size_um": "Voxel", "grains.ct.specimen_mask": "Specimen",
    "grains.ct.split_h_voxels": "Split depth", "grains.ct.min_voxels": "Min voxels",
    "grains.ct.library": "Library", "grains.randomization.vertex_jitter": "Jitter",
    "grains.randomization.corner_cut_probability": "Corner cuts", "grains.randomization.corner_cut_depth": "Depth",
    "grains.randomization.edge_cut_probability": "Edge cuts", "grains.randomization.edge_cut_depth": "Depth",
    "grains.randomization.cut_tilt_deg": "Cut tilt", "packing.compact_toward": "Toward",
    "packing.plane_axis": "Plane axis", "packing.relax_sweeps": "Relaxation", "packing.min_gap_um": "Min gap",
    "packing.contact_range_um": "Range", "packing.max_sweeps": "Max sweeps",
    "mesh.max_tet_volume_um3": "Tet volume", "mesh.max_grain_face_area_um2": "Face area",
    "bond.volume_fraction": "Fraction", "bond.max_iterations": "Iterations", "bond.adjacency_factor": "R",
    "bond.circle_positions": "Circles", "bond.skip_occluded": "Skip occluded",
    "bond.skip_unspannable": "Skip far gaps", "bond.growth.alpha1_deg": "α₁ steps", "bond.growth.alpha2_deg": "α₂",
    "bond.attachment.width": "Width", "bond.attachment.thickness": "Thickness",
    "materials.grain.E_gpa": "Grain E", "materials.grain.nu": "Grain ν", "materials.bond.E_gpa": "Bond E",
    "materials.bond.nu": "Bond ν", "materials.grain.k_w_mk": "Grain k", "materials.bond.k_w_mk": "Bond k",
    "materials.pore.k_w_mk": "Pore k",
}


def unit_symbol(unit: str) -> str:
    return UNIT_SYMBOLS.get(unit, unit)


def short_label(key: str) -> str:
    """The panel's label of a spec key (its unit is drawn beside the value)."""
    if key in SHORT_LABELS:
        return SHORT_LABELS[key]
    name = key.split(".")[-1]
    for suffix in ("_um3", "_um2", "_um", "_deg"):
        name = name.removesuffix(suffix)
    return name.replace("_", " ").capitalize()


def _label(key: str, unit: str) -> str:
    """The property's name (tooltips, the Python console): the label with its unit."""
    name = short_label(key)
    return f"{name} ({unit_symbol(unit)})" if unit else name


def _precision(default: float) -> int:
    """Decimals shown: two, or as many as the default has (a 0.001 tolerance reads
    0.001, not 0.00; a Poisson's ratio of 0.112 reads 0.112); editing a field shows all
    of them."""
    import math

    d = abs(float(default))
    if d == 0:
        return 2
    decimals = len(f"{d:.6g}".partition(".")[2]) if "e" not in f"{d:.6g}" else 6
    return min(6, max(2, decimals, math.ceil(-math.log10(d) - 1e-9) if d < 0.1 else 0))


_applying = False  # a preset or a spec file is filling the fields: not an edit


def _edited(self, context):
    """A field changed by hand: the fields no longer hold the preset they came from."""
    if not _applying and self.preset_name != "Custom":
        self.preset_name = "Custom"


def _property(key: str, f):
    doc = f"{f.doc} [{key}]"
    lo = {} if f.minimum is None else {"min": f.minimum}
    hi = {} if f.maximum is None else {"max": f.maximum}
    label = _label(key, f.unit)
    if f.kind == "bool":
        return bpy.props.BoolProperty(name=label, description=doc, default=f.default, update=_edited)
    if f.kind == "int":
        lim = {k: int(max(min(v, 2**31 - 1), -(2**31))) for k, v in {**lo, **hi}.items()}
        return bpy.props.IntProperty(name=label, description=doc, default=int(f.default), update=_edited, **lim)
    if f.kind == "float":
        # Fractions as sliders with three decimals; lengths and others with two
        # (Blender shows more where a value needs them, and all of them when edited).
        fraction = f.minimum == 0.0 and f.maximum == 1.0
        return bpy.props.FloatProperty(name=label, description=doc, default=float(f.default),
                                       precision=3 if fraction else _precision(f.default),
                                       subtype="FACTOR" if fraction else "NONE", update=_edited, **lo, **hi)
    if f.kind == "str":
        items = [(c, c, "") for c in f.choices]
        return bpy.props.EnumProperty(name=label, description=doc, items=items, default=f.default, update=_edited)
    if f.kind == "range":
        return bpy.props.FloatVectorProperty(name=label, description=doc, size=2, default=tuple(f.default),
                                             precision=3, update=_edited, **lo, **hi)
    if f.kind == "size":
        d = f.default if isinstance(f.default, list) else [f.default] * 3
        return bpy.props.FloatVectorProperty(name=label, description=doc, size=3, default=tuple(d), min=0.0,
                                             precision=2, subtype="XYZ", update=_edited, **hi)
    if f.kind == "floats":
        return bpy.props.StringProperty(name=label, description=doc + " Comma-separated.",
                                        default=", ".join(f"{x:g}" for x in f.default), update=_edited)
    if f.kind in ("path", "paths"):
        more = " Several files: separate them with ';'." if f.kind == "paths" else ""
        return bpy.props.StringProperty(name=label, description=doc + more, default=f.default, subtype="FILE_PATH",
                                        update=_edited)
    if f.kind == "auto_float":
        return bpy.props.StringProperty(name=label, description=doc + " Type 'otsu' or a number.",
                                        default=str(f.default), update=_edited)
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


def props_from_spec(p, spec: dict, name: str = "Custom") -> None:
    """Fill the fields from a spec; ``name`` is what the preset button shows then."""
    global _applying
    spec = validate(spec)
    if spec["seed"] > SEED_MAX:
        raise SpecError("seed", f"{spec['seed']} is above {SEED_MAX}, the largest the panel holds; run this spec "
                                "with 'vitrify generate'")
    values = []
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
        values.append((prop_name(key), v))
    _applying = True
    try:
        for attr, v in values:
            setattr(p, attr, v)
    finally:
        _applying = False
    p.preset_name = name


PRESET_DEFAULTS = ("defaults", "Defaults", "The schema's defaults: the paper's left element built by Vitrify's "
                                          "methods (Monte Carlo packing, solid bond)")


def preset_label(name: str) -> str:
    return PRESET_DEFAULTS[1] if name == "defaults" else presets.PRESETS[name][0]


def apply_preset(p, name: str, context=None) -> None:
    """Fill the fields from a built-in preset (or the defaults)."""
    from ..spec import default_spec
    from . import prefs

    spec = default_spec() if name == "defaults" else presets.preset(name, prefs.data_dir(prefs.get(context)))
    props_from_spec(p, spec, preset_label(name))


def _apply_preset(self, context):
    if self.preset != "custom":
        apply_preset(self, self.preset, context)


def _settings_class():
    ann = {prop_name(key): _property(key, f) for key, f in fields()}
    ann["preset"] = bpy.props.EnumProperty(
        name="Preset", description="Fill every field from a built-in preset (scripts; the panel uses its "
                                   "preset button)",
        items=[("custom", "Custom", "Keep the fields as they are"), PRESET_DEFAULTS] +
              [(k, label, "") for k, (label, _) in presets.PRESETS.items()],
        default="defaults", update=_apply_preset)
    ann["preset_name"] = bpy.props.StringProperty(
        name="Preset shown", default=PRESET_DEFAULTS[1],
        description="What the fields hold: a preset's name, or Custom after an edit")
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
    ann["render_samples"] = bpy.props.IntProperty(name="Samples", default=32, min=1, max=65536,
                                                  description="Cycles samples (no denoiser in Debian's Blender: "
                                                              "128 or more for a smooth bond); EEVEE's "
                                                              "anti-aliasing passes")
    ann["render_transparent"] = bpy.props.BoolProperty(
        name="Transparent", default=False,
        description="Transparent background: the cutaway without its world, the section's pores clear")
    ann["render_legend"] = bpy.props.BoolProperty(name="Legend", default=True,
                                                  description="The cut faces' colours on the cutaway")
    ann["render_scale_bar"] = bpy.props.BoolProperty(name="Scale bar", default=True,
                                                     description="A scale bar on the cutaway, valid on the cut face "
                                                                 "(the section always has one)")
    ann["properties_permeability"] = bpy.props.BoolProperty(
        name="Permeability", default=False,
        description="Properties also computes the Darcy permeability by Stokes flow through the pores: "
                    "on the paper's element about 50 s and 1.3 GB per process on 2 processes")
    return type("VitrifySettings", (bpy.types.PropertyGroup,), {"__annotations__": ann})


VitrifySettings = _settings_class()


def register():
    bpy.utils.register_class(VitrifySettings)
    bpy.types.Scene.vitrify = bpy.props.PointerProperty(type=VitrifySettings)


def unregister():
    del bpy.types.Scene.vitrify
    bpy.utils.unregister_class(VitrifySettings)

