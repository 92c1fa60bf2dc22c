# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender ``Mesh`` / ``BMesh`` <-> ``PolyMesh`` transfer.

Everything goes through the attribute API with C-contiguous float32 / int32
buffers, which Blender copies with a memcpy (see
``../shared/reference/blender-notes.md`` section 4). Inside a ``PolyMesh``
the arrays are float64 / int64.

What is carried, Blender name -> ``PolyMesh`` field:

=====================  ===================  =====================================
Blender attribute      type, domain         PolyMesh
=====================  ===================  =====================================
``position``           FLOAT_VECTOR POINT   ``positions``
``.corner_vert``       INT CORNER           ``corner_verts``
``loop_start``         (RNA, faces)         ``face_offsets``
``.edge_verts``        INT32_2D EDGE        ``edges``
``.corner_edge``       INT CORNER           ``corner_edges``
``crease_edge``        FLOAT EDGE           ``edge_creases``
``crease_vert``        FLOAT POINT          ``vertex_creases``
UV maps                FLOAT2 CORNER        ``uv_maps[name]``
``material_index``     INT FACE             ``face_attributes["material_index"]``
``sharp_face``         BOOLEAN FACE         ``face_attributes["sharp_face"]``
``sharp_edge``         BOOLEAN EDGE         ``edge_attributes["sharp_edge"]``
``uv_seam``            BOOLEAN EDGE         ``edge_attributes["uv_seam"]``
other attributes       see ``ATTRIBUTE_TYPES``       ``{point,corner,face,edge}_attributes``
vertex groups          deform weights       ``point_attributes[".vertex_group:" + name]``
=====================  ===================  =====================================

Seams are the ``uv_seam`` attribute in Blender 5.0 and ``.uv_seam`` in 4.x;
both are read, and they are written under whichever name this Blender uses.
Internal (dot-prefixed) attributes such as selection are not carried, and
neither are shape keys. Vertex groups: ``vertex_groups.py``.

Modules: ``read.py`` (Mesh, BMesh -> PolyMesh), ``write.py`` (PolyMesh ->
Mesh, adopting new meshes, custom normals), ``vertex_groups.py``,
``attributes.py`` (the type tables and bulk readers / writers).
"""

from .attributes import ATTRIBUTE_TYPES
from .read import bmesh_to_polymesh, mesh_to_polymesh
from .vertex_groups import (VERTEX_GROUP_PREFIX, read_vertex_groups, vertex_groups_of,
                            write_vertex_groups)
from .write import (adopt_meshes, copy_materials, discard_meshes, polymesh_to_mesh,
                    removed_on_error, write_custom_normals)

__all__ = ["mesh_to_polymesh", "bmesh_to_polymesh", "polymesh_to_mesh",
           "read_vertex_groups", "write_vertex_groups", "vertex_groups_of",
           "write_custom_normals", "adopt_meshes", "discard_meshes", "removed_on_error",
           "copy_materials", "VERTEX_GROUP_PREFIX", "ATTRIBUTE_TYPES"]
