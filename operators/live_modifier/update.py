# SPDX-License-Identifier: GPL-3.0-or-later
"""Bringing a carrier's result objects up to date: read what reaches it,
compare it with the last input, compute and write.

Nothing changed -> nothing is written (this is what stops the handler from
looping on its own writes); only positions changed -> the cached ``Refiner``
maps them through its stencils and only positions are written; anything
else -> a new ``Refiner`` and a full write.  A refused cage shows what
reached the carrier unsubdivided and keeps the error for the panel.  Linked
(library) data is never written: it shows its library's result.
"""

import time

import bpy
import numpy as np

from ... import schemes
from .. import core_names
from ..adaptive import camera_of
from .cache import result_entry, same_cage, same_except_positions, state
from .cage import read_cage
from .carrier import RENDER_SOCKET, result_objects, set_socket, settings_view
from .results import claim, is_helper, is_local, needs_claim, new_helper
from .stack import clear_input, input_role, read_input
from .write import write_full, write_positions

__all__ = ["update_carrier", "compute", "compute_adaptive", "error_of", "predicted_faces",
           "camera_fingerprint", "separate_render_result"]


def update_carrier(cage, mod, *, render, shared=None, seen=None):
    """Bring the carrier's viewport result up to date now, and its render
    result too when ``render`` (else the render result is left as it is).
    Returns the action taken for the viewport result ("none", "positions",
    "full"); ``state.timing`` has the times.  ``shared``: ``references()``
    when the caller has it, ``seen``: the viewport results of the carriers
    updated before it in this pass (set, added to)."""
    if not is_local(cage):                 # linked: shows its library's result
        return "none"
    started = time.perf_counter()
    with state.quiet():
        seen = set() if seen is None else seen
        if needs_claim(cage, mod, seen):
            claim(cage, mod, shared)
        settings = settings_view(mod)
        viewport = result_objects(mod)[0]
        seen.add(viewport.session_uid)
        separate = separate_render_result(cage, mod, settings)
        render_obj = _render_result(cage, mod, separate)
        cage_pm = read_cage(cage)
        seen = read_input(cage, mod, False, cage_pm)
        read = time.perf_counter()
        camera = _adaptive_camera(cage) if settings.uses_adaptive() else None
        if camera is not None:
            action = compute_adaptive(viewport, settings, seen, cage.data, camera)
        else:
            action = compute(viewport, settings, settings.levels, seen, cage.data)
        if separate and render:
            compute(render_obj, settings, settings.render_levels,
                    read_input(cage, mod, True, cage_pm), cage.data)
            state.render_stale.discard(cage.session_uid)
        elif not separate:
            clear_input(mod, True)
    state.timing = {"read": read - started, "total": time.perf_counter() - started,
                    "action": action}
    return action


def separate_render_result(cage, mod, settings):
    """True when the render result differs from the viewport one: other
    levels, an adaptive viewport, or other modifiers above for rendering."""
    return (settings.separate_render_result()
            or input_role(cage, mod, True)[0] == "render_input")


def _render_result(cage, mod, separate):
    """The render result object (made when needed), or the viewport one."""
    viewport, render = result_objects(mod)
    if not separate:
        if render != viewport:
            set_socket(mod, RENDER_SOCKET, viewport)    # collect_orphans removes the old
        return viewport
    if render is None or render == viewport or not is_helper(render):
        render = new_helper(cage, mod, "render")
        set_socket(mod, RENDER_SOCKET, render)
    return render


