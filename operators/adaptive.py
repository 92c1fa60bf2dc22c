# SPDX-License-Identifier: GPL-3.0-or-later
"""Object > Adaptive Subdivide (Subdivision Schemes): refine where needed, crack-free.

Each selected mesh object's mesh is tessellated on the scheme's limit surface
by ``schemes.adaptive_subdivide`` at a level per patch chosen from the flatness and/or
the scene's active camera (continuous level of detail: a patch's projected
size in pixels over the pixel tolerance). UV maps (linear inside each patch,
seams kept), vertex groups and other attributes ride along. New meshes are
written first; the objects switch to them only after every mesh succeeded.
"""

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty

from .. import schemes
from . import core_names
from .common import MAX_LEVELS, levels_property, use_creases_property
from .mesh_io import (adopt_meshes, copy_materials, mesh_to_polymesh, polymesh_to_mesh,
                      removed_on_error)

ADAPTIVE_SCHEME_ITEMS = (
    ("catmull_clark", "Catmull-Clark", "Catmull-Clark limit surface (quad patches)"),
    ("loop", "Loop", "Loop limit surface (triangle patches)"),
)


def camera_of(scene, obj, camera_obj=None, depsgraph=None):
    """The ``camera`` dict of ``schemes.surface.adaptive`` for ``obj`` seen through the
    scene's active camera (or ``camera_obj``); None without a camera.

    Uses the render resolution (with its percentage), the lens and sensor
    (sensor fit AUTO / HORIZONTAL / VERTICAL), orthographic scale and clip start."""
    cam = camera_obj or scene.camera
    if cam is None or cam.type != 'CAMERA':
        return None
    render = scene.render
    scale = render.resolution_percentage / 100.0
    width = max(1.0, render.resolution_x * scale * render.pixel_aspect_x)
    height = max(1.0, render.resolution_y * scale * render.pixel_aspect_y)
    data = cam.data
    cam_eval = cam.evaluated_get(depsgraph) if depsgraph is not None else cam
    obj_eval = obj.evaluated_get(depsgraph) if depsgraph is not None else obj
    to_camera = np.array(cam_eval.matrix_world.inverted()) @ np.array(obj_eval.matrix_world)
    fit = data.sensor_fit
    if fit == 'AUTO':
        sensor, fitted = data.sensor_width, max(width, height)
    elif fit == 'HORIZONTAL':
        sensor, fitted = data.sensor_width, width
    else:
        sensor, fitted = data.sensor_height, height
    camera = {"matrix": to_camera, "resolution": (width, height), "near": data.clip_start}
    if data.type == 'ORTHO':
        camera.update(type="ORTHO", ortho_scale=data.ortho_scale * max(width, height) / fitted)
    else:
        camera["focal_px"] = data.lens / sensor * fitted
    return camera


class OBJECT_OT_subdivision_schemes_adaptive(bpy.types.Operator):
    """Subdivide the selected mesh objects adaptively on the limit surface: finer
    where the surface is curved or close to the active camera, without cracks"""

    bl_idname = "object.subdivision_schemes_adaptive"
    bl_label = "Adaptive Subdivide (Subdivision Schemes)"
    bl_options = {'REGISTER', 'UNDO'}

    scheme: EnumProperty(name="Scheme", items=ADAPTIVE_SCHEME_ITEMS, default="catmull_clark",
                         description="Subdivision scheme whose limit surface is tessellated")
    max_level: levels_property("Finest level anywhere", name="Max Level", default=4, min=0,
                               max=core_names.ADAPTIVE_MAX_LEVEL, soft_max=MAX_LEVELS)
    use_camera: BoolProperty(name="Use Camera", default=True,
                             description="Refine by the projected size in the scene's "
                                         "active camera (continuous level of detail)")
    pixel_tolerance: FloatProperty(name="Pixel Tolerance", default=4.0, min=0.01,
                                   soft_max=64.0,
                                   description="Largest projected size of a face, in pixels")
    use_flatness: BoolProperty(name="Use Flatness", default=False,
                               description="Refine only where the limit surface is not "
                                           "yet flat enough")
    flatness: FloatProperty(name="Flatness", default=0.001, min=0.0, soft_max=0.1,
                            precision=5, subtype='DISTANCE',
                            description="Largest distance of the surface from a face")
    balance: BoolProperty(name="Balance", default=True,
                          description="Neighbouring patches differ by at most one level")
    use_creases: use_creases_property()

    @classmethod
    def poll(cls, context):
        return context.mode == 'OBJECT' and any(
            obj.type == 'MESH' for obj in context.selected_objects)

    def execute(self, context):
        scene = context.scene
        objects = [obj for obj in context.selected_objects if obj.type == 'MESH']
        if self.use_camera and (scene.camera is None or scene.camera.type != 'CAMERA'):
            self.report({'ERROR'}, "The scene has no active camera (turn off Use Camera)")
            return {'CANCELLED'}
        depsgraph = context.evaluated_depsgraph_get()
        new_meshes = {}      # (object, old mesh): shared meshes are seen per object
        try:
            with removed_on_error([]) as made:
                for obj in objects:
                    pm = mesh_to_polymesh(obj.data, vertex_groups=obj)
                    camera = (camera_of(scene, obj, depsgraph=depsgraph) if self.use_camera
                              else None)
                    result = schemes.adaptive_subdivide(
                        pm, self.scheme, max_level=self.max_level, camera=camera,
                        pixel_tolerance=self.pixel_tolerance,
                        flatness=self.flatness if self.use_flatness else None,
                        balance=self.balance, use_creases=self.use_creases)
                    result.face_attributes.pop("adaptive_level", None)
                    new = bpy.data.meshes.new(obj.data.name)
                    made.append(new)
                    new_meshes[obj.name] = (obj, new)
                    polymesh_to_mesh(result, new, vertex_groups=True)
                    copy_materials(obj.data, new)
        except schemes.SubdivisionError as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        faces = adopt_meshes(list(new_meshes.values()))
        self.report({'INFO'}, f"Adaptive {self.scheme}: {len(new_meshes)} object(s), "
                              f"{faces:,} faces")
        return {'FINISHED'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "scheme")
        layout.prop(self, "max_level")
        layout.prop(self, "use_camera")
        row = layout.row()
        row.active = self.use_camera
        row.prop(self, "pixel_tolerance")
        layout.prop(self, "use_flatness")
        row = layout.row()
        row.active = self.use_flatness
        row.prop(self, "flatness")
        layout.prop(self, "balance")
        layout.prop(self, "use_creases")


classes = (OBJECT_OT_subdivision_schemes_adaptive,)
