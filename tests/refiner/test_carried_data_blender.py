# SPDX-License-Identifier: GPL-3.0-or-later
"""The data a subdivision carries, against Blender's Subdivision Surface modifier.

One object (Suzanne: triangles and quads; a cylinder: hexagons and quads)
holds three materials, mixed smooth/flat faces, sharp edges, seams, float,
vector, colour, int and bool point attributes, float/int/bool corner
attributes, a float edge and a float face attribute and two vertex groups
with partial membership (members of weight 0 included).  Blender's modifier
result (Catmull-Clark and Simple, levels 1 and 2, limit surface off and on)
is matched vertex by vertex with ours, and every layer is compared.

What Blender does (bpy 5.0.1 and 4.2.23 alike), which ``schemes/refiner/carry.py``
reproduces for catmull_clark and simple:

- faces (material_index, sharp_face, any face attribute): copied from the base face;
- edges (sharp_edge, uv_seam, any edge attribute): the two halves of a base
  edge copy it, edges inside a base face get 0 / False;
- point attributes of every type and vertex group weights: *not* smoothed
  like the positions but interpolated linearly (bilinear, as Simple), the
  limit surface setting makes no difference; ints rounded half away from
  zero, bools or-ed;
- corner attributes: the same linear rules;
- vertex groups: a base vertex keeps its membership, any other vertex is a
  member when its interpolated weight is not 0;
- creases: Blender copies ``crease_edge`` unchanged onto the halves and
  interpolates ``crease_vert`` like a float (so applying level 1 twice is not
  level 2); ours decay, so that applying one level twice equals two levels
  (test at the end);
- INT8 and INT32_2D point attributes: Blender copies base vertices and leaves
  new vertices 0; ours are treated as ints (linear, rounded).
"""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
from mathutils.kdtree import KDTree  # noqa: E402

from blender_reference import ATTRIBUTE_PROPS, domain_size, read_attribute  # noqa: E402
from subdivision_schemes import schemes  # noqa: E402
from subdivision_schemes.operators import mesh_io  # noqa: E402

pytestmark = pytest.mark.blender

POINT = {"weight": "FLOAT", "offset": "FLOAT_VECTOR", "tint": "FLOAT_COLOR",
         "count": "INT", "flag": "BOOLEAN"}
CORNER = {"corner_w": "FLOAT", "corner_i": "INT", "corner_b": "BOOLEAN"}
GROUPS = ("Left", "Top")


# Blender 5.1+ (checked on bpy 5.3.0) makes a new vertex a member of a group
# when any vertex of the base face it is interpolated in is a member, even at
# weight 0 (for a point on a base edge: the face that claims the edge first in
# Blender's threaded loop, so not always the same face); Blender 4.2-5.0 only
# when its weight is not 0. Ours follows 4.2-5.0 on every version (a known gap):
# on 5.1+ the tests check exactly that difference and nothing looser.
ANY_SOURCE_MEMBERSHIP = bpy.app.version >= (5, 1, 0)


def assert_membership(mine, want, msg=""):
    mine_member, want_member = ~np.isnan(mine), ~np.isnan(want)
    if not ANY_SOURCE_MEMBERSHIP:
        np.testing.assert_array_equal(mine_member, want_member, err_msg=msg)
        return
    assert not (mine_member & ~want_member).any(), msg
    assert (want[want_member & ~mine_member] == 0).all(), msg



@pytest.fixture
def scene():
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    return bpy.context.scene


read = read_attribute


def read_or_zero(me, name, domain, dtype):
    return read(me, name) if me.attributes.get(name) else np.zeros(domain_size(me, domain), dtype)


def deform_weights(obj, me):
    """{group: (n,) weights, NaN for non-members}, read without mesh_io."""
    out = {g.name: np.full(len(me.vertices), np.nan) for g in obj.vertex_groups}
    names = [g.name for g in obj.vertex_groups]
    for v in me.vertices:
        for element in v.groups:
            out[names[element.group]][v.index] = element.weight
    return out


