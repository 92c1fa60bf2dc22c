"""The installed extension's operator against Blender's modifier on the same object.

This is the user's path end to end: zip -> install -> Object > Subdivide,
reading creases from ``crease_edge``/``crease_vert`` and writing the result
back, compared with a SUBSURF modifier on a copy of the same mesh.
"""

import numpy as np
import pytest

import schemes

bpy = pytest.importorskip("bpy")
from blender_reference import BOUNDARY, match_meshes  # noqa: E402

pytestmark = pytest.mark.blender


def creased_suzanne(seed):
    bpy.ops.mesh.primitive_monkey_add()
    obj = bpy.context.object
    me = obj.data
    rng = np.random.default_rng(seed)
    edges = np.where(rng.random(len(me.edges)) < 0.3, rng.choice([0.3, 0.6, 1.0], len(me.edges)),
                     0.0).astype(np.float32)
    verts = np.where(rng.random(len(me.vertices)) < 0.1, 1.0, 0.0).astype(np.float32)
    me.attributes.new("crease_edge", "FLOAT", "EDGE").data.foreach_set("value", edges)
    me.attributes.new("crease_vert", "FLOAT", "POINT").data.foreach_set("value", verts)
    return obj


def modifier_result(obj, levels, boundary):
    copy = obj.copy()
    copy.data = obj.data.copy()
    bpy.context.scene.collection.objects.link(copy)
    mod = copy.modifiers.new("Subdivision", "SUBSURF")
    mod.levels = mod.render_levels = levels
    mod.use_limit_surface = False
    mod.boundary_smooth = BOUNDARY[boundary]
    evaluated = copy.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    faces = [tuple(p.vertices) for p in mesh.polygons]
    evaluated.to_mesh_clear()
    return co.reshape(-1, 3).astype(float), faces


def object_as_polymesh(obj):
    me = obj.data
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    return schemes.PolyMesh.from_faces(co.reshape(-1, 3), [tuple(p.vertices) for p in me.polygons])


@pytest.mark.parametrize("levels", [1, 2])
@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
def test_operator_matches_the_modifier(installed_extension, empty_scene, levels, boundary):
    obj = creased_suzanne(seed=levels)
    reference = modifier_result(obj, levels, boundary)
    result = bpy.ops.object.subdivision_schemes_subdivide(
        scheme="catmull_clark", levels=levels, boundary=boundary)
    assert result == {"FINISHED"}
    distance, same_faces, message = match_meshes(object_as_polymesh(obj), *reference)
    assert same_faces, message
    assert distance <= 1e-5
    assert "crease_edge" in obj.data.attributes       # the result carries its creases
    assert obj.data.validate() is False


def test_refused_input_leaves_the_object_untouched(installed_extension, empty_scene):
    bpy.ops.mesh.primitive_plane_add()
    obj = bpy.context.object
    me = obj.data
    # a triangle on edge (0, 1) that runs along it in the same direction as the plane
    me.vertices.add(1)
    me.vertices[-1].co = (0, 0, 1)
    me.loops.add(3)
    me.polygons.add(1)
    me.loops[-3].vertex_index, me.loops[-2].vertex_index, me.loops[-1].vertex_index = 0, 1, 4
    me.polygons[-1].loop_start = len(me.loops) - 3
    me.update(calc_edges=True)
    before = (len(me.vertices), len(me.polygons), me.name)
    with pytest.raises(RuntimeError, match=r"faces 1 and 0 are oriented inconsistently across edge \(0, 1\)"):
        bpy.ops.object.subdivision_schemes_subdivide(scheme="catmull_clark", levels=1)
    assert obj.data == me
    assert (len(me.vertices), len(me.polygons), me.name) == before


def test_linked_duplicates_stay_linked_and_the_old_mesh_goes(installed_extension, empty_scene):
    """A mesh shared by two selected objects is subdivided once; both get the
    new mesh, which takes the old one's name, and the old one is removed."""
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.object
    twin = obj.copy()
    bpy.context.scene.collection.objects.link(twin)
    old, name = obj.data.as_pointer(), obj.data.name
    twin.select_set(True)
    assert bpy.ops.object.subdivision_schemes_subdivide(scheme="loop", levels=1) == {'FINISHED'}
    assert obj.data == twin.data and obj.data.name == name
    assert len(obj.data.polygons) == 12 * 4
    assert old not in [m.as_pointer() for m in bpy.data.meshes]
