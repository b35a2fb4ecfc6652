"""Mirage in Blender: pairs placed as empties, a field solved for the active camera, and the
solved mirage put on any Cycles or EEVEE render through the compositor's Map UV node.

- `camera`: Blender's camera and axes as mirage's (pure functions).
- `shot`: the Blender scene as a `mirage.Scene` (`mirage_scene`), its pairs and meshes.
- `properties`: `scene.mirage`, the model, Earth, parameters, shimmer and the last solve.
- `operators`: `mirage.add_pair`, `mirage.solve`, `mirage.setup_compositor`.
- `panel`: the Mirage tab in the 3D view's sidebar.

It needs the `mirage` Python package in Blender's Python (see the README's "In Blender").
"""

import bpy

from . import operators, panel, properties
from .shot import mirage_scene

__all__ = ["mirage_scene", "register", "unregister"]

_CLASSES = properties.CLASSES + operators.CLASSES + panel.CLASSES


def register():
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    properties.attach()


def unregister():
    properties.detach()
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
