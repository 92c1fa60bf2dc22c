"""The live modifier in a real stack: it refines what the modifiers above it
make of the cage, as Blender's Subdivision Surface does.

References: the same object with the modifiers above applied first
(Blender's own Apply, on a copy) and then ``schemes.subdivide``; for
Catmull-Clark also Blender's SUBSURF in the carrier's place."""

import importlib
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
import bmesh  # noqa: E402
from blender_reference import match_meshes  # noqa: E402

pytestmark = pytest.mark.blender


@pytest.fixture
def live(installed_extension, empty_scene):
    return importlib.import_module(f"{installed_extension}.operators.live_modifier")


@pytest.fixture
def addon(installed_extension):
    return installed_extension


def evaluated(obj):
    """(positions, faces) of the object's evaluated mesh."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(depsgraph)
    me = ev.to_mesh()
    try:
        pos = np.empty(len(me.vertices) * 3, np.float32)
        me.vertices.foreach_get("co", pos)
        faces = [tuple(p.vertices) for p in me.polygons]
    finally:
        ev.to_mesh_clear()
    return pos.reshape(-1, 3).astype(np.float64), faces


def evaluated_polymesh(addon, obj):
    mesh_io = importlib.import_module(f"{addon}.operators.mesh_io")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(depsgraph)
    return mesh_io.mesh_to_polymesh(ev.data)


def applied_copy(obj, upto):
    """A copy of ``obj`` in the scene whose first ``upto`` modifiers are applied
    (shape keys mixed first) and the others removed."""
    copy = obj.copy()
    copy.data = obj.data.copy()
    bpy.context.scene.collection.objects.link(copy)
    for mod in list(copy.modifiers)[upto:]:
        copy.modifiers.remove(mod)
    with bpy.context.temp_override(object=copy, active_object=copy,
                                   selected_objects=[copy], selected_editable_objects=[copy]):
        if copy.data.shape_keys is not None:
            bpy.ops.object.shape_key_remove(all=True, apply_mix=True)
        for mod in list(copy.modifiers):
            bpy.ops.object.modifier_apply(modifier=mod.name)
    return copy


def reference(addon, obj, upto, scheme, levels, **options):
    """``schemes.subdivide`` of ``obj`` with its first ``upto`` modifiers applied."""
    mesh_io = importlib.import_module(f"{addon}.operators.mesh_io")
    core = importlib.import_module(f"{addon}.schemes")
    copy = applied_copy(obj, upto)
    try:
        groups = copy if len(copy.vertex_groups) else None
        pm = mesh_io.mesh_to_polymesh(copy.data, vertex_groups=groups)
    finally:
        bpy.data.objects.remove(copy)
    return core.subdivide(pm, scheme, levels, **options)


def subsurf_in_place(obj, index, levels):
    """Blender's SUBSURF where the carrier is (index ``index``), on a copy."""
    copy = obj.copy()
    bpy.context.scene.collection.objects.link(copy)
    for mod in list(copy.modifiers)[index:]:
        copy.modifiers.remove(mod)
    mod = copy.modifiers.new("Subdivision", "SUBSURF")
    mod.levels = mod.render_levels = levels
    mod.use_limit_surface = False
    try:
        return evaluated(copy)
    finally:
        bpy.data.objects.remove(copy)


def assert_same(ours, pm, tol=1e-5):
    positions, faces = ours
    assert len(faces) == pm.n_faces
    assert faces == [tuple(f) for f in pm.faces()]
    assert np.abs(positions - pm.positions).max() < tol


def assert_matches_subsurf(ours, theirs):
    import types
    distance, same_faces, message = match_meshes(
        types.SimpleNamespace(positions=ours[0], faces=lambda: ours[1]), theirs[0], theirs[1])
    assert same_faces, message
    assert distance < 1e-5


# ------------------------------------------------------------------ cages
def half_monkey():
    """Suzanne's right half (x >= 0): a Mirror makes the whole head again."""
    bpy.ops.mesh.primitive_monkey_add()
    obj = bpy.context.object
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bmesh.ops.delete(bm, geom=[v for v in bm.verts if v.co.x < -1e-4], context='VERTS')
    for v in bm.verts:
        if abs(v.co.x) < 1e-4:
            v.co.x = 0.0
    bm.to_mesh(obj.data)
    bm.free()
    obj.data.update()
    return obj


def mirrored():
    obj = half_monkey()
    mod = obj.modifiers.new("Mirror", "MIRROR")
    mod.use_clip = mod.use_mirror_merge = True
    return obj


