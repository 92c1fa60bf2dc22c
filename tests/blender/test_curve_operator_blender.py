"""Object > Subdivide Curve through the installed extension: splines and wire meshes.

The operator's result is compared with ``schemes.subdivide_curve`` of the same
points (x, y, z, radius, tilt), read back from Blender in float32.
"""

import numpy as np
import pytest

import schemes
from schemes.catalog.curves import edge_chains

bpy = pytest.importorskip("bpy")

pytestmark = pytest.mark.blender

OPERATOR_ID = "object.subdivision_schemes_subdivide_curve"


def subdivide_curve_op(**settings):
    return bpy.ops.object.subdivision_schemes_subdivide_curve(**settings)


def link_and_select(obj, others=()):
    for chosen in (obj, *others):
        if chosen.name not in bpy.context.scene.collection.objects:
            bpy.context.scene.collection.objects.link(chosen)
    for other in bpy.context.scene.objects:
        other.select_set(False)
    for chosen in (obj, *others):
        chosen.select_set(True)
    bpy.context.view_layer.objects.active = obj
    return obj


def curve_object(splines, name="Curve"):
    """A curve object from [(type, columns (n, 5) x y z radius tilt, cyclic)]."""
    curve = bpy.data.curves.new(name, 'CURVE')
    curve.dimensions = '3D'
    for kind, columns, cyclic in splines:
        spline = curve.splines.new(kind)
        n = len(columns)
        points = spline.bezier_points if kind == 'BEZIER' else spline.points
        points.add(n - 1)
        if kind == 'BEZIER':
            points.foreach_set("co", columns[:, :3].astype(np.float32).ravel())
            points.foreach_set("handle_left", (columns[:, :3] - 0.1).astype(np.float32).ravel())
            points.foreach_set("handle_right", (columns[:, :3] + 0.1).astype(np.float32).ravel())
        else:
            co = np.ones((n, 4), np.float32)
            co[:, :3] = columns[:, :3]
            points.foreach_set("co", co.ravel())
        points.foreach_set("radius", columns[:, 3].astype(np.float32))
        points.foreach_set("tilt", columns[:, 4].astype(np.float32))
        spline.use_cyclic_u = cyclic
    return link_and_select(bpy.data.objects.new(name, curve))


def random_columns(n, seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    xyz = np.stack([np.cos(t), np.sin(t), 0.2 * t], axis=1) + 0.05 * rng.normal(size=(n, 3))
    return np.column_stack([xyz, rng.uniform(0.5, 2, n), rng.uniform(-1, 1, n)]).astype(
        np.float32).astype(np.float64)


def read_poly_spline(spline):
    n = len(spline.points)
    co = np.empty(n * 4, np.float32)
    radius, tilt = np.empty(n, np.float32), np.empty(n, np.float32)
    spline.points.foreach_get("co", co)
    spline.points.foreach_get("radius", radius)
    spline.points.foreach_get("tilt", tilt)
    co = co.reshape(n, 4)
    assert np.all(co[:, 3] == 1)
    return np.column_stack([co[:, :3], radius, tilt]).astype(np.float64)


def mesh_positions(mesh):
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)


def mesh_edges(mesh):
    edges = np.empty(len(mesh.edges) * 2, np.int32)
    mesh.edges.foreach_get("vertices", edges)
    return edges.reshape(-1, 2)


def test_the_operator_is_registered_and_in_the_object_menu(installed_extension, empty_scene):
    assert hasattr(bpy.types, "OBJECT_OT_subdivision_schemes_subdivide_curve")
    op = bpy.ops.object.subdivision_schemes_subdivide_curve
    assert op.get_rna_type().name == "Subdivide Curve (Subdivision Schemes)"
    items = op.get_rna_type().properties["scheme"].enum_items.keys()
    assert tuple(items) == schemes.CURVE_SCHEMES
    assert not op.poll()                       # nothing selected
    curve_object([('POLY', random_columns(4, 0), False)])
    assert op.poll()


@pytest.mark.parametrize("scheme, levels", [("cubic_bspline", 2), ("chaikin", 3),
                                            ("four_point", 1), ("linear", 2)])
