# SPDX-License-Identifier: GPL-3.0-or-later
"""The report's rendering (``operators/report.py`` writes the report): a
throw-away scene with one camera moved for each view (``pipeline/views.py``),
a light and three objects (the cage with its wireframe, Blender's
Catmull-Clark, the scheme's heat-coloured result), one visible per render.

Engines: Workbench (studio light, FXAA, no specular highlight on the heat
colours, so they read as the scale) or Cycles on the CPU (fixed seed, no
denoising), both with the Standard view transform so the heat colours are
not tone-mapped. Everything the scene creates is removed on exit, also on
errors, and so is the "Render Result" image unless it existed before.
"""

import math
from pathlib import Path

import numpy as np

import bpy
from mathutils import Vector

from .. import schemes
from ..pipeline import views
from ..pipeline.colours import positive
from ..pipeline.distances import on_faces
from . import compat
from .compare import heat_material, write_distance

__all__ = ["ENGINES", "DISTANCE_ATTRIBUTE", "ReportScene", "read_image"]

ENGINES = {"CYCLES": "CYCLES", "WORKBENCH": "BLENDER_WORKBENCH"}
DISTANCE_ATTRIBUTE = "cc_distance"
_GREY = (0.62, 0.62, 0.62, 1.0)
_WIRE = (0.02, 0.02, 0.025, 1.0)


