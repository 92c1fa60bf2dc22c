# SPDX-License-Identifier: GPL-3.0-or-later
"""The visual comparison report: pictures and tables of every scheme against
Catmull-Clark, headless or from Object > Write Subdivision Report. This
module compares and renders; ``pipeline/`` composes the pictures
(``picture.py``, ``font.py``, ``png.py``) and writes the pages
(``report_page.py``).

    >>> from subdivision_schemes.operators.report import write_report
    >>> report = write_report(cage, "out/report", scheme_names=["loop", "butterfly"])
    >>> report.files          # index.html, report.md, report.json, compare_<scheme>.png

What it writes, into ``out_dir``:

- ``compare_<scheme>.png``: four panels side by side (``pipeline/picture.py``):
  the cage (flat, with its wireframe) and the Catmull-Clark result from the
  front, and between them the scheme's result coloured by its distance to
  Catmull-Clark (the colour attribute written by ``compare.write_distance``)
  from the front and from a second view facing its largest distance, or from
  the back when the front shows it (``pipeline/views.py``), the spot ringed
  where a view shows it. A title strip above and a legend strip below (every
  panel's face count, the colour bar with its distance scale) are drawn with
  NumPy (a 3x5 bitmap font, no font files). Size: ``picture_shape(size)``.
- ``index.html`` and ``report.md``: what the reference is and how distances
  are measured, a summary table of all schemes, then per scheme the picture
  and tables of the figures (counts, times and their ratio, distances, also
  relative to the bounding-box diagonal, area and volume, smoothness). Numbers
  are formatted by ``fmt``.
- ``report.json``: ``{"comparisons": {scheme: Comparison.as_dict()}, ...}``
  plus the settings, the pictures and their views, errors and the measured
  times.

Everything is first written into a hidden staging folder inside ``out_dir``
and moved into place only when the whole report succeeded; on an error the
staging folder is removed, so no partial report is left. Files of an earlier
report with the same names are replaced; other files in ``out_dir`` are left
alone.

Rendering happens in a scene built for the report (``bpy.data.scenes.new``),
never the user's: its objects, meshes, materials, camera, light, world and
the images read back are removed afterwards, also on errors, and so is the
"Render Result" image unless it existed before. Engines: Workbench (default:
studio light, FXAA, no specular highlight on the heat colours; about 0.2 s per
320x320 panel on 2 cores after a first, slower one) or Cycles on the CPU (16
samples, no denoising, fixed seed: about 0.6 s per panel), both with the
Standard view transform so the heat colours are not tone-mapped. Blender's
Catmull-Clark is made once (``compare.blender_reference``) and its panel and
the cage's are rendered once, shared by every scheme.
"""

import math
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty
from mathutils import Vector

from .. import schemes
from ..pipeline import views
from ..pipeline.colours import heat_ramp, positive
from ..pipeline.distances import on_faces
from ..pipeline.picture import compose, picture_shape, scale_note
from ..pipeline.png import write_png
from ..pipeline.report_page import Report, fmt, write_json, write_pages
from . import compat
from .common import levels_property, scheme_label, use_creases_property
from .compare import (blender_reference, compare_with_catmull_clark, heat_material,
                      write_distance)
from .mesh_io import mesh_to_polymesh

__all__ = ["write_report", "Report", "picture_shape", "fmt", "ENGINES",
           "OBJECT_OT_subdivision_schemes_write_report"]

ENGINES = {"CYCLES": "CYCLES", "WORKBENCH": "BLENDER_WORKBENCH"}
DISTANCE_ATTRIBUTE = "cc_distance"
_GREY = (0.62, 0.62, 0.62, 1.0)
_WIRE = (0.02, 0.02, 0.025, 1.0)
# The compare options Blender's side takes (the rest are the schemes' own).
_REFERENCE_OPTIONS = ("boundary", "use_creases", "uv_smooth", "quality", "limit")


