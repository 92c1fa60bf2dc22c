"""The live modifier through the installed extension, headless.

A carrier is added, evaluated, its cage edited (object and edit mode) and the
result followed; settings, render levels, save/reload, duplicates, shape keys,
modifiers above it, rendering and apply are each checked. References: the
NumPy core (tested elsewhere against Blender) and, for Catmull-Clark, Blender's
own Subdivision Surface modifier on a copy of the same object.
"""

import importlib

import numpy as np
import pytest

import schemes

bpy = pytest.importorskip("bpy")
import bmesh  # noqa: E402
from blender_reference import RecordingLayout, match_meshes  # noqa: E402

pytestmark = pytest.mark.blender


@pytest.fixture
def live(installed_extension, empty_scene):
    return importlib.import_module(f"{installed_extension}.operators.live_modifier")


@pytest.fixture
def mesh_io(installed_extension):
    return importlib.import_module(f"{installed_extension}.operators.mesh_io")


def add_object(kind="monkey"):
    getattr(bpy.ops.mesh, f"primitive_{kind}_add")()
    return bpy.context.object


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


def core_result(mesh_io, obj, scheme, levels, positions=None, **options):
    pm = mesh_io.mesh_to_polymesh(obj.data)
    if positions is not None:
        pm.positions = positions
    core = importlib.import_module(mesh_io.__name__.rsplit(".", 2)[0] + ".schemes")
    return core.subdivide(pm, scheme, levels, **options)


def assert_same(result, pm, tol=1e-5):
    positions, faces = result
    assert len(faces) == pm.n_faces
    assert np.abs(positions - pm.positions.astype(np.float32)).max() < tol
    assert faces == [tuple(f) for f in pm.faces()]


def assert_matches_builtin(ours, theirs):
    """Our evaluated (positions, faces) against the built-in modifier's."""
    import types
    ours_pm = types.SimpleNamespace(positions=ours[0], faces=lambda: ours[1])
    distance, same_faces, message = match_meshes(ours_pm, theirs[0], theirs[1])
    assert same_faces, message
    assert distance < 1e-5


def builtin_subsurf(obj, levels):
    """Blender's modifier on a copy of ``obj`` (same mesh data, shape keys)."""
    copy = obj.copy()
    copy.modifiers.clear()
    bpy.context.scene.collection.objects.link(copy)
    mod = copy.modifiers.new("Subdivision", "SUBSURF")
    mod.levels = mod.render_levels = levels
    mod.use_limit_surface = False
    mod.uv_smooth = 'NONE'
    try:
        return evaluated(copy)
    finally:
        bpy.data.objects.remove(copy)


def move_vertices(obj, seed=0, scale=0.05):
    me = obj.data
    pos = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", pos)
    rng = np.random.default_rng(seed)
    pos += rng.normal(scale=scale, size=pos.shape).astype(np.float32)
    me.vertices.foreach_set("co", pos)
    me.update()
    bpy.context.view_layer.update()
    return pos.reshape(-1, 3).astype(np.float64)


# ----------------------------------------------------------------- basics
def test_add_modifier_shows_the_scheme_result(live, mesh_io):
    obj = add_object()
    mod = live.add_modifier(obj, "loop")
    assert mod.type == 'NODES' and live.is_carrier(mod)
    assert mod.name == "Loop Subdivision"
    assert_same(evaluated(obj), core_result(mesh_io, obj, "loop", 1))
    # the cage itself is untouched
    assert len(obj.data.polygons) == 500


def test_catmull_clark_carrier_equals_blenders_modifier(live):
    obj = add_object()
    mod = live.add_modifier(obj, "catmull_clark")
    settings = live.settings_of(mod)
    settings.use_limit_surface = False
    settings.uv_smooth = "none"
    for levels in (1, 2):
        settings.levels = levels
        ours, theirs = evaluated(obj), builtin_subsurf(obj, levels)
        assert_matches_builtin(ours, theirs)


def test_add_modifier_operator_and_menu(live, installed_extension):
    obj = add_object("cube")
    assert bpy.ops.object.subdivision_schemes_add_modifier(scheme="butterfly") == {'FINISHED'}
    assert [m.name for m in live.carriers(obj)] == ["Butterfly Subdivision"]
    menu = bpy.types.OBJECT_MT_modifier_add_generate
    ui = importlib.import_module(f"{installed_extension}.ui")
    assert ui.menus.menu_modifier_add in menu._dyn_ui_initialize()


