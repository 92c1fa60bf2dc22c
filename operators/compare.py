# SPDX-License-Identifier: GPL-3.0-or-later
"""Compare any scheme with Blender's own Catmull-Clark, in Blender.

``compare_with_catmull_clark(cage, scheme, levels, ...)`` subdivides a cage
(``PolyMesh``) with one of this project's schemes and with Blender's
Subdivision Surface modifier at the same settings (the same limit-surface
setting too: like with like), finds the nearest points between the two
results with ``mathutils.bvhtree`` and returns a ``Comparison``
(``pipeline/comparison.py``: counts, times, distances, area, volume,
smoothness). ``blender_reference`` makes Blender's side once for several
schemes (the report). ``write_distance`` puts the
per-vertex distance on a Blender mesh as an attribute and a colour ramp;
``heat_material`` shows that colour in Cycles and EEVEE; the operator
``OBJECT_OT_subdivision_schemes_compare`` does all of it for the active
object. What the figures mean, and how exact they are: ``docs/comparison.md``.
"""

import json
import time

import numpy as np

import bpy
from bpy.props import IntProperty, StringProperty
from mathutils import Matrix
from mathutils.bvhtree import BVHTree

from .. import schemes
from ..pipeline.colours import heat_colors
from ..pipeline.comparison import Comparison, measure, mesh_figures
from ..pipeline import distances
from . import compat, live_modifier
from .common import (CONFIRM_FACES, boundary_property, levels_property,
                     limit_surface_property, scheme_label, scheme_property,
                     use_creases_property, uv_smooth_property)
from .mesh_io import copy_materials, mesh_to_polymesh, polymesh_to_mesh

__all__ = ["Comparison", "Reference", "Surface", "compare_with_catmull_clark",
           "blender_reference", "blender_catmull_clark", "distance_stats",
           "point_surface_distances", "vertex_distances", "write_distance", "heat_colors",
           "heat_material", "show_attribute_colors", "OBJECT_OT_subdivision_schemes_compare",
           "PROPERTY", "DISTANCE_NAME", "MATERIAL_NAME"]

PROPERTY = "subdivision_schemes_comparison"     # JSON of Comparison.as_dict() on the result
DISTANCE_NAME = "cc_distance"
MATERIAL_NAME = "Subdivision Schemes Distance"
_TEMP_NAME = ".Subdivision Schemes Compare"

# The core's boundary and UV smoothing names -> the Subdivision Surface modifier's.
BOUNDARY = {"edge_only": "ALL", "edge_and_corner": "PRESERVE_CORNERS"}
UV_SMOOTH = {"none": "NONE", "preserve_corners": "PRESERVE_CORNERS",
             "preserve_corners_and_junctions": "PRESERVE_CORNERS_AND_JUNCTIONS",
             "preserve_corners_junctions_and_concave": "PRESERVE_CORNERS_JUNCTIONS_AND_CONCAVE",
             "preserve_boundaries": "PRESERVE_BOUNDARIES", "smooth_all": "SMOOTH_ALL"}