def compute(target, settings, levels, cage_pm, cage_mesh):
    """Bring one result object up to date with ``cage_pm``; returns what was done:
    "none", "positions" or "full"."""
    entry = state.entry(("result", target.session_uid), target)
    key = settings.refiner_key(levels)
    if entry.key == key and entry.cage is not None and entry.error is None:
        if same_cage(entry.cage, cage_pm):
            return "none"
        # Same topology: the cached stencils apply. The scheme's preparation is
        # kept too, so triangle schemes keep their quad diagonals while the
        # cage is dragged (no flicker); a topology or settings change
        # re-chooses them (the shorter diagonal of the cage at that time).
        if entry.refiner is not None and same_except_positions(entry.cage, cage_pm):
            write_positions(target.data, entry.refiner.evaluate(cage_pm.positions))
            entry.cage = cage_pm
            return "positions"
    entry.key, entry.cage, entry.error = key, cage_pm, None
    try:
        if levels == 0:
            entry.refiner = None
            result = cage_pm
        else:
            entry.refiner = schemes.Refiner(cage_pm, settings.scheme, levels,
                                            **settings.core_options())
            result = entry.refiner.result()
    except schemes.SubdivisionError as err:
        entry.refiner, entry.error = None, str(err)
        result = cage_pm      # show the cage, not nothing; the panel shows the error
    write_full(target, result, cage_mesh)
    return "full"


def compute_adaptive(target, settings, cage_pm, cage_mesh, camera):
    """The viewport result tessellated adaptively on the limit surface. The
    tessellator (limit evaluator) is kept while the cage is unchanged; a
    camera move only re-chooses the patch levels and writes when they changed."""
    entry = state.entry(("result", target.session_uid), target)
    key = settings.adaptive_key()
    if not (entry.key == key and same_cage(entry.cage, cage_pm)):
        entry.key, entry.cage, entry.error, entry.refiner = key, cage_pm, None, None
        entry.tessellator, entry.levels = None, None
        try:
            entry.tessellator = core_names.AdaptiveTessellator(
                cage_pm, settings.scheme, boundary=settings.boundary,
                use_creases=settings.use_creases, **settings.scheme_options())
        except schemes.SubdivisionError as err:
            entry.error = str(err)
            write_full(target, cage_pm, cage_mesh)
            return "full"
    elif entry.tessellator is None:
        return "none"                 # refused cage: already showing it
    tess = entry.tessellator
    try:
        max_level = max(settings.adaptive_max_level, tess.patch_level)
        levels = tess.patch_levels(max_level=max_level, camera=camera,
                                   pixel_tolerance=settings.adaptive_pixels)
        if entry.levels is not None and np.array_equal(levels, entry.levels):
            return "none"
        result = tess.tessellate(levels)
    except schemes.SubdivisionError as err:
        entry.error, entry.levels = str(err), None
        write_full(target, cage_pm, cage_mesh)
        return "full"
    entry.levels, entry.error = levels, None
    write_full(target, result, cage_mesh)
    return "full"


def _adaptive_camera(cage):
    """The camera dict for the cage in the active scene's camera (None: no
    camera, the uniform viewport levels are used)."""
    scene = bpy.context.scene
    return camera_of(scene, cage) if scene is not None else None


def camera_fingerprint(scene):
    """What an adaptive result depends on besides the cage: the active camera's
    matrix, lens, sensor, type and clip start, and the render resolution."""
    cam = scene.camera if scene is not None else None
    if cam is None or cam.type != 'CAMERA':
        return None
    data, render = cam.data, scene.render
    return (cam.name, tuple(round(x, 7) for row in cam.matrix_world for x in row),
            data.type, data.lens, data.sensor_width, data.sensor_height, data.sensor_fit,
            data.ortho_scale, data.clip_start, render.resolution_x, render.resolution_y,
            render.resolution_percentage, render.pixel_aspect_x, render.pixel_aspect_y)


def error_of(mod):
    """The last error of this carrier's update, or None."""
    viewport = result_objects(mod)[0]
    entry = result_entry(viewport) if viewport is not None else None
    return entry.error if entry is not None else None


def predicted_faces(cage, mod, settings, levels):
    """Faces the result will have (None if what reaches the carrier is refused)."""
    try:
        with state.quiet():
            seen = read_input(cage, mod, False)
        return schemes.predict_faces(seen, settings.scheme, levels,
                                     **settings.scheme_options())
    except schemes.SubdivisionError:
        return None