def arrayed():
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.object
    mod = obj.modifiers.new("Array", "ARRAY")
    mod.count = 3
    mod.relative_offset_displace = (1.5, 0.0, 0.0)
    return obj


def solidified():
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=3)
    obj = bpy.context.object
    obj.modifiers.new("Solidify", "SOLIDIFY").thickness = 0.2
    return obj


def bevelled():
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.object
    mod = obj.modifiers.new("Bevel", "BEVEL")
    mod.width, mod.segments = 0.2, 2
    return obj


def posed():
    """A cube bound to a one-bone armature, the bone bent (its vertex group
    covers the top half)."""
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.object
    group = obj.vertex_groups.new(name="Bone")
    group.add([v.index for v in obj.data.vertices if v.co.z > 0], 1.0, 'REPLACE')
    armature = bpy.data.objects.new("Rig", bpy.data.armatures.new("Rig"))
    bpy.context.scene.collection.objects.link(armature)
    bpy.context.view_layer.objects.active = armature
    bpy.ops.object.mode_set(mode='EDIT')
    bone = armature.data.edit_bones.new("Bone")
    bone.head, bone.tail = (0, 0, 0), (0, 0, 1)
    bpy.ops.object.mode_set(mode='POSE')
    armature.pose.bones["Bone"].rotation_mode = 'XYZ'
    armature.pose.bones["Bone"].rotation_euler = (0.4, 0.0, 0.0)
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.view_layer.objects.active = obj
    obj.modifiers.new("Armature", "ARMATURE").object = armature
    return obj


def geometry_nodes():
    """A cube through a Geometry Nodes group that subdivides it once (linear)
    and moves every point up by a quarter of its x."""
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.object
    group = bpy.data.node_groups.new("Above", "GeometryNodeTree")
    group.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    group.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, link = group.nodes, group.links.new
    gin, gout = nodes.new("NodeGroupInput"), nodes.new("NodeGroupOutput")
    split = nodes.new("GeometryNodeSubdivideMesh")
    move = nodes.new("GeometryNodeSetPosition")
    position, separate = nodes.new("GeometryNodeInputPosition"), nodes.new("ShaderNodeSeparateXYZ")
    scale, combine = nodes.new("ShaderNodeMath"), nodes.new("ShaderNodeCombineXYZ")
    scale.operation = 'MULTIPLY'
    scale.inputs[1].default_value = 0.25
    link(gin.outputs[0], split.inputs["Mesh"])
    link(split.outputs[0], move.inputs["Geometry"])
    link(position.outputs[0], separate.inputs[0])
    link(separate.outputs["X"], scale.inputs[0])
    link(scale.outputs[0], combine.inputs["Z"])
    link(combine.outputs[0], move.inputs["Offset"])
    link(move.outputs[0], gout.inputs[0])
    obj.modifiers.new("Nodes", "NODES").node_group = group
    return obj


CAGES = {"mirror": mirrored, "array": arrayed, "solidify": solidified, "bevel": bevelled,
         "armature": posed, "geometry_nodes": geometry_nodes}


# ------------------------------------------------------------------ tests
@pytest.mark.parametrize("above", CAGES)
@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_the_modifiers_above_are_refined(live, addon, above, scheme):
    obj = CAGES[above]()
    index = len(obj.modifiers)
    mod = live.add_modifier(obj, scheme)
    bpy.context.view_layer.update()
    assert_same(evaluated(obj), reference(addon, obj, index, scheme, 1))
    if scheme == "catmull_clark":
        assert_matches_subsurf(evaluated(obj), subsurf_in_place(obj, index, 1))
    assert [m.name for m in live.modifiers_above(obj, mod)] == \
        [m.name for m in list(obj.modifiers)[:index]]


def test_a_vertex_moved_under_a_mirror_updates_both_halves_from_the_stencils(live, addon):
    obj = mirrored()
    mod = live.add_modifier(obj, "catmull_clark")
    live.settings_of(mod).levels = 2
    viewport = live.owned_results(mod)[0]
    refiner = live.result_entry(viewport).refiner
    before = evaluated(obj)[0]
    vertex = next(v for v in obj.data.vertices if v.co.x > 0.3)
    vertex.co.z += 0.1
    obj.data.update()
    bpy.context.view_layer.update()
    assert live.cache.state.timing["action"] == "positions"
    assert live.result_entry(viewport).refiner is refiner
    after = evaluated(obj)
    assert_same(after, reference(addon, obj, 1, "catmull_clark", 2))
    moved = np.abs(after[0] - before).max(axis=1) > 1e-6
    assert (after[0][moved, 0] > 0).any() and (after[0][moved, 0] < 0).any()   # both halves