# ================================================================ the API
def compare_with_catmull_clark(cage, scheme, levels=2, *, boundary="edge_only",
                               use_creases=True, limit=False,
                               uv_smooth="preserve_boundaries", quality=3,
                               chordal_error=False, reference=None,
                               **scheme_options) -> Comparison:
    """Subdivide ``cage`` with ``scheme`` and with Blender's Catmull-Clark at the
    same levels, boundary, creases, UV smoothing and limit-surface setting
    (``limit``: both on their limit surfaces, else both their level-``levels``
    meshes; ``quality`` is Blender's for its limit surface) and measure both
    (``docs/comparison.md``).

    ``reference``: a ``blender_reference`` of this cage at these settings, made
    once and shared (the report); None makes one.  ``chordal_error=True``
    also evaluates Blender's limit surface at ``levels + 1`` to estimate how
    far the reference surface is from the limit surface.  The scheme runs
    first: a cage it refuses raises its ``schemes.SubdivisionError`` before
    Blender is touched."""
    cage = _own_polymesh(cage)
    levels = int(levels)
    if levels < 1:
        raise schemes.OptionError(f"levels must be 1 or more to compare, got {levels}")
    if uv_smooth not in UV_SMOOTH:
        raise schemes.OptionError(f"uv_smooth must be one of {tuple(UV_SMOOTH)}, "
                                  f"got {uv_smooth!r}")
    if boundary not in BOUNDARY:
        raise schemes.OptionError(f"boundary must be one of {tuple(BOUNDARY)}, got {boundary!r}")
    start = time.perf_counter()
    result = schemes.subdivide(cage, scheme, levels, boundary=boundary, limit=limit,
                               use_creases=use_creases, uv_smooth=uv_smooth, **scheme_options)
    scheme_time = time.perf_counter() - start
    blender = dict(boundary=boundary, use_creases=bool(use_creases), uv_smooth=uv_smooth,
                   quality=int(quality), limit=bool(limit))
    if reference is None:
        reference = blender_reference(cage, levels, **blender)
    elif (reference.levels, reference.settings) != (levels, blender):
        raise ValueError(f"the reference is level {reference.levels} with {reference.settings}, "
                         f"not level {levels} with {blender}")
    forward = vertex_distances(result, reference.surface)
    backward = vertex_distances(reference.mesh, Surface(result))
    chordal = None
    if chordal_error:
        finer, _ = blender_catmull_clark(cage, levels + 1, **dict(blender, limit=True))
        chordal = distances.summarize(vertex_distances(finer, reference.surface))
    return measure(cage, scheme, levels, result, reference.mesh, forward, backward,
                   times={"scheme": scheme_time, "catmull_clark": reference.seconds},
                   settings={"boundary": boundary, "use_creases": bool(use_creases),
                             "limit": bool(limit), "uv_smooth": uv_smooth,
                             "quality": int(quality), "options": dict(scheme_options)},
                   chordal_error=chordal, known=reference.figures)


class Reference:
    """Blender's side of comparisons at one level and settings: its result
    (``mesh``), the seconds it took, its surface (``Surface``) and its
    ``mesh_figures`` with the cage's, all made once."""

    def __init__(self, cage, levels, settings, mesh, seconds):
        self.levels, self.settings = levels, settings
        self.mesh, self.seconds = mesh, seconds
        self.surface = Surface(mesh)
        self.figures = {"cage": mesh_figures(cage), "catmull_clark": mesh_figures(mesh)}


def blender_reference(cage, levels, *, boundary="edge_only", use_creases=True,
                      uv_smooth="preserve_boundaries", quality=3, limit=False):
    """The ``Reference`` of ``cage``: Blender's Catmull-Clark at these settings."""
    cage = _own_polymesh(cage)
    settings = dict(boundary=boundary, use_creases=bool(use_creases), uv_smooth=uv_smooth,
                    quality=int(quality), limit=bool(limit))
    mesh, seconds = blender_catmull_clark(cage, int(levels), **settings)
    return Reference(cage, int(levels), settings, mesh, seconds)


def _own_polymesh(mesh):
    """``mesh`` as this add-on's ``schemes.PolyMesh``: a PolyMesh of the
    top-level ``schemes`` package (scripts and tests run from the repository
    root) is the same data under another class, and is re-wrapped."""
    if isinstance(mesh, schemes.PolyMesh):
        return mesh
    fields = ("uv_maps", "point_attributes", "corner_attributes", "face_attributes",
              "edge_attributes", "metadata")
    return schemes.PolyMesh(mesh.positions, mesh.face_offsets, mesh.corner_verts,
                            edges=mesh.edges, corner_edges=mesh.corner_edges,
                            edge_creases=mesh.edge_creases, vertex_creases=mesh.vertex_creases,
                            **{name: getattr(mesh, name) for name in fields})


