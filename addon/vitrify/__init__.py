"""Vitrify: volumetric structure elements of vitrified CBN grinding wheels.

This package is both the pure-Python library behind the ``vitrify`` command
(importable without Blender) and a Blender add-on: ``bpy`` is imported only by
``register()``, via the ``blender`` subpackage.
"""

bl_info = {
    "name": "Vitrify",
    "author": "Vitrify developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D View > Sidebar > Vitrify",
    "description": "Model vitrified CBN grinding-wheel structures: grains, packing, bond bridges",
    "category": "Object",
}

__version__ = "0.1.0"


def register():
    from .blender import register as _register

    _register()


def unregister():
    from .blender import unregister as _unregister

    _unregister()
