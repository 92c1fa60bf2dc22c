# SPDX-License-Identifier: GPL-3.0-or-later
"""``PolyMesh`` -> Blender ``Mesh``, and what follows a write: swapping objects
onto their new meshes and custom normals."""

from contextlib import contextmanager

import bpy
import numpy as np

from ... import schemes
from .. import core_names
from .attributes import (F32, F64, I32, I64, SEAM, attribute_plan, buffer, new_attribute,
                         read_values, seam_attribute, write_values)
from .vertex_groups import vertex_groups_of, write_vertex_groups


def polymesh_to_mesh(pm, mesh=None, *, name="Subdivided", calc_edges=False,
                     vertex_groups=False):
    """Write ``pm`` into ``mesh`` (cleared first) or into a new mesh ``name``.

    By default the edges are ``pm.edges`` in their order, written together
    with ``pm.corner_edges`` (checked against the faces first, so a
    ``PolyMesh`` with inconsistent edges raises ``schemes.TopologyError`` instead of
    reaching Blender). ``calc_edges=True`` lets Blender derive the edges
    instead (about 5x slower for large meshes; loose edges of ``pm`` are then
    lost) and maps edge creases and edge attributes onto Blender's edge order.

    Written: positions, faces, edges, ``crease_edge`` / ``crease_vert`` (only
    when some crease is non-zero), every UV map, ``material_index`` (INT FACE),
    ``sharp_face`` (BOOLEAN FACE), ``sharp_edge`` and seams (BOOLEAN EDGE),
    these four only when some value is non-zero, and every other attribute
    in ``pm``'s point/corner/face/edge dicts, with the data type inferred from
    dtype and shape: float (n,) FLOAT, (n, 2) FLOAT2, (n, 3) FLOAT_VECTOR,
    (n, 4) FLOAT_COLOR; int8 (n,) INT8, other ints (n,) INT, (n, 2) INT32_2D;
    bool (n,) BOOLEAN. Names starting with "." are not written. Materials of
    a given mesh stay as they are. ``vertex_groups=True`` (or an Object using
    ``mesh``) also replaces the mesh's vertex groups by ``pm``'s
    (``write_vertex_groups``); by default they are left out, because writing
    them needs an Object (a temporary one when none is given). Returns the
    mesh.
    """
    check_for_blender(pm, own_edges=not calc_edges)
    plan = attribute_plan(pm)   # raises on an unwritable attribute, before any change
    if mesh is None:
        mesh = bpy.data.meshes.new(name)
    else:
        if mesh.is_editmode:
            raise RuntimeError(f"mesh {mesh.name!r} is in edit mode")
        mesh.clear_geometry()   # also removes every attribute and UV map
    nv, nf, nc, ne = pm.n_vertices, pm.n_faces, pm.n_corners, pm.n_edges
    attrs = mesh.attributes

    mesh.vertices.add(nv)
    if not calc_edges:
        mesh.edges.add(ne)
    mesh.loops.add(nc)
    mesh.polygons.add(nf)
    # The required attributes exist only while their domain is not empty.
    if nv:
        write_values(attrs["position"], "vector", pm.positions, F32)
    if nc:
        write_values(attrs[".corner_vert"], "value", pm.corner_verts, I32)
        mesh.polygons.foreach_set("loop_start", buffer(pm.face_offsets[:-1], I32))
    if calc_edges:
        mesh.update(calc_edges=True)
        edge_source = _blender_edge_order(mesh, pm)
    else:
        if ne:
            write_values(attrs[".edge_verts"], "value", pm.edges, I32)
        if nc:
            write_values(attrs[".corner_edge"], "value", pm.corner_edges, I32)
        edge_source = None

    def on_edges(values):
        return values if edge_source is None else np.asarray(values)[edge_source]

    if pm.n_edges and np.any(pm.edge_creases):
        new_attribute(mesh, "crease_edge", "FLOAT", "EDGE", on_edges(pm.edge_creases))
    if np.any(pm.vertex_creases):
        new_attribute(mesh, "crease_vert", "FLOAT", "POINT", pm.vertex_creases)

    for uv_name, values in pm.uv_maps.items():
        layer = mesh.uv_layers.new(name=uv_name, do_init=False)
        if layer is None:
            raise schemes.GeometryError(f"Blender refused UV map {uv_name!r} "
                                f"({len(mesh.uv_layers)} UV maps already)")
        write_values(attrs[layer.name], "vector", values, F32)

    for attr_name, data_type, domain, values in plan:
        if domain == "EDGE":
            values = on_edges(values)
        if attr_name == SEAM and domain == "EDGE":
            write_values(seam_attribute(mesh, values), "value", values, np.bool_)
        else:
            new_attribute(mesh, attr_name, data_type, domain, values)

    if vertex_groups is not False and vertex_groups is not None:
        holder = vertex_groups if isinstance(vertex_groups, bpy.types.Object) else None
        write_vertex_groups(holder, mesh, vertex_groups_of(pm))
    mesh.update()
    return mesh


