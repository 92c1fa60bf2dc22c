# SPDX-License-Identifier: GPL-3.0-or-later
"""The hidden helper objects of a carrier: its results and its stack inputs.

They are linked to no scene (a dot before the name keeps them out of ID
lists) and only the carrier's inputs refer to them, so nothing but the
carrier keeps them alive: when Blender applies or removes the modifier, or
deletes its object, ``collect_orphans`` removes what no carrier names any
more.  A duplicated object or modifier still names the original's helpers;
``claim`` gives it its own.
"""

import bpy

from .carrier import (CARRIER_TAG, OBJECT_SOCKETS, RENDER_SOCKET, VIEWPORT_SOCKET, carriers,
                      helper_objects, result_objects, set_socket, socket_ids, socket_value)

__all__ = ["RESULT_PREFIX", "owned_results", "new_helper", "references", "claim",
           "needs_claim", "cage_needs_claim", "collect_orphans", "is_helper", "is_local", "render_socket_target",
           "mark_helper", "stack_scene", "is_stack_scene", "in_stack_scene", "STACK_SCENE"]

RESULT_PREFIX = ".Subdivision Schemes"    # dot: hidden from ID lists
STACK_SCENE = ".Subdivision Schemes Stack"  # the scene the stack inputs are evaluated in
STACK_TAG = "subdivision_schemes_stack"


def stack_scene(create=True):
    """The hidden scene whose own depsgraph evaluates the stack inputs (a depsgraph
    apart from the user's, so evaluating it from a handler never re-enters the
    one being handled); None when there is none and ``create`` is False."""
    for scene in bpy.data.scenes:
        if scene.get(STACK_TAG) and scene.library is None:
            return scene
    if not create:
        return None
    scene = bpy.data.scenes.new(STACK_SCENE)
    scene[STACK_TAG] = 1
    return scene


def is_stack_scene(scene):
    return scene is not None and bool(scene.get(STACK_TAG))


def in_stack_scene(obj):
    """Link an input helper into the stack scene (appended or copied ones are not)."""
    scene = stack_scene()
    if obj.name not in scene.collection.objects:
        scene.collection.objects.link(obj)


def is_helper(obj):
    return obj is not None and obj.subdivision_schemes_result.is_result


def is_local(id_block):
    """True for data this file owns (not linked from a library)."""
    return id_block.library is None


def owned_results(mod):
    """(viewport, render) result objects the carrier shows (the render one is
    the viewport one while both levels are equal)."""
    return result_objects(mod)


def new_helper(cage, mod, role):
    """A new hidden helper object of ``role`` ("viewport", "render",
    "viewport_input", "render_input") with a mesh of its own."""
    name = f"{RESULT_PREFIX} {role.replace('_', ' ').title()} {cage.name} {mod.name}"
    obj = bpy.data.objects.new(name, bpy.data.meshes.new(name))
    mark_helper(obj, cage, role)
    return obj


def mark_helper(obj, cage, role):
    """Mark ``obj`` as ``cage``'s helper of ``role``."""
    marker = obj.subdivision_schemes_result
    marker.is_result, marker.role, marker.owner_name = True, role, cage.name


def _copy(obj, cage):
    copy = obj.copy()
    copy.data = obj.data.copy()
    mark_helper(copy, cage, obj.subdivision_schemes_result.role)
    return copy


def references():
    """{helper object name: [(cage, modifier), ...]} over every carrier in the file."""
    found = {}
    for obj in bpy.data.objects:
        if obj.type != 'MESH' or is_helper(obj):     # an input's copies are not users
            continue
        for mod in carriers(obj):
            for helper in helper_objects(mod):
                found.setdefault(helper.name, []).append((obj, mod))
    return found


def needs_claim(cage, mod, seen=()):
    """True when the carrier may share helpers with another one, or has none
    (added, duplicated, appended, loaded, renamed); ``seen``: the session ids
    of the viewport results of the cage's carriers before it."""
    viewport = result_objects(mod)[0]
    return (viewport is None or not is_helper(viewport) or not is_local(viewport)
            or viewport.subdivision_schemes_result.owner_name != cage.name
            or viewport.session_uid in seen)


def cage_needs_claim(cage):
    """True when any carrier of the cage needs ``claim``."""
    seen = set()
    for mod in carriers(cage):
        if needs_claim(cage, mod, seen):
            return True
        seen.add(result_objects(mod)[0].session_uid)
    return False


def claim(cage, mod, shared=None):
    """Make every helper the carrier names its own: a helper another carrier
    also names stays with the carrier it was made for (its owner's name, else
    the first), the others get copies; a helper from a library (an override)
    is copied into this file.  ``shared``: ``references()``, when the caller
    has it."""
    shared = references() if shared is None else shared
    viewport = result_objects(mod)[0]
    if viewport is None or not is_helper(viewport):
        set_socket(mod, VIEWPORT_SOCKET, new_helper(cage, mod, "viewport"))
    copies = {}
    ids = socket_ids(mod.node_group)
    for name in OBJECT_SOCKETS:
        helper = socket_value(mod, ids[name]) if name in ids else None
        if helper is None:
            continue
        if helper.name not in copies:
            users = shared.setdefault(helper.name, [(cage, mod)])
            if is_local(helper) and _keeper(helper, users) == (cage, mod):
                helper.subdivision_schemes_result.owner_name = cage.name
                copies[helper.name] = helper
                continue
            copies[helper.name] = _copy(helper, cage)
            shared[copies[helper.name].name] = [(cage, mod)]
            if helper.subdivision_schemes_result.role.endswith("_input"):
                in_stack_scene(copies[helper.name])
        set_socket(mod, name, copies[helper.name])


def _keeper(helper, users):
    """Of the carriers naming ``helper``, the one it was made for: the cage
    of its recorded owner name, else the first."""
    owner = helper.subdivision_schemes_result.owner_name
    for cage, mod in users:
        if cage.name == owner:
            return cage, mod
    return users[0]


def collect_orphans():
    """Remove the helper objects (and their meshes) that no carrier names:
    after Blender's Apply, the modifier's remove button, deleting or purging
    the cage.  Checked against the carriers, not ``ID.users`` (Blender 5.3
    still counts the user of a modifier that was just removed).  Returns how
    many objects were removed."""
    named = set(references())
    orphans = [obj for obj in bpy.data.objects
               if is_helper(obj) and is_local(obj) and obj.name not in named]
    for obj in orphans:
        mesh = obj.data
        bpy.data.objects.remove(obj, do_unlink=True)
        if mesh is not None and mesh.users == 0 and is_local(mesh):
            bpy.data.meshes.remove(mesh)
    scene = stack_scene(create=False)
    if scene is not None and not scene.collection.all_objects:
        bpy.data.scenes.remove(scene)
    for group in [g for g in bpy.data.node_groups if g.get(CARRIER_TAG) and g.users == 0
                  and is_local(g)]:
        bpy.data.node_groups.remove(group)
    return len(orphans)


def render_socket_target(mod, render_obj):
    """Point the carrier's render input at ``render_obj`` (None: the viewport result)."""
    set_socket(mod, RENDER_SOCKET, render_obj if render_obj is not None
               else result_objects(mod)[0])