def blender_catmull_clark(cage, levels, *, boundary="edge_only", use_creases=True,
                          uv_smooth="preserve_boundaries", quality=3, limit=True):
    """(PolyMesh, seconds): Blender's Subdivision Surface (Catmull-Clark, Use
    Limit Surface = ``limit``) of ``cage`` on a temporary object linked to the current scene
    for the evaluation only.  The time covers ``evaluated_depsgraph_get`` and
    ``to_mesh`` (in background mode Blender defers the tessellation to
    ``to_mesh``).  The temporary object and its mesh are removed again, on
    errors too."""
    scene = bpy.context.scene
    mesh = polymesh_to_mesh(cage, name=_TEMP_NAME)
    obj = None
    try:
        obj = bpy.data.objects.new(_TEMP_NAME, mesh)
        bpy.context.evaluated_depsgraph_get()     # flush pending updates first
        scene.collection.objects.link(obj)
        mod = obj.modifiers.new("Catmull-Clark", 'SUBSURF')
        mod.subdivision_type = 'CATMULL_CLARK'
        mod.levels = mod.render_levels = int(levels)
        mod.boundary_smooth = BOUNDARY[boundary]
        mod.use_creases = bool(use_creases)
        mod.use_limit_surface = bool(limit)
        mod.quality = int(quality)
        mod.uv_smooth = UV_SMOOTH[uv_smooth]
        start = time.perf_counter()
        evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        out = evaluated.to_mesh()
        seconds = time.perf_counter() - start
        try:
            reference = mesh_to_polymesh(out)
        finally:
            evaluated.to_mesh_clear()
    finally:
        if obj is not None:
            bpy.data.objects.remove(obj)
        bpy.data.meshes.remove(mesh)
    return reference, seconds


# ================================================================ distances
def distance_stats(points_mesh, surface_mesh, *, two_sided=True):
    """({"mean", "rms", "max", "hausdorff", ...}, (V,) per-vertex distances)
    from every vertex of ``points_mesh`` on a face to the surface of
    ``surface_mesh`` (both PolyMeshes; NaN at vertices on no face).
    ``hausdorff`` is two-sided (also the largest distance from
    ``surface_mesh``'s vertices to ``points_mesh``'s surface; those are
    summarised under "reverse"); with ``two_sided=False`` it is None."""
    forward = vertex_distances(points_mesh, Surface(surface_mesh))
    if not two_sided:
        return {**distances.summarize(forward), "hausdorff": None}, forward
    backward = vertex_distances(surface_mesh, Surface(points_mesh))
    return distances.two_sided(forward, backward), forward


