# SPDX-License-Identifier: GPL-3.0-or-later
"""Panels, menus and preferences."""

import bpy

from ..operators.object_subdivide import OBJECT_OT_subdivision_schemes_subdivide
from ..operators.curve_subdivide import OBJECT_OT_subdivision_schemes_subdivide_curve
from ..operators.edit_subdivide import MESH_OT_subdivision_schemes_subdivide_selected
from ..operators.compare import OBJECT_OT_subdivision_schemes_compare

from ..operators import live_modifier as live
from ..operators.object_subdivide import SCHEME_ITEMS, scheme_label


class OBJECT_MT_subdivision_schemes_add_modifier(bpy.types.Menu):
    """Add Modifier > Generate > Subdivision Schemes"""
    bl_label = "Subdivision Schemes"
    bl_idname = "OBJECT_MT_subdivision_schemes_add_modifier"

    def draw(self, context):
        for name, label, _description in SCHEME_ITEMS:
            op = self.layout.operator(live.OBJECT_OT_subdivision_schemes_add_modifier.bl_idname,
                                      text=f"{label} Subdivision", icon='MOD_SUBSURF')
            op.scheme = name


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
        for mod in live.carriers(obj):
            draw_carrier(layout.box(), context, obj, mod)


def draw_carrier(layout, context, obj, mod):
    settings = live.settings_of(mod)
    header = layout.row()
    header.label(text=mod.name, icon='MOD_SUBSURF')
    op = header.operator(live.OBJECT_OT_subdivision_schemes_apply_modifier.bl_idname,
                         text="Apply", icon='CHECKMARK')
    op.modifier = mod.name
    op = header.operator(live.OBJECT_OT_subdivision_schemes_remove_modifier.bl_idname,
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
    if settings.scheme in live.ADAPTIVE_SCHEMES:
        adaptive = layout.column(align=True)
        adaptive.prop(settings, "use_adaptive")
        sub = adaptive.column(align=True)
        sub.active = settings.use_adaptive
        sub.prop(settings, "adaptive_pixels")
        sub.prop(settings, "adaptive_max_level")
        if settings.use_adaptive and context.scene.camera is None:
            adaptive.label(text="No active camera: uniform viewport levels", icon='INFO')
    scheme = live.schemes.catalog.get_scheme(settings.scheme)
    for option in scheme.options:
        layout.prop(settings, live.option_property(scheme.name, option))
    advanced = layout.column()
    advanced.prop(settings, "use_creases")
    advanced.prop(settings, "boundary")
    uv_row = advanced.row()
    uv_row.active = bool(getattr(scheme, "face_varying", False))   # else UVs are linear
    uv_row.prop(settings, "uv_smooth")
    op = layout.operator(OBJECT_OT_subdivision_schemes_compare.bl_idname, icon='MOD_SUBSURF')
    op.scheme, op.levels, op.modifier = settings.scheme, max(settings.levels, 1), mod.name
    op.boundary, op.use_creases, op.uv_smooth = (settings.boundary, settings.use_creases,
                                                 settings.uv_smooth)
    op.use_limit_surface = settings.use_limit_surface
    viewport, _render = live.owned_results(mod)
    layout.label(text=f"Result: {len(viewport.data.polygons):,} faces "
                      f"(render: {_render_faces(obj, mod, settings)})")
    error = live.error_of(mod)
    if error:
        layout.label(text=error, icon='ERROR')
    above = live.modifiers_above(obj, mod)
    if above:
        layout.label(text=f"Ignores the modifiers above it: {', '.join(above)}",
                     icon='INFO')


def _render_faces(obj, mod, settings):
    if settings.render_levels == settings.levels:
        return "same"
    _viewport, render = live.owned_results(mod)
    if render is not None and obj.name not in live._state.render_stale:
        return f"{len(render.data.polygons):,} faces"
    return "updated when idle"


def menu_modifier_add(self, context):
    self.layout.menu(OBJECT_MT_subdivision_schemes_add_modifier.bl_idname, icon='MOD_SUBSURF')


# Panel, menu and preference classes go here, in registration order.
classes = (OBJECT_MT_subdivision_schemes_add_modifier, DATA_PT_subdivision_schemes_modifiers)

# Add Modifier > Generate (a Python menu in Blender 4.0+; 4.2 is the minimum).
_MODIFIER_MENU = getattr(bpy.types, "OBJECT_MT_modifier_add_generate", None)


def menu_object_subdivide(self, context):
    self.layout.separator()
    self.layout.operator(OBJECT_OT_subdivision_schemes_subdivide.bl_idname)
    self.layout.operator(OBJECT_OT_subdivision_schemes_subdivide_curve.bl_idname)
    self.layout.operator("object.subdivision_schemes_adaptive")       # operators/adaptive.py
    self.layout.operator("object.subdivision_schemes_write_report")   # operators/report.py


def menu_edit_subdivide_selected(self, context):
    self.layout.separator()
    self.layout.operator(MESH_OT_subdivision_schemes_subdivide_selected.bl_idname)


def menu_object_compare(self, context):
    self.layout.operator(OBJECT_OT_subdivision_schemes_compare.bl_idname)


def register() -> None:
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.VIEW3D_MT_object_context_menu.append(menu_object_compare)
    bpy.types.VIEW3D_MT_object.append(menu_object_subdivide)
    bpy.types.VIEW3D_MT_edit_mesh_faces.append(menu_edit_subdivide_selected)
    if _MODIFIER_MENU is not None:
        _MODIFIER_MENU.append(menu_modifier_add)


def unregister() -> None:
    if _MODIFIER_MENU is not None:
        _MODIFIER_MENU.remove(menu_modifier_add)
    bpy.types.VIEW3D_MT_edit_mesh_faces.remove(menu_edit_subdivide_selected)
    bpy.types.VIEW3D_MT_object.remove(menu_object_subdivide)
    bpy.types.VIEW3D_MT_object_context_menu.remove(menu_object_compare)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
