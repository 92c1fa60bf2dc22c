# SPDX-License-Identifier: GPL-3.0-or-later
"""What each helper object was last computed from, and the live modifier's
state: the NumPy cache of the last input (the cage PolyMesh, the Refiner or
tessellator built from it) and the test that tells a position-only edit from
any other change.  Entries are keyed by the objects' ``session_uid``, which
Blender never gives to another ID in the session (names are reused)."""

import bpy
import numpy as np

__all__ = ["Entry", "State", "state", "same_except_positions", "same_cage", "arrays_equal",
           "is_render_stale", "result_entry"]


class Entry:
    """What one result object was last computed from."""

    def __init__(self, owner):
        self.owner = owner      # session_uid of the object the entry belongs to
        self.cage = None        # PolyMesh the result was computed from
        self.key = None         # settings the refiner was built with
        self.refiner = None
        self.error = None
        self.tessellator = None  # adaptive: the core's AdaptiveTessellator
        self.levels = None      # adaptive: the patch levels last written


class _Quiet:
    def __init__(self, state):
        self.state = state

    def __enter__(self):
        self.was, self.state.busy = self.state.busy, True

    def __exit__(self, *exc):
        self.state.busy = self.was


class State:
    """The live modifier's state in this Blender session (never saved)."""

    def __init__(self):
        self.entries = {}       # key (object session_uid first) -> Entry
        self.pending = {}       # cage session_uid -> True when a full update is due
        self.render_stale = set()   # cage session_uids
        self.busy = False
        self.rendering = False
        self.timing = {}        # last update's timings (seconds), for the panel and bench
        self.camera_key = None  # adaptive: the camera state last seen by the handler
        self.signatures = {}    # cage session_uid -> settings and stack it was seen with
        self.carrier_counts = {}    # cage session_uid -> carriers it was seen with
        self.object_count = 0   # objects in the file when the handler last looked
        self.migrated = False   # the open file was checked for older carriers

    def entry(self, key, obj):
        """The entry ``key`` (a tuple), created for ``obj`` if missing."""
        entry = self.entries.get(key)
        if entry is None:
            entry = self.entries[key] = Entry(obj.session_uid)
        return entry

    def forget(self):
        self.entries.clear()
        self.pending.clear()
        self.render_stale.clear()
        self.signatures.clear()
        self.carrier_counts.clear()
        self.migrated = False

    def forget_missing(self):
        alive = {obj.session_uid for obj in bpy.data.objects}
        for key in [k for k, entry in self.entries.items() if entry.owner not in alive]:
            del self.entries[key]

    def quiet(self):
        """Block the handlers and setting callbacks while we write."""
        return _Quiet(self)


state = State()


def result_entry(obj):
    """What the result object ``obj`` was last computed from (None: never)."""
    return state.entries.get(("result", obj.session_uid))


def is_render_stale(obj):
    """True when the cage's render results wait for a refresh (the UI is busy)."""
    return obj.session_uid in state.render_stale


def same_except_positions(a, b):
    """True when two PolyMeshes differ at most in their positions."""
    if a is None or b is None or a.n_vertices != b.n_vertices:
        return False
    arrays = ("face_offsets", "corner_verts", "edges", "edge_creases", "vertex_creases")
    if not all(arrays_equal(getattr(a, n), getattr(b, n)) for n in arrays):
        return False
    for field in ("uv_maps", "point_attributes", "corner_attributes",
                  "face_attributes", "edge_attributes"):
        da, db = getattr(a, field), getattr(b, field)
        if da.keys() != db.keys() or not all(arrays_equal(da[k], db[k]) for k in da):
            return False
    return True


def same_cage(a, b):
    """True when two PolyMeshes are equal, positions included."""
    return a is not None and np.array_equal(a.positions, b.positions) \
        and same_except_positions(a, b)


def arrays_equal(a, b):
    """Array equality; NaN equals NaN (vertex-group weights use NaN for "not
    a member")."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    if np.issubdtype(a.dtype, np.floating) and np.issubdtype(b.dtype, np.floating):
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))
