# SPDX-License-Identifier: GPL-3.0-or-later
"""What reaches the carrier in the stack: the cage after the modifiers above it.

Python cannot read a mesh in the middle of a modifier stack, so each carrier
with enabled modifiers above it has a hidden *input* object: a copy of the
cage (``Object.copy()``, which copies every modifier with its settings,
targets and bind data, the vertex groups, parent, constraints and animation)
that keeps only the modifiers above the carrier, on a mesh of its own into
which the cage is written (shape keys mixed, edit BMesh in edit mode).  The
carrier's Object Info of that input makes Blender evaluate it; its
evaluated mesh is what the scheme refines.  The copies are rebuilt when the
modifiers above change (``fingerprint``: every setting Blender stores on
them), and the cage is rewritten only where it changed: positions alone
when only they moved, so a drag under a Mirror stays on the cached
stencils.  The render input keeps the modifiers enabled for render, at
their render levels; without modifiers above, the cage itself is read.

The input objects share the cage's modifiers by copy, never its mesh (a
mesh with two users would make Blender refuse to apply any modifier).
"""

import bpy
import numpy as np

from .. import compat
from ..mesh_io import mesh_to_polymesh
from .cache import same_except_positions, state
from .cage import read_cage
from .carrier import (RENDER_INPUT_SOCKET, VIEWPORT_INPUT_SOCKET, set_socket, socket_id,
                      socket_value)
from .results import RESULT_PREFIX, in_stack_scene, is_stack_scene, mark_helper, stack_scene
from .write import write_full, write_positions

__all__ = ["modifiers_above", "input_role", "read_input", "clear_input", "fingerprint",
           "is_stack_scene"]

# modifier settings that are not geometry settings (or are read-only state)
_NOT_SETTINGS = {"rna_type", "name", "type", "show_expanded", "is_active", "is_override_data",
                 "persistent_uid", "use_pin_to_last", "is_bind", "is_bound",
                 "execution_time", "show_on_cage", "use_apply_on_spline", "show_viewport",
                 "show_render", "show_in_editmode"}
# settings whose render value lives in another property
_RENDER_LEVELS = {"SUBSURF": ("levels", "render_levels"),
                  "MULTIRES": ("levels", "render_levels")}


def modifiers_above(cage, mod, render=False):
    """The modifiers above ``mod`` Blender evaluates: enabled for the viewport
    (and in edit mode for edit mode) or, with ``render``, for rendering."""
    found = []
    editing = cage.mode == 'EDIT'
    for other in cage.modifiers:
        if other == mod:
            break
        if (other.show_render if render
                else other.show_viewport and (other.show_in_editmode or not editing)):
            found.append(other)
    return found


def fingerprint(mods, render):
    """Everything the modifiers' result depends on besides the cage: type,
    name and each setting (ID pointers by their session id)."""
    out = []
    for mod in mods:
        values = [mod.type, mod.name, render]
        for prop in mod.bl_rna.properties:
            key = prop.identifier
            if key in _NOT_SETTINGS or (prop.is_readonly and prop.type != 'POINTER'):
                continue
            values.append((key, _plain(getattr(mod, key, None))))
        if mod.type == 'NODES':
            values.append(tuple(sorted((k, _plain(v)) for k, v in
                                       compat.modifier_input_values(mod).items())))
        out.append(tuple(values))
    return tuple(out)


def _plain(value):
    if isinstance(value, bpy.types.ID):
        return ("ID", value.session_uid)
    if isinstance(value, bpy.types.bpy_struct):
        return ("struct", value.as_pointer())
    if hasattr(value, "__len__") and not isinstance(value, str):
        try:
            return tuple(_plain(v) for v in value)
        except TypeError:
            return repr(value)
    return value


def input_role(cage, mod, render):
    """("viewport_input" or "render_input", modifiers) of what the result of
    ``render`` sees, or (None, []) when nothing is above the carrier; the
    render result shares the viewport input when both see the same."""
    above = modifiers_above(cage, mod, render)
    if not above:
        return None, []
    if render and not _render_differs(above) and \
            [m.name for m in above] == [m.name for m in modifiers_above(cage, mod, False)]:
        return "viewport_input", above
    return ("render_input" if render else "viewport_input"), above


