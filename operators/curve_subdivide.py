# SPDX-License-Identifier: GPL-3.0-or-later
"""Object > Subdivide Curve (Subdivision Schemes): curve splines and wire meshes.

Each selected object is refined by ``schemes.subdivide_curve`` into a NEW
datablock; the objects are switched to their new data only after every
object succeeded, so on any error nothing changes (the pattern of
``object_subdivide.py``).  An old datablock that nothing uses any more is
removed and its name passed on; one still used elsewhere is kept.

Curve objects (``type == 'CURVE'``): the new curve is a copy of the old one
(bevel, extrude, materials and other settings kept) whose splines are
replaced by POLY splines, one per old spline, in order, with the old
``use_cyclic_u`` as ``closed``, and the old ``material_index`` and
``use_smooth``.  What is refined, as columns x, y, z, radius, tilt:

* POLY and NURBS splines: their control points (a NURBS point's weight is
  dropped: the new points have w = 1);
* BEZIER splines: the anchor points only (``bezier_points[i].co``); the
  handles are ignored, so the result follows the anchors' control polygon,
  not the drawn Bezier curve.

Radii are clamped at 0 afterwards (the 4-point rule can overshoot).  A spline
too short to refine (1 point, or cyclic with 2) is copied as it is.  Curves
with shape keys are refused.

Mesh objects must be wire meshes: edges only, no faces, no vertex with more
than 2 edges.  The edges are split into chains (``edge_chains`` of the core:
open chains and closed loops), each chain is refined, and the new mesh holds
the refined chains (open chains first, then loops) followed by the loose
vertices, joined by edges.  Only positions are carried (no other
attributes, vertex groups or shape keys); materials are kept.
"""

import bpy
import numpy as np
from bpy.props import EnumProperty, FloatProperty

from .. import schemes
from ..pipeline.labels import curve_scheme_label
from . import core_names
from .common import levels_property
from .mesh_io import copy_materials

F32 = np.float32
I32 = np.int32

_DESCRIPTIONS = {
    "linear": "Insert edge midpoints (kernel [1, 2, 1]/2)",
    "chaikin": "Corner cutting; converges to the quadratic B-spline (kernel [1, 3, 3, 1]/4)",
    "cubic_bspline": "Converges to the cubic B-spline (kernel [1, 4, 6, 4, 1]/8)",
    "four_point": "Interpolating 4-point scheme (Dyn-Levin-Gregory), keeps the points",
}


# Built once at import time: Blender keeps references to static enum strings.
CURVE_SCHEME_ITEMS = tuple(
    (name, curve_scheme_label(name), _DESCRIPTIONS.get(name, curve_scheme_label(name)))
    for name in schemes.CURVE_SCHEMES
)


# ------------------------------------------------------------------ reading
def spline_columns(spline):
    """(n, 5) float64 array x, y, z, radius, tilt of a spline's control points."""
    if spline.type == 'BEZIER':
        points, width = spline.bezier_points, 3
    else:
        points, width = spline.points, 4
    n = len(points)
    co = np.empty(n * width, F32)
    radius = np.empty(n, F32)
    tilt = np.empty(n, F32)
    points.foreach_get("co", co)
    points.foreach_get("radius", radius)
    points.foreach_get("tilt", tilt)
    co = co.reshape(n, width)[:, :3]
    return np.column_stack([co, radius, tilt]).astype(np.float64)


def _refinable(n, closed):
    return n >= (3 if closed else 2)


def _check_budget(counts, what):
    total = sum(counts)
    budget = core_names.get_point_budget()
    if total > budget:
        raise schemes.BudgetError(f"{what} would get {total:,} points, over the point "
                                  f"budget of {budget:,}; lower the levels")


def _subdivide(columns, closed, settings, where):
    try:
        return schemes.subdivide_curve(columns, settings["scheme"], settings["levels"],
                                       closed=closed, tension=settings["tension"])
    except schemes.SubdivisionError as err:
        raise type(err)(f"{where}: {err}") from err


# ------------------------------------------------------------------ curves
def subdivided_curve(curve, settings):
    """A new Curve datablock: ``curve`` with every spline refined (see module doc)."""
    if curve.shape_keys is not None:
        raise schemes.TopologyError(f"curve '{curve.name}' has shape keys, which "
                                    f"Subdivide Curve cannot carry; remove them first")
    splines = [(spline, spline_columns(spline), bool(spline.use_cyclic_u))
               for spline in curve.splines]
    _check_budget([core_names.curve_point_count(len(c), settings["levels"], closed=closed,
                                                scheme=settings["scheme"])
                   if _refinable(len(c), closed) else len(c)
                   for _, c, closed in splines], f"curve '{curve.name}'")
    results = []
    for index, (spline, columns, closed) in enumerate(splines):
        if _refinable(len(columns), closed):
            columns = _subdivide(columns, closed, settings,
                                 f"curve '{curve.name}', spline {index}")
        results.append((spline.material_index, spline.use_smooth, closed, columns))

    new = curve.copy()
    try:
        new.splines.clear()
        for material_index, use_smooth, closed, columns in results:
            _write_poly_spline(new, columns, closed, material_index, use_smooth)
    except BaseException:
        bpy.data.curves.remove(new)
        raise
    return new


def _write_poly_spline(curve, columns, closed, material_index, use_smooth):
    n = len(columns)
    spline = curve.splines.new('POLY')
    if n > 1:
        spline.points.add(n - 1)
    co = np.ones((n, 4), F32)
    co[:, :3] = columns[:, :3]
    spline.points.foreach_set("co", np.ascontiguousarray(co).ravel())
    spline.points.foreach_set("radius", np.ascontiguousarray(np.maximum(columns[:, 3], 0),
                                                            dtype=F32))
    spline.points.foreach_set("tilt", np.ascontiguousarray(columns[:, 4], dtype=F32))
    spline.use_cyclic_u = closed
    spline.material_index = material_index
    spline.use_smooth = use_smooth
    return spline