def add(me, name, data_type, domain, values):
    attr = me.attributes.get(name) or me.attributes.new(name, data_type, domain)
    attr.data.foreach_set(ATTRIBUTE_PROPS[data_type][0], np.ascontiguousarray(values).ravel())


def dressed_object(kind, seed=3):
    """``kind`` "suzanne" or "cylinder" with every layer the tests compare."""
    if kind == "suzanne":
        bpy.ops.mesh.primitive_monkey_add()
    else:
        bpy.ops.mesh.primitive_cylinder_add(vertices=6, depth=1.5)
    obj = bpy.context.object
    me = obj.data
    rng = np.random.default_rng(seed)
    # Suzanne has coincident vertices; a small jitter makes the matching unique.
    co = read(me, "position") + rng.normal(0, 2e-3, (len(me.vertices), 3)).astype(np.float32)
    add(me, "position", "FLOAT_VECTOR", "POINT", co)
    nv, ne, nf, nc = len(me.vertices), len(me.edges), len(me.polygons), len(me.loops)
    for k in range(3):
        me.materials.append(bpy.data.materials.new(f"M{k}"))
    add(me, "material_index", "INT", "FACE", rng.integers(0, 3, nf).astype(np.int32))
    add(me, "sharp_face", "BOOLEAN", "FACE", rng.random(nf) < 0.5)
    add(me, "sharp_edge", "BOOLEAN", "EDGE", rng.random(ne) < 0.2)
    for e in np.flatnonzero(rng.random(ne) < 0.15):
        me.edges[int(e)].use_seam = True
    add(me, "weight", "FLOAT", "POINT", rng.random(nv).astype(np.float32))
    add(me, "offset", "FLOAT_VECTOR", "POINT", rng.random((nv, 3)).astype(np.float32))
    add(me, "tint", "FLOAT_COLOR", "POINT", rng.random((nv, 4)).astype(np.float32))
    add(me, "count", "INT", "POINT", rng.integers(-40, 40, nv).astype(np.int32))
    add(me, "flag", "BOOLEAN", "POINT", rng.random(nv) < 0.2)
    add(me, "corner_w", "FLOAT", "CORNER", rng.random(nc).astype(np.float32))
    add(me, "corner_i", "INT", "CORNER", rng.integers(-40, 40, nc).astype(np.int32))
    add(me, "corner_b", "BOOLEAN", "CORNER", rng.random(nc) < 0.2)
    add(me, "edge_w", "FLOAT", "EDGE", rng.random(ne).astype(np.float32))
    add(me, "face_w", "FLOAT", "FACE", rng.random(nf).astype(np.float32))
    x = co[:, 0]
    for name, members in zip(GROUPS, (x < 0.1, co[:, 2] > 0)):
        group = obj.vertex_groups.new(name=name)
        weights = rng.random(nv)
        weights[rng.random(nv) < 0.2] = 0.0          # members of weight 0
        weights[rng.random(nv) < 0.1] = 1.0
        for v in np.flatnonzero(members):
            group.add([int(v)], float(weights[v]), 'REPLACE')
    return obj


class Result:
    """The layers of a Blender mesh, in Blender's order."""

    def __init__(self, obj, me):
        self.positions = read(me, "position").astype(np.float64)
        self.faces = [tuple(p.vertices) for p in me.polygons]
        self.corner_verts = read(me, ".corner_vert")
        self.face_offsets = np.append(np.array([p.loop_start for p in me.polygons]), len(me.loops))
        self.edges = [tuple(e.vertices) for e in me.edges]
        self.point = {name: read(me, name) for name in POINT if me.attributes.get(name)}
        self.corner = {name: read(me, name) for name in CORNER if me.attributes.get(name)}
        self.face = {"material_index": read_or_zero(me, "material_index", "FACE", np.int32),
                     "sharp_face": read_or_zero(me, "sharp_face", "FACE", np.bool_),
                     "face_w": read_or_zero(me, "face_w", "FACE", np.float32)}
        self.edge = {"sharp_edge": read_or_zero(me, "sharp_edge", "EDGE", np.bool_),
                     "uv_seam": np.array([e.use_seam for e in me.edges]),
                     "edge_w": read_or_zero(me, "edge_w", "EDGE", np.float32)}
        self.crease_edge = read_or_zero(me, "crease_edge", "EDGE", np.float32)
        self.groups = deform_weights(obj, me)
        self.materials = [m.name for m in me.materials]


