# SPDX-License-Identifier: GPL-3.0-or-later
"""A live modifier's life in the stack: add, apply (its result becomes the
mesh) and remove, as functions and as the operators the panel and the Add
Modifier menu run.  Blender's own Apply and remove work as well: the handler
then removes the helpers no carrier names (``results.collect_orphans``)."""

import bpy
from bpy.props import StringProperty

from ..common import CONFIRM_FACES, operator_error, scheme_label, scheme_property
from .cache import state
from .carrier import carrier_group, carriers, is_carrier, settings_view
from .results import collect_orphans
from .update import error_of, predicted_faces, update_carrier

__all__ = ["add_modifier", "remove_modifier", "apply_modifier",
           "OBJECT_OT_subdivision_schemes_add_modifier",
           "OBJECT_OT_subdivision_schemes_apply_modifier",
           "OBJECT_OT_subdivision_schemes_remove_modifier", "classes"]


def add_modifier(cage, scheme, name=None):
    """Add a live modifier to ``cage`` and compute its result; returns it."""
    mod = cage.modifiers.new(name or f"{scheme_label(scheme)} Subdivision", 'NODES')
    mod.node_group = carrier_group()
    mod.show_in_editmode = True       # like Subdivision Surface: shown while editing
    with state.quiet():
        settings_view(mod).scheme = scheme
    update_carrier(cage, mod, render=True)
    return mod


def remove_modifier(cage, mod):
    """Remove a live modifier and its helper objects."""
    with state.quiet():
        cage.modifiers.remove(mod)
        collect_orphans()


def apply_modifier(cage, mod):
    """Apply: update now (viewport levels, as Blender's Apply), then let Blender
    apply the carrier and drop the result objects. Returns None or an error."""
    update_carrier(cage, mod, render=False)
    error = error_of(mod)
    if error:
        return f"{mod.name}: {error}"
    name = mod.name
    with state.quiet(), bpy.context.temp_override(object=cage, active_object=cage):
        try:
            bpy.ops.object.modifier_apply(modifier=name)
        except RuntimeError as err:          # e.g. "cannot be applied to multi-user data"
            return f"{name}: {operator_error(err)}"
        collect_orphans()
    return None


class OBJECT_OT_subdivision_schemes_add_modifier(bpy.types.Operator):
    """Add a live Subdivision Schemes modifier to the active object"""

    bl_idname = "object.subdivision_schemes_add_modifier"
    bl_label = "Add Subdivision Schemes Modifier"
    bl_options = {'REGISTER', 'UNDO'}

    scheme: scheme_property("")

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH' and obj.library is None

    def execute(self, context):
        obj = context.object
        mod = add_modifier(obj, self.scheme)
        error = error_of(mod)
        if error:
            self.report({'WARNING'}, f"{mod.name}: {error}")
        return {'FINISHED'}


class _NamedCarrier:
    """An operator on the active object's carrier named ``modifier`` (a mix-in:
    Blender also registers the annotated properties of an operator's bases)."""

    modifier: StringProperty(name="Modifier")

    @staticmethod
    def has_carriers(context):
        obj = context.object
        return obj is not None and obj.type == 'MESH' and any(carriers(obj))

    def carrier(self, context):
        """The named carrier, or None."""
        mod = context.object.modifiers.get(self.modifier)
        return mod if mod is not None and is_carrier(mod) else None


class OBJECT_OT_subdivision_schemes_apply_modifier(_NamedCarrier, bpy.types.Operator):
    """Apply a Subdivision Schemes modifier: its result becomes the mesh"""

    bl_idname = "object.subdivision_schemes_apply_modifier"
    bl_label = "Apply Subdivision Schemes Modifier"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return context.mode == 'OBJECT' and cls.has_carriers(context)

    def invoke(self, context, event):
        mod = self.carrier(context)
        if mod is not None:
            settings = settings_view(mod)
            faces = predicted_faces(context.object, mod, settings, settings.levels)
            if faces is not None and faces > CONFIRM_FACES:
                return context.window_manager.invoke_confirm(
                    self, event, title="Apply a heavy result?",
                    message=f"{faces:,} faces", confirm_text="Apply")
        return self.execute(context)

    def execute(self, context):
        obj = context.object
        mod = self.carrier(context)
        if mod is None:
            self.report({'ERROR'}, f"{obj.name!r} has no Subdivision Schemes modifier "
                                   f"{self.modifier!r}")
            return {'CANCELLED'}
        result = apply_modifier(obj, mod)
        if isinstance(result, str):
            self.report({'ERROR'}, result)
            return {'CANCELLED'}
        self.report({'INFO'}, f"Applied {self.modifier}: {len(obj.data.polygons):,} faces")
        return {'FINISHED'}


class OBJECT_OT_subdivision_schemes_remove_modifier(_NamedCarrier, bpy.types.Operator):
    """Remove a Subdivision Schemes modifier and its hidden result objects"""

    bl_idname = "object.subdivision_schemes_remove_modifier"
    bl_label = "Remove Subdivision Schemes Modifier"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return cls.has_carriers(context)

    def execute(self, context):
        mod = self.carrier(context)
        if mod is None:
            return {'CANCELLED'}
        remove_modifier(context.object, mod)
        return {'FINISHED'}


classes = (OBJECT_OT_subdivision_schemes_add_modifier,
           OBJECT_OT_subdivision_schemes_apply_modifier,
           OBJECT_OT_subdivision_schemes_remove_modifier)
