# SPDX-License-Identifier: GPL-3.0-or-later
"""The menu entries: Add Modifier > Generate > Subdivision Schemes, and the
operators in the Object menu, the object context menu and Edit Mode's Face
menu."""

import bpy

from ..operators import live_modifier
from ..operators.adaptive import OBJECT_OT_subdivision_schemes_adaptive
from ..operators.common import SCHEME_ITEMS
from ..operators.compare import OBJECT_OT_subdivision_schemes_compare
from ..operators.curve_subdivide import OBJECT_OT_subdivision_schemes_subdivide_curve
from ..operators.edit_subdivide import MESH_OT_subdivision_schemes_subdivide_selected
from ..operators.object_subdivide import OBJECT_OT_subdivision_schemes_subdivide
from ..operators.report import OBJECT_OT_subdivision_schemes_write_report

__all__ = ["OBJECT_MT_subdivision_schemes_add_modifier", "menu_modifier_add",
           "menu_object_subdivide", "menu_edit_subdivide_selected", "menu_object_compare",
           "classes", "menu_entries"]


class OBJECT_MT_subdivision_schemes_add_modifier(bpy.types.Menu):
    """Add Modifier > Generate > Subdivision Schemes"""
    bl_label = "Subdivision Schemes"
    bl_idname = "OBJECT_MT_subdivision_schemes_add_modifier"

    def draw(self, context):
        for name, label, _description in SCHEME_ITEMS:
            op = self.layout.operator(
                live_modifier.OBJECT_OT_subdivision_schemes_add_modifier.bl_idname,
                text=f"{label} Subdivision", icon='MOD_SUBSURF')
            op.scheme = name


def menu_modifier_add(self, context):
    self.layout.menu(OBJECT_MT_subdivision_schemes_add_modifier.bl_idname, icon='MOD_SUBSURF')


def menu_object_subdivide(self, context):
    self.layout.separator()
    self.layout.operator(OBJECT_OT_subdivision_schemes_subdivide.bl_idname)
    self.layout.operator(OBJECT_OT_subdivision_schemes_subdivide_curve.bl_idname)
    self.layout.operator(OBJECT_OT_subdivision_schemes_adaptive.bl_idname)
    self.layout.operator(OBJECT_OT_subdivision_schemes_write_report.bl_idname)


def menu_edit_subdivide_selected(self, context):
    self.layout.separator()
    self.layout.operator(MESH_OT_subdivision_schemes_subdivide_selected.bl_idname)


def menu_object_compare(self, context):
    self.layout.operator(OBJECT_OT_subdivision_schemes_compare.bl_idname)


classes = (OBJECT_MT_subdivision_schemes_add_modifier,)


# (Blender menu, draw function appended to it), in the order they are added.
menu_entries = ((bpy.types.VIEW3D_MT_object_context_menu, menu_object_compare),
                (bpy.types.VIEW3D_MT_object, menu_object_subdivide),
                (bpy.types.VIEW3D_MT_edit_mesh_faces, menu_edit_subdivide_selected),
                (bpy.types.OBJECT_MT_modifier_add_generate, menu_modifier_add))
