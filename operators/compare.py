# SPDX-License-Identifier: GPL-3.0-or-later
"""Compare any scheme with Blender's own Catmull-Clark.

``compare_with_catmull_clark(cage, scheme, levels, ...)`` subdivides a cage
(``PolyMesh``) with one of this project's schemes and with Blender's
Subdivision Surface modifier at the same settings, and measures both:

- **counts** (vertices, faces) of the cage and of both results;
- **times**: ours is ``schemes.subdivide``; Blender's is
  ``evaluated_depsgraph_get()`` + ``evaluated_get().to_mesh()`` on a
  temporary object (in background mode Blender defers the tessellation to
  ``to_mesh``, ``../shared/reference/blender-notes.md`` §5).  The temporary
  object and its mesh are removed again, on errors too;
- **distance** from the scheme's result to the Catmull-Clark *limit surface*
  (below), mean / RMS / largest over the result's vertices, and the
  two-sided Hausdorff distance (the larger of the largest distance from our
  vertices to Blender's surface and from Blender's vertices to ours);
- **area** and **volume** of cage and results, with the relative changes
  against the cage (volume ``None`` for open meshes: it is not defined);
- **smoothness**: dihedral-angle and discrete (angle-defect) Gaussian
  curvature statistics (``schemes/core/metrics.py``).

What "distance to the limit surface" means here.  Blender's modifier runs with
``use_limit_surface=True``: every vertex of its result lies on the
Catmull-Clark limit surface (as Blender's patches evaluate it, see below).
The reference *surface* is the polygonal mesh through those limit points at
the same level, each quad split into four triangles around its centre
(``schemes.metrics.triangulation``).  It is a
chordal approximation of the limit surface: points of the limit surface lie
up to the chordal error away from it.  ``chordal_error=True`` estimates that
error by evaluating Blender at ``levels + 1`` too (its vertices are more
points of the limit surface) and measuring their distance to the level-L
reference surface; distances of that size are at the resolution of the
reference.  Measured (largest / mean): Suzanne L1 1.8e-2 / 1.7e-3, L2
4.9e-3 / 4.3e-4, L3 1.3e-3 / 1.1e-4; the 12x8 torus L1 1.6e-2, L2 4.2e-3,
L3 1.1e-3 (about 4x less per level, h^2); a 100x100 torus at L2 5.3e-5.
Our catmull_clark with ``limit=True`` is 3e-7..1e-6 from Blender's, far
below.  Distances are *vertex-sampled*: from each result vertex to the
nearest point of the other surface (not the continuous Hausdorff distance
between the two piecewise-linear surfaces, whose maximum can fall inside a
face).

Blender's limit patches at its default quality 3 approximate the surface at
boundary corners with "All" boundaries (3.8e-3 off at a one-face corner),
at darts (3e-4) and at semi-sharp creases (4e-4); quality 10 converges to the
exact limit at corners and darts but not at semi-sharp creases (README
"Correctness notes").  There the reference itself is off by that much.

Nearest points: ``mathutils.bvhtree.BVHTree`` over those triangles, one
``find_nearest`` per point (O(N log M)); the BVH works in float32, so the
distance to the triangle it returns is then recomputed in float64 with
NumPy (closest point on a triangle, Ericson, *Real-Time Collision
Detection* 5.1.5): identical meshes give exactly 0 and a known offset gives
that offset to 1e-15.  Cost (bpy 5.0.1, 2 cores): 160k points against 640k
triangles (a 100x100 torus at L2) 1.0 s to build the tree, 1.15 s to query
(7 us a point, so 100k points about 0.7 s); a whole comparison there, both
directions, 7 s.

``write_distance`` puts the per-vertex distance on a Blender mesh (FLOAT
POINT attribute plus a colour ramp as the active FLOAT_COLOR attribute);
``heat_material`` shows that colour in Cycles and EEVEE; the operator
``OBJECT_OT_subdivision_schemes_compare`` does all of it for the active
object.
"""

import json
import math
import time
from dataclasses import dataclass, field

import numpy as np

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty
from mathutils import Matrix
from mathutils.bvhtree import BVHTree

from .. import schemes
from ..schemes import metrics
from .mesh_io import mesh_to_polymesh, polymesh_to_mesh
from .object_subdivide import (BOUNDARY_ITEMS, CONFIRM_FACES, SCHEME_ITEMS, UV_SMOOTH_ITEMS,
                               scheme_label)

__all__ = ["Comparison", "compare_with_catmull_clark", "blender_catmull_clark",
           "distance_stats", "point_surface_distances", "write_distance", "heat_colors",
           "heat_material", "show_attribute_colors", "OBJECT_OT_subdivision_schemes_compare",
           "PROPERTY", "DISTANCE_NAME", "MATERIAL_NAME"]

