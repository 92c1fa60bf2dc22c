# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender ``Mesh`` and ``BMesh`` -> ``PolyMesh`` (the table of what is carried
is in this package's docstring)."""

import bpy
import numpy as np

from ... import schemes
from .attributes import (ATTRIBUTE_TYPES, F32, F64, HANDLED_NAMES, I32, I64, SEAM, SEAM_NAMES,
                         read_optional, read_or_rna, read_values)
from .vertex_groups import VERTEX_GROUP_PREFIX, read_vertex_groups


def mesh_to_polymesh(mesh, *, uv=True, attributes=True, vertex_groups=None,
                     keep_loose_edges=False) -> schemes.PolyMesh:
    """Read a ``bpy.types.Mesh`` (object mode) into a ``PolyMesh``.

    Always read: positions, faces, edges, corner edges, edge and vertex creases
    (zero where the attributes are absent), ``material_index`` and
    ``sharp_face`` as face attributes (0 / False where absent), ``sharp_edge``
    and ``uv_seam`` as edge attributes (False where absent).
    ``uv=True`` reads every UV map into ``uv_maps``; ``attributes=True`` reads
    every other non-internal FLOAT, INT, INT8, BOOLEAN, FLOAT2, FLOAT_VECTOR,
    FLOAT_COLOR or INT32_2D attribute of the point, corner, face and edge
    domains (other types are skipped). ``vertex_groups=obj`` (an Object whose
    groups are the mesh's, normally the object using it) also reads the
    vertex groups (see ``read_vertex_groups``) as point attributes
    ``VERTEX_GROUP_PREFIX + name``.

    Loose edges (edges that belong to no face) are dropped, with their creases
    and edge attributes; the remaining edges keep their relative order
    (``keep_loose_edges=True`` keeps every edge, in Blender's order). Loose
    vertices are kept. The mesh is not modified. Bad data raises the
    ``schemes`` error that ``PolyMesh`` validation gives.
    """
    if mesh.is_editmode:
        raise RuntimeError(
            f"mesh {mesh.name!r} is in edit mode; use "
            f"bmesh_to_polymesh(bmesh.from_edit_mesh(mesh)) or call "
            f"object.update_from_editmode() first")
    attrs = mesh.attributes
    nv, ne = len(mesh.vertices), len(mesh.edges)
    nf, nc = len(mesh.polygons), len(mesh.loops)

    # A mesh without vertices has no ``position`` attribute at all.
    positions = read_or_rna(attrs, "position", "vector", nv * 3, F32,
                             mesh.vertices, "co").reshape(nv, 3)
    face_offsets = np.empty(nf + 1, dtype=I64)
    starts = np.empty(nf, dtype=I32)
    mesh.polygons.foreach_get("loop_start", starts)
    face_offsets[:-1] = starts
    face_offsets[-1] = nc

    corner_verts = read_or_rna(attrs, ".corner_vert", "value", nc, I32,
                                mesh.loops, "vertex_index")
    edges = read_or_rna(attrs, ".edge_verts", "value", ne * 2, I32,
                         mesh.edges, "vertices").reshape(ne, 2)
    corner_edges = read_or_rna(attrs, ".corner_edge", "value", nc, I32,
                                mesh.loops, "edge_index")

    edge_creases = read_optional(attrs, "crease_edge", "EDGE", "value", ne, F32)
    vertex_creases = read_optional(attrs, "crease_vert", "POINT", "value", nv, F32)

    uv_maps = {}
    if uv:
        for layer in mesh.uv_layers:
            attr = attrs.get(layer.name)
            if attr is not None and attr.data_type == "FLOAT2" and attr.domain == "CORNER":
                values = read_values(attr, "vector", nc * 2, F32)
            else:  # an older layout: the UV data only reachable through the layer
                values = np.empty(nc * 2, dtype=F32)
                layer.uv.foreach_get("vector", values)
            uv_maps[layer.name] = values.astype(F64).reshape(nc, 2)

    seam_attr = next((attrs.get(n) for n in SEAM_NAMES if attrs.get(n) is not None), None)
    face_attributes = {
        "material_index": read_optional(attrs, "material_index", "FACE", "value",
                                        nf, I32),
        "sharp_face": read_optional(attrs, "sharp_face", "FACE", "value", nf, np.bool_),
    }
    edge_attributes = {
        "sharp_edge": read_optional(attrs, "sharp_edge", "EDGE", "value", ne, np.bool_),
        SEAM: (read_values(seam_attr, "value", ne, np.bool_) if seam_attr is not None
               and seam_attr.domain == "EDGE" else np.zeros(ne, dtype=np.bool_)),
    }
    point_attributes, corner_attributes = {}, {}
    if attributes:
        by_domain = {"POINT": point_attributes, "CORNER": corner_attributes,
                     "FACE": face_attributes, "EDGE": edge_attributes}
        sizes = {"POINT": nv, "CORNER": nc, "FACE": nf, "EDGE": ne}
        skip = HANDLED_NAMES | set(mesh.uv_layers.keys())
        for attr in attrs:
            name = attr.name
            if (name.startswith(".") or name in skip or attr.domain not in by_domain
                    or attr.data_type not in ATTRIBUTE_TYPES):
                continue
            prop, width, buffer, inside = ATTRIBUTE_TYPES[attr.data_type]
            n = sizes[attr.domain]
            values = read_values(attr, prop, n * width, buffer).astype(inside, copy=False)
            by_domain[attr.domain][name] = values.reshape(n, width) if width > 1 else values

    if vertex_groups is not None:
        for group, weights in read_vertex_groups(vertex_groups, mesh).items():
            point_attributes[VERTEX_GROUP_PREFIX + group] = weights

    if not keep_loose_edges:
        edges, corner_edges, edge_creases, edge_attributes = _drop_loose_edges(
            edges, corner_edges, edge_creases, edge_attributes)
    return schemes.PolyMesh(positions, face_offsets, corner_verts, edges=edges,
                    corner_edges=corner_edges, edge_creases=edge_creases,
                    vertex_creases=vertex_creases, uv_maps=uv_maps,
                    point_attributes=point_attributes,
                    corner_attributes=corner_attributes,
                    face_attributes=face_attributes,
                    edge_attributes=edge_attributes)