def test_poly_spline_matches_the_core(installed_extension, empty_scene, scheme, levels):
    columns = random_columns(7, seed=levels)
    obj = curve_object([('POLY', columns, False)], name="Wave")
    old = obj.data
    old.bevel_depth = 0.05
    assert subdivide_curve_op(scheme=scheme, levels=levels) == {'FINISHED'}
    assert obj.data != old and obj.data.name == "Wave"          # old one removed, name kept
    assert "Wave" in bpy.data.curves and len(bpy.data.curves) == 1
    assert obj.data.bevel_depth == pytest.approx(0.05)          # settings carried
    spline, = obj.data.splines
    assert spline.type == 'POLY' and not spline.use_cyclic_u
    expected = schemes.subdivide_curve(columns, scheme, levels)
    expected[:, 3] = np.maximum(expected[:, 3], 0)
    got = read_poly_spline(spline)
    assert got.shape == expected.shape
    assert np.abs(got - expected).max() < 1e-5
    assert np.array_equal(got[[0, -1]], columns[[0, -1]])       # open: end points kept


def test_cyclic_splines_stay_cyclic(installed_extension, empty_scene):
    closed, opened = random_columns(6, 1), random_columns(5, 2)
    obj = curve_object([('NURBS', closed, True), ('POLY', opened, False)])
    for name in ("A", "B"):
        obj.data.materials.append(bpy.data.materials.new(name))
    obj.data.splines[0].material_index = 1
    assert subdivide_curve_op(scheme="four_point", levels=2, tension=0.1) == {'FINISHED'}
    first, second = obj.data.splines
    assert first.use_cyclic_u and not second.use_cyclic_u
    assert first.material_index == 1 and second.material_index == 0
    assert [m.name for m in obj.data.materials] == ["A", "B"]
    assert len(first.points) == 6 * 4 and len(second.points) == 4 * 4 + 1
    expected = schemes.subdivide_curve(closed, "four_point", 2, closed=True, tension=0.1)
    expected[:, 3] = np.maximum(expected[:, 3], 0)
    assert np.abs(read_poly_spline(first) - expected).max() < 1e-5


def test_bezier_splines_refine_their_anchors(installed_extension, empty_scene):
    anchors = random_columns(5, 3)
    obj = curve_object([('BEZIER', anchors, True)])
    assert subdivide_curve_op(scheme="chaikin", levels=2) == {'FINISHED'}
    spline, = obj.data.splines
    assert spline.type == 'POLY' and spline.use_cyclic_u
    expected = schemes.subdivide_curve(anchors, "chaikin", 2, closed=True)
    assert np.abs(read_poly_spline(spline) - expected).max() < 1e-5


def test_shared_curve_data_is_refined_once(installed_extension, empty_scene):
    obj = curve_object([('POLY', random_columns(4, 4), False)], name="Shared")
    twin = bpy.data.objects.new("Twin", obj.data)
    link_and_select(obj, others=[twin])
    assert subdivide_curve_op(scheme="linear", levels=1) == {'FINISHED'}
    assert obj.data == twin.data and len(obj.data.splines[0].points) == 7
    assert list(bpy.data.curves.keys()) == ["Shared"]


def test_a_user_elsewhere_keeps_the_old_curve(installed_extension, empty_scene):
    obj = curve_object([('POLY', random_columns(4, 5), False)], name="Kept")
    old = obj.data
    unselected = bpy.data.objects.new("Other", old)
    bpy.context.scene.collection.objects.link(unselected)
    assert subdivide_curve_op(scheme="linear", levels=1) == {'FINISHED'}
    assert unselected.data == old and len(old.splines[0].points) == 4
    assert obj.data != old and len(obj.data.splines[0].points) == 7