def modifier_result(obj, levels, simple=False, limit=False):
    mod = obj.modifiers.new("Subdivision", "SUBSURF")
    mod.subdivision_type = "SIMPLE" if simple else "CATMULL_CLARK"
    mod.levels = mod.render_levels = levels
    mod.use_limit_surface = limit
    mod.uv_smooth = "NONE"
    try:
        evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        me = evaluated.to_mesh()
        result = Result(obj, me)
        evaluated.to_mesh_clear()
    finally:
        obj.modifiers.remove(mod)
    return result


class Matching:
    """Our PolyMesh's elements -> the Blender result's (vertices by position)."""

    def __init__(self, ours, theirs, tolerance=1e-5):
        tree = KDTree(len(theirs.positions))
        for i, p in enumerate(theirs.positions):
            tree.insert(p, i)
        tree.balance()
        found = [tree.find(p) for p in ours.positions]
        self.vertex = np.array([j for _, j, _ in found])
        self.distance = max((d for _, _, d in found), default=0.0)
        assert len(ours.positions) == len(theirs.positions)
        assert self.distance < tolerance, self.distance
        assert len(set(self.vertex.tolist())) == len(self.vertex), "matching not one-to-one"
        by_verts = {frozenset(f): k for k, f in enumerate(theirs.faces)}
        self.face = np.array([by_verts[frozenset(self.vertex[list(f)].tolist())]
                              for f in ours.faces()])
        corner_of = {}
        for k in range(len(theirs.faces)):
            for c in range(theirs.face_offsets[k], theirs.face_offsets[k + 1]):
                corner_of[(k, int(theirs.corner_verts[c]))] = c
        faces = np.repeat(np.arange(ours.n_faces), np.diff(ours.face_offsets))
        self.corner = np.array([corner_of[(int(self.face[f]), int(self.vertex[v]))]
                                for f, v in zip(faces, ours.corner_verts)])
        by_pair = {frozenset(e): k for k, e in enumerate(theirs.edges)}
        self.edge = np.array([by_pair[frozenset(self.vertex[list(e)].tolist())]
                              for e in ours.edges.tolist()])


def ours_for(obj, levels, simple=False, limit=False):
    pm = mesh_io.mesh_to_polymesh(obj.data, vertex_groups=obj)
    return schemes.subdivide(pm, "simple" if simple else "catmull_clark", levels, limit=limit)


def assert_layers_match(ours, theirs, match):
    """Every carried layer of ``ours`` (a PolyMesh) equals Blender's."""
    for name, data_type in POINT.items():
        mine, want = ours.point_attributes[name], theirs.point[name][match.vertex]
        if data_type.startswith("FLOAT"):
            np.testing.assert_allclose(mine, want, atol=1e-6, err_msg=name)
        else:
            np.testing.assert_array_equal(mine, want, err_msg=name)
    for name, data_type in CORNER.items():
        mine, want = ours.corner_attributes[name], theirs.corner[name][match.corner]
        if data_type == "FLOAT":
            np.testing.assert_allclose(mine, want, atol=1e-6, err_msg=name)
        else:
            np.testing.assert_array_equal(mine, want, err_msg=name)
    for name in ("material_index", "sharp_face"):
        np.testing.assert_array_equal(ours.face_attributes[name], theirs.face[name][match.face],
                                      err_msg=name)
    np.testing.assert_allclose(ours.face_attributes["face_w"], theirs.face["face_w"][match.face],
                               atol=0)
    for name in ("sharp_edge", "uv_seam"):
        np.testing.assert_array_equal(ours.edge_attributes[name], theirs.edge[name][match.edge],
                                      err_msg=name)
    np.testing.assert_allclose(ours.edge_attributes["edge_w"], theirs.edge["edge_w"][match.edge],
                               atol=0)
    groups = mesh_io.vertex_groups_of(ours)
    assert list(groups) == list(theirs.groups) == list(GROUPS)
    for name in GROUPS:
        mine, want = groups[name], theirs.groups[name][match.vertex]
        assert_membership(mine, want, f"{name} membership")
        np.testing.assert_allclose(np.nan_to_num(mine), np.nan_to_num(want), atol=1e-6,
                                   err_msg=f"{name} weights")


