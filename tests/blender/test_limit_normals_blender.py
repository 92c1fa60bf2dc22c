"""Limit normals written as custom normals by Object > Subdivide."""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
from subdivision_schemes import schemes  # noqa: E402

pytestmark = pytest.mark.blender


def corner_normals(me):
    normals = np.empty(len(me.loops) * 3, np.float32)
    me.corner_normals.foreach_get("vector", normals) if hasattr(me, "corner_normals") \
        else me.loops.foreach_get("normal", normals)
    return normals.reshape(-1, 3).astype(float)


def as_polymesh(me):
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    return schemes.PolyMesh.from_faces(co.reshape(-1, 3).astype(float),
                                       [tuple(p.vertices) for p in me.polygons])


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_custom_normals_are_the_limit_normals(installed_extension, empty_scene, scheme):
    bpy.ops.mesh.primitive_torus_add(major_segments=12, minor_segments=8)
    obj = bpy.context.object
    bpy.ops.object.shade_smooth()        # custom normals show on smooth faces only
    from subdivision_schemes.operators.mesh_io import mesh_to_polymesh   # same edge order
    cage = mesh_to_polymesh(obj.data)
    assert bpy.ops.object.subdivision_schemes_subdivide(
        scheme=scheme, levels=2, use_limit_surface=True, use_limit_normals=True) == {'FINISHED'}
    me = obj.data
    expected = schemes.LimitEvaluator(cage, scheme).vertex_normals(2)
    corners = np.empty(len(me.loops), np.int32)
    me.loops.foreach_get("vertex_index", corners)
    got = corner_normals(me)
    cosine = np.einsum("ij,ij->i", got, expected[corners])
    assert me.has_custom_normals
    assert cosine.min() > np.cos(np.radians(0.05))        # Blender stores them compressed
    # Blender's own normals of the same mesh are further from the limit's
    plain = bpy.data.meshes.new("plain")
    plain.from_pydata(as_polymesh(me).positions.tolist(), [],
                      [tuple(p.vertices) for p in me.polygons])
    plain.shade_smooth()
    own = corner_normals(plain)
    assert np.einsum("ij,ij->i", own, expected[corners]).min() < cosine.min()
