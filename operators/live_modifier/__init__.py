# SPDX-License-Identifier: GPL-3.0-or-later
"""The live modifier: a Geometry Nodes "carrier" in the stack, fed by Python.

Python cannot add a modifier type (``../shared/reference/blender-notes.md``
§2), so each Subdivision Schemes modifier is a real ``NODES`` modifier whose
shared node group outputs one of two hidden result objects through Object
Info; Python writes the subdivided cage into those result meshes. The parts:

- ``settings.py``: the settings, inputs of the modifier (``CarrierSettings``);
- ``carrier.py``: the node group, its inputs and the carrier's sockets;
- ``results.py``: the hidden helper objects (duplicates get their own; those
  no carrier names are removed);
- ``cage.py``: reading the cage (edit BMesh or mesh, shape keys mixed in);
- ``stack.py``: what the modifiers above the carrier make of the cage;
- ``cache.py``: the last input of each result and the session's state;
- ``write.py``: writing into a helper's mesh;
- ``update.py``: compute and write (nothing, positions only, or everything);
- ``scheduling.py``: now in background mode, through timers in the UI;
- ``handlers.py``: edits, frames, camera, renders, file loads and undo;
- ``migrate.py``: files of the previous version (settings on the object);
- ``modifier.py``: add, apply and remove, and their operators.

Design notes: ``docs/live-modifier.md``.  This module is the interface the
panels (``ui/``) and the other operators use.
"""

import bpy
from bpy.props import PointerProperty

from . import modifier, settings
from .cache import is_render_stale, result_entry
from .cage import read_cage
from .carrier import (CARRIER_NAME, CARRIER_TAG, RENDER_SOCKET, VIEWPORT_SOCKET, carriers,
                      helper_objects, is_carrier, result_objects, setting_path)
from .handlers import register_handlers, unregister_handlers
from .migrate import migrate_file
from .modifier import (OBJECT_OT_subdivision_schemes_add_modifier,
                       OBJECT_OT_subdivision_schemes_apply_modifier,
                       OBJECT_OT_subdivision_schemes_remove_modifier, add_modifier,
                       apply_modifier, remove_modifier)
from .results import RESULT_PREFIX, collect_orphans, is_helper, owned_results
from .scheduling import settings_of, update_object
from .settings import SETTINGS, CarrierSettings, SubdivisionSchemesResult
from .stack import modifiers_above, read_input
from .update import error_of, predicted_faces

__all__ = ["carriers", "is_carrier", "settings_of", "owned_results", "result_objects",
           "helper_objects", "is_helper", "result_entry", "setting_path", "error_of", "modifiers_above", "is_render_stale",
           "predicted_faces", "read_cage", "read_input", "add_modifier", "apply_modifier",
           "remove_modifier", "update_object", "collect_orphans", "migrate_file",
           "OBJECT_OT_subdivision_schemes_add_modifier",
           "OBJECT_OT_subdivision_schemes_apply_modifier",
           "OBJECT_OT_subdivision_schemes_remove_modifier",
           "SubdivisionSchemesResult", "CarrierSettings", "SETTINGS",
           "CARRIER_TAG", "CARRIER_NAME", "VIEWPORT_SOCKET", "RENDER_SOCKET", "RESULT_PREFIX",
           "classes", "register", "unregister"]

classes = settings.classes + modifier.classes


def register():
    """After ``classes`` are registered: the Object property and the handlers
    (which migrate an open file of an older version at their first call: an
    add-on cannot read ``bpy.data`` while it registers)."""
    bpy.types.Object.subdivision_schemes_result = PointerProperty(
        type=SubdivisionSchemesResult, options={'HIDDEN'})
    register_handlers()


def unregister():
    """Before ``classes`` are unregistered."""
    unregister_handlers()
    del bpy.types.Object.subdivision_schemes_result
