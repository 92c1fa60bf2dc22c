# SPDX-License-Identifier: GPL-3.0-or-later
"""The hidden result objects of a carrier (not linked to any scene; a dot
before the name keeps them out of ID lists): finding a carrier's settings
and results, making them, giving duplicates their own, and removing those no
carrier refers to any more."""

import bpy

from .cache import state
from .carrier import VIEWPORT_SOCKET, carriers, result_objects, set_socket

__all__ = ["RESULT_PREFIX", "settings_of", "owned_results", "new_result_object",
           "claim_results", "needs_claim", "remove_settings", "remove_results", "results_of"]

RESULT_PREFIX = ".Subdivision Schemes"    # dot: hidden from ID lists


def settings_of(mod):
    """The settings entry of a carrier on its cage (None if it has none yet)."""
    viewport = result_objects(mod)[0]
    entries = mod.id_data.subdivision_schemes_modifiers
    for entry in entries:
        if viewport is not None and entry.viewport_result == viewport:
            return entry
    return entries.get(mod.name)


def owned_results(mod):
    """(viewport, render) result objects the carrier's settings name."""
    settings = settings_of(mod)
    if settings is None:
        return result_objects(mod)
    return settings.viewport_result, settings.render_result


def new_result_object(cage, mod, role):
    """A new hidden result object of ``role`` "viewport" or "render"."""
    name = f"{RESULT_PREFIX} {role.title()} {cage.name} {mod.name}"
    obj = bpy.data.objects.new(name, bpy.data.meshes.new(name))
    _mark_result(obj, cage)
    return obj


def _mark_result(obj, cage):
    obj.subdivision_schemes_result.is_result = True
    obj.subdivision_schemes_result.owner = cage


def _copy_result_object(obj, cage):
    copy = obj.copy()
    copy.data = obj.data.copy()
    _mark_result(copy, cage)
    return copy


def claim_results(cage, mod, claimed):
    """Settings and result objects of the carrier's own; returns the settings.

    A duplicated object (Shift+D, Alt+D) copies its settings but still points
    at the original's result objects; a duplicated modifier points at them too
    and has no settings. The first carrier keeps the objects, any other gets
    copies (and a copy of the settings). ``claimed`` holds the result objects
    already taken in this pass."""
    viewport = result_objects(mod)[0]
    settings = settings_of(mod)
    if settings is None or (viewport is not None and viewport.name in claimed):
        source = settings
        settings = cage.subdivision_schemes_modifiers.add()
        if source is not None:
            settings.copy_settings_from(source)
        else:
            source_cage = viewport.subdivision_schemes_result.owner if viewport else None
            for entry in (source_cage.subdivision_schemes_modifiers if source_cage else ()):
                if entry.viewport_result == viewport:
                    settings.copy_settings_from(entry)
        settings.viewport_result = settings.render_result = None
    settings.name = mod.name
    for role in ("viewport", "render"):
        prop = f"{role}_result"
        obj = getattr(settings, prop)
        if obj is None:
            obj = new_result_object(cage, mod, role)
        elif obj.subdivision_schemes_result.owner != cage or obj.name in claimed:
            obj = _copy_result_object(obj, cage)
        if getattr(settings, prop) != obj:
            setattr(settings, prop, obj)
        claimed.add(obj.name)
    set_socket(mod, VIEWPORT_SOCKET, settings.viewport_result)
    return settings


def needs_claim(cage, mod):
    """True when the carrier is new to this cage (added, duplicated, loaded)."""
    viewport = result_objects(mod)[0]
    return (viewport is None or settings_of(mod) is None
            or viewport.subdivision_schemes_result.owner != cage
            or viewport.name not in state.entries)


def remove_settings(cage, settings):
    if settings is not None:
        entries = cage.subdivision_schemes_modifiers
        entries.remove(list(entries).index(settings))


def remove_results(results):
    """Remove result objects (and their meshes) no remaining carrier refers to.

    Checked against the carriers, not ``ID.users``: Blender 5.3 still counts
    the user of a modifier that was just removed."""
    referenced = set()
    for obj in bpy.data.objects:
        for mod in carriers(obj) if obj.type == 'MESH' else ():
            referenced.update(o.name for o in (*result_objects(mod), *owned_results(mod))
                              if o is not None)
    for name in {obj.name for obj in results} - referenced:
        obj = bpy.data.objects.get(name)
        if obj is None or not obj.subdivision_schemes_result.is_result:
            continue
        mesh = obj.data
        bpy.data.objects.remove(obj, do_unlink=True)
        if mesh is not None and mesh.users == 0:
            bpy.data.meshes.remove(mesh)
    state.forget_missing()


def results_of(mod):
    """Every result object the carrier names or shows (to remove with it)."""
    return [obj for obj in (*owned_results(mod), *result_objects(mod)) if obj is not None]
