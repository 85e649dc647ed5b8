"""Materials: CBN grains (amber to dark brown, crystalline, a shade per grain), the
vitrified bond (glassy), and opaque cap colours for cut faces. Every material also has
a viewport colour (``diffuse_color``) so that Workbench and Solid view, which ignore
the node tree, show the same distinction: amber grains, pale blue-green bond, violet
uncut bridges."""

from __future__ import annotations

from dataclasses import dataclass

import bpy

# Viewport (Workbench/Solid) colours, linear RGBA.
GRAIN_VIEW = (0.50, 0.22, 0.04, 1.0)
BOND_VIEW = (0.55, 0.78, 0.80, 1.0)
# The uncut bridges (eqs. 15-16) are a construction aid, not the bond: violet, so that
# they are never taken for it when shown.
BRIDGE_VIEW = (0.45, 0.25, 0.70, 1.0)
GRAIN_CAP_VIEW = (0.80, 0.45, 0.10, 1.0)
BOND_CAP_VIEW = (0.15, 0.45, 0.55, 1.0)
# The 2D section (section.png): grains grey, bond black; pores are the white background.
SECTION_GRAIN = (0.45, 0.45, 0.45, 1.0)
SECTION_BOND = (0.0, 0.0, 0.0, 1.0)


@dataclass
class Materials:
    grain: bpy.types.Material
    bond: bpy.types.Material
    bridge: bpy.types.Material
    grain_cap: bpy.types.Material
    bond_cap: bpy.types.Material
    section_grain: bpy.types.Material
    section_bond: bpy.types.Material
    scale_bar: bpy.types.Material


def _set(node, values: dict) -> None:
    """Set Principled BSDF inputs by name; Blender 4 renamed some (the second name)."""
    for names, value in values.items():
        for n in (names if isinstance(names, tuple) else (names,)):
            if n in node.inputs:
                node.inputs[n].default_value = value
                break


def _principled(name: str, view, **inputs) -> bpy.types.Material:
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    mat.diffuse_color = view
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    _set(bsdf, inputs.get("values", {}))
    return mat, bsdf


def _grain() -> bpy.types.Material:
    mat, bsdf = _principled("Vitrify CBN grain", GRAIN_VIEW, values={
        "Roughness": 0.18, ("Specular", "Specular IOR Level"): 0.6, "IOR": 2.1, "Metallic": 0.0})
    nt = mat.node_tree
    # A shade per grain: white noise on the grain id picks a colour between amber and
    # dark brown, as real CBN grains vary.
    attr = nt.nodes.new("ShaderNodeAttribute")
    attr.attribute_name = "grain_id"
    noise = nt.nodes.new("ShaderNodeTexWhiteNoise")
    noise.noise_dimensions = "1D"
    ramp = nt.nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].color = (0.42, 0.16, 0.015, 1.0)  # amber
    ramp.color_ramp.elements[1].color = (0.07, 0.022, 0.005, 1.0)  # dark brown
    nt.links.new(attr.outputs["Fac"], noise.inputs["W"])
    nt.links.new(noise.outputs["Value"], ramp.inputs["Fac"])
    nt.links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    return mat


def _glass(name: str, view, colour, transmission: float) -> bpy.types.Material:
    mat, _ = _principled(name, view, values={
        "Base Color": colour, "Roughness": 0.08, "IOR": 1.5,
        ("Transmission", "Transmission Weight"): transmission})
    return mat


def flat(name: str, colour) -> bpy.types.Material:
    """An emission-only material: exactly its colour in Cycles under the Standard view
    transform, and its viewport colour in Workbench with flat lighting."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    mat.diffuse_color = colour
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = colour
    em.inputs["Strength"].default_value = 1.0
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
    return mat


def ensure() -> Materials:
    """The add-on's materials, created once per file (found again by name)."""
    def get(name, make):
        mat = bpy.data.materials.get(name)
        return mat if mat is not None else make()

    return Materials(
        grain=get("Vitrify CBN grain", _grain),
        bond=get("Vitrify bond", lambda: _glass("Vitrify bond", BOND_VIEW, (0.80, 0.90, 0.86, 1.0), 0.85)),
        bridge=get("Vitrify bond bridge", lambda: _glass("Vitrify bond bridge", BRIDGE_VIEW,
                                                          (0.55, 0.35, 0.80, 1.0), 0.5)),
        grain_cap=get("Vitrify grain cap", lambda: _principled(
            "Vitrify grain cap", GRAIN_CAP_VIEW, values={"Base Color": (0.50, 0.22, 0.03, 1.0),
                                                         "Roughness": 0.6})[0]),
        bond_cap=get("Vitrify bond cap", lambda: _principled(
            "Vitrify bond cap", BOND_CAP_VIEW, values={"Base Color": (0.12, 0.40, 0.50, 1.0),
                                                       "Roughness": 0.6})[0]),
        section_grain=get("Vitrify section grain", lambda: flat("Vitrify section grain", SECTION_GRAIN)),
        section_bond=get("Vitrify section bond", lambda: flat("Vitrify section bond", SECTION_BOND)),
        scale_bar=get("Vitrify scale bar", lambda: flat("Vitrify scale bar", (0.0, 0.0, 0.0, 1.0))),
    )


FIELD_ATTRIBUTE = "vitrify_field"


def _field_surface() -> bpy.types.Material:
    mat, bsdf = _principled("Vitrify field surface", (0.8, 0.8, 0.8, 1.0), values={"Roughness": 0.6})
    nt = mat.node_tree
    attr = nt.nodes.new("ShaderNodeAttribute")
    attr.attribute_name = FIELD_ATTRIBUTE
    nt.links.new(attr.outputs["Color"], bsdf.inputs["Base Color"])
    return mat


def _field_flat() -> bpy.types.Material:
    mat = flat("Vitrify field flat", (0.8, 0.8, 0.8, 1.0))
    nt = mat.node_tree
    attr = nt.nodes.new("ShaderNodeAttribute")
    attr.attribute_name = FIELD_ATTRIBUTE
    nt.links.new(attr.outputs["Color"], nt.nodes["Emission"].inputs["Color"])
    return mat


def field_materials() -> tuple[bpy.types.Material, bpy.types.Material]:
    """The materials of a field drawn as colours (the colour attribute
    FIELD_ATTRIBUTE): shaded for the element's surfaces (they show its shape), flat
    for cut faces (exactly the colour bar's colours under the Standard view transform,
    as Workbench shows them with flat light)."""
    return (bpy.data.materials.get("Vitrify field surface") or _field_surface(),
            bpy.data.materials.get("Vitrify field flat") or _field_flat())