def bmesh_to_polymesh(bm, *, uv=True, attributes=True, selected=False,
                      vertex_groups=None, keep_loose_edges=False) -> schemes.PolyMesh:
    """Read a ``bmesh.types.BMesh`` (for example ``bmesh.from_edit_mesh(me)``).

    The same data as ``mesh_to_polymesh``: positions, faces, edges, creases
    (the float layers ``crease_edge`` / ``crease_vert``), UV maps
    (``bm.loops.layers.uv``), ``material_index``, ``sharp_face``
    (``not face.smooth``), ``sharp_edge`` (``not edge.smooth``), ``uv_seam``
    (``edge.seam``) and, with ``attributes=True``, every other generic layer.
    ``selected=True`` adds the face selection as a bool face attribute
    ``".select"``. Loose edges are dropped unless ``keep_loose_edges``, as in
    ``mesh_to_polymesh``.
    ``vertex_groups=obj`` reads the deform layer under ``obj``'s group names.

    BMesh has no bulk API, and a Python pass over its elements costs about
    10 us per face (1 s for 100k faces, UVs included). ``bm.to_mesh`` into a
    temporary, immediately removed mesh followed by the vectorised
    ``mesh_to_polymesh`` reads the same data 10x faster, so that is what this
    does. ``bm`` is not modified (``to_mesh`` only refreshes its element
    indices, which are scratch data in BMesh).
    """
    temp = bpy.data.meshes.new(".subdivision_schemes_bmesh_read")
    try:
        bm.to_mesh(temp)
        pm = mesh_to_polymesh(temp, uv=uv, attributes=attributes,
                              vertex_groups=vertex_groups, keep_loose_edges=keep_loose_edges)
        if selected:
            # Faces are kept one-to-one (only loose edges are dropped).
            select = np.zeros(pm.n_faces, dtype=np.bool_)
            temp.polygons.foreach_get("select", select)
            pm.face_attributes[".select"] = select
    finally:
        bpy.data.meshes.remove(temp)
    return pm


def _drop_loose_edges(edges, corner_edges, edge_creases, edge_attributes):
    """Remove edges no corner uses; renumber ``corner_edges`` to match."""
    ne = len(edges)
    if ne == 0:
        return edges, corner_edges, edge_creases, edge_attributes
    bad = (corner_edges < 0) | (corner_edges >= ne)
    if bad.any():
        c = int(np.flatnonzero(bad)[0])
        raise schemes.TopologyError(f"corner {c} uses edge {corner_edges[c]}, out of range "
                            f"for {ne} edges")
    used = np.zeros(ne, dtype=np.bool_)
    used[corner_edges] = True
    if used.all():
        return edges, corner_edges, edge_creases, edge_attributes
    remap = np.cumsum(used, dtype=I64) - 1
    return (edges[used], remap[corner_edges], edge_creases[used],
            {k: v[used] for k, v in edge_attributes.items()})
