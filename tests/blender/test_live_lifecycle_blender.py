"""Every way a user ends a live modifier or its object leaves nothing behind,
and the modifier survives renames, undo, saving, appending, linking and
copy/paste, with the add-on installed from the zip.

Counted before and after: ``bpy.data.objects``, ``bpy.data.meshes``, the
carrier node group's users and the hidden helper objects."""

import importlib

import pytest

bpy = pytest.importorskip("bpy")
import addon_utils  # noqa: E402

pytestmark = pytest.mark.blender


@pytest.fixture
def live(installed_extension, empty_scene):
    return importlib.import_module(f"{installed_extension}.operators.live_modifier")


def suzanne(name="Suzanne"):
    bpy.ops.mesh.primitive_monkey_add()
    obj = bpy.context.object
    obj.name = obj.data.name = name
    return obj


def faces(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return len(obj.evaluated_get(depsgraph).data.polygons)


def move_a_vertex(obj, dz=0.1):
    obj.data.vertices[0].co.z += dz
    obj.data.update()
    bpy.context.view_layer.update()


def helpers(live):
    return sorted(obj.name for obj in bpy.data.objects if live.is_helper(obj))


def carrier_users():
    return sum(g.users for g in bpy.data.node_groups if g.get("subdivision_schemes_carrier"))


def snapshot(live):
    return {"objects": sorted(o.name for o in bpy.data.objects),
            "meshes": len(bpy.data.meshes), "helpers": helpers(live),
            "carrier users": carrier_users()}


def nothing_but(live, *objects):
    """What is left after a modifier ended: exactly ``objects`` and the meshes
    they use (a deleted cage's own mesh stays as Blender leaves it: unused
    until purged), no helper, no helper mesh, no user of the carrier group."""
    bpy.context.view_layer.update()
    assert sorted(o.name for o in bpy.data.objects) == sorted(o.name for o in objects)
    used = sorted(m.name for m in bpy.data.meshes if m.users)
    assert used == sorted({o.data.name for o in objects if o.data})
    assert not [m for m in bpy.data.meshes if m.name.startswith(live.RESULT_PREFIX)]
    assert helpers(live) == []
    assert carrier_users() == 0


def with_modifier(live, scheme="catmull_clark", name="Suzanne", above=False):
    """Suzanne with a live modifier (below an Array of two heads: ``above``)."""
    obj = suzanne(name)
    if above:
        array = obj.modifiers.new("Array", "ARRAY")
        array.count, array.relative_offset_displace = 2, (1.5, 0.0, 0.0)
    mod = live.add_modifier(obj, scheme)
    bpy.context.view_layer.update()
    return obj, mod


def expected_faces(live, obj, mod):
    """The faces of the carrier's result, from the core's own count of what
    reaches the carrier."""
    core = importlib.import_module(live.__name__.rsplit(".", 2)[0] + ".schemes")
    settings = live.settings_of(mod)
    return core.predict_faces(live.read_input(obj, mod, False), settings.scheme,
                              settings.levels, **settings.scheme_options())


def works(live, obj, mod):
    """The modifier is live: its result has the right faces before and after
    a vertex moves, without an error."""
    assert faces(obj) == expected_faces(live, obj, mod)
    move_a_vertex(obj)
    assert live.error_of(mod) is None
    assert faces(obj) == expected_faces(live, obj, mod)


def in_context(obj):
    return bpy.context.temp_override(object=obj, active_object=obj, selected_objects=[obj],
                                     selected_editable_objects=[obj])


# ------------------------------------------------------------ ending it
def test_blenders_apply_leaves_nothing(live):
    obj, mod = with_modifier(live, above=True)
    assert len(helpers(live)) == 3     # the viewport and render results, the Array's input
    expected = expected_faces(live, obj, mod)
    with in_context(obj):
        bpy.ops.object.modifier_apply(modifier="Array")
        bpy.ops.object.modifier_apply(modifier=mod.name)
    assert len(obj.data.polygons) == expected
    nothing_but(live, obj)


def test_the_add_ons_apply_leaves_nothing(live):
    obj, mod = with_modifier(live)
    expected = expected_faces(live, obj, mod)
    assert live.apply_modifier(obj, mod) is None
    assert len(obj.data.polygons) == expected
    nothing_but(live, obj)


def test_the_remove_button_leaves_nothing(live):
    obj, mod = with_modifier(live, above=True)
    with in_context(obj):
        bpy.ops.object.modifier_remove(modifier=mod.name)
    nothing_but(live, obj)


@pytest.mark.parametrize("how", ["delete", "data"])
def test_deleting_the_cage_frees_everything(live, how):
    """Ctrl+X / X (and the Outliner's Delete, which runs the same deletion)
    or ``bpy.data.objects.remove``: the cage is freed with its helpers, so the
    next object of that name gets the name."""
    obj, _mod = with_modifier(live, above=True)
    if how == "delete":
        with in_context(obj):
            bpy.ops.object.delete()
    else:
        bpy.data.objects.remove(obj)
    bpy.context.view_layer.update()
    bpy.ops.outliner.orphans_purge(do_recursive=True)
    assert helpers(live) == []
    assert not bpy.data.objects and not bpy.data.meshes
    assert carrier_users() == 0
    again, mod = with_modifier(live)
    assert again.name == "Suzanne"
    works(live, again, mod)                        # no stale cache under a reused name
    assert live.cache.state.timing["action"] == "positions"


def test_purge_after_delete_then_the_same_name_again(live):
    obj, _mod = with_modifier(live)
    with in_context(obj):
        bpy.ops.object.delete()
    bpy.ops.outliner.orphans_purge(do_recursive=True)
    again, mod = with_modifier(live, scheme="loop")
    works(live, again, mod)


# ------------------------------------------------------------ undo, redo, files
def undoable(step):
    bpy.ops.ed.undo_push(message="before")
    step()
    bpy.ops.ed.undo_push(message="after")


@pytest.mark.parametrize("ending", ["apply", "remove", "delete"])
def test_undo_brings_it_back_working_and_redo_ends_it_again(live, ending):
    obj, mod = with_modifier(live)
    name = mod.name

    def end():
        target = bpy.data.objects["Suzanne"]
        with in_context(target):
            if ending == "apply":
                bpy.ops.object.modifier_apply(modifier=name)
            elif ending == "remove":
                bpy.ops.object.modifier_remove(modifier=name)
            else:
                bpy.ops.object.delete()
        bpy.context.view_layer.update()

    undoable(end)
    bpy.ops.ed.undo()
    bpy.context.view_layer.update()
    obj = bpy.data.objects["Suzanne"]
    mod = obj.modifiers[name]
    assert live.is_carrier(mod)
    works(live, obj, mod)                          # live again after undo
    bpy.ops.ed.redo()
    bpy.context.view_layer.update()
    left = [bpy.data.objects["Suzanne"]] if ending != "delete" else []
    nothing_but(live, *left)


def test_a_new_file_and_revert(live, tmp_path):
    obj, mod = with_modifier(live)
    path = tmp_path / "cage.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    live.settings_of(mod).levels = 2
    bpy.ops.wm.revert_mainfile()
    obj = bpy.data.objects["Suzanne"]
    mod = live.carriers(obj)[0]
    assert live.settings_of(mod).levels == 1
    works(live, obj, mod)
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    assert not live.cache.state.entries and helpers(live) == []
    again, mod = with_modifier(live)
    works(live, again, mod)


def test_renaming_keeps_settings_and_result(live):
    obj, mod = with_modifier(live)
    live.settings_of(mod).levels = 2
    result = live.owned_results(mod)[0]
    mod.name = "Smooth"
    obj.name = "Head"
    bpy.context.view_layer.update()
    mod = obj.modifiers["Smooth"]
    assert live.settings_of(mod).levels == 2
    assert live.owned_results(mod)[0] == result
    assert result.subdivision_schemes_result.owner_name == "Head"
    works(live, obj, mod)
    assert live.cache.state.timing["action"] == "positions"


# ------------------------------------------------------------ other files
def saved(tmp_path, live, **kwargs):
    obj, mod = with_modifier(live, **kwargs)
    live.settings_of(mod).levels = 2
    path = tmp_path / "library.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    return path


def test_append_brings_a_working_modifier(live, tmp_path):
    path = saved(tmp_path, live, above=True)
    suzanne("Suzanne")                            # a name to clash with
    bpy.ops.wm.append(filepath=str(path / "Object" / "Suzanne"),
                      directory=str(path / "Object"), filename="Suzanne")
    bpy.context.view_layer.update()
    obj = bpy.data.objects["Suzanne.001"]
    mod = live.carriers(obj)[0]
    assert live.settings_of(mod).levels == 2
    works(live, obj, mod)
    for helper in live.helper_objects(mod):
        assert helper.subdivision_schemes_result.owner_name == "Suzanne.001"


def test_linking_shows_the_librarys_result_and_writes_nothing(live, tmp_path):
    path = saved(tmp_path, live)
    bpy.ops.wm.link(filepath=str(path / "Object" / "Suzanne"),
                    directory=str(path / "Object"), filename="Suzanne")
    bpy.context.view_layer.update()
    obj = bpy.data.objects["Suzanne"]
    assert obj.library is not None
    mod = live.carriers(obj)[0]
    shown = faces(obj)
    assert shown == expected_faces(live, obj, mod)     # the library's level-2 result
    bpy.context.scene.frame_set(2)                 # handlers run; nothing is written
    assert all(h.library is not None for h in live.helper_objects(mod))
    assert faces(obj) == shown
    assert not [o for o in bpy.data.objects if o.library is None]


def test_copy_and_paste_between_files(live, tmp_path):
    obj, mod = with_modifier(live, above=True)
    live.settings_of(mod).levels = 2
    for other in bpy.context.view_layer.objects:
        other.select_set(other == obj)
    bpy.ops.view3d.copybuffer()
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    bpy.ops.view3d.pastebuffer()
    bpy.context.view_layer.update()
    obj = bpy.data.objects["Suzanne"]
    mod = live.carriers(obj)[0]
    assert live.settings_of(mod).levels == 2
    works(live, obj, mod)


def test_a_file_opens_without_the_add_on_and_works_when_it_is_back(live, tmp_path,
                                                                 installed_extension):
    path = saved(tmp_path, live)
    addon_utils.disable(installed_extension, default_set=True)
    try:
        bpy.ops.wm.open_mainfile(filepath=str(path))
        obj = bpy.data.objects["Suzanne"]
        shown = faces(obj)                         # the last result, from the file
        assert shown > 500 * 4
    finally:
        addon_utils.enable(installed_extension, default_set=True)
    live = importlib.import_module(f"{installed_extension}.operators.live_modifier")
    bpy.ops.wm.open_mainfile(filepath=str(path))
    obj = bpy.data.objects["Suzanne"]
    mod = live.carriers(obj)[0]
    assert faces(obj) == shown == expected_faces(live, obj, mod)
    works(live, obj, mod)


def test_a_linked_duplicate_and_a_copy_get_their_own_helpers(live):
    obj, mod = with_modifier(live, above=True)
    for other in bpy.context.view_layer.objects:
        other.select_set(other == obj)
    with in_context(obj):
        bpy.ops.object.duplicate(linked=True)
    bpy.context.view_layer.update()
    copy = bpy.context.object
    assert copy != obj
    mine = set(h.name for h in live.helper_objects(live.carriers(obj)[0]))
    theirs = set(h.name for h in live.helper_objects(live.carriers(copy)[0]))
    assert mine and theirs and not mine & theirs
    with in_context(copy):
        bpy.ops.object.delete()
    bpy.context.view_layer.update()
    assert set(helpers(live)) == mine


def test_a_file_of_the_previous_version_is_migrated(live, tmp_path):
    """A version 1 file (settings in ``Object.subdivision_schemes_modifiers``,
    results pointing at their cage), reproduced as raw ID properties the way
    that version saved them: the settings move into the modifier's inputs,
    the old data goes, and the modifier is live."""
    obj, mod = with_modifier(live)
    group = mod.node_group
    old = bpy.data.node_groups.new("Subdivision Schemes Carrier", "GeometryNodeTree")
    old["subdivision_schemes_carrier"] = 1
    old.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    for name in ("Viewport Result", "Render Result"):
        old.interface.new_socket(name, in_out="INPUT", socket_type="NodeSocketObject")
    old.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    result = live.owned_results(mod)[0]
    mod.node_group = old
    key = next(i.identifier for i in old.interface.items_tree if i.name == "Viewport Result")
    compat = importlib.import_module(live.__name__.rsplit(".", 1)[0] + ".compat")
    compat.set_modifier_input(mod, key, result)
    store = compat.property_stores(obj)[0]      # where bpy.props data is kept
    store["subdivision_schemes_modifiers"] = [{"name": mod.name, "scheme": 2, "levels": 2,
                                               "boundary": 1, "viewport_result": result}]
    result.subdivision_schemes_result["owner"] = obj       # version 1's pointer
    bpy.data.node_groups.remove(group)
    path = tmp_path / "old.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    obj = bpy.data.objects["Suzanne"]
    mod = live.carriers(obj)[0]
    settings = live.settings_of(mod)
    assert (settings.scheme, settings.levels, settings.boundary) == ("loop", 2, "edge_and_corner")
    assert all("subdivision_schemes_modifiers" not in store.keys()
               for store in compat.property_stores(obj))
    assert "owner" not in live.owned_results(mod)[0].subdivision_schemes_result.keys()
    works(live, obj, mod)


def test_a_library_override_makes_it_editable(live, tmp_path):
    path = saved(tmp_path, live)
    bpy.ops.wm.link(filepath=str(path / "Object" / "Suzanne"),
                    directory=str(path / "Object"), filename="Suzanne")
    linked = bpy.data.objects["Suzanne"]
    for other in bpy.context.view_layer.objects:
        other.select_set(other == linked)
    bpy.context.view_layer.objects.active = linked
    with in_context(linked):
        bpy.ops.object.make_override_library()
    bpy.context.view_layer.update()
    obj = next(o for o in bpy.data.objects if o.override_library is not None
               and o.type == 'MESH' and not live.is_helper(o))
    mod = live.carriers(obj)[0]
    live.settings_of(mod).levels = 1
    bpy.context.view_layer.update()
    assert all(h.library is None for h in live.helper_objects(mod))
    assert faces(obj) == expected_faces(live, obj, mod)


def test_a_real_file_of_the_previous_version_is_migrated(live):
    """tests/data/live_modifier_v1.blend: saved by the previous version of the
    add-on with bpy 4.2 (a cube with "Loop Subdivision": levels 2, render 3,
    Keep Corners)."""
    from pathlib import Path
    path = Path(__file__).resolve().parent.parent / "data" / "live_modifier_v1.blend"
    bpy.ops.wm.open_mainfile(filepath=str(path))
    obj = bpy.data.objects["Cube"]
    mod = live.carriers(obj)[0]
    settings = live.settings_of(mod)
    assert (settings.scheme, settings.levels, settings.render_levels, settings.boundary) == \
        ("loop", 2, 3, "edge_and_corner")
    compat = importlib.import_module(live.__name__.rsplit(".", 1)[0] + ".compat")
    assert all("subdivision_schemes_modifiers" not in store.keys()
               for store in compat.property_stores(obj))
    for helper in live.helper_objects(mod):
        assert "owner" not in helper.subdivision_schemes_result.keys()
        assert helper.subdivision_schemes_result.owner_name == "Cube"
    works(live, obj, mod)
    assert not [g for g in bpy.data.node_groups if g.get("subdivision_schemes_carrier") == 1]


def test_enabling_the_add_on_on_an_open_file_of_the_previous_version(live,
                                                                   installed_extension):
    from pathlib import Path
    path = Path(__file__).resolve().parent.parent / "data" / "live_modifier_v1.blend"
    addon_utils.disable(installed_extension, default_set=True)
    try:
        bpy.ops.wm.open_mainfile(filepath=str(path))
    finally:
        addon_utils.enable(installed_extension, default_set=True)
    live = importlib.import_module(f"{installed_extension}.operators.live_modifier")
    obj = bpy.data.objects["Cube"]
    move_a_vertex(obj)                  # the first update migrates the file
    mod = live.carriers(obj)[0]
    assert live.settings_of(mod).levels == 2
    works(live, obj, mod)
