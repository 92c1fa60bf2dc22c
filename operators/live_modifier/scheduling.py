# SPDX-License-Identifier: GPL-3.0-or-later
"""When updates run: at once in background mode (no event loop runs timers
there); in the UI through ``bpy.app.timers``, which coalesce a burst of
edits into one update, and render results refreshed once the UI has been
idle for ``RENDER_IDLE_S``.  Removing helpers no carrier names any more
(``results.collect_orphans``) runs the same way.  Nothing runs while a
render job runs."""

import bpy

from .cache import state
from .carrier import carriers, read_setting, settings_view, write_setting
from .results import collect_orphans, is_helper, is_local, references
from .settings import CarrierSettings
from .update import separate_render_result, update_carrier

__all__ = ["DEBOUNCE_S", "RENDER_IDLE_S", "use_timers", "schedule", "schedule_by_uid",
           "schedule_cleanup",
           "settings_of",
           "update_object", "find_object", "flush", "flush_render", "refresh_render_results",
           "rendering_now", "cancel_timers"]

DEBOUNCE_S = 0.02                         # viewport: coalesce one burst of edits
RENDER_IDLE_S = 1.0                       # render result: after this long idle


def use_timers():
    """Timers run only with an event loop, i.e. not in background mode."""
    return not bpy.app.background


def schedule(cage, full=False):
    """Update ``cage``'s carriers soon (UI) or now (background)."""
    schedule_by_uid(cage.session_uid, cage.name, full)


def schedule_by_uid(session_uid, name, full=False):
    """``schedule`` of the object with ``session_uid`` (named ``name``)."""
    if state.rendering:
        return
    if not use_timers():
        _safe_update(session_uid, name)
        return
    state.pending[session_uid] = (name, state.pending.get(session_uid, (None, False))[1]
                                  or full)
    if not bpy.app.timers.is_registered(flush):
        bpy.app.timers.register(flush, first_interval=DEBOUNCE_S)


def schedule_cleanup():
    """Remove orphaned helpers soon (UI) or now (background)."""
    if not use_timers():
        _safe_cleanup()
    elif not bpy.app.timers.is_registered(_cleanup_timer):
        bpy.app.timers.register(_cleanup_timer, first_interval=0.0)


def settings_of(mod):
    """The carrier's settings (``CarrierSettings``); setting one updates the
    result as editing it in the modifier's box does."""
    def write(mod, setting, value):
        write_setting(mod, setting, value)
        if not state.busy:
            schedule(mod.id_data, full=True)
    return CarrierSettings(mod, read_setting, write)


def update_object(cage, render=None):
    """Update every carrier of ``cage`` now. ``render=None``: the render
    results too when no timers run (background mode), else they are marked
    stale and refreshed when the UI is idle."""
    if render is None:
        render = not use_timers()
    shared, seen = references(), set()
    for mod in carriers(cage):
        action = update_carrier(cage, mod, render=render, shared=shared, seen=seen)
        if (not render and action != "none"
                and separate_render_result(cage, mod, settings_view(mod))):
            state.render_stale.add(cage.session_uid)
            _schedule_render()


def find_object(session_uid, name=None):
    """The object with ``session_uid`` (looked up by ``name`` first), or None."""
    obj = bpy.data.objects.get(name) if name is not None else None
    if obj is not None and obj.session_uid == session_uid:
        return obj
    return next((o for o in bpy.data.objects if o.session_uid == session_uid), None)


def _safe_update(session_uid, name=None, render=None):
    cage = find_object(session_uid, name)
    if cage is None or cage.type != 'MESH' or is_helper(cage) or not is_local(cage):
        return
    try:
        update_object(cage, render=render)
    except Exception as err:       # a handler must never raise into Blender
        print(f"Subdivision Schemes: update of {cage.name!r} failed: {err!r}")
    state.object_count = len(bpy.data.objects)     # helpers made count as seen


def _safe_cleanup():
    try:
        with state.quiet():
            collect_orphans()
        state.forget_missing()
        state.object_count = len(bpy.data.objects)
    except Exception as err:       # a handler must never raise into Blender
        print(f"Subdivision Schemes: cleaning up failed: {err!r}")


def _cleanup_timer():
    if rendering_now():
        return 0.25
    _safe_cleanup()
    return None


def flush():
    """The debounce timer: update the cages edited since it was registered."""
    if rendering_now():
        return 0.25                   # try again after the render
    pending, state.pending = state.pending, {}
    for uid, (name, _full) in pending.items():
        _safe_update(uid, name)
    return None


def _schedule_render():
    if not use_timers():
        return
    if bpy.app.timers.is_registered(flush_render):
        bpy.app.timers.unregister(flush_render)
    bpy.app.timers.register(flush_render, first_interval=RENDER_IDLE_S)


def flush_render():
    """The idle timer: refresh the stale render results."""
    if rendering_now():
        return RENDER_IDLE_S
    refresh_render_results()
    return None


def refresh_render_results():
    stale, state.render_stale = list(state.render_stale), set()
    for uid in stale:
        _safe_update(uid, render=True)


def rendering_now():
    return state.rendering or bpy.app.is_job_running('RENDER')


def cancel_timers():
    for timer in (flush, flush_render, _cleanup_timer):
        if bpy.app.timers.is_registered(timer):
            bpy.app.timers.unregister(timer)
