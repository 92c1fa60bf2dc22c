# SPDX-License-Identifier: GPL-3.0-or-later
"""Object > Subdivide (Subdivision Schemes): destructive, one-shot subdivision.

Each selected mesh object's mesh is read into a ``schemes.PolyMesh``,
subdivided by the NumPy core and written into a NEW mesh datablock. The
objects are switched to their new meshes only after every mesh succeeded, so
on any error no object changes and every original mesh stays intact.
"""

import bpy
from bpy.props import BoolProperty

from .. import schemes
from .common import CONFIRM_FACES, SubdivideProperties, scheme_label, uv_smooth_property
from .mesh_io import (adopt_meshes, copy_materials, mesh_to_polymesh, polymesh_to_mesh,
                      removed_on_error, write_custom_normals)


class OBJECT_OT_subdivision_schemes_subdivide(SubdivideProperties, bpy.types.Operator):
    """Subdivide the selected mesh objects with a subdivision scheme"""

    bl_idname = "object.subdivision_schemes_subdivide"
    bl_label = "Subdivide (Subdivision Schemes)"
    bl_options = {'REGISTER', 'UNDO'}

    use_limit_normals: BoolProperty(
        name="Limit Normals",
        description="Write the limit surface's exact normals as custom normals "
                    "(Catmull-Clark and Loop)",
        default=False,
    )
    uv_smooth: uv_smooth_property(
        "How UV maps are smoothed (Catmull-Clark, Loop, Butterfly, Kobbelt; "
        "the other schemes carry UVs linearly)")

    @classmethod
    def poll(cls, context):
        return context.mode == 'OBJECT' and any(
            obj.type == 'MESH' for obj in context.selected_objects
        )

    def invoke(self, context, event):
        """Ask before a heavy result: the face count is predicted first."""
        faces = self.predicted_faces(context)
        if faces > CONFIRM_FACES:
            return context.window_manager.invoke_confirm(
                self, event, title="Subdivide into a heavy mesh?",
                message=f"{scheme_label(self.scheme)} x{self.levels} makes {faces:,} faces",
                confirm_text="Subdivide")
        return self.execute(context)

    def predicted_faces(self, context):
        """Faces the selected meshes will have (refused meshes count 0; execute
        reports them)."""
        total, seen = 0, set()
        for obj in context.selected_objects:
            if obj.type != 'MESH' or obj.data.as_pointer() in seen:
                continue
            seen.add(obj.data.as_pointer())
            try:
                total += schemes.predict_faces(mesh_to_polymesh(obj.data, uv=False,
                                                                attributes=False),
                                               self.scheme, self.levels)
            except schemes.SubdivisionError:
                pass
        return total

    def execute(self, context):
        objects = [obj for obj in context.selected_objects if obj.type == 'MESH']
        # Objects that share a mesh share the result: subdivide each mesh once.
        new_meshes = {}  # old.as_pointer() -> (old mesh, new mesh)
        wm = context.window_manager
        wm.progress_begin(0, max(len(objects), 1))
        try:
            with removed_on_error([]) as made:
                for done, obj in enumerate(objects):
                    wm.progress_update(done)
                    old = obj.data
                    if old.as_pointer() in new_meshes:
                        continue
                    pm = mesh_to_polymesh(old, vertex_groups=obj)
                    result = schemes.subdivide(pm, self.scheme, self.levels,
                                               boundary=self.boundary,
                                               limit=self.use_limit_surface,
                                               use_creases=self.use_creases,
                                               uv_smooth=self.uv_smooth)
                    new = bpy.data.meshes.new(old.name)
                    made.append(new)
                    new_meshes[old.as_pointer()] = (old, new)
                    polymesh_to_mesh(result, new, vertex_groups=True)
                    if self.use_limit_normals and self.scheme in schemes.LIMIT_SCHEMES:
                        write_custom_normals(new, schemes.LimitEvaluator(
                            pm, self.scheme, boundary=self.boundary,
                            use_creases=self.use_creases).vertex_normals(self.levels,
                                                                         strict=False))
                    copy_materials(old, new)
        except schemes.SubdivisionError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        finally:
            wm.progress_end()

        # Every mesh succeeded: swap, then drop the originals nobody uses. The
        # vertex group names live on the mesh, so the new mesh brings its own.
        faces = adopt_meshes([(obj, new_meshes[obj.data.as_pointer()][1]) for obj in objects])
        self.report({'INFO'}, f"{scheme_label(self.scheme)} x{self.levels}: "
                              f"{len(new_meshes)} mesh(es), {faces} faces")
        return {'FINISHED'}


classes = (OBJECT_OT_subdivision_schemes_subdivide,)