def check_for_blender(pm, own_edges):
    """Cheap checks that keep out-of-range indices from ever reaching Blender.

    A ``PolyMesh`` built with ``validate=False`` is not checked by its
    constructor; writing bad indices into a Blender mesh can crash Blender.
    """
    off, cv = pm.face_offsets, pm.corner_verts
    nv, nc, ne = pm.n_vertices, pm.n_corners, pm.n_edges
    if len(off) == 0 or off[0] != 0 or off[-1] != nc:
        raise schemes.TopologyError(f"face_offsets must run from 0 to the corner count {nc}")
    if pm.n_faces and np.diff(off).min() < 3:
        raise schemes.TopologyError("a face has fewer than 3 corners")
    if nc and (cv.min() < 0 or cv.max() >= nv):
        raise schemes.TopologyError(f"a corner uses a vertex out of range for {nv} vertices")
    if not own_edges or nc == 0:
        return
    ce, edges = pm.corner_edges, pm.edges
    if len(ce) != nc:
        raise schemes.TopologyError(f"corner_edges has {len(ce)} entries for {nc} corners")
    if ce.min() < 0 or ce.max() >= ne or edges.min() < 0 or edges.max() >= nv:
        raise schemes.TopologyError("corner_edges or edges hold out-of-range indices")
    # Edge ce[c] must join cv[c] and the next corner's vertex, in either order:
    # the unordered pair {a, b} is fixed by a + b and a * b.
    a = cv
    b = cv[core_names.next_corner(off)]
    e0 = edges[ce, 0]
    e1 = edges[ce, 1]
    if not (np.array_equal(e0 + e1, a + b) and np.array_equal(e0 * e1, a * b)):
        bad = np.flatnonzero((e0 + e1 != a + b) | (e0 * e1 != a * b))[0]
        raise schemes.TopologyError(f"corner {bad} runs from vertex {a[bad]} to {b[bad]} but "
                            f"its edge {ce[bad]} joins {e0[bad]} and {e1[bad]}")


def _blender_edge_order(mesh, pm):
    """For each Blender edge (after calc_edges) the index of the same pm edge."""
    ne = len(mesh.edges)
    got = read_values(mesh.attributes[".edge_verts"], "value", ne * 2, I32).reshape(ne, 2)
    n = I64(max(pm.n_vertices, 1))
    keys = np.minimum(pm.edges[:, 0], pm.edges[:, 1]) * n + np.maximum(pm.edges[:, 0], pm.edges[:, 1])
    want = np.minimum(got[:, 0], got[:, 1]) * n + np.maximum(got[:, 0], got[:, 1])
    order = np.argsort(keys, kind="stable")
    pos = np.searchsorted(keys, want, sorter=order)
    found = order[np.minimum(pos, max(len(keys) - 1, 0))] if len(keys) else pos
    if len(want) and (not len(keys) or np.any(keys[found] != want)):
        raise schemes.TopologyError("Blender derived an edge that pm.edges does not have")
    return found


def adopt_meshes(assignments):
    """Give objects their new meshes and retire the old ones (after every
    object succeeded): ``assignments`` is [(object, new mesh)].  Each object
    keeps its active vertex group; an old mesh no one uses any more is
    removed and its name passed on to the (first) new mesh made from it.
    Returns the face count of the distinct new meshes."""
    retired = {}
    for obj, new in assignments:
        retired.setdefault(obj.data.as_pointer(), (obj.data, new))
        active_group = obj.vertex_groups.active_index
        obj.data = new
        if 0 <= active_group < len(obj.vertex_groups):
            obj.vertex_groups.active_index = active_group
    for old, new in retired.values():
        if old.users == 0:
            name = old.name
            bpy.data.meshes.remove(old)
            new.name = name
    distinct = {new.as_pointer(): new for _obj, new in assignments}
    return sum(len(new.polygons) for new in distinct.values())


def discard_meshes(meshes):
    """Remove meshes made for a result that is not used after all."""
    for mesh in meshes:
        bpy.data.meshes.remove(mesh)


@contextmanager
def removed_on_error(made):
    """Around making new meshes: when the block raises, the meshes in the list
    ``made`` (filled inside it) are removed and the error propagates."""
    try:
        yield made
    except BaseException:
        discard_meshes(made)
        raise


def copy_materials(source, target):
    """Append the materials of mesh ``source`` to mesh ``target``."""
    for material in source.materials:
        target.materials.append(material)


def write_custom_normals(mesh, normals):
    """Set per-vertex custom normals (for example the limit surface's).

    Rows that are NaN (vertices an evaluator could not reach) keep Blender's
    own vertex normal. Blender stores custom normals in a compressed form,
    good to about 1e-4 rad."""
    normals = np.asarray(normals, dtype=F64).reshape(-1, 3)
    if len(normals) != len(mesh.vertices):
        raise schemes.GeometryError(f"{len(normals)} normals for {len(mesh.vertices)} vertices")
    missing = np.isnan(normals).any(axis=1)
    if missing.any():
        own = np.empty(len(mesh.vertices) * 3, dtype=F32)
        mesh.vertex_normals.foreach_get("vector", own)
        normals = np.where(missing[:, None], own.reshape(-1, 3), normals)
    mesh.normals_split_custom_set_from_vertices(np.ascontiguousarray(normals, dtype=F32))
    return int(missing.sum())