PROPERTY = "subdivision_schemes_comparison"     # JSON of Comparison.as_dict() on the result
DISTANCE_NAME = "cc_distance"
MATERIAL_NAME = "Subdivision Schemes Distance"
_TEMP_NAME = ".Subdivision Schemes Compare"

BOUNDARY = {"edge_only": "ALL", "edge_and_corner": "PRESERVE_CORNERS"}
UV_SMOOTH = {"none": "NONE", "preserve_corners": "PRESERVE_CORNERS",
             "preserve_corners_and_junctions": "PRESERVE_CORNERS_AND_JUNCTIONS",
             "preserve_corners_junctions_and_concave": "PRESERVE_CORNERS_JUNCTIONS_AND_CONCAVE",
             "preserve_boundaries": "PRESERVE_BOUNDARIES", "smooth_all": "SMOOTH_ALL"}


# ================================================================ the result
@dataclass
class Comparison:
    """Figures of one scheme against Blender's Catmull-Clark (module docstring).

    ``reference_distance`` (Blender's vertices -> the scheme's surface),
    ``settings`` and ``chordal_error`` are additions to the agreed fields;
    ``as_dict`` includes the last two."""
    scheme: str
    levels: int
    counts: dict
    times: dict
    distance: dict
    per_vertex_distance: np.ndarray
    area: dict
    volume: dict
    smoothness: dict
    result: "schemes.PolyMesh"
    reference: "schemes.PolyMesh"
    reference_distance: np.ndarray = None
    settings: dict = field(default_factory=dict)
    chordal_error: dict = None

    def as_dict(self) -> dict:
        """Everything but arrays and meshes, JSON-serialisable (NaN -> None)."""
        return _jsonable({
            "scheme": self.scheme, "levels": self.levels, "settings": self.settings,
            "counts": self.counts, "times": self.times, "distance": self.distance,
            "area": self.area, "volume": self.volume, "smoothness": self.smoothness,
            "chordal_error": self.chordal_error,
        })

    def summary(self) -> str:
        """One line for a report."""
        d, a, v = self.distance, self.area, self.volume
        area = "" if a["scheme_change"] is None else f"; area {a['scheme_change']:+.2%}"
        volume = "" if v["scheme_change"] is None else f", volume {v['scheme_change']:+.2%}"
        return (f"{scheme_label(self.scheme)} L{self.levels} vs Blender Catmull-Clark: "
                f"Hausdorff {d['hausdorff']:.3g}, mean {d['mean']:.3g}, RMS {d['rms']:.3g}; "
                f"faces {self.counts['scheme'][1]:,} / {self.counts['catmull_clark'][1]:,}; "
                f"{area}{volume}; "
                f"{self.times['scheme'] * 1e3:.0f} ms / {self.times['catmull_clark'] * 1e3:.0f} ms")


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    raise TypeError(f"cannot store {type(value).__name__} in a comparison")


# ================================================================ the API
def compare_with_catmull_clark(cage, scheme, levels=2, *, boundary="edge_only",
                               use_creases=True, limit=False,
                               uv_smooth="preserve_boundaries", quality=3,
                               chordal_error=False, **scheme_options) -> Comparison:
    """Subdivide ``cage`` with ``scheme`` and with Blender's Catmull-Clark (limit
    surface on, ``quality`` as given) and measure both (module docstring).

    ``limit`` applies to the scheme only (Blender's result is always on its
    limit surface).  ``chordal_error=True`` also evaluates Blender at
    ``levels + 1`` to estimate how far the level-``levels`` reference surface
    is from the limit surface.  The scheme runs first: a cage it refuses
    raises its ``schemes.SubdivisionError`` before Blender is touched."""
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
    blender = dict(boundary=boundary, use_creases=use_creases, uv_smooth=uv_smooth,
                   quality=quality)
    reference, cc_time = blender_catmull_clark(cage, levels, **blender)

    distance, forward, backward = _distances(result, reference)
    chordal = None
    if chordal_error:
        finer, _ = blender_catmull_clark(cage, levels + 1, **blender)
        chordal = _summary(point_surface_distances(finer.positions, reference))

    meshes = {"cage": cage, "scheme": result, "catmull_clark": reference}
    area = {k: metrics.surface_area(m) for k, m in meshes.items()}
    volume = {k: metrics.signed_volume(m) for k, m in meshes.items()}
    for name in ("scheme", "catmull_clark"):
        area[name + "_change"] = _relative(area[name], area["cage"])
        volume[name + "_change"] = _relative(volume[name], volume["cage"])
    return Comparison(
        scheme=schemes.catalog.get_scheme(scheme).name, levels=levels,
        counts={k: (m.n_vertices, m.n_faces) for k, m in meshes.items()},
        times={"scheme": scheme_time, "catmull_clark": cc_time},
        distance=distance, per_vertex_distance=forward,
        area=area, volume=volume,
        smoothness={"scheme": metrics.smoothness(result),
                    "catmull_clark": metrics.smoothness(reference)},
        result=result, reference=reference, reference_distance=backward,
        settings={"boundary": boundary, "use_creases": bool(use_creases), "limit": bool(limit),
                  "uv_smooth": uv_smooth, "quality": int(quality),
                  "options": dict(scheme_options)},
        chordal_error=chordal)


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