def test_every_scheme_as_a_modifier(live, mesh_io):
    obj = add_object("cube")
    for scheme in schemes.SCHEMES:
        mod = live.add_modifier(obj, scheme)
        assert live.error_of(mod) is None, scheme
        assert_same(evaluated(obj), core_result(mesh_io, obj, scheme, 1)), scheme
        live.remove_modifier(obj, mod)
    assert not any(o.name.startswith(live.RESULT_PREFIX) for o in bpy.data.objects)


def test_scheme_options_reach_the_core(live, mesh_io):
    obj = add_object("cube")
    mod = live.add_modifier(obj, "butterfly")
    settings = live.settings_of(mod)
    settings.butterfly_tension = 0.1
    assert_same(evaluated(obj), core_result(mesh_io, obj, "butterfly", 1, tension=0.1))
    settings.scheme = "kobbelt"
    settings.kobbelt_tension = 0.05
    assert_same(evaluated(obj), core_result(mesh_io, obj, "kobbelt", 1, tension=0.05))


# ------------------------------------------------------------------- live
def test_moving_vertices_reuses_the_stencils(live, mesh_io):
    obj = add_object()
    mod = live.add_modifier(obj, "catmull_clark")
    live.settings_of(mod).levels = 2
    viewport, _ = live.result_objects(mod)
    refiner = live.result_entry(viewport).refiner
    moved = move_vertices(obj)
    assert live.cache.state.timing["action"] == "positions"
    assert live.result_entry(viewport).refiner is refiner
    assert_same(evaluated(obj), core_result(mesh_io, obj, "catmull_clark", 2))
    theirs = builtin_subsurf(obj, 2)
    ours = evaluated(obj)
    assert_matches_builtin(ours, theirs)
    assert moved.shape == (507, 3)


def test_triangulation_is_kept_while_dragging(live, mesh_io):
    """Loop triangulates quads along the shorter diagonal. While only positions
    change, the live modifier keeps the diagonals it chose (no flicker while
    dragging); a topology change chooses them again."""
    obj = add_object("plane")
    mod = live.add_modifier(obj, "loop")
    first = evaluated(obj)[1]
    cage = mesh_io.mesh_to_polymesh(obj.data)
    obj.data.vertices[0].co = (-3.0, -3.0, 0.0)     # the other diagonal is now shorter
    obj.data.update()
    bpy.context.view_layer.update()
    assert live.cache.state.timing["action"] == "positions"
    dragged = evaluated(obj)
    assert dragged[1] == first
    core = importlib.import_module(mesh_io.__name__.rsplit(".", 2)[0] + ".schemes")
    kept = core.Refiner(cage, "loop", 1).evaluate(mesh_io.mesh_to_polymesh(obj.data).positions)
    assert np.abs(dragged[0] - kept).max() < 1e-6
    # a topology change (here: a settings change) re-triangulates
    live.settings_of(mod).use_creases = False
    assert_same(evaluated(obj), core_result(mesh_io, obj, "loop", 1, use_creases=False))
    assert evaluated(obj)[1] != first


def test_adding_and_removing_geometry_rebuilds(live, mesh_io):
    obj = add_object("cube")
    live.add_modifier(obj, "loop")
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.faces.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[bm.faces[0]], context='FACES_ONLY')
    bm.to_mesh(obj.data)
    bm.free()
    obj.data.update()
    bpy.context.view_layer.update()
    assert live.cache.state.timing["action"] == "full"
    assert_same(evaluated(obj), core_result(mesh_io, obj, "loop", 1))
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bmesh.ops.subdivide_edges(bm, edges=bm.edges[:3], cuts=1)
    bm.to_mesh(obj.data)
    bm.free()
    obj.data.update()
    bpy.context.view_layer.update()
    assert_same(evaluated(obj), core_result(mesh_io, obj, "loop", 1))


