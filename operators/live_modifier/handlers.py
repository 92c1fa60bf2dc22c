# SPDX-License-Identifier: GPL-3.0-or-later
"""The application handlers that keep results up to date and leave nothing
behind: edits of a cage's mesh, shape keys, settings or the modifiers above
its carriers, and anything that moves an input (an Armature's pose)
(``depsgraph_update_post``); animation (``frame_change_post``); the active
camera for adaptive results; renders (stale render results refreshed first,
nothing run while rendering); and file loads, undo and redo (the cache
refers to old data then).  A carrier that disappears (Blender's Apply, its
remove button, its object deleted or purged) has its helpers removed."""

import threading

import bpy
from bpy.app.handlers import persistent

from .cache import state
from .carrier import carriers, settings_view
from .migrate import migrate_file
from .results import cage_needs_claim, is_helper, is_local
from .scheduling import (cancel_timers, refresh_render_results, rendering_now, schedule,
                         schedule_by_uid, schedule_cleanup)
from .stack import fingerprint, is_stack_scene, modifiers_above
from .update import camera_fingerprint

__all__ = ["on_depsgraph_update", "on_frame_change", "on_render_init", "on_render_end",
           "on_file_or_undo", "HANDLERS", "register_handlers", "unregister_handlers",
           "signature", "referenced_ids"]


def signature(cage):
    """What the cage's results depend on besides its mesh: each carrier's
    settings and the modifiers above it."""
    out = []
    for mod in carriers(cage):
        out.append((mod.persistent_uid, tuple(settings_view(mod).values().items()),
                    fingerprint(modifiers_above(cage, mod), False),
                    fingerprint(modifiers_above(cage, mod, True), True)))
    return tuple(out)


@persistent
def on_depsgraph_update(scene, depsgraph):
    if state.busy or rendering_now() or is_stack_scene(scene):
        return
    # Copy the update list into plain values before anything runs: an update
    # or the migration may remove data-blocks it names (background mode runs
    # them at once).  Only mesh objects are kept, which neither removes.
    meshes, touched, objects = set(), set(), []
    for update_ in depsgraph.updates:
        data = update_.id.original
        touched.add(data.session_uid)
        if isinstance(data, bpy.types.Mesh) and update_.is_updated_geometry:
            meshes.add(data.session_uid)
        elif isinstance(data, bpy.types.Key) and data.user is not None:
            meshes.add(data.user.session_uid)
        elif isinstance(data, bpy.types.Object) and data.type == 'MESH':
            objects.append((data, update_.is_updated_geometry, update_.is_updated_transform))
    due = _migrate() if not state.migrated else []
    moved = set()
    vanished = len(bpy.data.objects) < state.object_count
    for obj, geometry, transform in objects:
        if is_helper(obj) or not is_local(obj):
            continue
        count = len(carriers(obj))
        vanished |= count < state.carrier_counts.get(obj.session_uid, 0)
        state.carrier_counts[obj.session_uid] = count
        if count and _needs_update(obj, geometry, transform, meshes, touched):
            due.append(obj)
        elif count and transform:
            moved.add(obj.session_uid)
    due = [(obj.session_uid, obj.name) for obj in due]
    for uid, name in due:
        schedule_by_uid(uid, name)
    if vanished:
        schedule_cleanup()
    _schedule_adaptive(scene, moved)
    state.object_count = len(bpy.data.objects)


def _needs_update(obj, geometry, transform, meshes, touched):
    """True when the cage's own data, a carrier's settings, the modifiers above
    one or what they refer to (an Armature's pose, a Mirror's object) changed,
    or a carrier is new (added, duplicated, appended, renamed)."""
    changed = False
    if geometry:                        # also our own result writes echoing back
        key = signature(obj)
        changed = state.signatures.get(obj.session_uid) != key
        state.signatures[obj.session_uid] = key
        changed |= bool(referenced_ids(key) & touched)
    return (changed or cage_needs_claim(obj)
            or (obj.data is not None and obj.data.session_uid in meshes)
            or (transform and _has_inputs(obj)))


def _has_inputs(obj):
    return any(modifiers_above(obj, mod) for mod in carriers(obj))


def referenced_ids(key):
    """Session ids of the data-blocks a signature's modifiers refer to."""
    found = set()

    def walk(value):
        if isinstance(value, tuple):
            if len(value) == 2 and value[0] == "ID":
                found.add(value[1])
            else:
                for item in value:
                    walk(item)
    walk(key)
    return found


def _schedule_adaptive(scene, moved):
    """Adaptive results follow the camera: when the active camera (or the
    render resolution) changed since the last look, or an adaptive cage moved,
    schedule those cages. The fingerprint, not the update list, decides, so our
    own writes (which do not move the camera) never schedule again."""
    key = camera_fingerprint(scene)
    camera_changed = key != state.camera_key
    state.camera_key = key
    if not camera_changed and not moved:
        return
    for obj in scene.objects if scene is not None else ():
        if (obj.type != 'MESH' or is_helper(obj) or not is_local(obj)
                or (not camera_changed and obj.session_uid not in moved)):
            continue
        if any(settings_view(mod).uses_adaptive() for mod in carriers(obj)):
            schedule(obj)


@persistent
def on_frame_change(scene, depsgraph=None):
    """Animated settings or shape keys: the fingerprint check skips the rest."""
    if state.busy or rendering_now() or is_stack_scene(scene):
        return
    for obj in scene.objects:
        if obj.type == 'MESH' and not is_helper(obj) and is_local(obj) and carriers(obj):
            schedule(obj)


@persistent
def on_render_init(scene, *args):
    # Before the render's depsgraph is built: refresh stale render results,
    # only when this is the main thread (a headless or command-line render).
    if threading.current_thread() is threading.main_thread():
        refresh_render_results()
    state.rendering = True


@persistent
def on_render_end(scene, *args):
    state.rendering = False


@persistent
def on_file_or_undo(*args):
    """IDs were replaced (load, undo, redo): the cache refers to old data.
    Files of an older version get this version's carrier; helpers nothing
    names any more (an undone removal redone) go."""
    state.forget()
    for cage in _migrate():
        schedule(cage, full=True)
    state.object_count = len(bpy.data.objects)
    schedule_cleanup()


def _migrate():
    """Bring the open file's carriers of an older version to this one (once per
    file: at its load, or at the first update after the add-on was enabled);
    returns the cages to update."""
    state.migrated = True
    with state.quiet():
        return migrate_file()


HANDLERS = (("depsgraph_update_post", on_depsgraph_update),
            ("frame_change_post", on_frame_change),
            ("render_init", on_render_init),
            ("render_complete", on_render_end),
            ("render_cancel", on_render_end),
            ("load_post", on_file_or_undo),
            ("undo_post", on_file_or_undo),
            ("redo_post", on_file_or_undo))


def register_handlers():
    for name, function in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if function not in handlers:
            handlers.append(function)


def unregister_handlers():
    for name, function in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        while function in handlers:
            handlers.remove(function)
    cancel_timers()
    state.forget()