def _render_differs(mods):
    """True when a modifier has settings of its own for rendering (levels)."""
    for mod in mods:
        levels = _RENDER_LEVELS.get(mod.type)
        if levels is not None and getattr(mod, levels[0]) != getattr(mod, levels[1]):
            return True
    return False


def read_input(cage, mod, render, cage_pm=None):
    """The PolyMesh that reaches the carrier for the viewport (or render)
    result: the cage itself when nothing is above it, else the evaluated input
    object, brought up to date first."""
    cage_pm = read_cage(cage) if cage_pm is None else cage_pm
    role, above = input_role(cage, mod, render)
    if role is None:
        clear_input(mod, render)
        return cage_pm
    if render and role == "viewport_input":          # the same as the viewport's
        clear_input(mod, True)
        return read_input(cage, mod, False, cage_pm)
    obj = _synced_input(cage, mod, role, above, render)
    _write_cage(obj, cage_pm, cage)
    return _evaluated(obj)


def clear_input(mod, render):
    """Drop the carrier's viewport (or render) input (``collect_orphans``
    removes the object)."""
    socket = RENDER_INPUT_SOCKET if render else VIEWPORT_INPUT_SOCKET
    if socket_value(mod, socket_id(mod.node_group, socket)) is not None:
        set_socket(mod, socket, None)


def _input_object(mod, render):
    return socket_value(mod, socket_id(mod.node_group,
                                       RENDER_INPUT_SOCKET if render else VIEWPORT_INPUT_SOCKET))


def _synced_input(cage, mod, role, above, render):
    """The input object with copies of ``above`` (rebuilt when they changed)."""
    key = fingerprint(above, render)
    obj = _input_object(mod, render)
    entry = state.entry(("input", cage.session_uid, mod.persistent_uid, role), cage)
    if obj is None or entry.key != key or obj.data is None:
        obj = _rebuilt(cage, mod, role, above, render, obj)
        set_socket(mod, RENDER_INPUT_SOCKET if render else VIEWPORT_INPUT_SOCKET, obj)
        entry.key, entry.cage = key, None
    if obj.matrix_world != cage.matrix_world:
        obj.matrix_world = cage.matrix_world
    return obj


def _rebuilt(cage, mod, role, above, render, old):
    """A fresh copy of the cage keeping only ``above`` (their render settings
    for ``render``), on the old input's mesh or a new one."""
    name = f"{RESULT_PREFIX} {role.replace('_', ' ').title()} {cage.name} {mod.name}"
    mesh = old.data if old is not None and old.data is not None else bpy.data.meshes.new(name)
    copy = cage.copy()
    keep = {other.name for other in above}
    for other in list(copy.modifiers):
        if other.name not in keep:
            copy.modifiers.remove(other)
    if render:
        for other in copy.modifiers:
            other.show_viewport = True
            levels = _RENDER_LEVELS.get(other.type)
            if levels is not None:
                setattr(other, levels[0], getattr(other, levels[1]))
    copy.data = mesh
    if old is not None:
        bpy.data.objects.remove(old, do_unlink=True)
    mark_helper(copy, cage, role)
    copy.name = name
    in_stack_scene(copy)
    return copy


def _write_cage(obj, cage_pm, cage):
    """Write the cage into the input's mesh: positions only when nothing else
    changed since the last write."""
    entry = state.entry(("written", obj.session_uid), obj)
    if entry.cage is not None and same_except_positions(entry.cage, cage_pm):
        if np.array_equal(entry.cage.positions, cage_pm.positions):
            return                               # unchanged: nothing to evaluate again
        write_positions(obj.data, cage_pm.positions)
    else:
        write_full(obj, cage_pm, cage.data)
    entry.cage = cage_pm


def _evaluated(obj):
    """The evaluated input object's mesh as a PolyMesh (its vertex groups too),
    from the stack scene's depsgraph at the user's frame."""
    scene, user = stack_scene(), bpy.context.scene
    in_stack_scene(obj)
    if user is not None and scene.frame_current != user.frame_current:
        scene.frame_set(user.frame_current)
    layer = scene.view_layers[0]
    layer.update()
    evaluated = obj.evaluated_get(layer.depsgraph)
    groups = obj if len(obj.vertex_groups) else None
    return mesh_to_polymesh(evaluated.data, vertex_groups=groups)