CASES = [(simple, levels, limit) for simple in (False, True) for levels in (1, 2)
         for limit in (False, True)
         # Blender's Simple with the limit surface is not bilinear from level 2 on
         # (its positions move off the bilinear patch by ~3e-3 on Suzanne); ours
         # stays bilinear, so vertices cannot be matched there.
         if not (simple and limit and levels == 2)]


@pytest.mark.parametrize("kind", ["suzanne", "cylinder"])
@pytest.mark.parametrize("simple, levels, limit", CASES)
def test_layers_match_the_modifier(scene, kind, simple, levels, limit):
    obj = dressed_object(kind)
    theirs = modifier_result(obj, levels, simple, limit)
    ours = ours_for(obj, levels, simple, limit)
    match = Matching(ours, theirs)
    assert_layers_match(ours, theirs, match)


def test_the_int_rounding_quirk_is_real(scene):
    """At level 2, ints in children of non-quad faces start from rounded level-1
    values; a direct rounding would differ from Blender somewhere."""
    obj = dressed_object("cylinder")
    theirs = modifier_result(obj, 2)
    ours = ours_for(obj, 2)
    match = Matching(ours, theirs)
    pm = mesh_io.mesh_to_polymesh(obj.data)
    direct = schemes.Refiner(pm, "simple", 2).evaluate(pm.point_attributes["count"].astype(float))
    rounded = np.copysign(np.floor(np.abs(direct) + 0.5), direct)
    assert (rounded != theirs.point["count"][match.vertex]).any()
    np.testing.assert_array_equal(ours.point_attributes["count"],
                                  theirs.point["count"][match.vertex])


def test_membership_rules_of_vertex_groups(scene):
    """A base vertex of weight 0 stays in its group; a new vertex between two
    members of weight 0 leaves it (Blender's rule, ours too)."""
    bpy.ops.mesh.primitive_plane_add()
    obj = bpy.context.object
    group = obj.vertex_groups.new(name="G")
    group.add([0, 1], 0.0, 'REPLACE')          # edge (0, 1) of the plane
    group.add([2], 0.5, 'REPLACE')
    theirs = modifier_result(obj, 1)
    ours = ours_for(obj, 1)
    match = Matching(ours, theirs)
    mine = mesh_io.vertex_groups_of(ours)["G"]
    want = theirs.groups["G"][match.vertex]
    assert_membership(mine, want)
    np.testing.assert_allclose(np.nan_to_num(mine), np.nan_to_num(want), atol=1e-7)
    assert mine[0] == 0 and mine[1] == 0                     # base members of weight 0
    base = mesh_io.mesh_to_polymesh(obj.data)
    midpoint = base.n_vertices + base.edge_index(np.array([[0, 1]]))[0]   # [N | E | F]
    assert np.isnan(mine[midpoint])
    assert np.isnan(want[midpoint]) or (ANY_SOURCE_MEMBERSHIP and want[midpoint] == 0)


def test_blender_copies_creases_ours_decay(scene):
    obj = dressed_object("cylinder")
    crease = np.zeros(len(obj.data.edges), np.float32)
    crease[::3] = 0.5
    add(obj.data, "crease_edge", "FLOAT", "EDGE", crease)
    theirs = modifier_result(obj, 1)
    ours = ours_for(obj, 1)
    Matching(ours, theirs)
    assert sorted(set(np.round(theirs.crease_edge, 6).tolist())) == [0.0, 0.5]
    # sharpness 10 c^2 = 2.5 decays by one per level: c' = sqrt(1.5 / 10)
    assert np.allclose(sorted(set(np.round(ours.edge_creases, 6).tolist())),
                       [0.0, np.sqrt(0.15)], atol=1e-6)