# ================================================================== main entry
def write_report(cage, out_dir, *, scheme_names=None, levels=2, engine="WORKBENCH", size=320,
                 samples=16, shared_scale=False, title=None, source="", progress=None,
                 **compare_options):
    """Compare ``scheme_names`` (default: every scheme) with Catmull-Clark on
    the PolyMesh ``cage`` and write the report into ``out_dir``.

    ``engine``: "WORKBENCH" or "CYCLES" (CPU); ``size``: pixels of one square
    panel; ``samples``: Cycles samples. ``shared_scale``: one distance scale
    (the largest maximum) for every picture instead of one per scheme.
    ``compare_options`` go to ``compare_with_catmull_clark`` (boundary,
    use_creases, limit, ...); Blender's side is made once with them.
    ``progress(done, total)`` is called after each step.
    A scheme that refuses the cage (``SubdivisionError``) is listed with its
    message instead of a picture; any other error removes the partial report
    and propagates.

    ``Report.times``: per scheme ``{"compare", "render", "total"}`` and
    ``"shared_render"`` (cage and Catmull-Clark panels), ``"page"``,
    ``"total"``; all in seconds.
    """
    start = time.perf_counter()
    names = list(schemes.SCHEMES if scheme_names is None else scheme_names)
    unknown = [n for n in names if n not in schemes.SCHEMES]
    if unknown or not names:
        raise ValueError(f"unknown schemes {unknown}; choose from {list(schemes.SCHEMES)}"
                         if unknown else "no scheme to report")
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {sorted(ENGINES)}, not {engine!r}")
    size = int(size)
    if size < 16:
        raise ValueError("size must be at least 16 pixels")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    report = Report(out_dir=out_dir)
    total_steps = 2 * len(names) + 3
    done = [0]

    def step():
        done[0] += 1
        if progress is not None:
            progress(done[0], total_steps)

    staging = Path(tempfile.mkdtemp(prefix=".report-", dir=out_dir))
    try:
        t0 = time.perf_counter()
        reference = blender_reference(cage, levels, **{
            k: v for k, v in compare_options.items() if k in _REFERENCE_OPTIONS})
        report.times["reference"] = time.perf_counter() - t0
        for name in names:
            t0 = time.perf_counter()
            try:
                report.comparisons[name] = compare_with_catmull_clark(
                    cage, name, levels, reference=reference, **compare_options)
            except schemes.SubdivisionError as err:
                report.errors[name] = str(err)
            report.times[name] = {"compare": time.perf_counter() - t0, "render": 0.0}
            step()
        if not report.comparisons:
            raise schemes.SubdivisionError(
                "no scheme could subdivide this mesh: " + "; ".join(
                    f"{n}: {m}" for n, m in report.errors.items()))
        maxima = {n: float(c.distance["max"]) for n, c in report.comparisons.items()}
        if shared_scale:
            maxima = dict.fromkeys(maxima, max(maxima.values()))

        with _ReportScene(cage, engine, size, samples, staging) as stage:
            t0 = time.perf_counter()
            cage_panel = stage.render_cage()
            step()
            cc_panel = stage.render_catmull_clark(reference.mesh)
            step()
            report.times["shared_render"] = time.perf_counter() - t0
            for name, comparison in report.comparisons.items():
                t0 = time.perf_counter()
                label = f"{name.replace('_', ' ')} L{levels}"
                heat, kind, rings = stage.render_heat(comparison, maxima[name])
                picture = compose(
                    [cage_panel, *heat, cc_panel],
                    ["CAGE", f"{label} FRONT", f"{label} {'AT MAX' if kind == 'max' else 'BACK'}",
                     f"CATMULL-CLARK L{levels}"],
                    [cage.n_faces, comparison.result.n_faces, comparison.result.n_faces,
                     reference.mesh.n_faces],
                    heat_ramp(maxima[name]), maxima[name], size,
                    note=scale_note(maxima[name], comparison.distance["diagonal"]),
                    rings=rings)
                path = staging / f"compare_{name}.png"
                write_png(path, picture)
                report.pictures[name] = out_dir / path.name
                report.views[name] = {"second": kind, "ringed": [k for k, _r, _c in rings]}
                report.times[name]["render"] = time.perf_counter() - t0
                step()

        t0 = time.perf_counter()
        for entry in report.times.values():
            if isinstance(entry, dict):
                entry["total"] = entry["compare"] + entry["render"]
        settings = {"levels": levels, "engine": engine, "size": size, "samples": samples,
                    "shared_scale": bool(shared_scale), "source": str(source),
                    "schemes": names, "cage": {"vertices": cage.n_vertices,
                                               "faces": cage.n_faces},
                    "reference": reference.settings,
                    "options": {k: v for k, v in compare_options.items()}}
        title = title or f"Subdivision schemes against Catmull-Clark, level {levels}"
        write_pages(staging, report, settings, title, maxima)
        report.times["page"] = time.perf_counter() - t0
        report.times["total"] = time.perf_counter() - start
        write_json(staging, report, settings, title)
        step()
        for path in sorted(staging.iterdir()):
            if path.suffix in (".png", ".html", ".md", ".json") and path.is_file():
                target = out_dir / path.name
                os.replace(path, target)
                report.files.append(target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return report


# ================================================================== rendering
class _ReportScene:
    """A throw-away scene with a camera framing ``cage``, a light and three
    objects (cage, scheme result, Catmull-Clark result), one visible per
    render. Everything it creates is removed on exit."""

    def __init__(self, cage, engine, size, samples, folder):
        self.cage, self.engine, self.size, self.samples = cage, engine, size, samples
        self.folder = Path(folder)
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
        return self._render(self.cage_object, attribute=False)

    def render_catmull_clark(self, reference):
        mesh = self._mesh(".Subdivision Report Catmull-Clark", reference, True)
        mesh.materials.append(self.grey)
        self.reference_object = self._object(".Subdivision Report Catmull-Clark", mesh)
        self._aim(views.FRONT)
        return self._render(self.reference_object, attribute=False)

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
        image = bpy.data.images.load(str(path))
        try:
            width, height = image.size
            pixels = np.empty(width * height * 4, np.float32)
            image.pixels.foreach_get(pixels)
        finally:
            bpy.data.images.remove(image)
            path.unlink()
        rgba = pixels.reshape(height, width, 4)[::-1]          # Blender's rows are bottom-up
        alpha = rgba[..., 3:]
        return rgba[..., :3] * alpha + (1.0 - alpha)           # over white


def _look_at(forward):
    """Quaternion (w, x, y, z) turning a camera's -Z onto ``forward``, Z up."""
    return tuple(Vector(tuple(float(c) for c in forward)).to_track_quat('-Z', 'Y'))


# ================================================================== operator
# Static enum items: Blender keeps the strings.
_SCHEME_ITEMS = tuple((name, scheme_label(name),
                       f"Compare {scheme_label(name)} with Catmull-Clark")
                      for name in schemes.SCHEMES)
MAX_REPORT_LEVELS = 5     # the report renders every scheme at these levels


class OBJECT_OT_subdivision_schemes_write_report(bpy.types.Operator):
    """Compare subdivision schemes with Catmull-Clark on the active mesh and write a
    report (pictures and tables, HTML and Markdown) into a folder"""

    bl_idname = "object.subdivision_schemes_write_report"
    bl_label = "Write Subdivision Report\u2026"
    bl_options = {'REGISTER'}

    directory: StringProperty(name="Folder", subtype='DIR_PATH',
                              description="Folder the report is written into")
    filter_folder: BoolProperty(default=True, options={'HIDDEN', 'SKIP_SAVE'})
    schemes: EnumProperty(name="Schemes", description="Schemes to compare with Catmull-Clark",
                          items=_SCHEME_ITEMS, options={'ENUM_FLAG'},
                          default={item[0] for item in _SCHEME_ITEMS})
    levels: levels_property("Subdivision levels of every result", default=2,
                            max=MAX_REPORT_LEVELS)
    engine: EnumProperty(name="Engine", description="Render engine (on the CPU)",
                         items=(("WORKBENCH", "Workbench", "Workbench, studio light (fast)"),
                                ("CYCLES", "Cycles", "Cycles on the CPU, 16 samples")),
                         default="WORKBENCH")
    size: IntProperty(name="Panel Size", description="Width and height of each panel, pixels",
                      default=320, min=64, max=2048, subtype='PIXEL')
    use_creases: use_creases_property()
    shared_scale: BoolProperty(name="Shared Scale", default=False,
                               description="One distance scale (the largest) for every "
                                           "scheme's picture, instead of one each")

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == 'MESH' and context.mode == 'OBJECT'

    def invoke(self, context, event):
        if not self.directory:
            blend = bpy.data.filepath
            base = os.path.dirname(blend) if blend else tempfile.gettempdir()
            self.directory = os.path.join(base, "subdivision_report", "")
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "levels")
        layout.prop(self, "engine")
        layout.prop(self, "size")
        layout.prop(self, "use_creases")
        layout.prop(self, "shared_scale")
        layout.label(text="Schemes")
        layout.column(align=True).prop(self, "schemes")

    def execute(self, context):
        if not self.directory:
            self.report({'ERROR'}, "Choose a folder for the report")
            return {'CANCELLED'}
        chosen = [name for name in schemes.SCHEMES if name in self.schemes]
        if not chosen:
            self.report({'ERROR'}, "Choose at least one scheme")
            return {'CANCELLED'}
        obj = context.active_object
        cage = mesh_to_polymesh(obj.data, uv=False, attributes=False)
        wm = context.window_manager
        wm.progress_begin(0, 2 * len(chosen) + 3)
        try:
            report = write_report(cage, bpy.path.abspath(self.directory), scheme_names=chosen,
                                  levels=self.levels, engine=self.engine, size=self.size,
                                  source=obj.name, use_creases=self.use_creases,
                                  shared_scale=self.shared_scale,
                                  progress=lambda done, _total: wm.progress_update(done))
        except (schemes.SubdivisionError, ValueError, OSError) as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        finally:
            wm.progress_end()
        index = report.out_dir / "index.html"
        refused = f"; refused: {', '.join(report.errors)}" if report.errors else ""
        self.report({'INFO'}, f"Report of {len(report.comparisons)} scheme(s) written to "
                              f"{index} in {report.times['total']:.1f} s{refused}")
        return {'FINISHED'}


classes = (OBJECT_OT_subdivision_schemes_write_report,)
