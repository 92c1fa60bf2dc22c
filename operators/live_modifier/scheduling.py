# SPDX-License-Identifier: GPL-3.0-or-later
"""When updates run: at once in background mode (no event loop runs timers
there); in the UI through ``bpy.app.timers``, which coalesce a burst of
edits into one update, and render results refreshed once the UI has been
idle for ``RENDER_IDLE_S``. Nothing runs while a render job runs."""

import bpy

from .cache import state
from .carrier import carriers
from .results import settings_of
from .update import update_carrier

__all__ = ["DEBOUNCE_S", "RENDER_IDLE_S", "use_timers", "schedule", "update_object",
           "flush", "flush_render", "refresh_render_results", "rendering_now",
           "cancel_timers"]

DEBOUNCE_S = 0.02                         # viewport: coalesce one burst of edits
RENDER_IDLE_S = 1.0                       # render result: after this long idle


def use_timers():
    """Timers run only with an event loop, i.e. not in background mode."""
    return not bpy.app.background


def schedule(cage, full=False):
    """Update ``cage``'s carriers soon (UI) or now (background)."""
    if state.rendering:
        return
    if not use_timers():
        _safe_update(cage.name)
        return
    state.pending[cage.name] = state.pending.get(cage.name, False) or full
    if not bpy.app.timers.is_registered(flush):
        bpy.app.timers.register(flush, first_interval=DEBOUNCE_S)


def update_object(cage, render=None):
    """Update every carrier of ``cage`` now. ``render=None``: the render
    results too when no timers run (background mode), else they are marked
    stale and refreshed when the UI is idle."""
    if render is None:
        render = not use_timers()
    claimed = set()
    for mod in carriers(cage):
        action = update_carrier(cage, mod, render=render, claimed=claimed)
        if not render and action != "none" and settings_of(mod).separate_render_result():
            state.render_stale.add(cage.name)
            _schedule_render()


def _safe_update(name, render=None):
    cage = bpy.data.objects.get(name)
    if cage is None or cage.type != 'MESH':
        return
    try:
        update_object(cage, render=render)
    except Exception as err:       # a handler must never raise into Blender
        print(f"Subdivision Schemes: update of {name!r} failed: {err!r}")


def flush():
    """The debounce timer: update the cages edited since it was registered."""
    if rendering_now():
        return 0.25                   # try again after the render
    names, state.pending = list(state.pending), {}
    for name in names:
        _safe_update(name)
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
    names, state.render_stale = list(state.render_stale), set()
    for name in names:
        _safe_update(name, render=True)


def rendering_now():
    return state.rendering or bpy.app.is_job_running('RENDER')


def cancel_timers():
    for timer in (flush, flush_render):
        if bpy.app.timers.is_registered(timer):
            bpy.app.timers.unregister(timer)