def _relative(value, base):
    if value is None or base is None or base == 0:
        return None
    return (value - base) / abs(base)


def blender_catmull_clark(cage, levels, *, boundary="edge_only", use_creases=True,
                          uv_smooth="preserve_boundaries", quality=3):
    """(PolyMesh, seconds): Blender's Subdivision Surface (Catmull-Clark, limit
    surface on) of ``cage`` on a temporary object linked to the current scene
    for the evaluation only.  The time covers ``evaluated_depsgraph_get`` and
    ``to_mesh``."""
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
        mod.use_limit_surface = True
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
    """({"mean", "rms", "max", "hausdorff"}, (V,) per-vertex distances) from
    every vertex of ``points_mesh`` to the surface of ``surface_mesh`` (both
    PolyMeshes).  ``hausdorff`` is two-sided (also the largest distance from
    ``surface_mesh``'s vertices to ``points_mesh``'s surface; those are
    summarised under "reverse"); with ``two_sided=False`` it is None."""
    if two_sided:
        stats, forward, _ = _distances(points_mesh, surface_mesh)
        return stats, forward
    forward = point_surface_distances(points_mesh.positions, surface_mesh)
    return {**_summary(forward), "hausdorff": None}, forward


def _distances(points_mesh, surface_mesh):
    forward = point_surface_distances(points_mesh.positions, surface_mesh)
    backward = point_surface_distances(surface_mesh.positions, points_mesh)
    stats = _summary(forward)
    stats["hausdorff"] = max(stats["max"], float(backward.max(initial=0.0)))
    stats["reverse"] = _summary(backward)
    return stats, forward, backward


def _summary(values):
    if len(values) == 0:
        return {"mean": 0.0, "rms": 0.0, "max": 0.0}
    return {"mean": float(values.mean()), "rms": float(np.sqrt(np.mean(values ** 2))),
            "max": float(values.max())}


def point_surface_distances(points, surface_mesh):
    """(N,) distance from each point to the nearest point of ``surface_mesh``
    (``metrics.triangulation`` of its faces): BVH search (float32), then the exact
    distance to the found triangle in float64."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    positions, triangles, _ = metrics.triangulation(surface_mesh)
    if len(triangles) == 0:
        raise schemes.GeometryError("the surface to measure distances to has no faces")
    tree = BVHTree.FromPolygons(positions.tolist(), triangles.tolist(),
                                all_triangles=True, epsilon=0.0)
    find = tree.find_nearest
    nearest = np.fromiter((find(p)[2] for p in points.tolist()), dtype=np.int64,
                          count=len(points))
    tri = triangles[nearest]
    return _point_triangle_distance(points, positions[tri[:, 0]], positions[tri[:, 1]],
                                    positions[tri[:, 2]])


def _dot(u, v):
    return np.einsum("ij,ij->i", u, v)


def _point_triangle_distance(p, a, b, c):
    """(N,) distance from p[i] to triangle (a[i], b[i], c[i]), float64,
    by the closest-point regions of Ericson 5.1.5."""
    ab, ac, ap, bp, cp = b - a, c - a, p - a, p - b, p - c
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        closest = a + ab * (vb / denom)[:, None] + ac * (vc / denom)[:, None]   # inside
        regions = (   # highest priority last, so that it wins
            (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
            (vb <= 0) & (d2 >= 0) & (d6 <= 0),
            (d6 >= 0) & (d5 <= d6),
            (vc <= 0) & (d1 >= 0) & (d3 <= 0),
            (d3 >= 0) & (d4 <= d3),
            (d1 <= 0) & (d2 <= 0))
        values = (
            b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None],
            a + ac * (d2 / (d2 - d6))[:, None],
            c,
            a + ab * (d1 / (d1 - d3))[:, None],
            b,
            a)
        for where, value in zip(regions, values):
            closest = np.where(where[:, None], value, closest)
    distance = np.linalg.norm(p - closest, axis=1)
    bad = ~np.isfinite(distance)            # degenerate triangles: nearest corner
    if bad.any():
        corners = np.stack([a[bad], b[bad], c[bad]], 1)
        distance[bad] = np.linalg.norm(corners - p[bad][:, None], axis=2).min(1)
    return distance


# ================================================================ Blender side
_RAMP = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def heat_colors(values, maximum=None):
    """(N, 4) float32 linear RGBA: blue -> green -> yellow -> red over
    0 .. ``maximum`` (default the largest value; everything blue when that
    is 0), interpolated in sRGB and converted to scene-linear as Blender's
    FLOAT_COLOR attributes hold colour."""
    values = np.asarray(values, dtype=np.float64)
    if maximum is None:
        maximum = float(values.max(initial=0.0))
    t = np.clip(np.nan_to_num(values / maximum if maximum > 0 else values * 0.0), 0.0, 1.0)
    x = t * (len(_RAMP) - 1)
    low = np.minimum(x.astype(np.int64), len(_RAMP) - 2)
    w = (x - low)[:, None]
    srgb = _RAMP[low] * (1 - w) + _RAMP[low + 1] * w
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    return np.concatenate([linear, np.ones((len(t), 1))], axis=1).astype(np.float32)


def write_distance(mesh, distances, *, name=DISTANCE_NAME, maximum=None):
    """Write ``distances`` (one per vertex) on the Blender mesh as the FLOAT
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
    if hasattr(mesh.color_attributes, "default_color_name"):
        mesh.color_attributes.default_color_name = color_name
    else:    # pragma: no cover - older Blender
        mesh.color_attributes.render_color_index = mesh.color_attributes.active_color_index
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
    if material.node_tree is None:           # Blender 4.x; always a tree in 5.0
        material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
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
    context's screen; False (nothing done) without a screen (headless)."""
    screen = getattr(context, "screen", None)
    if screen is None:
        return False
    done = False
    for area in screen.areas:
        for space in area.spaces:
            if space.type != 'VIEW_3D':
                continue
            shading = space.shading
            shading.type = 'SOLID'
            names = shading.bl_rna.properties["color_type"].enum_items.keys()
            shading.color_type = 'ATTRIBUTE' if 'ATTRIBUTE' in names else 'VERTEX'
            done = True
    return done