def test_blender_leaves_int8_and_int2_points_unset_ours_interpolate(scene):
    obj = dressed_object("cylinder")
    me = obj.data
    nv = len(me.vertices)
    rng = np.random.default_rng(4)
    me.attributes.new("i8", "INT8", "POINT").data.foreach_set(
        "value", rng.integers(-100, 100, nv).astype(np.int8))
    me.attributes.new("i2", "INT32_2D", "POINT").data.foreach_set(
        "value", rng.integers(-100, 100, 2 * nv).astype(np.int32))
    mod = obj.modifiers.new("Subdivision", "SUBSURF")
    mod.levels, mod.use_limit_surface = 1, False
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    result = evaluated.to_mesh()
    theirs = Result(obj, result)
    i8 = np.empty(len(result.vertices), np.int8)
    result.attributes["i8"].data.foreach_get("value", i8)
    evaluated.to_mesh_clear()
    obj.modifiers.remove(mod)
    ours = ours_for(obj, 1)
    match = Matching(ours, theirs)
    i8 = i8[match.vertex]
    if bpy.app.version < (5, 1, 0):     # Blender 4.2-5.0 leaves new INT8 points 0
        assert (i8[nv:] == 0).all() and not (ours.point_attributes["i8"][nv:] == 0).all()
    else:                               # 5.1+ interpolates them, as ours does
        np.testing.assert_array_equal(i8, ours.point_attributes["i8"])
    np.testing.assert_array_equal(i8[:nv], ours.point_attributes["i8"][:nv])
    pm = mesh_io.mesh_to_polymesh(me)
    linear = schemes.Refiner(pm, "simple", 1).evaluate(pm.point_attributes["i8"].astype(float))
    np.testing.assert_array_equal(ours.point_attributes["i8"],
                                  np.copysign(np.floor(np.abs(linear) + 0.5 + 1e-9), linear))


# ------------------------------------------------------- through the operator
def test_operator_carries_every_layer(installed_extension, empty_scene):
    obj = dressed_object("suzanne")
    active = obj.vertex_groups.active_index = 0
    theirs = modifier_result(obj, 2)
    result = bpy.ops.object.subdivision_schemes_subdivide(scheme="catmull_clark", levels=2)
    assert result == {"FINISHED"}
    me = obj.data
    assert me.validate() is False
    assert [m.name for m in me.materials] == theirs.materials == ["M0", "M1", "M2"]
    assert [g.name for g in obj.vertex_groups] == list(GROUPS)
    assert obj.vertex_groups.active_index == active
    ours = mesh_io.mesh_to_polymesh(me, vertex_groups=obj)
    match = Matching(ours, theirs)
    ours.point_attributes = {k: v.astype(np.float32) if v.dtype.kind == "f" else v
                             for k, v in ours.point_attributes.items()}
    assert_layers_match(ours, theirs, match)
    # the same groups as Blender reports them, straight from the deform weights
    weights = deform_weights(obj, me)
    for name in GROUPS:
        want = theirs.groups[name][match.vertex]
        assert_membership(weights[name], want, name)
        np.testing.assert_allclose(np.nan_to_num(weights[name]), np.nan_to_num(want), atol=1e-6)


def random_creases(obj, seed):
    me = obj.data
    rng = np.random.default_rng(seed)
    # semi-sharp values whose sharpness 10 c^2 outlives two levels, and weaker ones
    values = np.array([0.2, 0.35, 0.55, 0.7, 0.9, 1.0])
    edges = np.where(rng.random(len(me.edges)) < 0.4, rng.choice(values, len(me.edges)), 0.0)
    verts = np.where(rng.random(len(me.vertices)) < 0.2, rng.choice(values, len(me.vertices)),
                     0.0)
    add(me, "crease_edge", "FLOAT", "EDGE", edges.astype(np.float32))
    add(me, "crease_vert", "FLOAT", "POINT", verts.astype(np.float32))