def test_reordering_the_carrier_changes_what_it_refines(live, addon):
    obj = bevelled()
    mod = live.add_modifier(obj, "catmull_clark")
    bpy.context.view_layer.update()
    assert_same(evaluated(obj), reference(addon, obj, 1, "catmull_clark", 1))
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.modifier_move_to_index(modifier=mod.name, index=0)
    bpy.context.view_layer.update()
    assert not live.modifiers_above(obj, mod)
    # now the bevel follows the carrier: Blender's Bevel of the cage's subdivision
    core = importlib.import_module(f"{addon}.schemes")
    mesh_io = importlib.import_module(f"{addon}.operators.mesh_io")
    smooth = core.subdivide(mesh_io.mesh_to_polymesh(obj.data), "catmull_clark", 1)
    check = bpy.data.objects.new("Check", mesh_io.polymesh_to_mesh(smooth))
    bpy.context.scene.collection.objects.link(check)
    bevel = check.modifiers.new("Bevel", "BEVEL")
    bevel.width, bevel.segments = 0.2, 2
    theirs = evaluated(check)
    ours = evaluated(obj)
    assert ours[1] == theirs[1]
    assert np.abs(ours[0] - theirs[0]).max() < 1e-5


def test_a_modifier_enabled_above_or_disabled_changes_the_result(live, addon):
    obj = bevelled()
    mod = live.add_modifier(obj, "loop")
    obj.modifiers["Bevel"].show_viewport = False
    bpy.context.view_layer.update()
    assert_same(evaluated(obj), reference(addon, obj, 0, "loop", 1))
    obj.modifiers["Bevel"].segments = 3          # settings of a modifier above
    obj.modifiers["Bevel"].show_viewport = True
    bpy.context.view_layer.update()
    assert_same(evaluated(obj), reference(addon, obj, 1, "loop", 1))
    assert live.modifiers_above(obj, mod)


def test_render_sees_the_modifiers_enabled_for_render(live, addon):
    """A modifier above shown only in renders reaches the render result only;
    a Subdivision Surface above gives the render result its render levels."""
    obj = arrayed()
    obj.modifiers["Array"].show_viewport = False
    mod = live.add_modifier(obj, "catmull_clark")
    settings = live.settings_of(mod)
    settings.render_levels = 1
    viewport, render = live.owned_results(mod)
    assert render != viewport                   # another stack for rendering
    assert len(viewport.data.polygons) == 24
    assert len(render.data.polygons) == 3 * 24
    obj.modifiers["Array"].show_viewport = True
    subsurf = obj.modifiers.new("Subsurf", "SUBSURF")
    subsurf.levels, subsurf.render_levels = 0, 1
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.modifier_move_to_index(modifier=subsurf.name, index=1)
    live.update_object(obj, render=True)
    viewport, render = live.owned_results(mod)
    assert len(viewport.data.polygons) == 3 * 24
    assert len(render.data.polygons) == 3 * 24 * 4


def test_creases_uvs_and_vertex_groups_reach_the_scheme(live, addon):
    """Mirror keeps the cage's creases, mirrors its UVs (u) and its groups;
    Bevel writes attributes of its own."""
    obj = half_monkey()
    obj.data.uv_layers.new(name="UVMap")
    crease = obj.data.attributes.new("crease_edge", 'FLOAT', 'EDGE')
    crease.data.foreach_set("value", np.where(np.arange(len(obj.data.edges)) % 5 == 0, 0.7,
                                              0.0).astype(np.float32))
    group = obj.vertex_groups.new(name="Top")
    group.add([v.index for v in obj.data.vertices if v.co.z > 0.2], 0.5, 'REPLACE')
    mirror = obj.modifiers.new("Mirror", "MIRROR")
    mirror.use_clip = mirror.use_mirror_merge = mirror.use_mirror_u = True
    mod = live.add_modifier(obj, "loop")
    settings = live.settings_of(mod)
    settings.uv_smooth = "none"
    bpy.context.view_layer.update()
    expected = reference(addon, obj, 1, "loop", 1, uv_smooth="none")
    ours = evaluated_polymesh(addon, obj)
    assert np.abs(ours.positions - expected.positions).max() < 1e-5
    assert np.abs(ours.uv_maps["UVMap"] - expected.uv_maps["UVMap"]).max() < 1e-5
    assert np.abs(ours.edge_creases - expected.edge_creases).max() < 1e-6
    assert ours.edge_creases.max() > 0
    mesh_io = importlib.import_module(f"{addon}.operators.mesh_io")
    shown = mesh_io.read_vertex_groups(obj, obj.evaluated_get(
        bpy.context.evaluated_depsgraph_get()).data)
    assert np.allclose(np.nan_to_num(shown["Top"]),
                       np.nan_to_num(expected.point_attributes[".vertex_group:Top"]), atol=1e-6)