# ------------------------------------------------------------------ wire meshes
def subdivided_wire_mesh(mesh, settings):
    """A new Mesh datablock: the refined edge chains of a wire mesh."""
    if len(mesh.polygons):
        raise schemes.TopologyError(
            f"mesh '{mesh.name}' has {len(mesh.polygons)} face(s); Subdivide Curve takes "
            f"wire meshes (edges only); use Subdivide (Subdivision Schemes) for surfaces")
    nv, ne = len(mesh.vertices), len(mesh.edges)
    if ne == 0:
        raise schemes.TopologyError(f"mesh '{mesh.name}' has no edges to subdivide")
    positions = np.empty(nv * 3, F32)
    mesh.vertices.foreach_get("co", positions)
    positions = positions.reshape(nv, 3).astype(np.float64)
    edges = np.empty(ne * 2, I32)
    mesh.edges.foreach_get("vertices", edges)
    try:
        chains, loose = core_names.edge_chains(edges.reshape(ne, 2), nv)
    except schemes.SubdivisionError as err:
        raise type(err)(f"mesh '{mesh.name}': {err}") from err
    levels, scheme = settings["levels"], settings["scheme"]
    _check_budget([core_names.curve_point_count(len(c), levels, closed=closed, scheme=scheme)
                   for c, closed in chains] + [len(loose)], f"mesh '{mesh.name}'")

    blocks, edge_blocks, offset = [], [], 0
    for number, (chain, closed) in enumerate(chains):
        points = _subdivide(positions[chain], closed, settings,
                            f"mesh '{mesh.name}', chain {number} (from vertex {chain[0]})")
        m = len(points)
        index = offset + np.arange(m)
        pairs = np.stack([index[:-1], index[1:]], axis=1)
        if closed:
            pairs = np.concatenate([pairs, [[index[-1], index[0]]]])
        blocks.append(points)
        edge_blocks.append(pairs)
        offset += m
    blocks.append(positions[loose])
    new_positions = np.concatenate(blocks)
    new_edges = np.concatenate(edge_blocks)

    new = bpy.data.meshes.new(mesh.name)
    try:
        new.vertices.add(len(new_positions))
        new.edges.add(len(new_edges))
        new.vertices.foreach_set("co", np.ascontiguousarray(new_positions, F32).ravel())
        new.edges.foreach_set("vertices", np.ascontiguousarray(new_edges, I32).ravel())
        new.update()
        copy_materials(mesh, new)
    except BaseException:
        bpy.data.meshes.remove(new)
        raise
    return new


# ------------------------------------------------------------------ operator
def _collection(data):
    return bpy.data.curves if isinstance(data, bpy.types.Curve) else bpy.data.meshes


class OBJECT_OT_subdivision_schemes_subdivide_curve(bpy.types.Operator):
    """Subdivide the selected curves and wire meshes with a curve subdivision scheme"""

    bl_idname = "object.subdivision_schemes_subdivide_curve"
    bl_label = "Subdivide Curve (Subdivision Schemes)"
    bl_options = {'REGISTER', 'UNDO'}

    scheme: EnumProperty(
        name="Scheme",
        description="Curve subdivision scheme",
        items=CURVE_SCHEME_ITEMS,
        default="cubic_bspline",
    )
    levels: levels_property("Number of subdivision steps (each doubles the points)")
    tension: FloatProperty(
        name="Tension",
        description="Tension w of the 4-point scheme (1/16 reproduces cubics; "
                    "smooth for 0 < w < 0.154)",
        default=1.0 / 16.0,
        min=0.0,
        max=0.25,
        step=0.5,
        precision=4,
    )

    @classmethod
    def poll(cls, context):
        return context.mode == 'OBJECT' and any(
            obj.type in {'CURVE', 'MESH'} for obj in context.selected_objects)

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "scheme")
        layout.prop(self, "levels")
        row = layout.row()
        row.active = self.scheme == "four_point"
        row.prop(self, "tension")

    def execute(self, context):
        objects = [obj for obj in context.selected_objects if obj.type in {'CURVE', 'MESH'}]
        settings = {"scheme": self.scheme, "levels": self.levels, "tension": self.tension}
        # Objects that share data share the result: refine each datablock once.
        new_data = {}  # old.as_pointer() -> (old, new)
        try:
            for obj in objects:
                old = obj.data
                if old.as_pointer() in new_data:
                    continue
                if obj.type == 'CURVE':
                    new = subdivided_curve(old, settings)
                else:
                    new = subdivided_wire_mesh(old, settings)
                new_data[old.as_pointer()] = (old, new)
        except schemes.SubdivisionError as err:
            self._discard(new_data)
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        except BaseException:
            self._discard(new_data)
            raise

        # Every object succeeded: swap, then drop the originals nobody uses.
        for obj in objects:
            obj.data = new_data[obj.data.as_pointer()][1]
        for old, new in new_data.values():
            if old.users == 0:
                name = old.name
                _collection(old).remove(old)
                new.name = name
        self.report({'INFO'}, f"{curve_scheme_label(self.scheme)} x{self.levels}: "
                              f"{len(new_data)} curve(s) / wire mesh(es)")
        return {'FINISHED'}

    @staticmethod
    def _discard(new_data):
        for old, new in new_data.values():
            _collection(new).remove(new)


classes = (OBJECT_OT_subdivision_schemes_subdivide_curve,)