@pytest.mark.parametrize("kind", ["suzanne", "cylinder"])
def test_one_level_twice_equals_two_levels(installed_extension, empty_scene, kind):
    once = dressed_object(kind, seed=11)
    random_creases(once, seed=5)
    twice = once.copy()
    twice.data = once.data.copy()
    empty_scene.collection.objects.link(twice)
    for obj, steps, levels in ((once, 1, 2), (twice, 2, 1)):
        bpy.ops.object.select_all(action="DESELECT")
        obj.select_set(True)
        bpy.context.view_layer.objects.active = obj
        for _ in range(steps):
            assert bpy.ops.object.subdivision_schemes_subdivide(
                scheme="catmull_clark", levels=levels) == {"FINISHED"}
    a = mesh_io.mesh_to_polymesh(once.data, vertex_groups=once)
    b = mesh_io.mesh_to_polymesh(twice.data, vertex_groups=twice)
    assert a.faces() == b.faces()
    np.testing.assert_allclose(a.positions, b.positions, atol=1e-6)
    np.testing.assert_array_equal(a.edges, b.edges)
    np.testing.assert_array_equal(a.edge_creases, b.edge_creases)
    np.testing.assert_array_equal(a.vertex_creases, b.vertex_creases)
    assert a.edge_creases.any() and a.vertex_creases.any()
    for name in a.point_attributes:
        # Each level reads the previous one's float32 values: 1e-6, not exact.
        if a.point_attributes[name].dtype.kind == "f":
            np.testing.assert_allclose(a.point_attributes[name], b.point_attributes[name],
                                       atol=1e-6, err_msg=name)


# ---------------------------------------------- vertex groups through Geometry Nodes
def test_vertex_groups_of_a_hidden_result_reach_a_geometry_nodes_carrier(scene):
    """Groups written with ``write_vertex_groups`` on a result object in an
    excluded collection come out of a carrier whose GN tree is Object Info
    (Original) -> Group Output: in the evaluated mesh and after applying."""
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=4)
    hidden_result = bpy.context.object
    nv = len(hidden_result.data.vertices)
    weights = np.linspace(0, 1, nv)
    weights[::3] = np.nan
    weights[1] = 0.0
    groups = {"Alpha": weights, "Beta": np.where(np.arange(nv) == 5, 1.0, np.nan)}
    mesh_io.write_vertex_groups(None, hidden_result.data, groups)
    collection = bpy.data.collections.new("results")
    scene.collection.children.link(collection)
    scene.collection.objects.unlink(hidden_result)
    collection.objects.link(hidden_result)
    bpy.context.view_layer.layer_collection.children["results"].exclude = True

    carrier = bpy.data.objects.new("Carrier", bpy.data.meshes.new("carrier"))
    scene.collection.objects.link(carrier)
    tree = bpy.data.node_groups.new("carrier", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    info = tree.nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "ORIGINAL"
    info.inputs["Object"].default_value = hidden_result
    output = tree.nodes.new("NodeGroupOutput")
    tree.links.new(info.outputs["Geometry"], output.inputs[0])
    carrier.modifiers.new("GN", "NODES").node_group = tree

    evaluated = carrier.evaluated_get(bpy.context.evaluated_depsgraph_get())
    me = evaluated.to_mesh()
    got = mesh_io.read_vertex_groups(hidden_result, me)   # names: the result's
    evaluated.to_mesh_clear()
    for name, want in groups.items():
        np.testing.assert_array_equal(np.isnan(got[name]), np.isnan(want))
        np.testing.assert_allclose(np.nan_to_num(got[name]), np.nan_to_num(want), atol=1e-7)

    bpy.context.view_layer.objects.active = carrier
    with bpy.context.temp_override(object=carrier, active_object=carrier):
        assert bpy.ops.object.modifier_apply(modifier="GN") == {"FINISHED"}
    assert [g.name for g in carrier.vertex_groups] == ["Alpha", "Beta"]
    got = mesh_io.read_vertex_groups(carrier)
    for name, want in groups.items():
        np.testing.assert_array_equal(np.isnan(got[name]), np.isnan(want))
        np.testing.assert_allclose(np.nan_to_num(got[name]), np.nan_to_num(want), atol=1e-7)