class Surface:
    """The surface of a PolyMesh for nearest-point queries: its
    ``schemes.metrics.triangulation`` (quads and n-gons split around their
    centre) in a ``mathutils.bvhtree``, built once."""

    def __init__(self, mesh):
        self.positions, self.triangles, _ = schemes.metrics.triangulation(mesh)
        if len(self.triangles) == 0:
            raise schemes.GeometryError("the surface to measure distances to has no faces")
        self.tree = BVHTree.FromPolygons(self.positions.tolist(), self.triangles.tolist(),
                                         all_triangles=True, epsilon=0.0)

    def distances(self, points):
        """(N,) distance from each point to the nearest point of the surface:
        the BVH search (float32, about 7 us a point), then the exact distance
        to the found triangle in float64."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        find = self.tree.find_nearest
        nearest = np.fromiter((find(p)[2] for p in points.tolist()), dtype=np.int64,
                              count=len(points))
        return distances.distances_to_triangles(points, self.positions, self.triangles,
                                                nearest)


def point_surface_distances(points, surface_mesh):
    """(N,) distance from each point to the nearest point of ``surface_mesh``'s
    surface (``Surface``)."""
    return Surface(surface_mesh).distances(points)


def vertex_distances(mesh, surface):
    """(V,) distance from each vertex of ``mesh`` to ``surface`` (a
    ``Surface``); NaN at vertices on no face, which are not on ``mesh``'s
    surface (``distances.on_faces``)."""
    out = np.full(mesh.n_vertices, np.nan)
    used = distances.on_faces(mesh)
    out[used] = surface.distances(np.asarray(mesh.positions)[used])
    return out


# ================================================================ Blender side
def write_distance(mesh, distances, *, name=DISTANCE_NAME, maximum=None):
    """Write ``distances`` (one per vertex; NaN where not measured, at vertices
    on no face) on the Blender mesh as the FLOAT
    POINT attribute ``name`` and, through ``heat_colors``, as the FLOAT_COLOR
    POINT attribute ``name + "_color"``, made the active and the render
    (default) colour attribute.  Existing attributes of those names are
    replaced.  Returns the colour attribute."""
    distances = np.asarray(distances, dtype=np.float32).ravel()
    if len(distances) != len(mesh.vertices):
        raise ValueError(f"{len(distances)} distances for {len(mesh.vertices)} vertices")
    color_name = name + "_color"
    for existing in (name, color_name):
        attr = mesh.attributes.get(existing)
        if attr is not None:
            mesh.attributes.remove(attr)
    mesh.attributes.new(name, 'FLOAT', 'POINT').data.foreach_set("value", distances)
    colors = mesh.color_attributes.new(color_name, 'FLOAT_COLOR', 'POINT')
    colors.data.foreach_set("color", heat_colors(distances, maximum).ravel())
    colors = mesh.color_attributes[color_name]
    mesh.color_attributes.active_color = colors
    mesh.color_attributes.default_color_name = color_name
    mesh.update()
    return colors


def heat_material(name=MATERIAL_NAME, *, attribute=DISTANCE_NAME + "_color"):
    """A material that shows the colour attribute ``attribute`` (Attribute
    node -> Principled BSDF base colour) in Cycles and EEVEE; reused when a
    material of that name already shows that attribute."""
    material = bpy.data.materials.get(name)
    if material is not None and material.get("subdivision_schemes_heat") == attribute:
        return material
    material = bpy.data.materials.new(name)
    material["subdivision_schemes_heat"] = attribute
    tree = compat.node_tree(material)
    nodes, links = tree.nodes, tree.links
    nodes.clear()
    source = nodes.new("ShaderNodeAttribute")
    source.attribute_type = 'GEOMETRY'
    source.attribute_name = attribute
    source.location = (-400, 0)
    shader = nodes.new("ShaderNodeBsdfPrincipled")
    shader.inputs["Roughness"].default_value = 0.6
    output = nodes.new("ShaderNodeOutputMaterial")
    output.location = (300, 0)
    links.new(source.outputs["Color"], shader.inputs["Base Color"])
    links.new(shader.outputs["BSDF"], output.inputs["Surface"])
    material.diffuse_color = (0.8, 0.8, 0.8, 1.0)
    return material


def show_attribute_colors(context):
    """Solid shading with attribute colours in every 3D viewport of the
    context's screen; False (nothing done) without a screen."""
    if context.screen is None:
        return False
    done = False
    for area in context.screen.areas:
        for space in area.spaces:
            if space.type != 'VIEW_3D':
                continue
            shading = space.shading
            shading.type = 'SOLID'
            shading.color_type = 'VERTEX'      # shown as "Attribute": the active colour
            done = True
    return done