def test_edit_mode_edits_follow(live, mesh_io):
    obj = add_object()
    mod = live.add_modifier(obj, "catmull_clark")
    bpy.ops.object.mode_set(mode='EDIT')
    bm = bmesh.from_edit_mesh(obj.data)
    for vertex in list(bm.verts)[:50]:
        vertex.co.z += 0.2
    bmesh.update_edit_mesh(obj.data)
    bpy.context.view_layer.update()
    assert live.cache.state.timing["action"] == "positions"
    shown = evaluated(obj)
    bpy.ops.object.mode_set(mode='OBJECT')
    assert_same(shown, core_result(mesh_io, obj, "catmull_clark", 1))
    # adding geometry in edit mode
    bpy.ops.object.mode_set(mode='EDIT')
    bm = bmesh.from_edit_mesh(obj.data)
    bmesh.ops.subdivide_edges(bm, edges=list(bm.edges)[:10], cuts=1, use_grid_fill=True)
    bmesh.update_edit_mesh(obj.data)
    bpy.context.view_layer.update()
    assert live.cache.state.timing["action"] == "full"
    shown = evaluated(obj)
    bpy.ops.object.mode_set(mode='OBJECT')
    assert_same(shown, core_result(mesh_io, obj, "catmull_clark", 1))
    assert live.error_of(mod) is None


def test_handler_does_not_loop(live, monkeypatch):
    obj = add_object()
    mod = live.add_modifier(obj, "loop")
    live.settings_of(mod).render_levels = 1    # one result object to count
    calls = []
    original = live.update.compute

    def counting(*args):
        action = original(*args)
        calls.append(action)
        return action

    monkeypatch.setattr(live.update, "compute", counting)
    move_vertices(obj)
    for _ in range(3):
        bpy.context.view_layer.update()
        evaluated(obj)
    # one real update; later passes (our own writes echoing) change nothing
    assert len([action for action in calls if action != "none"]) == 1
    assert len(calls) <= 4


def test_settings_change_levels_and_render_levels(live, mesh_io):
    obj = add_object("cube")
    mod = live.add_modifier(obj, "doo_sabin")
    settings = live.settings_of(mod)
    settings.levels = 2
    assert_same(evaluated(obj), core_result(mesh_io, obj, "doo_sabin", 2))
    settings.render_levels = 3
    viewport, render = live.owned_results(mod)
    key = live.carrier.socket_id(mod.node_group, live.RENDER_SOCKET)
    assert live.carrier.socket_value(mod, key) == render
    expected = core_result(mesh_io, obj, "doo_sabin", 3)
    assert len(render.data.polygons) == expected.n_faces
    settings.render_levels = 2
    assert live.carrier.socket_value(mod, key) == viewport          # same levels: render shows the viewport result


def test_render_uses_render_levels(live, mesh_io, tmp_path):
    scene = bpy.context.scene
    obj = add_object("cube")
    bpy.ops.object.camera_add(location=(4, -4, 3), rotation=(1.1, 0, 0.785))
    scene.camera = bpy.context.object
    scene.render.engine = 'BLENDER_WORKBENCH'
    scene.render.resolution_x = scene.render.resolution_y = 48
    scene.display.shading.light = 'FLAT'
    mod = live.add_modifier(obj, "catmull_clark")
    settings = live.settings_of(mod)
    settings.levels, settings.render_levels = 1, 3

    def render(name):
        scene.render.filepath = str(tmp_path / name)
        bpy.ops.render.render(write_still=True)
        image = bpy.data.images.load(str(tmp_path / name))
        pixels = np.array(image.pixels[:])
        bpy.data.images.remove(image)
        return pixels

    carrier = render("carrier.png")
    # the same picture with the level-3 result as a plain mesh
    reference = bpy.data.objects.new("reference", mesh_io.polymesh_to_mesh(
        core_result(mesh_io, obj, "catmull_clark", 3)))
    scene.collection.objects.link(reference)
    obj.hide_render = True
    level3 = render("level3.png")
    reference.data = mesh_io.polymesh_to_mesh(core_result(mesh_io, obj, "catmull_clark", 1))
    level1 = render("level1.png")
    assert np.abs(level1 - level3).max() > 0.1          # the picture can tell them apart
    assert np.abs(carrier - level3).max() < 1e-6


def test_nothing_runs_while_rendering(live, mesh_io):
    obj = add_object("cube")
    mod = live.add_modifier(obj, "catmull_clark")
    before = evaluated(obj)
    live.handlers.on_render_init(bpy.context.scene)
    try:
        move_vertices(obj)
        assert evaluated(obj)[0].tobytes() == before[0].tobytes()
    finally:
        live.handlers.on_render_end(bpy.context.scene)
    move_vertices(obj, seed=1)
    assert_same(evaluated(obj), core_result(mesh_io, obj, "catmull_clark", 1))
    assert live.error_of(mod) is None


