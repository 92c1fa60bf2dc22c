"""Blender's own Subdivision Surface modifier as the reference for Catmull-Clark.

Builds a Blender mesh from a PolyMesh with ``from_pydata`` (independent of the
add-on's I/O code), sets ``crease_edge``/``crease_vert``, evaluates a SUBSURF
modifier and returns positions and faces.  ``match_meshes`` pairs vertices by
nearest neighbour (mathutils KD-tree) and compares the faces.
"""

import bpy
import numpy as np
from mathutils.kdtree import KDTree

BOUNDARY = {"edge_only": "ALL", "edge_and_corner": "PRESERVE_CORNERS"}

# attribute data type -> (foreach property, width, dtype), read without the add-on
ATTRIBUTE_PROPS = {"FLOAT": ("value", 1, np.float32), "INT": ("value", 1, np.int32),
                   "INT8": ("value", 1, np.int8), "BOOLEAN": ("value", 1, np.bool_),
                   "FLOAT2": ("vector", 2, np.float32),
                   "FLOAT_VECTOR": ("vector", 3, np.float32),
                   "FLOAT_COLOR": ("color", 4, np.float32), "INT32_2D": ("value", 2, np.int32)}


def domain_size(me, domain):
    return {"POINT": len(me.vertices), "EDGE": len(me.edges),
            "FACE": len(me.polygons), "CORNER": len(me.loops)}[domain]


def read_attribute(me, name):
    """Attribute ``name`` of mesh ``me`` as an (n,) or (n, width) array."""
    attr = me.attributes[name]
    prop, width, dtype = ATTRIBUTE_PROPS[attr.data_type]
    n = domain_size(me, attr.domain)
    out = np.empty(n * width, dtype)
    attr.data.foreach_get(prop, out)
    return out.reshape(n, width) if width > 1 else out


def blender_mesh(pm, name="cage"):
    me = bpy.data.meshes.new(name)
    me.from_pydata(pm.positions.tolist(), [], [list(f) for f in pm.faces()])
    me.update()
    if pm.edge_creases.any():
        ev = np.empty(len(me.edges) * 2, np.int32)
        me.edges.foreach_get("vertices", ev)
        ev = ev.reshape(-1, 2)
        index = pm.edge_index(ev)
        assert (index >= 0).all()
        layer = me.attributes.new("crease_edge", "FLOAT", "EDGE")
        layer.data.foreach_set("value", pm.edge_creases[index].astype(np.float32))
    if pm.vertex_creases.any():
        layer = me.attributes.new("crease_vert", "FLOAT", "POINT")
        layer.data.foreach_set("value", pm.vertex_creases.astype(np.float32))
    return me


def blender_subsurf(pm, levels, boundary="edge_only", limit=False, simple=False,
                    uv_smooth="NONE", quality=3):
    """(positions (N, 3) float64, faces list of tuples) of Blender's modifier result."""
    me = blender_mesh(pm)
    ob = bpy.data.objects.new("cage", me)
    bpy.context.scene.collection.objects.link(ob)
    mod = ob.modifiers.new("Subdivision", "SUBSURF")
    mod.subdivision_type = "SIMPLE" if simple else "CATMULL_CLARK"
    mod.levels = mod.render_levels = levels
    mod.boundary_smooth = BOUNDARY[boundary]
    mod.use_limit_surface = limit
    mod.quality = quality
    mod.use_creases = True
    mod.uv_smooth = uv_smooth
    try:
        depsgraph = bpy.context.evaluated_depsgraph_get()
        evaluated = ob.evaluated_get(depsgraph)
        result = evaluated.to_mesh()
        co = np.empty(len(result.vertices) * 3, np.float32)
        result.vertices.foreach_get("co", co)
        faces = [tuple(p.vertices) for p in result.polygons]
        evaluated.to_mesh_clear()
    finally:
        bpy.data.objects.remove(ob)
        bpy.data.meshes.remove(me)
    return co.reshape(-1, 3).astype(np.float64), faces


def canonical_face(face):
    """Rotate a face so its smallest index is first (orientation kept)."""
    k = face.index(min(face))
    return tuple(face[k:] + face[:k])


def match_meshes(ours, theirs_positions, theirs_faces, same_point=1e-9):
    """Largest vertex distance after matching, and whether the faces agree.

    Vertices are paired by nearest neighbour.  Meshes may hold coincident
    vertices (Suzanne has two pairs), so Blender's vertices are first grouped
    into classes of coincident points and faces are compared class by class.
    Returns (max_distance, same_faces, message).
    """
    if len(ours.positions) != len(theirs_positions):
        return np.inf, False, (f"{len(ours.positions)} vertices here, "
                               f"{len(theirs_positions)} in Blender")
    tree = KDTree(len(theirs_positions))
    for i, p in enumerate(theirs_positions):
        tree.insert(p, i)
    tree.balance()
    group = np.arange(len(theirs_positions))
    for i, p in enumerate(theirs_positions):
        group[i] = min(j for _, j, _ in tree.find_range(p, same_point))
    mapping = np.empty(len(ours.positions), np.int64)
    distance = np.empty(len(ours.positions))
    for i, p in enumerate(ours.positions):
        _, j, d = tree.find(p)
        mapping[i], distance[i] = group[j], d
    if not np.array_equal(np.bincount(mapping, minlength=len(group)),
                          np.bincount(group, minlength=len(group))):
        return float(distance.max()), False, "vertex matching is not one-to-one"
    mine = sorted(canonical_face([int(mapping[v]) for v in f]) for f in ours.faces())
    blender = sorted(canonical_face([int(group[v]) for v in f]) for f in theirs_faces)
    same = mine == blender
    return float(distance.max()), same, "" if same else (
        f"{len(set(mine) ^ set(blender))} faces differ of {len(blender)}")


