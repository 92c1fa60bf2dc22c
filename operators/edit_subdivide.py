# SPDX-License-Identifier: GPL-3.0-or-later
"""Mesh > Face > Subdivide Selected Faces (Subdivision Schemes), in Edit mode.

The operator reads the edit BMesh of each edited mesh, runs
``schemes.selection.subdivide_selected`` on it (NumPy only: the selected faces
are subdivided as their own region and put back crack-free; its docstring
says how the seam stays closed) and writes the result back.
"""

import numpy as np

try:
    import bpy
    import bmesh
    from bpy.props import EnumProperty
except ImportError:      # pragma: no cover - the core needs NumPy only
    bpy = None

try:
    from .. import schemes
    from ..schemes.surface.selection import region_submesh, subdivide_selected
except ImportError:
    import schemes
    from schemes.surface.selection import region_submesh, subdivide_selected

__all__ = ["subdivide_selected", "region_submesh",
           "MESH_OT_subdivision_schemes_subdivide_selected"]

INDEX = np.int64


# ============================================================ the Blender part
try:   # inside the add-on; not when this file is imported from the repository root
    from .mesh_io import ATTRIBUTE_TYPES, mesh_to_polymesh, polymesh_to_mesh
    from .object_subdivide import BOUNDARY_ITEMS, SubdivideProperties, scheme_label
except ImportError:
    mesh_to_polymesh = None