def test_save_and_reload(live, mesh_io, tmp_path):
    obj = add_object()
    mod = live.add_modifier(obj, "sqrt3")
    live.settings_of(mod).levels = 2
    expected = core_result(mesh_io, obj, "sqrt3", 2)
    path = str(tmp_path / "live.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
    obj = bpy.data.objects["Suzanne"]
    mod = obj.modifiers["\u221a3 Subdivision"]
    assert live.settings_of(mod).levels == 2
    assert_same(evaluated(obj), expected)
    move_vertices(obj)
    assert_same(evaluated(obj), core_result(mesh_io, obj, "sqrt3", 2))


def test_duplicates_get_their_own_results(live, mesh_io):
    obj = add_object("cube")
    mod = live.add_modifier(obj, "catmull_clark")
    for linked in (True, False):
        bpy.ops.object.select_all(action='DESELECT')
        obj.select_set(True)
        bpy.context.view_layer.objects.active = obj
        bpy.ops.object.duplicate(linked=linked)
        copy = bpy.context.object
        assert copy != obj and (copy.data == obj.data) == linked
        bpy.context.view_layer.update()
        copy_mod = live.carriers(copy)[0]
        assert live.result_objects(copy_mod)[0] != live.result_objects(mod)[0]
        live.settings_of(copy_mod).levels = 2
        assert live.settings_of(mod).levels == 1
        assert len(evaluated(obj)[1]) == 24 and len(evaluated(copy)[1]) == 96
    # editing the shared mesh updates both objects of the linked pair
    linked_copy = [o for o in bpy.data.objects if o.data == obj.data and o != obj][0]
    move_vertices(obj)
    assert_same(evaluated(obj), core_result(mesh_io, obj, "catmull_clark", 1))
    assert_same(evaluated(linked_copy), core_result(mesh_io, obj, "catmull_clark", 2))


def test_duplicated_modifier_gets_its_own_results(live):
    obj = add_object("cube")
    mod = live.add_modifier(obj, "loop")
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.modifier_copy(modifier=mod.name)
    bpy.context.view_layer.update()
    first, second = live.carriers(obj)
    assert live.result_objects(first)[0] != live.result_objects(second)[0]
    live.settings_of(second).levels = 2
    assert live.settings_of(first).levels == 1
    # the second refines what reaches it: the first's result (Loop once, then twice)
    assert len(evaluated(obj)[1]) == 6 * 2 * 4 * 16


def test_shape_keys_are_mixed_like_blender(live):
    obj = add_object()
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Bulge")
    rng = np.random.default_rng(3)
    co = np.empty(len(obj.data.vertices) * 3, np.float32)
    key.data.foreach_get("co", co)
    key.data.foreach_set("co", co + rng.normal(scale=0.1, size=co.shape).astype(np.float32))
    key.value = 0.6
    mod = live.add_modifier(obj, "catmull_clark")
    settings = live.settings_of(mod)
    settings.uv_smooth = "none"
    ours, theirs = evaluated(obj), builtin_subsurf(obj, 1)
    assert_matches_builtin(ours, theirs)
    key.value = 0.2                       # changing a key's value updates the result
    bpy.context.view_layer.update()
    ours, theirs = evaluated(obj), builtin_subsurf(obj, 1)
    assert_matches_builtin(ours, theirs)
    half = obj.vertex_groups.new(name="Half")   # a key's vertex group scales it
    half.add(list(range(0, len(obj.data.vertices), 2)), 0.5, 'REPLACE')
    key.vertex_group = "Half"
    bpy.context.view_layer.update()
    ours, theirs = evaluated(obj), builtin_subsurf(obj, 1)
    assert_matches_builtin(ours, theirs)


def test_modifiers_above_are_named(live):
    obj = add_object("cube")
    obj.modifiers.new("Bevel", "BEVEL")
    hidden = obj.modifiers.new("Hidden", "SOLIDIFY")
    hidden.show_viewport = False
    mod = live.add_modifier(obj, "loop")
    assert [m.name for m in live.modifiers_above(obj, mod)] == ["Bevel"]
    assert [m.name for m in live.modifiers_above(obj, mod, render=True)] == ["Bevel", "Hidden"]


def test_refused_cage_shows_error_and_keeps_the_cage(live, mesh_io):
    obj = add_object("cube")
    me = obj.data
    # a third face on one edge: non-manifold
    bm = bmesh.new()
    bm.from_mesh(me)
    bm.edges.ensure_lookup_table()
    a, b = bm.edges[0].verts
    c = bm.verts.new((3.0, 3.0, 3.0))
    bm.faces.new((a, b, c))
    bm.to_mesh(me)
    bm.free()
    before = mesh_io.mesh_to_polymesh(me)
    mod = live.add_modifier(obj, "catmull_clark")
    assert "edge" in live.error_of(mod)
    shown = evaluated(obj)
    assert len(shown[1]) == len(me.polygons)            # the cage, unsubdivided
    after = mesh_io.mesh_to_polymesh(me)
    assert np.array_equal(before.positions, after.positions)
    assert np.array_equal(before.corner_verts, after.corner_verts)


def test_apply_gives_real_mesh_data(live, mesh_io):
    obj = add_object()
    mod = live.add_modifier(obj, "loop")
    live.settings_of(mod).levels = 2
    expected = core_result(mesh_io, obj, "loop", 2, uv_smooth=live.settings_of(mod).uv_smooth)
    results = [o.name for o in live.owned_results(mod)]
    with bpy.context.temp_override(object=obj, active_object=obj):
        assert bpy.ops.object.subdivision_schemes_apply_modifier(
            modifier=mod.name) == {'FINISHED'}
    assert not live.carriers(obj)
    assert not any(name in bpy.data.objects for name in results)
    applied = mesh_io.mesh_to_polymesh(obj.data)
    assert applied.n_faces == expected.n_faces
    assert np.abs(applied.positions - expected.positions).max() < 1e-5
    assert set(applied.uv_maps) == set(expected.uv_maps)
    for name in expected.uv_maps:
        assert np.abs(applied.uv_maps[name] - expected.uv_maps[name]).max() < 1e-5


def test_apply_on_shared_mesh_is_refused_cleanly(live):
    obj = add_object("cube")
    mod = live.add_modifier(obj, "loop")
    other = obj.copy()
    bpy.context.scene.collection.objects.link(other)
    with bpy.context.temp_override(object=obj, active_object=obj):
        with pytest.raises(RuntimeError, match="multi-user"):
            bpy.ops.object.subdivision_schemes_apply_modifier(modifier=mod.name)
    assert live.carriers(obj) and len(obj.data.polygons) == 6


def test_blenders_own_apply_works_too(live, mesh_io):
    obj = add_object("cube")
    mod = live.add_modifier(obj, "mid_edge")
    expected = core_result(mesh_io, obj, "mid_edge", 1)
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.modifier_apply(modifier=mod.name)
    assert len(obj.data.polygons) == expected.n_faces


def test_cache_forgotten_after_undo_or_load(live, mesh_io):
    obj = add_object("cube")
    live.add_modifier(obj, "loop")
    live.handlers.on_file_or_undo(None)
    assert not live.cache.state.entries
    move_vertices(obj)
    assert_same(evaluated(obj), core_result(mesh_io, obj, "loop", 1))


def test_ui_edits_are_debounced_into_one_update(live, mesh_io, monkeypatch):
    """With an event loop (the UI), edits only mark the cage; one timer run
    updates it once, the render result later when idle."""
    obj = add_object()
    mod = live.add_modifier(obj, "catmull_clark")
    monkeypatch.setattr(live.scheduling, "use_timers", lambda: True)
    calls = []
    original = live.scheduling.update_object
    monkeypatch.setattr(live.scheduling, "update_object",
                        lambda cage, render=None: calls.append(render) or original(cage, render))
    try:
        for seed in range(3):
            move_vertices(obj, seed=seed)
        assert calls == [] and obj.session_uid in live.cache.state.pending
        assert bpy.app.timers.is_registered(live.scheduling.flush)
        live.scheduling.flush()
        assert calls == [None]
        assert obj.session_uid in live.cache.state.render_stale     # render levels 2 != 1
        live.scheduling.flush_render()
        assert calls == [None, True] and not live.cache.state.render_stale
    finally:
        for timer in (live.scheduling.flush, live.scheduling.flush_render):
            if bpy.app.timers.is_registered(timer):
                bpy.app.timers.unregister(timer)
    assert_same(evaluated(obj), core_result(mesh_io, obj, "catmull_clark", 1))
    _viewport, render = live.owned_results(mod)
    assert len(render.data.polygons) == core_result(mesh_io, obj, "catmull_clark", 2).n_faces


def test_animated_levels_follow_the_frame(live):
    obj = add_object("cube")
    mod = live.add_modifier(obj, "catmull_clark")
    settings = live.settings_of(mod)
    path = live.setting_path(mod, "levels")      # the modifier input's RNA path
    settings.levels = 1
    obj.keyframe_insert(path, frame=1)
    settings.levels = 3
    obj.keyframe_insert(path, frame=10)
    scene = bpy.context.scene
    scene.frame_set(1)
    assert len(evaluated(obj)[1]) == 24
    scene.frame_set(10)
    assert len(evaluated(obj)[1]) == 6 * 64


def test_panel_draws_the_state_and_the_modifier_box_the_settings(live, installed_extension):
    """The panel (a recording layout) shows the face count and the modifiers
    above; every setting is an input of the modifier, with the scheme's
    options, so Blender draws them in the modifier's own box."""
    ui = importlib.import_module(f"{installed_extension}.ui")
    obj = add_object("cube")
    obj.modifiers.new("Mirror", "MIRROR")
    layout = RecordingLayout()
    for scheme in schemes.SCHEMES:
        mod = live.add_modifier(obj, scheme)
        ui.modifier_panel.draw_carrier(layout, bpy.context, obj, mod)
        assert live.settings_of(mod).scheme == scheme
        live.remove_modifier(obj, mod)
    assert any("faces" in text for text in layout.labels)
    assert any("Mirror" in text for text in layout.labels)
    names = {item.name for item in live.carrier.carrier_group().interface.items_tree}
    for setting in live.SETTINGS:
        assert setting.label in names
    for scheme in schemes.SCHEMES:
        for option in schemes.catalog.get_scheme(scheme).options:
            assert any(s.key in (option, f"{scheme}_{option}") for s in live.SETTINGS)


def test_vertex_groups_reach_the_evaluated_mesh_and_apply(live, mesh_io):
    """Weights are carried like Blender's modifier carries them (linearly,
    membership kept), so an Armature below the carrier finds its groups."""
    obj = add_object()
    n = len(obj.data.vertices)
    left = obj.vertex_groups.new(name="Left")
    left.add([i for i in range(n) if obj.data.vertices[i].co.x > 0], 0.75, 'REPLACE')
    obj.vertex_groups.new(name="Empty")
    mod = live.add_modifier(obj, "catmull_clark")
    live.settings_of(mod).uv_smooth = "none"
    depsgraph = bpy.context.evaluated_depsgraph_get()
    shown = mesh_io.read_vertex_groups(obj, obj.evaluated_get(depsgraph).data)
    theirs_obj = obj.copy()
    theirs_obj.modifiers.clear()
    bpy.context.scene.collection.objects.link(theirs_obj)
    sub = theirs_obj.modifiers.new("Subdivision", "SUBSURF")
    sub.levels, sub.use_limit_surface = 1, False
    depsgraph = bpy.context.evaluated_depsgraph_get()
    theirs_eval = theirs_obj.evaluated_get(depsgraph)
    theirs = mesh_io.read_vertex_groups(theirs_obj, theirs_eval.data)
    ours_positions = evaluated(obj)[0]
    their_positions = np.array([v.co for v in theirs_eval.data.vertices])
    order = [int(np.argmin(np.linalg.norm(their_positions - p, axis=1))) for p in ours_positions]
    for name in ("Left", "Empty"):
        # Blender 5.1+ also keeps zero-weight new vertices as members (see
        # tests/refiner/test_carried_data_blender.py, assert_membership)
        extra = np.isnan(shown[name]) & ~np.isnan(theirs[name][order])
        if bpy.app.version < (5, 1, 0):
            assert not extra.any(), name
        assert (theirs[name][order][extra] == 0).all(), name
        assert not (~np.isnan(shown[name]) & np.isnan(theirs[name][order])).any(), name
        member = ~np.isnan(shown[name])
        assert np.abs(shown[name][member] - theirs[name][order][member]).max(initial=0) < 1e-6
    bpy.data.objects.remove(theirs_obj)
    # weight-only edits are seen too
    left.add([0], 0.1, 'REPLACE')
    obj.data.update()
    bpy.context.view_layer.update()
    depsgraph = bpy.context.evaluated_depsgraph_get()
    assert mesh_io.read_vertex_groups(obj, obj.evaluated_get(depsgraph).data)["Left"][0] == \
        pytest.approx(0.1)
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.subdivision_schemes_apply_modifier(modifier=mod.name)
    assert [g.name for g in obj.vertex_groups] == ["Left", "Empty"]
    assert mesh_io.read_vertex_groups(obj)["Left"][0] == pytest.approx(0.1)