class ReportScene:
    """The scene of one report (module docstring), a context manager; its
    ``panels`` (the cage's and Catmull-Clark's, once rendered) are shared by
    every picture ``operators/report.py`` composes."""

    def __init__(self, cage, engine, size, samples, folder):
        self.cage, self.engine, self.size, self.samples = cage, engine, size, samples
        self.folder = Path(folder)
        self.panels = {}
        self.created = []          # (collection, datablock), removed in reverse order
        self.had_render_result = any(i.type == 'RENDER_RESULT' for i in bpy.data.images)

    # -- set-up and tear-down
    def __enter__(self):
        try:
            self._build()
        except BaseException:
            self._remove()
            raise
        return self

    def __exit__(self, *exc):
        self._remove()
        return False

    def _keep(self, collection, block):
        self.created.append((collection, block))
        return block

    def _build(self):
        data = bpy.data
        scene = self.scene = self._keep(data.scenes, data.scenes.new(".Subdivision Report"))
        render = scene.render
        try:
            render.engine = ENGINES[self.engine]
        except TypeError:                                  # the Cycles add-on is disabled
            raise ValueError(f"the {self.engine.title()} engine is not available here; "
                             "choose Workbench") from None
        render.resolution_x = render.resolution_y = self.size
        render.resolution_percentage = 100
        render.film_transparent = True
        render.use_compositing = False
        render.use_sequencer = False
        settings = render.image_settings
        settings.file_format = 'PNG'
        settings.color_mode = 'RGBA'
        settings.color_depth = '8'
        scene.view_settings.view_transform = 'Standard'
        scene.view_settings.look = 'None'
        scene.view_settings.exposure = 0.0
        scene.view_settings.gamma = 1.0
        if self.engine == "CYCLES":
            cycles = scene.cycles
            cycles.device = 'CPU'
            cycles.samples = self.samples
            cycles.use_denoising = False
            cycles.use_adaptive_sampling = False
            cycles.seed = 0
            cycles.max_bounces = 3
            cycles.pixel_filter_type = 'BLACKMAN_HARRIS'
        else:
            shading = scene.display.shading
            shading.light = 'STUDIO'
            shading.show_cavity = False
            shading.show_shadows = False
            shading.show_object_outline = False
            scene.display.render_aa = 'FXAA'

        world = self._keep(data.worlds, data.worlds.new(".Subdivision Report"))
        world.color = (0.3, 0.3, 0.3)
        background = compat.node_tree(world).nodes.get("Background")
        if background is not None:
            background.inputs["Color"].default_value = (0.22, 0.22, 0.24, 1.0)
            background.inputs["Strength"].default_value = 1.0
        scene.world = world

        self.grey = self._material(".Subdivision Report Grey", _GREY)
        self.wire = self._material(".Subdivision Report Wire", _WIRE)
        heat_name = ".Subdivision Report Heat"
        existed = data.materials.get(heat_name)
        self.heat = heat_material(name=heat_name, attribute=DISTANCE_ATTRIBUTE + "_color")
        if self.heat != existed:                   # heat_material may reuse one: not ours
            self._keep(data.materials, self.heat)

        # One camera, moved for each view (pipeline/views.py frames the cage's
        # faces' bounding box from a direction).
        used = self.cage.positions[on_faces(self.cage)]
        self.points = used if len(used) else np.zeros((1, 3))
        radius = max(float(np.linalg.norm(np.ptp(self.points, axis=0))) / 2, 1e-6)
        camera_data = self._keep(data.cameras, data.cameras.new(".Subdivision Report"))
        camera_data.lens, camera_data.sensor_width = views.LENS_MM, views.SENSOR_MM
        camera_data.sensor_fit = 'AUTO'
        self.camera = self._object(".Subdivision Report Camera", camera_data)
        self.camera.rotation_mode = 'QUATERNION'
        scene.camera = self.camera

        light_data = self._keep(data.lights, data.lights.new(".Subdivision Report", 'SUN'))
        light_data.energy = 1.8
        light_data.angle = math.radians(10)
        self.light = self._object(".Subdivision Report Light", light_data)
        self.light.rotation_mode = 'QUATERNION'
        self._aim(views.FRONT)

        # The cage: flat grey with a dark wireframe (the modifier keeps the faces).
        self.cage_object = self._object(".Subdivision Report Cage",
                                        self._mesh(".Subdivision Report Cage", self.cage, False))
        self.cage_object.data.materials.append(self.grey)
        self.cage_object.data.materials.append(self.wire)
        wire = self.cage_object.modifiers.new("Wireframe", 'WIREFRAME')
        wire.thickness = radius * 0.006
        wire.use_replace = False
        wire.use_even_offset = True
        wire.material_offset = 1
        self.reference_object = None
        self.result_object = None

    def _remove(self):
        data = bpy.data
        for collection, block in reversed(self.created):
            try:
                collection.remove(block)
            except ReferenceError:           # already gone (e.g. removed with its user)
                pass
        self.created.clear()
        if not self.had_render_result:
            for image in [i for i in data.images if i.type == 'RENDER_RESULT']:
                data.images.remove(image)

    def _material(self, name, colour):
        material = self._keep(bpy.data.materials, bpy.data.materials.new(name))
        material.diffuse_color = colour                   # Workbench
        principled = compat.node_tree(material).nodes.get("Principled BSDF")
        if principled is not None:
            principled.inputs["Base Color"].default_value = colour
            principled.inputs["Roughness"].default_value = 0.6
        return material

    def _mesh(self, name, pm, smooth):
        """A Blender mesh with only the positions and faces of ``pm``."""
        mesh = self._keep(bpy.data.meshes, bpy.data.meshes.new(name))
        mesh.vertices.add(pm.n_vertices)
        mesh.loops.add(pm.n_corners)
        mesh.polygons.add(pm.n_faces)
        mesh.vertices.foreach_set("co", np.ascontiguousarray(pm.positions, np.float32).ravel())
        mesh.loops.foreach_set("vertex_index", np.ascontiguousarray(pm.corner_verts, np.int32))
        mesh.polygons.foreach_set("loop_start",
                                  np.ascontiguousarray(pm.face_offsets[:-1], np.int32))
        mesh.update(calc_edges=True)
        mesh.polygons.foreach_set("use_smooth", np.full(pm.n_faces, smooth, bool))
        mesh.update()
        return mesh

    def _object(self, name, data):
        obj = self._keep(bpy.data.objects, bpy.data.objects.new(name, data))
        self.scene.collection.objects.link(obj)
        return obj

    def _aim(self, direction):
        """Point the camera (and the light, from its upper left) at the cage from
        ``direction``; returns the ``views.Camera``."""
        view = views.frame(self.points, direction)
        self.camera.location = tuple(view.location)
        self.camera.rotation_quaternion = _look_at(view.forward)
        self.camera.data.clip_start, self.camera.data.clip_end = view.clip_start, view.clip_end
        key = -view.forward - 0.6 * view.right + 0.9 * view.up
        self.light.rotation_quaternion = _look_at(-key / np.linalg.norm(key))
        return view

    # -- the panels
    def render_cage(self):
        self._aim(views.FRONT)
        self.panels["cage"] = self._render(self.cage_object, attribute=False)
        return self.panels["cage"]

    def render_catmull_clark(self, reference):
        mesh = self._mesh(".Subdivision Report Catmull-Clark", reference, True)
        mesh.materials.append(self.grey)
        self.reference_object = self._object(".Subdivision Report Catmull-Clark", mesh)
        self._aim(views.FRONT)
        self.panels["catmull_clark"] = self._render(self.reference_object, attribute=False)
        return self.panels["catmull_clark"]

    def render_heat(self, comparison, maximum):
        """The scheme's result coloured by its distance to Catmull-Clark from
        the front and from ``views.second_view``: ([two panels], "max" or
        "back", [(panel, row, column)] rings where the largest distance shows,
        panel 1 and 2 being the picture's)."""
        mesh = self._mesh(".Subdivision Report Result", comparison.result, True)
        write_distance(mesh, np.asarray(comparison.per_vertex_distance, float),
                       name=DISTANCE_ATTRIBUTE, maximum=positive(maximum))
        mesh.materials.append(self.heat)
        if self.result_object is None:
            self.result_object = self._object(".Subdivision Report Result", mesh)
        else:
            old = self.result_object.data
            self.result_object.data = mesh
            bpy.data.meshes.remove(old)
            self.created = [(c, b) for c, b in self.created if b is not old]
        result = comparison.result
        worst = int(np.nanargmax(comparison.per_vertex_distance))
        point = result.positions[worst]
        positions, triangles, _ = schemes.metrics.triangulation(result)
        normal = schemes.metrics.vertex_normals(result)[worst]
        second, kind, seen = views.second_view(self.points, positions, triangles, point, normal)
        panels, rings = [], []
        for k, (direction, visible) in enumerate(zip((views.FRONT, second), seen), start=1):
            view = self._aim(direction)
            panels.append(self._render(self.result_object, attribute=True))
            at = views.project(view, point, self.size)
            if visible and at is not None:
                rings.append((k, *at))
        return panels, kind, rings

    def _render(self, visible, attribute):
        for collection, block in self.created:
            if isinstance(block, bpy.types.Object) and block.type == 'MESH':
                block.hide_render = block is not visible
        if self.engine == "WORKBENCH":
            shading = self.scene.display.shading
            shading.color_type = 'VERTEX' if attribute else 'MATERIAL'
            shading.show_specular_highlight = not attribute     # heat colours as they are
        path = self.folder / ".panel.png"
        self.scene.render.filepath = str(path)
        result = bpy.ops.render.render(write_still=True, scene=self.scene.name)
        if result != {'FINISHED'} or not path.is_file():
            raise RuntimeError(f"rendering the report panel failed: {result}")
        try:
            rgba = read_image(path)
        finally:
            path.unlink()
        alpha = rgba[..., 3:]
        return rgba[..., :3] * alpha + (1.0 - alpha)           # over white


def read_image(path):
    """(height, width, 4) float pixels of an image file, top row first (Blender's
    rows are bottom-up); the image it loads is removed again."""
    image = bpy.data.images.load(str(path))
    try:
        width, height = image.size
        pixels = np.empty(width * height * 4, np.float32)
        image.pixels.foreach_get(pixels)
    finally:
        bpy.data.images.remove(image)
    return pixels.reshape(height, width, 4)[::-1]


def _look_at(forward):
    """Quaternion (w, x, y, z) turning a camera's -Z onto ``forward``, Z up."""
    return tuple(Vector(tuple(float(c) for c in forward)).to_track_quat('-Z', 'Y'))


