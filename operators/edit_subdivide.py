# SPDX-License-Identifier: GPL-3.0-or-later
"""Mesh > Face > Subdivide Selected Faces (Subdivision Schemes), in Edit mode.

The operator reads the edit BMesh of each edited mesh, runs
``schemes.subdivide_selected`` on it (NumPy only: the selected faces are
subdivided as their own region and put back crack-free; its docstring says
how the seam stays closed) and writes the result back.
"""

import bmesh
import bpy
import numpy as np

from .. import schemes
from .common import SubdivideProperties, boundary_property, scheme_label
from .mesh_io import bmesh_to_polymesh, polymesh_to_mesh


def read_edit_mesh(bm, obj=None):
    """(PolyMesh with every edge, loose ones included; face selection).
    ``obj``: read its vertex groups too."""
    groups = obj if obj is not None and len(obj.vertex_groups) else None
    pm = bmesh_to_polymesh(bm, selected=True, keep_loose_edges=True, vertex_groups=groups)
    return pm, pm.face_attributes.pop(".select")


def _edit_objects(context):
    return [obj for obj in context.objects_in_mode_unique_data
            if obj is not None and obj.type == 'MESH']


class MESH_OT_subdivision_schemes_subdivide_selected(SubdivideProperties, bpy.types.Operator):
    """Subdivide the selected faces with a subdivision scheme; the other faces
    stay as they are and take the new points on the shared edges"""

    bl_idname = "mesh.subdivision_schemes_subdivide_selected"
    bl_label = "Subdivide Selected Faces (Subdivision Schemes)"
    bl_options = {'REGISTER', 'UNDO'}

    # scheme, levels, use_creases, use_limit_surface: SubdivideProperties
    boundary: boundary_property(
        "Controls how the mesh's own open boundaries inside the selection are smoothed "
        "(the border to the unselected faces always stays in place)")

    @classmethod
    def poll(cls, context):
        if context.mode != 'EDIT_MESH':
            return False
        return any(obj.data.total_face_sel > 0 for obj in _edit_objects(context))

    def execute(self, context):
        objects = [obj for obj in _edit_objects(context) if obj.data.total_face_sel > 0]
        wm = context.window_manager
        steps = max(len(objects), 1)
        wm.progress_begin(0, 100)
        results, temps = [], []
        try:
            for i, obj in enumerate(objects):
                def progress(fraction, i=i):
                    wm.progress_update(int(90 * (i + fraction) / steps))
                pm, selected = read_edit_mesh(bmesh.from_edit_mesh(obj.data), obj)
                if not selected.any():
                    continue
                try:
                    result, new_faces = schemes.subdivide_selected(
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
                bmesh.update_edit_mesh(obj.data, loop_triangles=True, destructive=True)
                faces += count
        except schemes.SubdivisionError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        finally:
            for temp in temps:
                bpy.data.meshes.remove(temp)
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


classes = (MESH_OT_subdivision_schemes_subdivide_selected,)