UV_SMOOTH = {"none": "NONE", "preserve_corners": "PRESERVE_CORNERS",
             "preserve_corners_and_junctions": "PRESERVE_CORNERS_AND_JUNCTIONS",
             "preserve_corners_junctions_and_concave": "PRESERVE_CORNERS_JUNCTIONS_AND_CONCAVE",
             "preserve_boundaries": "PRESERVE_BOUNDARIES", "smooth_all": "SMOOTH_ALL"}


def blender_subsurf_uv(pm, levels, boundary="edge_only", uv_smooth="preserve_boundaries",
                       limit=False, quality=3, uv_name="UVMap"):
    """(positions (N, 3), faces list of tuples, uv (C, 2) float64 in face order) of
    Blender's modifier on ``pm`` with its UV map ``uv_name`` (our mode names)."""
    me = blender_mesh(pm)
    me.uv_layers.new(name=uv_name)
    me.attributes[uv_name].data.foreach_set(
        "vector", np.asarray(pm.uv_maps[uv_name], np.float32).reshape(-1))
    ob = bpy.data.objects.new("cage", me)
    bpy.context.scene.collection.objects.link(ob)
    mod = ob.modifiers.new("Subdivision", "SUBSURF")
    mod.levels = mod.render_levels = levels
    mod.boundary_smooth = BOUNDARY[boundary]
    mod.use_limit_surface = limit
    mod.quality = quality
    mod.use_creases = True
    mod.uv_smooth = UV_SMOOTH[uv_smooth]
    try:
        evaluated = ob.evaluated_get(bpy.context.evaluated_depsgraph_get())
        result = evaluated.to_mesh()
        co = np.empty(len(result.vertices) * 3, np.float32)
        result.vertices.foreach_get("co", co)
        faces = [tuple(p.vertices) for p in result.polygons]
        uv = np.empty(len(result.loops) * 2, np.float32)
        result.attributes[uv_name].data.foreach_get("vector", uv)
        evaluated.to_mesh_clear()
    finally:
        bpy.data.objects.remove(ob)
        bpy.data.meshes.remove(me)
    return co.reshape(-1, 3).astype(np.float64), faces, uv.reshape(-1, 2).astype(np.float64)


def match_corners(ours, theirs_positions, theirs_faces, same_point=1e-9):
    """(C,) for each of our corners the index of Blender's matching corner (in
    face order), or None when vertices or faces do not match one to one.

    Vertices are matched as in ``match_meshes`` (coincident vertices form one
    class); each face is found by its cyclic sequence of classes, and corners
    pair up by their position in it."""
    if len(ours.positions) != len(theirs_positions):
        return None
    tree = KDTree(len(theirs_positions))
    for i, p in enumerate(theirs_positions):
        tree.insert(p, i)
    tree.balance()
    group = np.array([min(j for _, j, _ in tree.find_range(p, same_point))
                      for p in theirs_positions])
    mapping = np.array([group[tree.find(p)[1]] for p in ours.positions])
    where = {}
    start = 0
    for f, face in enumerate(theirs_faces):
        classes = [int(group[v]) for v in face]
        k = classes.index(min(classes))
        where[tuple(classes[k:] + classes[:k])] = (start, k, len(face))
        start += len(face)
    pairs = np.empty(ours.n_corners, np.int64)
    for f, face in enumerate(ours.faces()):
        classes = [int(mapping[v]) for v in face]
        k = classes.index(min(classes))
        key = tuple(classes[k:] + classes[:k])
        if key not in where:
            return None
        b_start, b_k, size = where[key]
        first = ours.face_offsets[f]
        for j in range(size):
            pairs[first + j] = b_start + (j - k + b_k) % size
    return pairs


class RecordingLayout:
    """A stand-in for a panel's ``UILayout``: every sub-layout call returns
    another one sharing the records; ``prop`` checks that the property exists
    and records its name in ``props``, ``operator`` records (idname, the
    button's properties object) in ``operators``."""

    use_property_split = False

    def __init__(self, props=None, operators=None, labels=None):
        self.props = [] if props is None else props
        self.operators = [] if operators is None else operators
        self.labels = [] if labels is None else labels   # the text of every label

    def __getattr__(self, name):
        return lambda *args, **kwargs: RecordingLayout(self.props, self.operators, self.labels)

    def label(self, *, text="", **kwargs):
        self.labels.append(text)

    def prop(self, data, name, **kwargs):
        assert hasattr(data, name), name
        self.props.append(name)

    def operator(self, idname, **kwargs):
        button = type("Op", (), {})()
        self.operators.append((idname, button))
        return button
