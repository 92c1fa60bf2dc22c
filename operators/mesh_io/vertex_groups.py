# SPDX-License-Identifier: GPL-3.0-or-later
"""Vertex groups (deform weights) <-> PolyMesh point attributes.

Vertex groups are not attributes in Blender (4.2 to 5.0: ``mesh.attributes``
does not list them; their names live on the Mesh since 3.0, reached through
``Object.vertex_groups``). They are read only when an object is given and
become float64 point attributes named ``VERTEX_GROUP_PREFIX + name`` in group
order, with NaN where the vertex is not in the group (a member of weight 0
holds 0.0). The dot prefix keeps them out of the generic attributes written
back. How a subdivision carries them (linearly, membership as Blender's
modifier) is in ``schemes/refiner/carry.py``.

Cost at 100k vertices, two groups, 60% membership (bpy 5.0.1 / 4.2):
reading is a Python loop over ``mesh.vertices[i].groups``, about 100 / 55 ms
(there is no bulk API); writing uses ``geometry.attribute_convert`` (a float
attribute becomes a vertex group in C), about 10 ms per group, with one
``VertexGroup.add`` call for the members of weight 0, which that operator
skips; the fallback is ``VertexGroup.add`` per vertex or per distinct weight
(about 110 ms for random weights).
"""

import bpy
import numpy as np

from ... import schemes
from .attributes import F32, F64, I64

# Vertex group ``name`` is the point attribute VERTEX_GROUP_PREFIX + name.
VERTEX_GROUP_PREFIX = ".vertex_group:"


def vertex_groups_of(pm):
    """{group name: (n,) float weights, NaN = not a member} held by ``pm``."""
    cut = len(VERTEX_GROUP_PREFIX)
    return {name[cut:]: values for name, values in pm.point_attributes.items()
            if name.startswith(VERTEX_GROUP_PREFIX)}


def read_vertex_groups(obj, mesh=None):
    """The vertex groups of ``mesh`` (default ``obj.data``) under ``obj``'s names.

    Returns {name: (n_vertices,) float64 weights} in group index order, NaN
    where the vertex is not in the group (weight 0 is a member of weight 0).
    ``mesh`` may be an evaluated mesh of ``obj``. There is no bulk API for
    deform weights in Blender 4.2 - 5.0, so this is one Python pass over the
    vertices (about 1 us per vertex and group membership).
    """
    mesh = obj.data if mesh is None else mesh
    names = [group.name for group in obj.vertex_groups]
    nv = len(mesh.vertices)
    dense = np.full((len(names), nv), np.nan)
    if names and nv:
        rows, cols, weights = [], [], []
        for index, vertex in enumerate(mesh.vertices):
            for element in vertex.groups:
                rows.append(index)
                cols.append(element.group)
                weights.append(element.weight)
        rows = np.array(rows, dtype=I64)
        cols = np.array(cols, dtype=I64)
        ok = cols < len(names)    # a weight may name a group that no longer exists
        dense[cols[ok], rows[ok]] = np.array(weights, dtype=F64)[ok]
    return {name: dense[k] for k, name in enumerate(names)}


def write_vertex_groups(obj, mesh, groups, *, use_operator=True):
    """Replace the vertex groups of ``mesh`` by ``groups`` {name: (n,) weights}.

    NaN weights mean "not a member"; the others are clamped to [0, 1] (the
    range Blender stores) and written as float32. The names are stored on the
    mesh (Blender 3.0+), so an object that later uses ``mesh`` (``obj.data =
    mesh``, or Object Info in Geometry Nodes) sees them. ``obj`` is an object
    whose data is ``mesh``; None (or another object) makes a temporary one.

    ``use_operator=True`` writes each group with ``geometry.attribute_convert``
    (C speed); pass False where operators must not run (draw or depsgraph
    callbacks). Either way the result is the same.
    """
    nv = len(mesh.vertices)
    checked = {}
    for name, weights in groups.items():
        weights = np.asarray(weights, dtype=F64).reshape(-1)
        if len(weights) != nv:
            raise schemes.GeometryError(f"vertex group {name!r} has {len(weights)} weights for "
                                f"{nv} vertices")
        checked[name] = weights
    temp = None
    holder = obj if obj is not None and obj.data == mesh else None
    if holder is None:
        holder = temp = bpy.data.objects.new(".subdivision_schemes_vertex_groups", mesh)
    try:
        holder.vertex_groups.clear()
        for name, weights in checked.items():
            member = ~np.isnan(weights)
            values = np.clip(np.where(member, weights, 0.0), 0.0, 1.0).astype(F32)
            if not (use_operator and _convert_group(holder, mesh, name, values)):
                group = holder.vertex_groups.new(name=name)
                if group.name != name:
                    holder.vertex_groups.remove(group)
                    raise schemes.GeometryError(f"cannot create vertex group {name!r}")
                _add_weights(group, member & (values != 0), values)
            zero = np.flatnonzero(member & (values == 0))
            if len(zero):
                holder.vertex_groups[name].add(zero.tolist(), 0.0, 'REPLACE')
    finally:
        if temp is not None:
            bpy.data.objects.remove(temp)


def _add_weights(group, where, values):
    """``VertexGroup.add`` for the vertices ``where``: one call per distinct
    weight when weights repeat (painted groups), else one call per vertex."""
    where = np.flatnonzero(where)
    unique, inverse = np.unique(values[where], return_inverse=True)
    add = group.add
    if 4 * len(unique) > len(where):
        for index, weight in zip(where.tolist(), values[where].tolist()):
            add((index,), weight, 'REPLACE')
        return
    order = np.argsort(inverse.reshape(-1), kind="stable")
    bounds = np.searchsorted(inverse.reshape(-1)[order], np.arange(len(unique) + 1))
    for k, weight in enumerate(unique.tolist()):
        add(where[order[bounds[k]:bounds[k + 1]]].tolist(), weight, 'REPLACE')


def _convert_group(holder, mesh, name, values):
    """Make group ``name`` from the non-zero ``values`` with
    ``geometry.attribute_convert``; False (nothing changed) if it cannot run."""
    if mesh.attributes.get(name) is not None:
        return False
    attr = mesh.attributes.new(name, "FLOAT", "POINT")
    if attr.name != name:
        mesh.attributes.remove(attr)
        return False
    attr.data.foreach_set("value", values)
    active = mesh.attributes.active
    previous = active.name if active is not None else None
    mesh.attributes.active = attr
    done = False
    try:
        with bpy.context.temp_override(object=holder, active_object=holder):
            if bpy.ops.geometry.attribute_convert.poll():
                done = bpy.ops.geometry.attribute_convert(mode='VERTEX_GROUP') == {'FINISHED'}
    except (RuntimeError, TypeError, AttributeError):
        done = False
    leftover = mesh.attributes.get(name)
    if leftover is not None and leftover.domain == "POINT" and leftover.data_type == "FLOAT":
        mesh.attributes.remove(leftover)
    if previous is not None and mesh.attributes.get(previous) is not None:
        mesh.attributes.active = mesh.attributes[previous]
    group = holder.vertex_groups.get(name)
    if not done or group is None or group.index != len(holder.vertex_groups) - 1:
        if group is not None:
            holder.vertex_groups.remove(group)
        return False
    return True