def test_shape_keys_reach_the_modifiers_above(live, addon):
    obj = mirrored()
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Up")
    co = np.empty(len(obj.data.vertices) * 3, np.float32)
    key.data.foreach_get("co", co)
    co[2::3] += 0.3
    key.data.foreach_set("co", co)
    key.value = 0.5
    live.add_modifier(obj, "catmull_clark")
    bpy.context.view_layer.update()
    assert_same(evaluated(obj), reference(addon, obj, 1, "catmull_clark", 1))


def test_edit_mode_under_a_mirror(live, addon):
    obj = mirrored()
    live.add_modifier(obj, "catmull_clark")
    bpy.ops.object.mode_set(mode='EDIT')
    bm = bmesh.from_edit_mesh(obj.data)
    for v in bm.verts:
        if v.co.x > 0.3:
            v.co.y += 0.05
    bmesh.update_edit_mesh(obj.data)
    bpy.context.view_layer.update()
    ours = evaluated(obj)
    bpy.ops.object.mode_set(mode='OBJECT')
    assert_same(ours, reference(addon, obj, 1, "catmull_clark", 1))


def test_an_armature_pose_reaches_the_result_on_the_fast_path(live, addon):
    obj = posed()
    mod = live.add_modifier(obj, "catmull_clark")
    bpy.context.view_layer.update()
    rig = bpy.data.objects["Rig"]
    rig.pose.bones["Bone"].rotation_euler = (0.0, math.radians(30), 0.0)
    bpy.context.view_layer.update()
    assert live.cache.state.timing["action"] == "positions"
    assert_same(evaluated(obj), reference(addon, obj, 1, "catmull_clark", 1))
    assert live.modifiers_above(obj, mod)


def test_in_the_ui_a_timer_updates_under_a_mirror(live, addon, monkeypatch):
    """With an event loop the handler only marks the cage; the timer brings the
    input and the result up to date (outside any depsgraph evaluation)."""
    obj = mirrored()
    live.add_modifier(obj, "catmull_clark")
    monkeypatch.setattr(live.scheduling, "use_timers", lambda: True)
    try:
        next(v for v in obj.data.vertices if v.co.x > 0.3).co.z += 0.1
        obj.data.update()
        bpy.context.view_layer.update()
        assert obj.session_uid in live.cache.state.pending
        live.scheduling.flush()
    finally:
        for timer in (live.scheduling.flush, live.scheduling.flush_render):
            if bpy.app.timers.is_registered(timer):
                bpy.app.timers.unregister(timer)
    assert live.cache.state.timing["action"] == "positions"
    assert_same(evaluated(obj), reference(addon, obj, 1, "catmull_clark", 1))


def test_attributes_a_bevel_writes_reach_the_result(live, addon):
    """With Mark Sharp and Mark Seams, Bevel marks the edges it makes from
    sharp and seam edges (edge attributes of its own making): the scheme
    carries them as it carries the cage's."""
    obj = bevelled()
    n = len(obj.data.edges)
    marked = np.arange(n) % 3 == 0
    obj.data.edges.foreach_set("use_edge_sharp", marked)
    obj.data.edges.foreach_set("use_seam", marked)
    bevel = obj.modifiers["Bevel"]
    bevel.mark_sharp = bevel.mark_seam = True
    live.add_modifier(obj, "catmull_clark")
    bpy.context.view_layer.update()
    expected = reference(addon, obj, 1, "catmull_clark", 1)
    ours = evaluated_polymesh(addon, obj)
    for name in ("sharp_edge", "uv_seam"):
        assert expected.edge_attributes[name].sum() > 2 * marked.sum()   # Bevel's own marks
        assert np.array_equal(ours.edge_attributes[name], expected.edge_attributes[name])