# ================================================================ the operator
class OBJECT_OT_subdivision_schemes_compare(bpy.types.Operator):
    """Subdivide the active mesh with a scheme and with Blender's Catmull-Clark side by side, and measure how far apart they are"""

    bl_idname = "object.subdivision_schemes_compare"
    bl_label = "Compare with Catmull-Clark"
    bl_options = {'REGISTER', 'UNDO'}

    scheme: scheme_property("Scheme to compare", default="loop")
    levels: levels_property("Subdivision steps of both", default=2)
    boundary: boundary_property("How open boundaries are smoothed (both)")
    use_creases: use_creases_property("Use the mesh's edge and vertex creases (both)")
    uv_smooth: uv_smooth_property("How UV maps are smoothed")
    quality: IntProperty(name="Quality", default=3, min=1, max=10,
                         description="Blender's limit-surface accuracy (its modifier's Quality; "
                                     "higher is exact at boundary corners and darts)")
    use_limit_surface: limit_surface_property("Place the vertices on the limit surface, the "
                                              "scheme's and Blender's alike")
    modifier: StringProperty(name="Modifier", options={'HIDDEN', 'SKIP_SAVE'},
                             description="Live modifier whose scheme options to use")

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return context.mode == 'OBJECT' and obj is not None and obj.type == 'MESH'

    def invoke(self, context, event):
        try:
            faces = schemes.predict_faces(mesh_to_polymesh(context.active_object.data, uv=False,
                                                           attributes=False),
                                          self.scheme, self.levels)
        except schemes.SubdivisionError:
            faces = 0        # execute reports it
        if faces > CONFIRM_FACES:
            return context.window_manager.invoke_confirm(
                self, event, title="Compare on a heavy mesh?",
                message=f"{scheme_label(self.scheme)} x{self.levels} makes {faces:,} faces "
                        f"(and Blender's Catmull-Clark about as many)",
                confirm_text="Compare")
        return self.execute(context)

    def _carrier(self, obj):
        """The live modifier ``self.modifier`` of ``obj``, or None."""
        mod = obj.modifiers.get(self.modifier) if self.modifier else None
        return mod if mod is not None and live_modifier.is_carrier(mod) else None

    def _cage(self, obj):
        """What the comparison subdivides: the geometry that reaches the live
        modifier ``self.modifier`` (after the modifiers above it), else the
        object's own mesh."""
        mod = self._carrier(obj)
        if mod is None:
            return mesh_to_polymesh(obj.data)
        return live_modifier.read_input(obj, mod, False)

    def _scheme_options(self, obj):
        """The options of the live modifier ``self.modifier`` when it runs this
        scheme; the scheme's defaults otherwise."""
        mod = self._carrier(obj)
        settings = live_modifier.settings_of(mod) if mod is not None else None
        if settings is None or settings.scheme != self.scheme:
            return {}
        return settings.scheme_options()

    def execute(self, context):
        cage_obj = context.active_object
        try:
            cage = self._cage(cage_obj)
            comparison = compare_with_catmull_clark(
                cage, self.scheme, self.levels, boundary=self.boundary,
                use_creases=self.use_creases, limit=self.use_limit_surface,
                uv_smooth=self.uv_smooth, quality=self.quality,
                **self._scheme_options(cage_obj))
        except schemes.SubdivisionError as err:
            self.report({'ERROR'}, f"{scheme_label(self.scheme)}: {err}")
            return {'CANCELLED'}
        made = []
        try:
            result_obj, reference_obj = self._build_objects(context, cage_obj, comparison, made)
        except BaseException:
            for obj in made:
                mesh = obj.data
                bpy.data.objects.remove(obj)
                if mesh.users == 0:
                    bpy.data.meshes.remove(mesh)
            raise
        result_obj[PROPERTY] = json.dumps(comparison.as_dict())
        show_attribute_colors(context)
        self.report({'INFO'}, comparison.summary())
        return {'FINISHED'}

    def _build_objects(self, context, cage_obj, comparison, made):
        label = scheme_label(comparison.scheme)
        names = (f"{cage_obj.name} {label} L{comparison.levels}",
                 f"{cage_obj.name} Catmull-Clark L{comparison.levels} (Blender)")
        collection = (cage_obj.users_collection[0] if cage_obj.users_collection
                      else context.scene.collection)
        width = cage_obj.dimensions.x or max(cage_obj.dimensions) or 1.0
        maximum = comparison.distance["hausdorff"] or None
        objects = []
        for k, (name, pm, per_vertex) in enumerate((
                (names[0], comparison.result, comparison.per_vertex_distance),
                (names[1], comparison.reference, comparison.reference_distance)), start=1):
            mesh = polymesh_to_mesh(pm, name=name)
            obj = bpy.data.objects.new(name, mesh)
            made.append(obj)
            collection.objects.link(obj)
            obj.matrix_world = Matrix.Translation((k * width, 0.0, 0.0)) @ cage_obj.matrix_world
            write_distance(mesh, per_vertex, maximum=maximum)
            objects.append(obj)
        result_obj, reference_obj = objects
        result_obj.data.materials.append(heat_material())
        copy_materials(cage_obj.data, reference_obj.data)
        return result_obj, reference_obj


classes = (OBJECT_OT_subdivision_schemes_compare,)
