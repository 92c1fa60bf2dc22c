# SPDX-License-Identifier: GPL-3.0-or-later
"""The Blender layer's pure parts: they import no ``bpy``, ``bmesh`` or
``mathutils``, only ``..schemes`` and each other, so they run and are tested
in plain Python. ``operators/`` uses them; they never import ``operators/`` or
``ui/``."""
