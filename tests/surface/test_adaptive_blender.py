"""Adaptive subdivision in Blender, through the installed extension, headless.

The operator makes a watertight mixed-level mesh; a nearer camera makes more
faces; the live modifier with ``use_adaptive`` follows a camera move (and does
not loop). The limit evaluator is the extension's ``schemes.surface.evaluate``.
"""

import importlib

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

pytestmark = pytest.mark.blender


@pytest.fixture
def addon(installed_extension, empty_scene):
    return installed_extension


@pytest.fixture
def live(addon):
    return importlib.import_module(f"{addon}.operators.live_modifier")


def add_camera(location, target=(0.0, 0.0, 0.0)):
    from mathutils import Vector
    data = bpy.data.cameras.new("Camera")
    cam = bpy.data.objects.new("Camera", data)
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.scene.camera = cam
    aim(cam, location, target)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = 320, 240
    scene.render.resolution_percentage = 100
    return cam


def aim(cam, location, target=(0.0, 0.0, 0.0)):
    from mathutils import Vector
    cam.location = location
    direction = Vector(target) - Vector(location)
    cam.rotation_euler = direction.to_track_quat('-Z', 'Y').to_euler()
    bpy.context.view_layer.update()


def add_torus():
    bpy.ops.mesh.primitive_torus_add(major_segments=24, minor_segments=12)
    return bpy.context.object


def mesh_stats(me):
    """(faces, edges with != 2 faces, Euler characteristic, min vertex distance)."""
    n_loops = len(me.loops)
    edges = np.empty(n_loops, np.int32)
    me.loops.foreach_get("edge_index", edges)
    counts = np.bincount(edges, minlength=len(me.edges))
    pos = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", pos)
    from mathutils.kdtree import KDTree      # comes with bpy (no SciPy in every venv)
    pos = pos.reshape(-1, 3)
    tree = KDTree(len(pos))
    for index, point in enumerate(pos):
        tree.insert(point, index)
    tree.balance()
    nearest = min(tree.find_n(point, 2)[1][2] for point in pos)
    return (len(me.polygons), int((counts != 2).sum()),
            len(me.vertices) - len(me.edges) + len(me.polygons), float(nearest))


