# SPDX-License-Identifier: GPL-3.0-or-later
"""Files saved by the previous version of the live modifier (carrier version
1), brought to this one when they are loaded.

Version 1 kept the settings in the cage's collection
``subdivision_schemes_modifiers`` (an entry per modifier, named after it,
pointing at its result objects), and each result object pointed at its cage.
Those pointers kept a deleted cage alive.  Now the settings are inputs of the
carrier (``carrier.py``) and a result names its cage only by name.  The old
data is read as the raw ID properties Blender keeps for it (enums as the
index of their item, which the menus keep), copied into the modifier's
inputs, and removed.
"""

import bpy

from .. import compat
from .carrier import (CARRIER_TAG, OBJECT_SOCKETS, RENDER_SOCKET, VIEWPORT_SOCKET,
                      carrier_group, is_current, set_socket, socket_ids, socket_value,
                      write_setting)
from .settings import SETTINGS

__all__ = ["migrate_file", "OLD_SETTINGS"]

OLD_SETTINGS = "subdivision_schemes_modifiers"      # version 1's collection on the cage


def migrate_file():
    """Migrate every local carrier of an older version in the open file;
    returns the cages whose carriers were migrated."""
    migrated = []
    for obj in bpy.data.objects:
        if obj.library is None:
            _unpin_owner(obj)
    for obj in bpy.data.objects:
        if obj.library is not None or obj.type != 'MESH':
            continue
        stores = [store for store in compat.property_stores(obj) if OLD_SETTINGS in store.keys()]
        entries = [entry for store in stores for entry in store[OLD_SETTINGS]]
        for mod in obj.modifiers:
            group = mod.node_group if mod.type == 'NODES' else None
            if group is None or not group.get(CARRIER_TAG) or is_current(group):
                continue
            _migrate_modifier(mod, _entry_of(mod, entries))
            if obj not in migrated:
                migrated.append(obj)
        for store in stores:
            del store[OLD_SETTINGS]
    for group in [g for g in bpy.data.node_groups if g.get(CARRIER_TAG)
                  and not is_current(g) and g.library is None and g.users == 0]:
        bpy.data.node_groups.remove(group)
    return migrated


def _unpin_owner(obj):
    """A version 1 result pointed at its cage; keep its name instead."""
    marker = obj.subdivision_schemes_result
    if "owner" not in marker.keys():
        return
    owner = marker["owner"]
    marker.owner_name = owner.name if isinstance(owner, bpy.types.ID) else ""
    del marker["owner"]


def _entry_of(mod, entries):
    """The old settings entry of a carrier: the one naming its viewport
    result, else the one named after it."""
    ids = socket_ids(mod.node_group)
    viewport = socket_value(mod, ids[VIEWPORT_SOCKET]) if VIEWPORT_SOCKET in ids else None
    for entry in entries:
        if viewport is not None and entry.get("viewport_result") == viewport:
            return entry
    return next((entry for entry in entries if entry.get("name") == mod.name), None)


def _migrate_modifier(mod, entry):
    old = {name: socket_value(mod, identifier)
           for name, identifier in socket_ids(mod.node_group).items() if name in OBJECT_SOCKETS}
    mod.node_group = carrier_group()
    for name in (VIEWPORT_SOCKET, RENDER_SOCKET):
        set_socket(mod, name, old.get(name))
    for setting in SETTINGS:
        stored = entry.get(setting.key) if entry is not None else None
        if stored is None:
            continue
        if setting.kind == "MENU":
            if not 0 <= int(stored) < len(setting.items):
                continue
            stored = setting.items[int(stored)][0]
        write_setting(mod, setting, stored)