# ================================================================ the operator
class OBJECT_OT_subdivision_schemes_compare(bpy.types.Operator):
    """Subdivide the active mesh with a scheme and with Blender's Catmull-Clark side by side, and measure how far apart they are"""

    bl_idname = "object.subdivision_schemes_compare"
    bl_label = "Compare with Catmull-Clark"
    bl_options = {'REGISTER', 'UNDO'}

    scheme: EnumProperty(name="Scheme", description="Scheme to compare", items=SCHEME_ITEMS,
                         default="loop" if "loop" in schemes.SCHEMES else schemes.SCHEMES[0])
    levels: IntProperty(name="Levels", description="Subdivision steps of both", default=2,
                        min=1, max=6)
    boundary: EnumProperty(name="Boundary Smooth", items=BOUNDARY_ITEMS, default="edge_only",
                           description="How open boundaries are smoothed (both)")
    use_creases: BoolProperty(name="Use Creases", default=True,
                              description="Use the mesh's edge and vertex creases (both)")
    uv_smooth: EnumProperty(name="UV Smooth", items=UV_SMOOTH_ITEMS,
                            default="preserve_boundaries", description="How UV maps are smoothed")
    quality: IntProperty(name="Quality", default=3, min=1, max=10,
                         description="Blender's limit-surface accuracy (its modifier's Quality; "
                                     "higher is exact at boundary corners and darts)")
    use_limit_surface: BoolProperty(name="Use Limit Surface", default=False,
                                    description="Place the scheme's vertices on its limit "
                                                "surface (Blender's are always on theirs)")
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

    def _scheme_options(self, obj):
        """The options of the live modifier ``self.modifier`` when it runs this
        scheme; the scheme's defaults otherwise."""
        if not self.modifier:
            return {}
        from . import live_modifier as live
        mod = obj.modifiers.get(self.modifier)
        settings = live.settings_of(mod) if mod is not None and live.is_carrier(mod) else None
        if settings is None or settings.scheme != self.scheme:
            return {}
        return live.scheme_options(settings)

    def execute(self, context):
        cage_obj = context.active_object
        try:
            cage = mesh_to_polymesh(cage_obj.data)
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
        for k, (name, pm, distances) in enumerate((
                (names[0], comparison.result, comparison.per_vertex_distance),
                (names[1], comparison.reference, comparison.reference_distance)), start=1):
            mesh = polymesh_to_mesh(pm, name=name)
            obj = bpy.data.objects.new(name, mesh)
            made.append(obj)
            collection.objects.link(obj)
            obj.matrix_world = Matrix.Translation((k * width, 0.0, 0.0)) @ cage_obj.matrix_world
            write_distance(mesh, distances, maximum=maximum)
            objects.append(obj)
        result_obj, reference_obj = objects
        result_obj.data.materials.append(heat_material())
        for material in cage_obj.data.materials:
            reference_obj.data.materials.append(material)
        return result_obj, reference_obj
