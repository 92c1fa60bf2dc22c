# SPDX-License-Identifier: GPL-3.0-or-later
"""The Subdivision Schemes panel of the Modifiers tab: a box per live
modifier with its settings, Apply / Remove, Compare with Catmull-Clark, the
result's face counts, its error and the modifiers above it it does not see."""

import bpy

from ..operators import live_modifier
from ..operators.common import scheme_option_names, smooths_uvs
from ..operators.compare import OBJECT_OT_subdivision_schemes_compare
from .menus import OBJECT_MT_subdivision_schemes_add_modifier

__all__ = ["DATA_PT_subdivision_schemes_modifiers", "draw_carrier", "classes"]


class DATA_PT_subdivision_schemes_modifiers(bpy.types.Panel):
    """Modifier tab: the settings of each Subdivision Schemes modifier."""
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
    if settings is None:
        layout.label(text="Result object missing: it is rebuilt on the next edit",
                     icon='ERROR')
        return
    layout.use_property_split = True
    layout.prop(settings, "scheme")
    col = layout.column(align=True)
    col.prop(settings, "levels")
    col.prop(settings, "render_levels")
    layout.prop(settings, "use_limit_surface")
    if settings.adaptive_available():
        adaptive = layout.column(align=True)
        adaptive.prop(settings, "use_adaptive")
        sub = adaptive.column(align=True)
        sub.active = settings.use_adaptive
        sub.prop(settings, "adaptive_pixels")
        sub.prop(settings, "adaptive_max_level")
        if settings.use_adaptive and context.scene.camera is None:
            adaptive.label(text="No active camera: uniform viewport levels", icon='INFO')
    for option in scheme_option_names(settings.scheme):
        layout.prop(settings, settings.option_property(option))
    advanced = layout.column()
    advanced.prop(settings, "use_creases")
    advanced.prop(settings, "boundary")
    uv_row = advanced.row()
    uv_row.active = smooths_uvs(settings.scheme)   # else UVs are linear
    uv_row.prop(settings, "uv_smooth")
    op = layout.operator(OBJECT_OT_subdivision_schemes_compare.bl_idname, icon='MOD_SUBSURF')
    op.scheme, op.levels, op.modifier = settings.scheme, max(settings.levels, 1), mod.name
    op.boundary, op.use_creases, op.uv_smooth = (settings.boundary, settings.use_creases,
                                                 settings.uv_smooth)
    op.use_limit_surface = settings.use_limit_surface
    viewport, _render = live_modifier.owned_results(mod)
    layout.label(text=f"Result: {len(viewport.data.polygons):,} faces "
                      f"(render: {_render_faces(obj, mod, settings)})")
    error = live_modifier.error_of(mod)
    if error:
        layout.label(text=error, icon='ERROR')
    above = live_modifier.modifiers_above(obj, mod)
    if above:
        layout.label(text=f"Ignores the modifiers above it: {', '.join(above)}",
                     icon='INFO')


def _render_faces(obj, mod, settings):
    if settings.render_levels == settings.levels:
        return "same"
    _viewport, render = live_modifier.owned_results(mod)
    if render is not None and not live_modifier.is_render_stale(obj):
        return f"{len(render.data.polygons):,} faces"
    return "updated when idle"


classes = (DATA_PT_subdivision_schemes_modifiers,)