def test_wire_circle_is_subdivided(installed_extension, empty_scene):
    bpy.ops.mesh.primitive_circle_add(vertices=12, radius=2.0, fill_type='NOTHING')
    obj = bpy.context.object
    positions, edges = mesh_positions(obj.data), mesh_edges(obj.data)
    (chain, closed), = edge_chains(edges, len(positions))[0]
    assert closed
    assert subdivide_curve_op(scheme="four_point", levels=2) == {'FINISHED'}
    me = obj.data
    assert me.name == "Circle" and list(bpy.data.meshes.keys()) == ["Circle"]
    assert len(me.vertices) == 48 and len(me.edges) == 48 and len(me.polygons) == 0
    expected = schemes.subdivide_curve(positions[chain], "four_point", 2, closed=True)
    assert np.abs(mesh_positions(me) - expected).max() < 1e-5
    new_edges = mesh_edges(me)
    assert set(map(frozenset, new_edges.tolist())) == \
        {frozenset((i, (i + 1) % 48)) for i in range(48)}
    assert me.validate() is False
    # interpolating: the circle's vertices are still there
    assert np.abs(mesh_positions(me)[::4] - positions[chain]).max() < 1e-6


def test_open_chains_and_loose_vertices(installed_extension, empty_scene):
    verts = [(i, 0.1 * i * i, 0) for i in range(5)] + [(0, 5, 0), (1, 5, 1), (2, 6, 0)] + \
        [(9, 9, 9)]
    edges = [(3, 4), (0, 1), (2, 3), (1, 2), (5, 6), (6, 7), (7, 5)]
    me = bpy.data.meshes.new("Wire")
    me.from_pydata(verts, edges, [])
    obj = link_and_select(bpy.data.objects.new("Wire", me))
    assert subdivide_curve_op(scheme="cubic_bspline", levels=3) == {'FINISHED'}
    new = obj.data
    assert len(new.vertices) == (4 * 8 + 1) + 3 * 8 + 1
    assert len(new.edges) == 4 * 8 + 3 * 8
    got = mesh_positions(new)
    expected_open = schemes.subdivide_curve(np.array(verts[:5], float), "cubic_bspline", 3)
    assert np.abs(got[:33] - expected_open).max() < 1e-5
    assert np.array_equal(got[-1], [9, 9, 9])
    assert new.validate() is False


def test_mesh_with_faces_is_refused_and_untouched(installed_extension, empty_scene):
    bpy.ops.mesh.primitive_plane_add()
    obj = bpy.context.object
    me = obj.data
    before = (len(me.vertices), len(me.edges), len(me.polygons), me.name)
    meshes_before = set(bpy.data.meshes.keys())
    with pytest.raises(RuntimeError, match=r"mesh 'Plane' has 1 face\(s\); .*wire meshes"):
        subdivide_curve_op(scheme="chaikin", levels=1)
    assert obj.data == me
    assert (len(me.vertices), len(me.edges), len(me.polygons), me.name) == before
    assert set(bpy.data.meshes.keys()) == meshes_before


def test_branching_wire_is_refused_naming_the_vertex(installed_extension, empty_scene):
    me = bpy.data.meshes.new("Tee")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (2, 0, 0), (1, 1, 0)], [(0, 1), (1, 2), (1, 3)], [])
    obj = link_and_select(bpy.data.objects.new("Tee", me))
    with pytest.raises(RuntimeError, match="mesh 'Tee': vertex 1 has 3 edges"):
        subdivide_curve_op(scheme="linear", levels=1)
    assert obj.data == me and len(me.vertices) == 4


def test_one_bad_object_changes_nothing(installed_extension, empty_scene):
    good = curve_object([('POLY', random_columns(5, 6), False)], name="Good")
    good_data = good.data
    bpy.ops.mesh.primitive_plane_add()
    plane = bpy.context.object
    good.select_set(True)                      # both selected, the plane is bad
    curves_before = set(bpy.data.curves.keys())
    with pytest.raises(RuntimeError, match="has 1 face"):
        subdivide_curve_op(scheme="linear", levels=1)
    assert good.data == good_data and len(good_data.splines[0].points) == 5
    assert set(bpy.data.curves.keys()) == curves_before


def test_non_finite_points_are_reported(installed_extension, empty_scene):
    columns = random_columns(5, 7)
    columns[2, 0] = np.nan
    obj = curve_object([('POLY', random_columns(4, 8), False), ('POLY', columns, False)],
                       name="Bad")
    with pytest.raises(RuntimeError, match="curve 'Bad', spline 1: curve point 2 is not finite"):
        subdivide_curve_op(scheme="linear", levels=1)
    assert len(obj.data.splines[0].points) == 4
