# SPDX-License-Identifier: GPL-3.0-or-later
"""Reading the cage: the object's own mesh (object mode) or its edit BMesh
(edit mode), with its relative shape keys mixed in.  What the modifiers
above the carrier make of it is ``stack.py``'s."""

import bmesh
import numpy as np

from ..mesh_io import bmesh_to_polymesh, mesh_to_polymesh, read_vertex_groups

__all__ = ["read_cage", "shape_key_positions"]


def read_cage(cage):
    """The cage as a PolyMesh: edit BMesh in edit mode, else the mesh with its
    relative shape keys mixed in."""
    mesh = cage.data
    groups = cage if len(cage.vertex_groups) else None
    if mesh.is_editmode:
        return bmesh_to_polymesh(bmesh.from_edit_mesh(mesh), vertex_groups=groups)
    pm = mesh_to_polymesh(mesh, vertex_groups=groups)
    mixed = shape_key_positions(cage)
    if mixed is not None:
        pm.positions = mixed
    return pm


def shape_key_positions(cage):
    """Positions with relative shape keys mixed (Blender's rule: basis +
    sum of value * (key - relative key), times the key's vertex group), or
    None when there is nothing to mix. Absolute keys are not evaluated."""
    key = cage.data.shape_keys
    if key is None or not key.use_relative or len(key.key_blocks) < 2:
        return None
    blocks = key.key_blocks
    n = len(cage.data.vertices)

    def coords(block):
        values = np.empty(n * 3, dtype=np.float32)
        block.data.foreach_get("co", values)
        return values.reshape(n, 3).astype(np.float64)

    if cage.show_only_shape_key:
        active = blocks[cage.active_shape_key_index]
        return coords(active) if not active.mute else coords(key.reference_key)
    result = coords(key.reference_key)
    groups = None                   # read once (a Python pass over the vertices)
    for block in blocks:
        if block == key.reference_key or block.mute or block.value == 0.0:
            continue
        delta = (coords(block) - coords(block.relative_key)) * block.value
        if block.vertex_group:
            groups = read_vertex_groups(cage) if groups is None else groups
            delta *= _key_weights(groups, block.vertex_group, n)[:, None]
        result += delta
    return result


def _key_weights(groups, name, n):
    """(n,) weights of vertex group ``name`` ({name: weights} of
    ``read_vertex_groups``), 0 for non-members (how a shape key's vertex group
    scales it); zeros if there is no such group."""
    weights = groups.get(name)
    return np.zeros(n) if weights is None else np.nan_to_num(weights, nan=0.0)
