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
neither are shape keys.

Vertex groups (deform weights) are not attributes in Blender (4.2 to 5.0:
``mesh.attributes`` does not list them; their names live on the Mesh since
3.0, reached through ``Object.vertex_groups``). They are read only when an
object is given (``vertex_groups=obj``) and become float64 point attributes
named ``VERTEX_GROUP_PREFIX + name`` in group order, with NaN where the vertex
is not in the group (a member of weight 0 holds 0.0). The dot prefix keeps
them out of the generic attributes written back; ``polymesh_to_mesh(...,
vertex_groups=True)`` writes them as vertex groups again. How a subdivision
carries them (linearly, membership as Blender's modifier) is in
``schemes/refiner/carry.py``.

Cost at 100k vertices, two groups, 60% membership (bpy 5.0.1 / 4.2):
reading is a Python loop over ``mesh.vertices[i].groups``, about 100 / 55 ms
(there is no bulk API); writing uses ``geometry.attribute_convert`` (a float
attribute becomes a vertex group in C), about 10 ms per group, with one
``VertexGroup.add`` call for the members of weight 0, which that operator
skips; the fallback is ``VertexGroup.add`` per vertex or per distinct weight
(about 110 ms for random weights).
"""

import numpy as np

import bpy

# Inside Blender this module is ``<addon>.operators.mesh_io`` and ``..schemes``
# is the sibling package. Tests and bench scripts run from the repository root
# import it with ``operators`` as a top-level package (or load the file alone),
# so the relative import has no parent package and raises ImportError; the
# top-level ``schemes`` package on sys.path is then the same code.
try:
    from ..schemes.core.errors import GeometryError, TopologyError
    from ..schemes.core.mesh import PolyMesh, next_corner
except ImportError:
    from schemes.core.errors import GeometryError, TopologyError
    from schemes.core.mesh import PolyMesh, next_corner

__all__ = ["mesh_to_polymesh", "bmesh_to_polymesh", "polymesh_to_mesh",
           "read_vertex_groups", "write_vertex_groups", "vertex_groups_of",
           "write_custom_normals", "VERTEX_GROUP_PREFIX"]

F32 = np.float32
I32 = np.int32
F64 = np.float64
I64 = np.int64

SEAM = "uv_seam"                       # the PolyMesh edge attribute name
_SEAM_NAMES = ("uv_seam", ".uv_seam")  # Blender 5.0, Blender 4.x

# Blender data type -> (property for foreach_get/set, components, buffer dtype,
# dtype inside the PolyMesh). INT8 stays int8 so it is written back as INT8.
ATTRIBUTE_TYPES = {   # data type -> (foreach property, width, buffer dtype, stored dtype)
    "FLOAT": ("value", 1, F32, F64),
    "INT": ("value", 1, I32, I64),
    "INT8": ("value", 1, np.int8, np.int8),
    "BOOLEAN": ("value", 1, np.bool_, np.bool_),
    "FLOAT2": ("vector", 2, F32, F64),
    "FLOAT_VECTOR": ("vector", 3, F32, F64),
    "FLOAT_COLOR": ("color", 4, F32, F64),
    "INT32_2D": ("value", 2, I32, I64),
}

# Names read into dedicated PolyMesh fields, never as generic attributes.
_HANDLED = {"position", "crease_edge", "crease_vert", "material_index",
            "sharp_face", "sharp_edge", *_SEAM_NAMES}

# Vertex group ``name`` is the point attribute VERTEX_GROUP_PREFIX + name.
VERTEX_GROUP_PREFIX = ".vertex_group:"

_DOMAIN_FIELDS = (("POINT", "point_attributes"), ("CORNER", "corner_attributes"),
                  ("FACE", "face_attributes"), ("EDGE", "edge_attributes"))


# ========================================================== Mesh -> PolyMesh
def mesh_to_polymesh(mesh, *, uv=True, attributes=True, vertex_groups=None) -> PolyMesh:
    """Read a ``bpy.types.Mesh`` (object mode) into a ``PolyMesh``.

    Always read: positions, faces, edges, corner edges, edge and vertex creases
    (zero where the attributes are absent), ``material_index`` and
    ``sharp_face`` as face attributes (0 / False where absent), ``sharp_edge``
    and ``uv_seam`` as edge attributes (False where absent).
    ``uv=True`` reads every UV map into ``uv_maps``; ``attributes=True`` reads
    every other non-internal FLOAT, INT, INT8, BOOLEAN, FLOAT2, FLOAT_VECTOR,
    FLOAT_COLOR or INT32_2D attribute of the point, corner, face and edge
    domains (other types are skipped). ``vertex_groups=obj`` (an Object whose
    groups are the mesh's, normally the object using it) also reads the
    vertex groups (see ``read_vertex_groups``) as point attributes
    ``VERTEX_GROUP_PREFIX + name``.

    Loose edges (edges that belong to no face) are dropped, with their creases
    and edge attributes; the remaining edges keep their relative order. Loose
    vertices are kept. The mesh is not modified. Bad data raises the
    ``schemes`` error that ``PolyMesh`` validation gives.
    """
    if mesh.is_editmode:
        raise RuntimeError(
            f"mesh {mesh.name!r} is in edit mode; use "
            f"bmesh_to_polymesh(bmesh.from_edit_mesh(mesh)) or call "
            f"object.update_from_editmode() first")
    attrs = mesh.attributes
    nv, ne = len(mesh.vertices), len(mesh.edges)
    nf, nc = len(mesh.polygons), len(mesh.loops)

    # A mesh without vertices has no ``position`` attribute at all.
    positions = _get_attr_or(attrs, "position", "vector", nv * 3, F32,
                             mesh.vertices, "co").reshape(nv, 3)
    face_offsets = np.empty(nf + 1, dtype=I64)
    starts = np.empty(nf, dtype=I32)
    mesh.polygons.foreach_get("loop_start", starts)
    face_offsets[:-1] = starts
    face_offsets[-1] = nc

    corner_verts = _get_attr_or(attrs, ".corner_vert", "value", nc, I32,
                                mesh.loops, "vertex_index")
    edges = _get_attr_or(attrs, ".edge_verts", "value", ne * 2, I32,
                         mesh.edges, "vertices").reshape(ne, 2)
    corner_edges = _get_attr_or(attrs, ".corner_edge", "value", nc, I32,
                                mesh.loops, "edge_index")

    edge_creases = _get_optional(attrs, "crease_edge", "EDGE", "value", ne, F32)
    vertex_creases = _get_optional(attrs, "crease_vert", "POINT", "value", nv, F32)

    uv_maps = {}
    if uv:
        for layer in mesh.uv_layers:
            attr = attrs.get(layer.name)
            if attr is not None and attr.data_type == "FLOAT2" and attr.domain == "CORNER":
                values = _get(attr, "vector", nc * 2, F32)
            else:  # an older layout: the UV data only reachable through the layer
                values = np.empty(nc * 2, dtype=F32)
                layer.uv.foreach_get("vector", values)
            uv_maps[layer.name] = values.astype(F64).reshape(nc, 2)

    seam_attr = next((attrs.get(n) for n in _SEAM_NAMES if attrs.get(n) is not None), None)
    face_attributes = {
        "material_index": _get_optional(attrs, "material_index", "FACE", "value",
                                        nf, I32),
        "sharp_face": _get_optional(attrs, "sharp_face", "FACE", "value", nf, np.bool_),
    }
    edge_attributes = {
        "sharp_edge": _get_optional(attrs, "sharp_edge", "EDGE", "value", ne, np.bool_),
        SEAM: (_get(seam_attr, "value", ne, np.bool_) if seam_attr is not None
               and seam_attr.domain == "EDGE" else np.zeros(ne, dtype=np.bool_)),
    }
    point_attributes, corner_attributes = {}, {}
    if attributes:
        by_domain = {"POINT": point_attributes, "CORNER": corner_attributes,
                     "FACE": face_attributes, "EDGE": edge_attributes}
        sizes = {"POINT": nv, "CORNER": nc, "FACE": nf, "EDGE": ne}
        skip = _HANDLED | set(mesh.uv_layers.keys())
        for attr in attrs:
            name = attr.name
            if (name.startswith(".") or name in skip or attr.domain not in by_domain
                    or attr.data_type not in ATTRIBUTE_TYPES):
                continue
            prop, width, buffer, inside = ATTRIBUTE_TYPES[attr.data_type]
            n = sizes[attr.domain]
            values = _get(attr, prop, n * width, buffer).astype(inside, copy=False)
            by_domain[attr.domain][name] = values.reshape(n, width) if width > 1 else values

    if vertex_groups is not None:
        for group, weights in read_vertex_groups(vertex_groups, mesh).items():
            point_attributes[VERTEX_GROUP_PREFIX + group] = weights

    edges, corner_edges, edge_creases, edge_attributes = _drop_loose_edges(
        edges, corner_edges, edge_creases, edge_attributes)
    return PolyMesh(positions, face_offsets, corner_verts, edges=edges,
                    corner_edges=corner_edges, edge_creases=edge_creases,
                    vertex_creases=vertex_creases, uv_maps=uv_maps,
                    point_attributes=point_attributes,
                    corner_attributes=corner_attributes,
                    face_attributes=face_attributes,
                    edge_attributes=edge_attributes)


# ========================================================= BMesh -> PolyMesh
def bmesh_to_polymesh(bm, *, uv=True, attributes=True, selected=False,
                      vertex_groups=None) -> PolyMesh:
    """Read a ``bmesh.types.BMesh`` (for example ``bmesh.from_edit_mesh(me)``).

    The same data as ``mesh_to_polymesh``: positions, faces, edges, creases
    (the float layers ``crease_edge`` / ``crease_vert``), UV maps
    (``bm.loops.layers.uv``), ``material_index``, ``sharp_face``
    (``not face.smooth``), ``sharp_edge`` (``not edge.smooth``), ``uv_seam``
    (``edge.seam``) and, with ``attributes=True``, every other generic layer.
    ``selected=True`` adds the face selection as a bool face attribute
    ``".select"``. Loose edges are dropped, as in ``mesh_to_polymesh``.
    ``vertex_groups=obj`` reads the deform layer under ``obj``'s group names.

    BMesh has no bulk API, and a Python pass over its elements costs about
    10 us per face (1 s for 100k faces, UVs included). ``bm.to_mesh`` into a
    temporary, immediately removed mesh followed by the vectorised
    ``mesh_to_polymesh`` reads the same data 10x faster, so that is what this
    does. ``bm`` is not modified (``to_mesh`` only refreshes its element
    indices, which are scratch data in BMesh).
    """
    temp = bpy.data.meshes.new(".subdivision_schemes_bmesh_read")
    try:
        bm.to_mesh(temp)
        pm = mesh_to_polymesh(temp, uv=uv, attributes=attributes,
                              vertex_groups=vertex_groups)
        if selected:
            # Faces are kept one-to-one (only loose edges are dropped).
            pm.face_attributes[".select"] = _get_optional(
                temp.attributes, ".select_poly", "FACE", "value", pm.n_faces, np.bool_)
    finally:
        bpy.data.meshes.remove(temp)
    return pm


# ========================================================== PolyMesh -> Mesh
def polymesh_to_mesh(pm, mesh=None, *, name="Subdivided", calc_edges=False,
                     vertex_groups=False):
    """Write ``pm`` into ``mesh`` (cleared first) or into a new mesh ``name``.

    By default the edges are ``pm.edges`` in their order, written together
    with ``pm.corner_edges`` (checked against the faces first, so a
    ``PolyMesh`` with inconsistent edges raises ``TopologyError`` instead of
    reaching Blender). ``calc_edges=True`` lets Blender derive the edges
    instead (about 5x slower for large meshes; loose edges of ``pm`` are then
    lost) and maps edge creases and edge attributes onto Blender's edge order.

    Written: positions, faces, edges, ``crease_edge`` / ``crease_vert`` (only
    when some crease is non-zero), every UV map, ``material_index`` (INT FACE),
    ``sharp_face`` (BOOLEAN FACE), ``sharp_edge`` and seams (BOOLEAN EDGE),
    these four only when some value is non-zero, and every other attribute
    in ``pm``'s point/corner/face/edge dicts, with the data type inferred from
    dtype and shape: float (n,) FLOAT, (n, 2) FLOAT2, (n, 3) FLOAT_VECTOR,
    (n, 4) FLOAT_COLOR; int8 (n,) INT8, other ints (n,) INT, (n, 2) INT32_2D;
    bool (n,) BOOLEAN. Names starting with "." are not written. Materials of
    a given mesh stay as they are. ``vertex_groups=True`` (or an Object using
    ``mesh``) also replaces the mesh's vertex groups by ``pm``'s
    (``write_vertex_groups``); by default they are left out, because writing
    them needs an Object (a temporary one when none is given). Returns the
    mesh.
    """
    _check_for_blender(pm, own_edges=not calc_edges)
    plan = _attribute_plan(pm)   # raises on an unwritable attribute, before any change
    if mesh is None:
        mesh = bpy.data.meshes.new(name)
    else:
        if mesh.is_editmode:
            raise RuntimeError(f"mesh {mesh.name!r} is in edit mode")
        mesh.clear_geometry()   # also removes every attribute and UV map
    nv, nf, nc, ne = pm.n_vertices, pm.n_faces, pm.n_corners, pm.n_edges
    attrs = mesh.attributes

    mesh.vertices.add(nv)
    if not calc_edges:
        mesh.edges.add(ne)
    mesh.loops.add(nc)
    mesh.polygons.add(nf)
    # The required attributes exist only while their domain is not empty.
    if nv:
        _set(attrs["position"], "vector", pm.positions, F32)
    if nc:
        _set(attrs[".corner_vert"], "value", pm.corner_verts, I32)
        mesh.polygons.foreach_set("loop_start", _buffer(pm.face_offsets[:-1], I32))
    if calc_edges:
        mesh.update(calc_edges=True)
        edge_source = _blender_edge_order(mesh, pm)
    else:
        if ne:
            _set(attrs[".edge_verts"], "value", pm.edges, I32)
        if nc:
            _set(attrs[".corner_edge"], "value", pm.corner_edges, I32)
        edge_source = None

    def on_edges(values):
        return values if edge_source is None else np.asarray(values)[edge_source]

    if pm.n_edges and np.any(pm.edge_creases):
        _new(mesh, "crease_edge", "FLOAT", "EDGE", on_edges(pm.edge_creases))
    if np.any(pm.vertex_creases):
        _new(mesh, "crease_vert", "FLOAT", "POINT", pm.vertex_creases)

    for uv_name, values in pm.uv_maps.items():
        layer = mesh.uv_layers.new(name=uv_name, do_init=False)
        if layer is None:
            raise GeometryError(f"Blender refused UV map {uv_name!r} "
                                f"({len(mesh.uv_layers)} UV maps already)")
        _set(attrs[layer.name], "vector", values, F32)

    for attr_name, data_type, domain, values in plan:
        if domain == "EDGE":
            values = on_edges(values)
        if attr_name == SEAM and domain == "EDGE":
            _set(_seam_attribute(mesh, values), "value", values, np.bool_)
        else:
            _new(mesh, attr_name, data_type, domain, values)

    if vertex_groups is not False and vertex_groups is not None:
        holder = vertex_groups if isinstance(vertex_groups, bpy.types.Object) else None
        write_vertex_groups(holder, mesh, vertex_groups_of(pm))
    mesh.update()
    return mesh


# ============================================================ vertex groups
def vertex_groups_of(pm):
    """{group name: (n,) float weights, NaN = not a member} held by ``pm``."""
    cut = len(VERTEX_GROUP_PREFIX)
    return {name[cut:]: values for name, values in pm.point_attributes.items()
            if name.startswith(VERTEX_GROUP_PREFIX)}


def read_vertex_groups(obj, mesh=None):
    """The vertex groups of ``mesh`` (default ``obj.data``) under ``obj``'s names.

    Returns {name: (n_vertices,) float64 weights} in group index order, NaN
    where the vertex is not in the group (weight 0 is a member of weight 0).
    ``mesh`` may be an evaluated mesh of ``obj``. There is no bulk API for
    deform weights in Blender 4.2 - 5.0, so this is one Python pass over the
    vertices (about 1 us per vertex and group membership).
    """
    mesh = obj.data if mesh is None else mesh
    names = [group.name for group in obj.vertex_groups]
    nv = len(mesh.vertices)
    dense = np.full((len(names), nv), np.nan)
    if names and nv:
        rows, cols, weights = [], [], []
        for index, vertex in enumerate(mesh.vertices):
            for element in vertex.groups:
                rows.append(index)
                cols.append(element.group)
                weights.append(element.weight)
        rows = np.array(rows, dtype=I64)
        cols = np.array(cols, dtype=I64)
        ok = cols < len(names)    # a weight may name a group that no longer exists
        dense[cols[ok], rows[ok]] = np.array(weights, dtype=F64)[ok]
    return {name: dense[k] for k, name in enumerate(names)}


def write_vertex_groups(obj, mesh, groups, *, use_operator=True):
    """Replace the vertex groups of ``mesh`` by ``groups`` {name: (n,) weights}.

    NaN weights mean "not a member"; the others are clamped to [0, 1] (the
    range Blender stores) and written as float32. The names are stored on the
    mesh (Blender 3.0+), so an object that later uses ``mesh`` (``obj.data =
    mesh``, or Object Info in Geometry Nodes) sees them. ``obj`` is an object
    whose data is ``mesh``; None (or another object) makes a temporary one.

    ``use_operator=True`` writes each group with ``geometry.attribute_convert``
    (C speed); pass False where operators must not run (draw or depsgraph
    callbacks). Either way the result is the same.
    """
    nv = len(mesh.vertices)
    checked = {}
    for name, weights in groups.items():
        weights = np.asarray(weights, dtype=F64).reshape(-1)
        if len(weights) != nv:
            raise GeometryError(f"vertex group {name!r} has {len(weights)} weights for "
                                f"{nv} vertices")
        checked[name] = weights
    temp = None
    holder = obj if obj is not None and obj.data == mesh else None
    if holder is None:
        holder = temp = bpy.data.objects.new(".subdivision_schemes_vertex_groups", mesh)
    try:
        holder.vertex_groups.clear()
        for name, weights in checked.items():
            member = ~np.isnan(weights)
            values = np.clip(np.where(member, weights, 0.0), 0.0, 1.0).astype(F32)
            if not (use_operator and _convert_group(holder, mesh, name, values)):
                group = holder.vertex_groups.new(name=name)
                if group.name != name:
                    holder.vertex_groups.remove(group)
                    raise GeometryError(f"cannot create vertex group {name!r}")
                _add_weights(group, member & (values != 0), values)
            zero = np.flatnonzero(member & (values == 0))
            if len(zero):
                holder.vertex_groups[name].add(zero.tolist(), 0.0, 'REPLACE')
    finally:
        if temp is not None:
            bpy.data.objects.remove(temp)


def _add_weights(group, where, values):
    """``VertexGroup.add`` for the vertices ``where``: one call per distinct
    weight when weights repeat (painted groups), else one call per vertex."""
    where = np.flatnonzero(where)
    unique, inverse = np.unique(values[where], return_inverse=True)
    add = group.add
    if 4 * len(unique) > len(where):
        for index, weight in zip(where.tolist(), values[where].tolist()):
            add((index,), weight, 'REPLACE')
        return
    order = np.argsort(inverse.reshape(-1), kind="stable")
    bounds = np.searchsorted(inverse.reshape(-1)[order], np.arange(len(unique) + 1))
    for k, weight in enumerate(unique.tolist()):
        add(where[order[bounds[k]:bounds[k + 1]]].tolist(), weight, 'REPLACE')


def _convert_group(holder, mesh, name, values):
    """Make group ``name`` from the non-zero ``values`` with
    ``geometry.attribute_convert``; False (nothing changed) if it cannot run."""
    if mesh.attributes.get(name) is not None:
        return False
    attr = mesh.attributes.new(name, "FLOAT", "POINT")
    if attr.name != name:
        mesh.attributes.remove(attr)
        return False
    attr.data.foreach_set("value", values)
    active = mesh.attributes.active
    previous = active.name if active is not None else None
    mesh.attributes.active = attr
    done = False
    try:
        with bpy.context.temp_override(object=holder, active_object=holder):
            if bpy.ops.geometry.attribute_convert.poll():
                done = bpy.ops.geometry.attribute_convert(mode='VERTEX_GROUP') == {'FINISHED'}
    except (RuntimeError, TypeError, AttributeError):
        done = False
    leftover = mesh.attributes.get(name)
    if leftover is not None and leftover.domain == "POINT" and leftover.data_type == "FLOAT":
        mesh.attributes.remove(leftover)
    if previous is not None and mesh.attributes.get(previous) is not None:
        mesh.attributes.active = mesh.attributes[previous]
    group = holder.vertex_groups.get(name)
    if not done or group is None or group.index != len(holder.vertex_groups) - 1:
        if group is not None:
            holder.vertex_groups.remove(group)
        return False
    return True


# ================================================================== helpers
_BUILTINS = {"FACE": {"material_index": "INT", "sharp_face": "BOOLEAN"},
             "EDGE": {"sharp_edge": "BOOLEAN", SEAM: "BOOLEAN"}}


def _attribute_plan(pm):
    """(name, data type, domain, values) for every attribute to write."""
    plan, seen = [], {"position", "crease_edge", "crease_vert", *_SEAM_NAMES}
    for uv_name, values in pm.uv_maps.items():
        _shaped(values, 2, f"UV map {uv_name!r}")
        seen.add(uv_name)
    for domain, field in _DOMAIN_FIELDS:
        builtin = _BUILTINS.get(domain, {})
        for attr_name, values in getattr(pm, field).items():
            if attr_name.startswith("."):
                continue
            values = np.asarray(values)
            if attr_name in builtin:
                if np.any(values):   # absent means 0 / False to Blender
                    plan.append((attr_name, builtin[attr_name], domain, values))
                continue
            if attr_name in seen or attr_name in _HANDLED:
                raise GeometryError(f"{domain.lower()} attribute {attr_name!r} clashes "
                                    f"with another attribute of that name")
            seen.add(attr_name)
            plan.append((attr_name, _data_type(values, attr_name), domain, values))
    return plan


def _buffer(values, dtype):
    """A flat C-contiguous array of ``dtype`` (no copy when it already is one)."""
    return np.ascontiguousarray(values, dtype=dtype).reshape(-1)


def _get(attr, prop, count, dtype):
    out = np.empty(count, dtype=dtype)
    attr.data.foreach_get(prop, out)
    return out.astype(_TYPES_INSIDE.get(np.dtype(dtype), dtype), copy=False)


_TYPES_INSIDE = {np.dtype(F32): F64, np.dtype(I32): I64}


def _get_attr_or(attrs, name, prop, count, dtype, collection, rna_prop):
    """Read attribute ``name``; fall back to the RNA property when it is missing."""
    attr = attrs.get(name)
    if attr is not None:
        return _get(attr, prop, count, dtype)
    out = np.empty(count, dtype=dtype)
    collection.foreach_get(rna_prop, out)
    return out.astype(_TYPES_INSIDE.get(np.dtype(dtype), dtype), copy=False)


def _get_optional(attrs, name, domain, prop, count, dtype):
    """Read attribute ``name`` on ``domain``; zeros when the mesh has none."""
    attr = attrs.get(name)
    if attr is None or attr.domain != domain:
        return np.zeros(count, dtype=_TYPES_INSIDE.get(np.dtype(dtype), dtype))
    return _get(attr, prop, count, dtype)


def _set(attr, prop, values, dtype):
    attr.data.foreach_set(prop, _buffer(values, dtype))


def _new(mesh, name, data_type, domain, values):
    attr = mesh.attributes.new(name, data_type, domain)
    if attr.name != name:   # Blender renamed it: the name is reserved or taken
        mesh.attributes.remove(attr)
        raise GeometryError(f"cannot create {domain.lower()} attribute {name!r}")
    prop, width, dtype, _ = ATTRIBUTE_TYPES[data_type]
    if dtype is I32 or dtype is np.int8:
        _check_int_range(values, dtype, name)
    _set(attr, prop, values, dtype)


def _check_int_range(values, dtype, name):
    values = np.asarray(values)
    if values.size and values.dtype.kind in "iu":
        info = np.iinfo(dtype)
        if values.min() < info.min or values.max() > info.max:
            raise GeometryError(f"attribute {name!r} has values outside the "
                                f"{np.dtype(dtype).name} range Blender stores")


def _shaped(values, width, what):
    values = np.asarray(values)
    if values.ndim != 2 or values.shape[1] != width:
        raise GeometryError(f"{what} must have shape (n, {width}), got {values.shape}")
    return values


def _data_type(values, name):
    """The Blender data type for an attribute array, from its dtype and shape."""
    shape = values.shape[1:]
    if shape == (1,):
        shape = ()
    kind = values.dtype.kind
    if kind == "b" and shape == ():
        return "BOOLEAN"
    if kind in "iu":
        if shape == ():
            return "INT8" if values.dtype == np.int8 else "INT"
        if shape == (2,):
            return "INT32_2D"
    if kind == "f":
        found = {(): "FLOAT", (2,): "FLOAT2", (3,): "FLOAT_VECTOR",
                 (4,): "FLOAT_COLOR"}.get(shape)
        if found:
            return found
    raise GeometryError(f"attribute {name!r} has dtype {values.dtype} and shape "
                        f"{values.shape}, which no Blender attribute type stores")


def _seam_attribute(mesh, values):
    """The seam attribute, created under the name this Blender uses.

    Blender 5.0 calls it ``uv_seam``, 4.x ``.uv_seam``. Marking one seam
    through RNA makes Blender create it under its own name, with no version
    table to keep up to date.
    """
    mesh.edges[int(np.flatnonzero(values)[0])].use_seam = True
    for name in _SEAM_NAMES:
        attr = mesh.attributes.get(name)
        if attr is not None:
            return attr
    raise GeometryError("Blender stores seams under an unknown attribute name")


def _drop_loose_edges(edges, corner_edges, edge_creases, edge_attributes):
    """Remove edges no corner uses; renumber ``corner_edges`` to match."""
    ne = len(edges)
    if ne == 0:
        return edges, corner_edges, edge_creases, edge_attributes
    bad = (corner_edges < 0) | (corner_edges >= ne)
    if bad.any():
        c = int(np.flatnonzero(bad)[0])
        raise TopologyError(f"corner {c} uses edge {corner_edges[c]}, out of range "
                            f"for {ne} edges")
    used = np.zeros(ne, dtype=np.bool_)
    used[corner_edges] = True
    if used.all():
        return edges, corner_edges, edge_creases, edge_attributes
    remap = np.cumsum(used, dtype=I64) - 1
    return (edges[used], remap[corner_edges], edge_creases[used],
            {k: v[used] for k, v in edge_attributes.items()})


def _check_for_blender(pm, own_edges):
    """Cheap checks that keep out-of-range indices from ever reaching Blender.

    A ``PolyMesh`` built with ``validate=False`` is not checked by its
    constructor; writing bad indices into a Blender mesh can crash Blender.
    """
    off, cv = pm.face_offsets, pm.corner_verts
    nv, nc, ne = pm.n_vertices, pm.n_corners, pm.n_edges
    if len(off) == 0 or off[0] != 0 or off[-1] != nc:
        raise TopologyError(f"face_offsets must run from 0 to the corner count {nc}")
    if pm.n_faces and np.diff(off).min() < 3:
        raise TopologyError("a face has fewer than 3 corners")
    if nc and (cv.min() < 0 or cv.max() >= nv):
        raise TopologyError(f"a corner uses a vertex out of range for {nv} vertices")
    if not own_edges or nc == 0:
        return
    ce, edges = pm.corner_edges, pm.edges
    if len(ce) != nc:
        raise TopologyError(f"corner_edges has {len(ce)} entries for {nc} corners")
    if ce.min() < 0 or ce.max() >= ne or edges.min() < 0 or edges.max() >= nv:
        raise TopologyError("corner_edges or edges hold out-of-range indices")
    # Edge ce[c] must join cv[c] and the next corner's vertex, in either order:
    # the unordered pair {a, b} is fixed by a + b and a * b.
    a = cv
    b = cv[next_corner(off)]
    e0 = edges[ce, 0]
    e1 = edges[ce, 1]
    if not (np.array_equal(e0 + e1, a + b) and np.array_equal(e0 * e1, a * b)):
        bad = np.flatnonzero((e0 + e1 != a + b) | (e0 * e1 != a * b))[0]
        raise TopologyError(f"corner {bad} runs from vertex {a[bad]} to {b[bad]} but "
                            f"its edge {ce[bad]} joins {e0[bad]} and {e1[bad]}")


def _blender_edge_order(mesh, pm):
    """For each Blender edge (after calc_edges) the index of the same pm edge."""
    ne = len(mesh.edges)
    got = _get(mesh.attributes[".edge_verts"], "value", ne * 2, I32).reshape(ne, 2)
    n = I64(max(pm.n_vertices, 1))
    keys = np.minimum(pm.edges[:, 0], pm.edges[:, 1]) * n + np.maximum(pm.edges[:, 0], pm.edges[:, 1])
    want = np.minimum(got[:, 0], got[:, 1]) * n + np.maximum(got[:, 0], got[:, 1])
    order = np.argsort(keys, kind="stable")
    pos = np.searchsorted(keys, want, sorter=order)
    found = order[np.minimum(pos, max(len(keys) - 1, 0))] if len(keys) else pos
    if len(want) and (not len(keys) or np.any(keys[found] != want)):
        raise TopologyError("Blender derived an edge that pm.edges does not have")
    return found


def adopt_meshes(assignments):
    """Give objects their new meshes and retire the old ones (after every
    object succeeded): ``assignments`` is [(object, new mesh)].  Each object
    keeps its active vertex group; an old mesh no one uses any more is
    removed and its name passed on to the (first) new mesh made from it.
    Returns the face count of the distinct new meshes."""
    retired = {}
    for obj, new in assignments:
        retired.setdefault(obj.data.as_pointer(), (obj.data, new))
        active_group = obj.vertex_groups.active_index
        obj.data = new
        if 0 <= active_group < len(obj.vertex_groups):
            obj.vertex_groups.active_index = active_group
    for old, new in retired.values():
        if old.users == 0:
            name = old.name
            bpy.data.meshes.remove(old)
            new.name = name
    distinct = {new.as_pointer(): new for _obj, new in assignments}
    return sum(len(new.polygons) for new in distinct.values())


def write_custom_normals(mesh, normals):
    """Set per-vertex custom normals (for example the limit surface's).

    Rows that are NaN (vertices an evaluator could not reach) keep Blender's
    own vertex normal. Blender stores custom normals in a compressed form,
    good to about 1e-4 rad."""
    normals = np.asarray(normals, dtype=F64).reshape(-1, 3)
    if len(normals) != len(mesh.vertices):
        raise GeometryError(f"{len(normals)} normals for {len(mesh.vertices)} vertices")
    missing = np.isnan(normals).any(axis=1)
    if missing.any():
        own = np.empty(len(mesh.vertices) * 3, dtype=F32)
        mesh.vertex_normals.foreach_get("vector", own)
        normals = np.where(missing[:, None], own.reshape(-1, 3), normals)
    mesh.normals_split_custom_set_from_vertices(np.ascontiguousarray(normals, dtype=F32))
    return int(missing.sum())