if bpy is not None and mesh_to_polymesh is not None:

    def read_edit_mesh(bm, obj=None):
        """(PolyMesh with every edge, loose ones included; face selection).
        ``obj``: read its vertex groups too."""
        temp = bpy.data.meshes.new(".subdivision_schemes_edit_read")
        try:
            bm.to_mesh(temp)
            groups = obj if obj is not None and len(obj.vertex_groups) else None
            pm = mesh_to_polymesh(temp, vertex_groups=groups)
            nf, ne, nc = len(temp.polygons), len(temp.edges), len(temp.loops)
            selected = np.zeros(nf, dtype=bool)
            temp.polygons.foreach_get("select", selected)
            if pm.n_edges != ne:          # loose edges were dropped: read every edge
                _read_all_edges(temp, pm, ne, nc)
        finally:
            bpy.data.meshes.remove(temp)
        return pm, selected

    def _read_all_edges(mesh, pm, ne, nc):
        attrs = mesh.attributes
        edges = np.empty(ne * 2, dtype=np.int32)
        mesh.edges.foreach_get("vertices", edges)
        corner_edges = np.empty(nc, dtype=np.int32)
        mesh.loops.foreach_get("edge_index", corner_edges)
        pm.edges = edges.reshape(ne, 2).astype(INDEX)
        pm.corner_edges = corner_edges.astype(INDEX)
        pm.edge_creases = _edge_values(attrs, "crease_edge", ne, np.float64, 0.0)
        for name, old in list(pm.edge_attributes.items()):
            names = ("uv_seam", ".uv_seam") if name == "uv_seam" else (name,)
            value = np.zeros((ne,) + old.shape[1:], dtype=old.dtype)
            for n in names:
                got = _edge_values(attrs, n, ne, old.dtype, None)
                if got is not None:
                    value = got.reshape(value.shape)
                    break
            pm.edge_attributes[name] = value

    def _edge_values(attrs, name, ne, dtype, default):
        attr = attrs.get(name)
        if attr is None or attr.domain != "EDGE" or attr.data_type not in ATTRIBUTE_TYPES:
            return None if default is None else np.full(ne, default, dtype=dtype)
        prop, width, buffer, _stored = ATTRIBUTE_TYPES[attr.data_type]
        out = np.empty(ne * width, dtype=buffer)
        attr.data.foreach_get(prop, out)
        out = out.reshape(ne, width) if width > 1 else out
        return out.astype(dtype)

    def _edit_objects(context):
        objects = getattr(context, "objects_in_mode_unique_data", None)
        if objects is None:
            objects = [context.edit_object] if context.edit_object else []
        return [obj for obj in objects if obj is not None and obj.type == 'MESH']

    class MESH_OT_subdivision_schemes_subdivide_selected(SubdivideProperties,
                                                          bpy.types.Operator):
        """Subdivide the selected faces with a subdivision scheme; the other faces
        stay as they are and take the new points on the shared edges"""

        bl_idname = "mesh.subdivision_schemes_subdivide_selected"
        bl_label = "Subdivide Selected Faces (Subdivision Schemes)"
        bl_options = {'REGISTER', 'UNDO'}

        # scheme, levels, use_creases, use_limit_surface: SubdivideProperties
        boundary: EnumProperty(
            name="Boundary Smooth",
            description="Controls how the mesh's own open boundaries inside the "
                        "selection are smoothed (the border to the unselected "
                        "faces always stays in place)",
            items=BOUNDARY_ITEMS,
            default="edge_only",
        )

        @classmethod
        def poll(cls, context):
            if context.mode != 'EDIT_MESH':
                return False
            return any(obj.data.total_face_sel > 0 for obj in _edit_objects(context))

        def execute(self, context):
            objects = [obj for obj in _edit_objects(context)
                       if obj.data.total_face_sel > 0]
            wm = getattr(context, "window_manager", None)
            steps = max(len(objects), 1)
            if wm is not None:
                wm.progress_begin(0, 100)
            results, temps = [], []
            try:
                for i, obj in enumerate(objects):
                    def progress(fraction, i=i):
                        if wm is not None:
                            wm.progress_update(int(90 * (i + fraction) / steps))
                    me = obj.data
                    bm = bmesh.from_edit_mesh(me)
                    pm, selected = read_edit_mesh(bm, obj)
                    if not selected.any():
                        continue
                    try:
                        result, new_faces = subdivide_selected(
                            pm, selected, self.scheme, self.levels,
                            boundary=self.boundary, limit=self.use_limit_surface,
                            use_creases=self.use_creases, progress=progress)
                    except schemes.SubdivisionError as err:
                        raise schemes.SubdivisionError(f"{obj.name}: {err}") from None
                    temp = bpy.data.meshes.new(".subdivision_schemes_edit_result")
                    temps.append(temp)
                    polymesh_to_mesh(result, temp, vertex_groups=bool(len(obj.vertex_groups)))
                    _select_faces(temp, result, new_faces)
                    results.append((obj, temp, int(new_faces.sum())))
                # Every object succeeded: only now is any edit mesh changed.
                faces = 0
                for obj, temp, count in results:
                    bm = bmesh.from_edit_mesh(obj.data)
                    bm.clear()
                    bm.from_mesh(temp)
                    bm.select_history.clear()
                    bmesh.update_edit_mesh(obj.data, loop_triangles=True,
                                           destructive=True)
                    faces += count
            except schemes.SubdivisionError as err:
                self.report({'ERROR'}, str(err))
                return {'CANCELLED'}
            finally:
                for temp in temps:
                    bpy.data.meshes.remove(temp)
                if wm is not None:
                    wm.progress_end()
            if not results:
                self.report({'WARNING'}, "No face is selected")
                return {'CANCELLED'}
            self.report({'INFO'}, f"{scheme_label(self.scheme)} x{self.levels}: "
                                  f"{len(results)} mesh(es), {faces} new faces")
            return {'FINISHED'}

    def _select_faces(mesh, pm, new_faces):
        """Select exactly the faces ``new_faces`` and their vertices and edges."""
        mesh.polygons.foreach_set("select", new_faces)
        verts = np.zeros(pm.n_vertices, dtype=bool)
        verts[pm.corner_verts[np.repeat(new_faces, pm.face_sizes)]] = True
        mesh.vertices.foreach_set("select", verts)
        edges = np.zeros(pm.n_edges, dtype=bool)
        edges[pm.corner_edges[np.repeat(new_faces, pm.face_sizes)]] = True
        mesh.edges.foreach_set("select", edges)