def evaluated_mesh_stats(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(depsgraph)
    me = ev.to_mesh()
    try:
        return mesh_stats(me)
    finally:
        ev.to_mesh_clear()


def test_operator_makes_a_watertight_mixed_level_mesh(addon):
    obj = add_torus()
    add_camera((3.0, 0.4, 1.0), (1.0, 0.0, 0.0))
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    result = bpy.ops.object.subdivision_schemes_adaptive(
        scheme="catmull_clark", max_level=4, pixel_tolerance=8.0, use_camera=True)
    assert result == {'FINISHED'}
    faces, open_edges, euler, min_distance = mesh_stats(obj.data)
    assert open_edges == 0 and euler == 0 and min_distance > 1e-6
    sizes = np.array([len(p.vertices) for p in obj.data.polygons])
    assert (sizes > 4).any()                    # transition faces: mixed levels
    assert 288 * 4 < faces < 288 * 4 ** 4       # not uniform at either end


def test_nearer_camera_makes_more_faces(addon):
    counts = []
    for distance in (2.5, 6.0):
        bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
        obj = add_torus()
        add_camera((distance, 0.0, 1.0))
        obj.select_set(True)
        bpy.context.view_layer.objects.active = obj
        assert bpy.ops.object.subdivision_schemes_adaptive(
            scheme="loop", max_level=4, pixel_tolerance=8.0) == {'FINISHED'}
        counts.append(len(obj.data.polygons))
        assert mesh_stats(obj.data)[1] == 0
    assert counts[0] > counts[1], counts


def test_operator_without_camera_refuses_and_keeps_the_mesh(addon):
    obj = add_torus()
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    mesh = obj.data
    with pytest.raises(RuntimeError):
        bpy.ops.object.subdivision_schemes_adaptive(use_camera=True)
    assert obj.data == mesh and len(mesh.polygons) == 288
    assert bpy.ops.object.subdivision_schemes_adaptive(
        use_camera=False, use_flatness=True, flatness=0.002, max_level=3) == {'FINISHED'}
    assert mesh_stats(obj.data)[1] == 0


def test_live_modifier_follows_the_camera(live, monkeypatch):
    obj = add_torus()
    cam = add_camera((6.0, 0.0, 1.0))
    mod = live.add_modifier(obj, "catmull_clark")
    settings = live.settings_of(mod)
    settings.adaptive_max_level, settings.adaptive_pixels = 4, 8.0
    settings.use_adaptive = True              # background: updates now
    bpy.context.view_layer.update()
    far_faces, open_edges, euler, _d = evaluated_mesh_stats(obj)
    assert open_edges == 0 and euler == 0
    calls = []
    original = live.update.compute_adaptive
    monkeypatch.setattr(live.update, "compute_adaptive",
                        lambda *a, **k: calls.append(1) or original(*a, **k))
    aim(cam, (2.5, 0.0, 1.0))                 # closer: the handler re-runs
    near_faces, open_edges, _e, _d = evaluated_mesh_stats(obj)
    assert open_edges == 0
    assert near_faces > far_faces
    assert calls, "the camera move did not reach the live modifier"
    # no loop: further updates without a camera move do nothing new
    before = len(calls)
    for _ in range(3):
        bpy.context.view_layer.update()
    assert len(calls) == before
    # off again: the uniform viewport levels
    settings.use_adaptive = False
    bpy.context.view_layer.update()
    assert evaluated_mesh_stats(obj)[0] == 288 * 4 ** settings.levels


def test_linked_duplicates_get_a_mesh_each_and_the_old_one_goes(addon):
    """Each object sees the camera from its own place, so linked duplicates
    get their own results; the shared original is removed, its name kept."""
    obj = add_torus()
    twin = obj.copy()                     # a linked duplicate: same mesh
    bpy.context.scene.collection.objects.link(twin)
    twin.location.x += 4.0
    add_camera((3.0, 0.4, 1.0), (1.0, 0.0, 0.0))
    name = obj.data.name
    for o in (obj, twin):
        o.select_set(True)
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.object.subdivision_schemes_adaptive(
        scheme="catmull_clark", max_level=3, pixel_tolerance=8.0) == {'FINISHED'}
    assert obj.data != twin.data
    assert name not in {m.name for m in bpy.data.meshes} - {obj.data.name}
    assert obj.data.name == name
    assert all(len(m.polygons) > 288 for m in (obj.data, twin.data))


def add_half_group(obj, name="Half", weight=0.5):
    """A vertex group of the vertices with x > 0, all of ``weight``."""
    group = obj.vertex_groups.new(name=name)
    members = [v.index for v in obj.data.vertices if v.co.x > 0]
    group.add(members, weight, 'REPLACE')
    return len(members)


def uv_values(me, name):
    layer = me.uv_layers[name]
    values = np.empty(len(me.loops) * 2, np.float32)
    layer.uv.foreach_get("vector", values)
    return values.reshape(-1, 2)


def vertex_positions(me):
    pos = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", pos)
    return pos.reshape(-1, 3)


def check_carried(addon, obj, me, uv_before):
    """``me`` (the result) keeps the UV map within the input's UV range, with
    its seams (corners of one vertex with different UVs), and the vertex group:
    weight 0.5 well inside the members' side, no member well outside it."""
    mesh_io = importlib.import_module(f"{addon}.operators.mesh_io")
    assert list(me.uv_layers.keys()) == ["UVMap"]
    uv = uv_values(me, "UVMap")
    assert uv.min(axis=0).round(5).tolist() >= uv_before.min(axis=0).round(5).tolist()
    assert uv.max(axis=0).round(5).tolist() <= uv_before.max(axis=0).round(5).tolist()
    corner_verts = np.empty(len(me.loops), np.int32)
    me.loops.foreach_get("vertex_index", corner_verts)
    pairs = np.unique(np.column_stack([corner_verts, np.round(uv, 5)]), axis=0)
    assert len(pairs) > len(me.vertices)                    # the torus's seams stay
    groups = mesh_io.read_vertex_groups(obj, me)
    assert list(groups) == ["Half"]
    weights, x = groups["Half"], vertex_positions(me)[:, 0]
    assert np.allclose(weights[x > 0.5], 0.5) and np.isnan(weights[x < -0.5]).all()
    member = ~np.isnan(weights)
    assert (weights[member] >= 0).all() and (weights[member] <= 0.5 + 1e-6).all()
    assert 0 < member.sum() < len(weights)


def test_operator_keeps_uvs_and_vertex_groups(addon):
    obj = add_torus()
    add_half_group(obj)
    uv_before = uv_values(obj.data, "UVMap")
    add_camera((3.0, 0.4, 1.0), (1.0, 0.0, 0.0))
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    assert bpy.ops.object.subdivision_schemes_adaptive(
        scheme="catmull_clark", max_level=3, pixel_tolerance=8.0) == {'FINISHED'}
    assert len(obj.data.polygons) > 288 * 4
    check_carried(addon, obj, obj.data, uv_before)
    assert bpy.ops.object.subdivision_schemes_adaptive(
        scheme="loop", max_level=3, pixel_tolerance=8.0) == {'FINISHED'}
    check_carried(addon, obj, obj.data, uv_before)


def test_live_modifier_adaptive_keeps_uvs_and_vertex_groups(addon, live):
    obj = add_torus()
    add_half_group(obj)
    uv_before = uv_values(obj.data, "UVMap")
    add_camera((3.0, 0.4, 1.0), (1.0, 0.0, 0.0))
    mod = live.add_modifier(obj, "catmull_clark")
    settings = live.settings_of(mod)
    settings.adaptive_max_level, settings.adaptive_pixels = 3, 8.0
    settings.use_adaptive = True              # background: updates now
    bpy.context.view_layer.update()
    result = live.owned_results(mod)[0]
    assert len(result.data.polygons) > 288 * 4
    check_carried(addon, result, result.data, uv_before)
