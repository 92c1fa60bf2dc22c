"""UV smoothing (face-varying refinement) against Blender's Subdivision Surface modifier.

Reference: the modifier itself through bpy (``blender_reference.blender_subsurf_uv``),
on Blender's own primitives with their UV maps (the cube's cross layout, Suzanne,
a UV sphere with its seam and pole fans, an open grid), with and without random
edge and vertex creases, both boundary modes, every ``uv_smooth`` mode, levels 1
and 2.  Corners are paired through the vertex matching of ``match_meshes`` and
each face's cyclic order (``match_corners``).  Blender stores UVs as float32,
so the tolerance is 1e-6 (largest differences seen: 2.4e-7).
"""

import numpy as np
import pytest

import meshes
import schemes

bpy = pytest.importorskip("bpy")
from blender_reference import blender_subsurf_uv, match_corners  # noqa: E402

pytestmark = pytest.mark.blender
TOLERANCE = 1e-6
MODES = schemes.UV_SMOOTH_MODES
PRIMITIVES = {
    "cube": ("primitive_cube_add", {}),
    "monkey": ("primitive_monkey_add", {}),
    "uv_sphere": ("primitive_uv_sphere_add", {"segments": 12, "ring_count": 6}),
    "grid": ("primitive_grid_add", {"x_subdivisions": 4, "y_subdivisions": 3}),
}


def _primitive(operator, **options):
    """A Blender primitive as a PolyMesh with its "UVMap"."""
    getattr(bpy.ops.mesh, operator)(**options)
    ob = bpy.context.active_object
    me = ob.data
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    uv = np.empty(len(me.loops) * 2, np.float32)
    me.attributes["UVMap"].data.foreach_get("vector", uv)
    pm = schemes.PolyMesh.from_faces(co.reshape(-1, 3).astype(float),
                                     [list(p.vertices) for p in me.polygons])
    pm.uv_maps["UVMap"] = uv.reshape(-1, 2).astype(float)
    bpy.data.objects.remove(ob)
    bpy.data.meshes.remove(me)
    return pm


@pytest.fixture(scope="module")
def primitives():
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    return {name: _primitive(op, **kw) for name, (op, kw) in PRIMITIVES.items()}


def uv_distance(ours, blender_result):
    positions, faces, uv = blender_result
    pairs = match_corners(ours, positions, faces, same_point=1e-6)
    assert pairs is not None, "vertices or faces do not match Blender's"
    return float(np.abs(ours.uv_maps["UVMap"] - uv[pairs]).max())


def cage(primitives, name, creased, seed=3):
    mesh = primitives[name]
    return meshes.with_random_creases(mesh, seed=seed) if creased else mesh


@pytest.mark.parametrize("levels", [1, 2])
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("creased", [False, True], ids=["smooth", "creased"])
@pytest.mark.parametrize("name", list(PRIMITIVES))
def test_uv_smooth_matches_blender(primitives, name, creased, boundary, mode, levels):
    mesh = cage(primitives, name, creased)
    ours = schemes.subdivide(mesh, "catmull_clark", levels, boundary=boundary,
                             uv_smooth=mode)
    assert ours.metadata["uv_smooth"] == mode
    distance = uv_distance(ours, blender_subsurf_uv(mesh, levels, boundary, mode))
    assert distance <= TOLERANCE, f"largest UV difference {distance:.3g}"


@pytest.mark.parametrize("seed", [3, 4, 5, 6, 7, 8, 9, 10])
@pytest.mark.parametrize("mode", ["preserve_corners_and_junctions",
                                  "preserve_corners_junctions_and_concave"])
def test_dependent_sharpness_matches_blender_at_level_3(primitives, mode, seed):
    """Junction modes with semi-sharp creases ending at two-valued seam vertices
    (OpenSubdiv's "dependent sharpness", fvar.py ``_dependent_sharpness``),
    with semi-sharp seams among them (seed 3, vertices 387 and 447)."""
    mesh = cage(primitives, "monkey", True, seed=seed)
    ours = schemes.subdivide(mesh, "catmull_clark", 3, uv_smooth=mode)
    distance = uv_distance(ours, blender_subsurf_uv(mesh, 3, "edge_only", mode))
    assert distance <= TOLERANCE, f"largest UV difference {distance:.3g}"


@pytest.mark.parametrize("name", ["cube", "monkey", "uv_sphere", "grid"])
def test_the_meshes_tell_the_modes_apart(primitives, name):
    """The comparisons above are not vacuous: on every primitive some modes
    give different UVs, in Blender as here."""
    mesh = primitives[name]
    ours = {mode: schemes.subdivide(mesh, "catmull_clark", 2, uv_smooth=mode)
            .uv_maps["UVMap"] for mode in ("none", "preserve_boundaries", "smooth_all")}
    assert np.abs(ours["none"] - ours["smooth_all"]).max() > 1e-3
    theirs = {mode: blender_subsurf_uv(mesh, 2, "edge_only", mode)[2]
              for mode in ("none", "smooth_all")}
    assert np.abs(theirs["none"] - theirs["smooth_all"]).max() > 1e-3
    if name != "grid":     # the grid's one island is flat: only its corners differ
        assert np.abs(ours["preserve_boundaries"] - ours["smooth_all"]).max() > 1e-3


@pytest.mark.parametrize("levels", [1, 2])
@pytest.mark.parametrize("mode", ["none", "preserve_corners", "preserve_boundaries"])
@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("name", list(PRIMITIVES))
def test_limit_uvs_match_blender(primitives, name, boundary, mode, levels):
    """Use Limit Surface: Blender evaluates the face-varying patches, i.e. the
    limit of the FVar mesh (OpenSubdiv's LimitFaceVarying); ours applies the
    scheme's limit on the FVar mesh (fvar.py)."""
    mesh = primitives[name]
    ours = schemes.subdivide(mesh, "catmull_clark", levels, boundary=boundary,
                             uv_smooth=mode, limit=True)
    blender = blender_subsurf_uv(mesh, levels, boundary, mode, limit=True)
    distance = uv_distance(ours, blender)
    assert distance <= TOLERANCE, f"largest UV difference {distance:.3g}"


@pytest.mark.parametrize("levels", [1, 2])
@pytest.mark.parametrize("name", list(PRIMITIVES))
def test_smooth_all_limit_uvs_match_blender_at_high_quality(primitives, name, levels):
    """With "All", a UV corner of one face is a crease value whose exact limit is
    the (1/6, 2/3, 1/6) mask; Blender's default quality 3 approximates its patch
    (off by up to 8.7e-4 here, as for positions at smooth boundary corners in
    test_catmull_clark_blender.py) and converges to ours at quality 10."""
    mesh = primitives[name]
    ours = schemes.subdivide(mesh, "catmull_clark", levels, uv_smooth="smooth_all",
                             limit=True)
    blender = blender_subsurf_uv(mesh, levels, "edge_only", "smooth_all", limit=True,
                                 quality=10)
    distance = uv_distance(ours, blender)
    assert distance <= TOLERANCE, f"largest UV difference {distance:.3g}"
