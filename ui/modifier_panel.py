# SPDX-License-Identifier: GPL-3.0-or-later
"""The Subdivision Schemes panel of the Modifiers tab: a box per live
modifier with what only Python knows (the result's face counts, its error,
the modifiers above it that it refines), Apply / Remove and Compare with
Catmull-Clark.  The settings themselves are in the modifier's own box."""

import bpy

from ..operators import live_modifier
from ..operators.compare import OBJECT_OT_subdivision_schemes_compare
from .menus import OBJECT_MT_subdivision_schemes_add_modifier

__all__ = ["DATA_PT_subdivision_schemes_modifiers", "draw_carrier", "classes"]


class DATA_PT_subdivision_schemes_modifiers(bpy.types.Panel):
    """Modifier tab: the state of each Subdivision Schemes modifier."""
    bl_label = "Subdivision Schemes"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "modifier"

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH'

    def draw(self, context):
        layout = self.layout
        obj = context.object
        layout.menu(OBJECT_MT_subdivision_schemes_add_modifier.bl_idname,
                    text="Add Subdivision Schemes Modifier", icon='ADD')
        for mod in live_modifier.carriers(obj):
            draw_carrier(layout.box(), context, obj, mod)


def draw_carrier(layout, context, obj, mod):
    """One live modifier's box."""
    settings = live_modifier.settings_of(mod)
    header = layout.row()
    header.label(text=mod.name, icon='MOD_SUBSURF')
    op = header.operator(live_modifier.OBJECT_OT_subdivision_schemes_apply_modifier.bl_idname,
                         text="Apply", icon='CHECKMARK')
    op.modifier = mod.name
    op = header.operator(live_modifier.OBJECT_OT_subdivision_schemes_remove_modifier.bl_idname,
                         text="", icon='X')
    op.modifier = mod.name
    viewport, render = live_modifier.owned_results(mod)
    if viewport is None:
        layout.label(text="The result is made on the next edit", icon='INFO')
        return
    layout.label(text=f"Result: {len(viewport.data.polygons):,} faces "
                      f"(render: {_render_faces(obj, viewport, render)})")
    error = live_modifier.error_of(mod)
    if error:
        layout.label(text=error, icon='ERROR')
    above = [m.name for m in live_modifier.modifiers_above(obj, mod)]
    if above:
        layout.label(text=f"Refines the result of: {', '.join(above)}", icon='MODIFIER')
    if settings.use_adaptive and context.scene.camera is None:
        layout.label(text="No active camera: uniform viewport levels", icon='INFO')
    op = layout.operator(OBJECT_OT_subdivision_schemes_compare.bl_idname, icon='MOD_SUBSURF')
    op.scheme, op.levels, op.modifier = settings.scheme, max(settings.levels, 1), mod.name
    op.boundary, op.use_creases, op.uv_smooth = (settings.boundary, settings.use_creases,
                                                 settings.uv_smooth)
    op.use_limit_surface = settings.use_limit_surface


def _render_faces(obj, viewport, render):
    if render is None or render == viewport:
        return "same"
    if not live_modifier.is_render_stale(obj):
        return f"{len(render.data.polygons):,} faces"
    return "updated when idle"


classes = (DATA_PT_subdivision_schemes_modifiers,)
