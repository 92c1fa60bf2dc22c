# SPDX-License-Identifier: GPL-3.0-or-later
"""The live modifier: a Geometry Nodes "carrier" in the stack, fed by Python.

Python cannot add a modifier type (``../shared/reference/blender-notes.md``
§2), so each Subdivision Schemes modifier is a real ``NODES`` modifier whose
shared node group outputs one of two hidden result objects through Object
Info; Python writes the subdivided cage into those result meshes. The parts:

- ``settings.py``: the settings property groups, stored on the cage object;
- ``carrier.py``: the node group and the carrier's sockets;
- ``results.py``: the hidden result objects (duplicates get their own);
- ``cage.py``: reading the cage (edit BMesh or mesh, shape keys mixed in);
- ``cache.py``: the last input of each result and the session's state;
- ``update.py``: compute and write (nothing, positions only, or everything);
- ``scheduling.py``: now in background mode, through timers in the UI;
- ``handlers.py``: edits, frames, camera, renders, file loads and undo;
- ``modifier.py``: add, apply and remove, and their operators.

This module is the interface the panels (``ui/``) and the other operators use.
"""

import bpy
from bpy.props import CollectionProperty, PointerProperty

from . import modifier, settings
from .cache import is_render_stale
from .cage import modifiers_above, read_cage
from .carrier import (CARRIER_NAME, CARRIER_TAG, RENDER_SOCKET, VIEWPORT_SOCKET, carriers,
                      is_carrier, result_objects)
from .handlers import register_handlers, unregister_handlers
from .modifier import (OBJECT_OT_subdivision_schemes_add_modifier,
                       OBJECT_OT_subdivision_schemes_apply_modifier,
                       OBJECT_OT_subdivision_schemes_remove_modifier, add_modifier,
                       apply_modifier, remove_modifier)
from .results import RESULT_PREFIX, owned_results, settings_of
from .scheduling import update_object
from .settings import SubdivisionSchemesResult, SubdivisionSchemesSettings
from .update import error_of, predicted_faces

__all__ = ["carriers", "is_carrier", "settings_of", "owned_results", "result_objects",
           "error_of", "modifiers_above", "is_render_stale", "predicted_faces", "read_cage",
           "add_modifier", "apply_modifier", "remove_modifier", "update_object",
           "OBJECT_OT_subdivision_schemes_add_modifier",
           "OBJECT_OT_subdivision_schemes_apply_modifier",
           "OBJECT_OT_subdivision_schemes_remove_modifier",
           "SubdivisionSchemesResult", "SubdivisionSchemesSettings",
           "CARRIER_TAG", "CARRIER_NAME", "VIEWPORT_SOCKET", "RENDER_SOCKET", "RESULT_PREFIX",
           "classes", "register", "unregister"]

classes = settings.classes + modifier.classes


def register():
    """After ``classes`` are registered: the Object properties and the handlers."""
    bpy.types.Object.subdivision_schemes_result = PointerProperty(
        type=SubdivisionSchemesResult, options={'HIDDEN'})
    bpy.types.Object.subdivision_schemes_modifiers = CollectionProperty(
        type=SubdivisionSchemesSettings, options={'HIDDEN'})
    register_handlers()


def unregister():
    """Before ``classes`` are unregistered."""
    unregister_handlers()
    del bpy.types.Object.subdivision_schemes_modifiers
    del bpy.types.Object.subdivision_schemes_result
