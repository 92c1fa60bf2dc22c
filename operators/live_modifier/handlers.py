# SPDX-License-Identifier: GPL-3.0-or-later
"""The application handlers that keep results up to date: edits of a cage's
mesh, shape keys or settings (``depsgraph_update_post``), animation
(``frame_change_post``), the active camera for adaptive results, renders
(stale render results refreshed first, nothing run while rendering), and
file loads and undo (the cache refers to old data then)."""

import threading

import bpy
from bpy.app.handlers import persistent

from .cache import state
from .carrier import carriers
from .results import needs_claim, settings_of
from .scheduling import cancel_timers, refresh_render_results, rendering_now, schedule
from .update import camera_fingerprint

__all__ = ["on_depsgraph_update", "on_frame_change", "on_render_init", "on_render_end",
           "on_file_or_undo", "HANDLERS", "register_handlers", "unregister_handlers"]


@persistent
def on_depsgraph_update(scene, depsgraph):
    if state.busy or rendering_now():
        return
    meshes = set()
    for update_ in depsgraph.updates:
        data = update_.id.original
        if isinstance(data, bpy.types.Mesh) and update_.is_updated_geometry:
            meshes.add(data.name)
        elif isinstance(data, bpy.types.Key) and data.user is not None:
            meshes.add(data.user.name)
    moved = set()           # objects whose transform changed (adaptive results)
    for update_ in depsgraph.updates:
        obj = update_.id.original
        if not isinstance(obj, bpy.types.Object) or obj.type != 'MESH':
            continue
        mods = carriers(obj)
        if not mods:
            continue
        new = any(needs_claim(obj, mod) for mod in mods)
        if new or (obj.data is not None and obj.data.name in meshes):
            schedule(obj)
        elif update_.is_updated_transform:
            moved.add(obj.name)
    _schedule_adaptive(scene, moved)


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
        if obj.type != 'MESH' or (not camera_changed and obj.name not in moved):
            continue
        settings = [settings_of(mod) for mod in carriers(obj)]
        if any(entry is not None and entry.uses_adaptive() for entry in settings):
            schedule(obj)


@persistent
def on_frame_change(scene, depsgraph=None):
    """Animated settings or shape keys: the fingerprint check skips the rest."""
    if state.busy or rendering_now():
        return
    for obj in scene.objects:
        if obj.type == 'MESH' and carriers(obj):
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
    """IDs were replaced (load, undo, redo): the cache refers to old data."""
    state.forget()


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
