# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators and the live modifier: with ``ui/``, the only layer that touches
``bpy``. Each module lists its Blender classes in ``classes``; they are
registered here in that order and unregistered in reverse."""

import bpy

from . import (adaptive, compare, curve_subdivide, edit_subdivide, live_modifier,
               object_subdivide, report)

MODULES = (object_subdivide, curve_subdivide, edit_subdivide, compare, report, adaptive,
           live_modifier)
classes = tuple(cls for module in MODULES for cls in module.classes)


def register() -> None:
    for cls in classes:
        bpy.utils.register_class(cls)
    live_modifier.register()


def unregister() -> None:
    live_modifier.unregister()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
