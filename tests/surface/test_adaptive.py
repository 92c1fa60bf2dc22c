"""Adaptive refinement / continuous level of detail (schemes/surface/adaptive.py), no bpy.

Crack-free means: a closed input gives a closed 2-manifold (every edge has two
faces: no T-junctions, no holes), the same Euler characteristic, no duplicated
vertices, with mixed levels present; every vertex lies on the limit surface
(it is one of the uniform ``subdivide(..., max_level, limit=True)`` vertices,
since all parameters are dyadic); uniform targets give exactly the uniform
limit vertex set; near faces are refined more than far ones.

The evaluator is ``schemes.surface.evaluate.LimitEvaluator``.
"""

import types

import numpy as np
import pytest

import schemes
from schemes.surface.adaptive import AdaptiveTessellator, adaptive_subdivide
from schemes.surface.camera import camera_pixel_size
from schemes.surface.evaluate import LimitEvaluator
from schemes.core.mesh import INDEX
from schemes.refinement.triangulate import triangulate


def cKDTree(points):
    """SciPy's KD-tree; the tests that use it skip where SciPy is absent (the
    bpy 4.2 / 5.3 compatibility venvs)."""
    return pytest.importorskip("scipy.spatial").cKDTree(points)
from meshes import cube, mixed_closed, open_grid, suzanne, torus_grid


def evaluator_for(mesh, scheme, **options):
    return LimitEvaluator(mesh, scheme, **options)


# ================================================================= helpers
def look_at(eye, target, up=(0, 0, 1)):
    """World-to-camera matrix (camera looks down -Z)."""
    eye, target, up = (np.asarray(x, float) for x in (eye, target, up))
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    true_up = np.cross(back, right)
    rot = np.stack([right, true_up, back])
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rot, -rot @ eye
    return m


def camera(eye, target=(0, 0, 0), resolution=(320, 240), lens=50.0):
    return {"matrix": look_at(eye, target), "resolution": resolution, "lens": lens}


def edge_face_counts(pm):
    return np.bincount(pm.corner_edges, minlength=pm.n_edges)


def euler(pm):
    return pm.n_vertices - pm.n_edges + pm.n_faces


def assert_crack_free(result, source):
    """Closed input: every edge has two faces. Open input (Suzanne's eyes):
    edges with one face only lie on the input's boundary, i.e. their vertices
    are the boundary vertices of a uniform limit mesh (checked by the caller
    through ``boundary_on``)."""
    counts = edge_face_counts(result)
    source_counts = edge_face_counts(source)
    if (source_counts == 2).all():
        assert (counts == 2).all(), f"{(counts != 2).sum()} edges without two faces"
    else:
        assert counts.max() == 2 and counts.min() >= 1
        uniform = schemes.subdivide(source, result.metadata["scheme"],
                                    int(result.metadata["adaptive_levels"][1]), limit=True)
        ours = np.unique(result.edges[counts == 1])
        theirs = np.unique(uniform.edges[edge_face_counts(uniform) == 1])
        distance, _ = cKDTree(uniform.positions[theirs]).query(result.positions[ours])
        assert distance.max() < 1e-9, "an inner edge lost a face (a crack)"
    assert euler(result) == euler(source)
    distance, _ = cKDTree(result.positions).query(result.positions, k=2)
    assert distance[:, 1].min() > 1e-9, "duplicated vertices"
    # consistent orientation: each edge is used once in each direction
    nxt = np.roll(np.arange(result.n_corners), -1)
    starts = result.face_offsets[:-1]
    ends = result.face_offsets[1:] - 1
    nxt[ends] = starts
    a, b = result.corner_verts, result.corner_verts[nxt]
    directed = a * result.n_vertices + b
    assert len(np.unique(directed)) == len(directed)
    assert_edges_match_corners(result)


def assert_edges_match_corners(result):
    """Each edge once, and each corner's edge joins it to the next corner of its
    face: the same edges as ``build_edges`` makes from the faces."""
    from schemes.core.mesh import build_edges
    expected, _ = build_edges(result.face_offsets, result.corner_verts, result.n_vertices)
    ours = np.sort(result.edges, axis=1)
    assert len(np.unique(ours, axis=0)) == len(ours) == len(expected)
    assert np.array_equal(np.unique(ours, axis=0), expected)
    nxt = np.roll(np.arange(result.n_corners), -1)
    nxt[result.face_offsets[1:] - 1] = result.face_offsets[:-1]
    pairs = np.sort(np.stack([result.corner_verts, result.corner_verts[nxt]], axis=1), axis=1)
    assert np.array_equal(ours[result.corner_edges], pairs)


def assert_on_uniform_limit(result, mesh, scheme, level, tol=1e-9):
    uniform = schemes.subdivide(mesh, scheme, level, limit=True)
    distance, _ = cKDTree(uniform.positions).query(result.positions)
    assert distance.max() < tol, distance.max()
    return uniform


SCHEME_MESHES = [("catmull_clark", cube), ("catmull_clark", suzanne),
                 ("loop", lambda: triangulate(cube())), ("loop", lambda: triangulate(torus_grid()))]


# =================================================================== tests
@pytest.mark.parametrize("scheme,make", SCHEME_MESHES)
@pytest.mark.parametrize("level", [1, 2, 3])
def test_uniform_targets_give_the_uniform_limit_vertices(scheme, make, level):
    mesh = make()
    ev = evaluator_for(mesh, scheme)
    for kwargs in ({}, {"flatness": 0.0}):
        result = adaptive_subdivide(mesh, scheme, max_level=level, evaluator=ev, **kwargs)
        uniform = schemes.subdivide(mesh, scheme, level, limit=True)
        assert result.n_vertices == uniform.n_vertices
        assert result.n_faces == uniform.n_faces
        distance, _ = cKDTree(uniform.positions).query(result.positions)
        assert distance.max() < 1e-9
        assert_crack_free(result, mesh)


LOD_MESHES = [("catmull_clark", suzanne), ("catmull_clark", lambda: torus_grid(24, 12)),
              ("loop", lambda: triangulate(torus_grid(24, 12))),
              ("loop", lambda: triangulate(suzanne()))]


@pytest.mark.parametrize("scheme,make", LOD_MESHES)
def test_camera_gives_mixed_levels_without_cracks(scheme, make):
    mesh = make()
    ev = evaluator_for(mesh, scheme)
    cam = camera((2.2, 0.3, 1.2), (0.6, 0.0, 0.0))
    tess = AdaptiveTessellator(mesh, scheme, evaluator=ev)
    levels = tess.patch_levels(max_level=5, camera=cam, pixel_tolerance=4.0)
    assert len(np.unique(levels)) >= 3, np.unique(levels)
    result = tess.tessellate(levels)
    assert_crack_free(result, mesh)
    assert_on_uniform_limit(result, mesh, scheme, 5)
    assert set(np.unique(result.face_attributes["adaptive_level"])) == set(np.unique(levels))


@pytest.mark.parametrize("scheme,make", SCHEME_MESHES[:3:2])
def test_unbalanced_jumps_are_still_crack_free(scheme, make):
    mesh = make()
    ev = evaluator_for(mesh, scheme)
    tess = AdaptiveTessellator(mesh, scheme, evaluator=ev)
    rng = np.random.default_rng(1)
    levels = rng.integers(tess.patch_level, 5, tess.n_patches)
    result = tess.tessellate(levels)
    assert_crack_free(result, mesh)
    assert_on_uniform_limit(result, mesh, scheme, 4)
    assert result.face_sizes.max() > tess.k        # transition n-gons
    balanced = tess.balanced(levels)
    assert (balanced >= levels).all()
    # neighbours differ by at most one after balancing
    edge_faces = [[] for _ in range(tess.patch.n_edges)]
    for f, edges in enumerate(tess.ce):
        for e in edges:
            edge_faces[e].append(balanced[f])
    assert max(max(x) - min(x) for x in edge_faces) <= 1


def test_near_faces_are_refined_more_than_far_ones():
    mesh = torus_grid(24, 12)
    ev = evaluator_for(mesh, "catmull_clark")
    tess = AdaptiveTessellator(mesh, "catmull_clark", evaluator=ev)
    eye = np.array([3.0, 0.0, 0.8])
    cam = camera(eye, (1.0, 0.0, 0.0))
    levels = tess.patch_levels(max_level=5, camera=cam, pixel_tolerance=16.0,
                               balance=False)
    centres = mesh.positions[mesh.corner_verts.reshape(-1, 4)].mean(axis=1)
    distance = np.linalg.norm(centres - eye, axis=1)
    near, far = distance < np.quantile(distance, 0.2), distance > np.quantile(distance, 0.8)
    assert levels[near].mean() > levels[far].mean() + 0.5
    # moving the camera away lowers the face count; closer raises it
    counts = [adaptive_subdivide(mesh, "catmull_clark", max_level=5, evaluator=ev,
                                 camera=camera(eye * s, (0, 0, 0)), pixel_tolerance=2.0).n_faces
              for s in (0.8, 1.5, 4.0)]
    assert counts[0] > counts[1] > counts[2], counts


def test_flatness_refines_curved_patches_only():
    # a planar grid stays at the lowest level, however fine the tolerance
    flat = open_grid(6, 5, bump=0.0)
    ev = evaluator_for(flat, "catmull_clark")
    levels = AdaptiveTessellator(flat, "catmull_clark", evaluator=ev).patch_levels(
        max_level=4, flatness=1e-6)
    assert (levels == 0).all()
    mesh = suzanne()
    ev = evaluator_for(mesh, "catmull_clark")
    tess = AdaptiveTessellator(mesh, "catmull_clark", evaluator=ev)
    counts = []
    for tol in (1e-2, 1e-3, 1e-4):
        levels = tess.patch_levels(max_level=5, flatness=tol)
        counts.append(tess.predict_faces(levels))
        result = tess.tessellate(levels)
        assert result.n_faces == counts[-1]
        assert_crack_free(result, mesh)
    assert counts[0] < counts[1] < counts[2]
    assert len(np.unique(tess.patch_levels(max_level=5, flatness=1e-3))) >= 2


def test_flatness_and_camera_take_the_smaller_level():
    mesh = suzanne()
    ev = evaluator_for(mesh, "catmull_clark")
    tess = AdaptiveTessellator(mesh, "catmull_clark", evaluator=ev)
    cam = camera((0, -3, 0.5))
    a = tess.patch_levels(max_level=4, camera=cam, balance=False)
    b = tess.patch_levels(max_level=4, flatness=1e-3, balance=False)
    both = tess.patch_levels(max_level=4, camera=cam, flatness=1e-3, balance=False)
    assert np.array_equal(both, np.minimum(a, b))


def test_corners_of_patches_equal_the_uniform_limit():
    mesh = suzanne()
    ev = evaluator_for(mesh, "catmull_clark")
    result = adaptive_subdivide(mesh, "catmull_clark", max_level=3, evaluator=ev,
                                camera=camera((0, -4, 0)), pixel_tolerance=8.0)
    level1 = schemes.subdivide(mesh, "catmull_clark", 1, limit=True)
    distance, _ = cKDTree(result.positions).query(level1.positions)
    assert distance.max() < 1e-9          # every level-1 vertex is present, on the limit


def test_camera_size_behind_and_offscreen():
    pts = np.array([[[0, 0, -10], [1, 0, -10], [1, 1, -10], [0, 1, -10]]], float)
    cam = {"matrix": np.eye(4), "resolution": (100, 100), "focal_px": 100.0}
    size = camera_pixel_size(pts, 4, cam)
    assert np.isclose(size[0], np.sqrt(2) * 10)
    farther = camera_pixel_size(pts * [1, 1, 2], 4, cam)
    assert np.isclose(farther[0], size[0] / 2)
    offscreen = camera_pixel_size(pts + [100, 0, 0], 4, {**cam, "offscreen_scale": 0.5})
    assert offscreen[0] < size[0]
    behind = camera_pixel_size(pts * [1, 1, -1], 4, cam)     # crossing/behind: finite
    assert np.isfinite(behind).all()
    ortho = camera_pixel_size(pts, 4, {**cam, "type": "ORTHO", "ortho_scale": 10.0})
    assert np.isclose(ortho[0], np.sqrt(2) * 10)
    by_position = camera_pixel_size(pts, 4, {"position": (0, 0, 0), "resolution": (100, 100),
                                             "focal_px": 100.0})
    assert np.isclose(by_position[0], np.sqrt(2) * 10)


def test_face_attributes_follow_the_base_face():
    mesh = cube()
    mesh.face_attributes["material_index"] = np.arange(6, dtype=np.int32)
    ev = evaluator_for(mesh, "catmull_clark")
    result = adaptive_subdivide(mesh, "catmull_clark", max_level=2, evaluator=ev)
    assert np.array_equal(np.bincount(result.face_attributes["material_index"]),
                          [16] * 6)


def test_refusals():
    mesh = cube()
    with pytest.raises(schemes.OptionError):
        adaptive_subdivide(mesh, "butterfly")
    ev = evaluator_for(mesh, "catmull_clark")
    with pytest.raises(schemes.BudgetError):
        adaptive_subdivide(mesh, "catmull_clark", max_level=3, evaluator=ev, max_faces=100)
    with pytest.raises(schemes.OptionError):
        adaptive_subdivide(mesh, "catmull_clark", max_level=-1, evaluator=ev)
    with pytest.raises(schemes.OptionError):
        adaptive_subdivide(mesh, "catmull_clark", evaluator=ev, camera=camera((0, -4, 0)),
                           pixel_tolerance=0)
    ev = evaluator_for(suzanne(), "catmull_clark")
    with pytest.raises(schemes.OptionError):        # Suzanne's patches are level 1
        adaptive_subdivide(suzanne(), "catmull_clark", max_level=0, evaluator=ev)


def test_real_evaluator_is_the_default():
    mesh = suzanne()
    result = adaptive_subdivide(mesh, "catmull_clark", max_level=3,
                                camera=camera((0, -4, 0)), pixel_tolerance=4.0)
    assert_crack_free(result, mesh)
    assert_on_uniform_limit(result, mesh, "catmull_clark", 3, tol=1e-6)


# ======================================================= bulk grids, caching
def creased(mesh):
    """Semi-sharp creases (sharpness 7: more local refinement steps than the
    bulk path takes) on every third edge."""
    mesh.edge_creases[::3] = 0.7
    return mesh


GRID_MESHES = [("catmull_clark", suzanne), ("catmull_clark", cube),
               ("catmull_clark", lambda: creased(torus_grid(12, 8))),
               ("loop", lambda: triangulate(suzanne())),
               ("loop", lambda: triangulate(torus_grid(12, 8))),
               ("loop", lambda: creased(triangulate(cube())))]


@pytest.mark.parametrize("scheme,make", GRID_MESHES)
def test_bulk_grids_equal_the_evaluator(scheme, make):
    """Every patch kind (regular, boundary, extraordinary, refined) in bulk
    gives the evaluator's own limit points."""
    mesh = make()
    ev = evaluator_for(mesh, scheme)
    tess = AdaptiveTessellator(mesh, scheme, evaluator=ev)
    faces = np.arange(tess.n_patches)
    for level in (0, 1, 3):
        grid = np.ones((17, 17), bool) if tess.k == 4 else np.tri(17, dtype=bool)[::-1]
        uv = np.argwhere(grid[::1 << (4 - level), ::1 << (4 - level)]) / (1 << level)
        ours = tess.grids.positions(faces, uv, ("test", level))
        theirs = ev.evaluate(np.repeat(faces, len(uv)), np.tile(uv[:, 0], len(faces)),
                             np.tile(uv[:, 1], len(faces))).positions
        assert np.abs(ours.reshape(-1, 3) - theirs).max() < 1e-10


@pytest.mark.parametrize("scheme,make", LOD_MESHES[1:3])
def test_reused_grids_give_the_fresh_result(scheme, make):
    """A camera move re-tessellates with the previous grids where levels stay."""
    mesh = make()
    ev = evaluator_for(mesh, scheme)
    tess = AdaptiveTessellator(mesh, scheme, evaluator=ev)
    near, far = (tess.patch_levels(max_level=4, camera=camera(eye, (0.6, 0, 0)),
                                   pixel_tolerance=4.0)
                 for eye in ((2.2, 0.3, 1.2), (3.5, 0.3, 1.2)))
    assert (near != far).any() and (near == far).any()
    tess.tessellate(near)
    moved = tess.tessellate(far)
    fresh = AdaptiveTessellator(mesh, scheme, evaluator=ev).tessellate(far)
    for name in ("face_offsets", "corner_verts", "edges", "corner_edges"):
        assert np.array_equal(getattr(moved, name), getattr(fresh, name)), name
    assert np.abs(moved.positions - fresh.positions).max() < 1e-12
    assert_crack_free(moved, mesh)


def test_limit_normals_and_a_plain_evaluator():
    """``limit_normals`` evaluates through the evaluator; an evaluator with only
    the public interface gives the same mesh."""
    mesh = suzanne()
    ev = evaluator_for(mesh, "catmull_clark")
    cam = camera((0, -4, 0))
    bulk = adaptive_subdivide(mesh, "catmull_clark", max_level=3, evaluator=ev, camera=cam)
    plain = types.SimpleNamespace(patch_mesh=ev.patch_mesh, base_face=ev.base_face,
                                  patch_level=ev.patch_level, evaluate=ev.evaluate)
    for kwargs in ({"evaluator": plain}, {"evaluator": ev, "limit_normals": True}):
        other = adaptive_subdivide(mesh, "catmull_clark", max_level=3, camera=cam, **kwargs)
        assert np.array_equal(other.corner_verts, bulk.corner_verts)
        assert np.abs(other.positions - bulk.positions).max() < 1e-10
    normals = other.point_attributes["limit_normal"]
    length = np.linalg.norm(normals, axis=1)
    assert np.isfinite(length).mean() > 0.99
    assert np.allclose(length[np.isfinite(length)], 1.0)


# ============================================= UVs, vertex groups, attributes
GROUP = ".vertex_group:side"


def with_data(mesh, seed=0):
    """``mesh`` with UV maps "random" (every edge a seam) and "vertex" (one UV per
    vertex: no seams), a float corner attribute, a vertex group (members:
    x > -0.2, one of weight 0), an int and a bool point attribute, and the
    index of each base face as a face attribute."""
    rng = np.random.default_rng(seed)
    mesh.uv_maps["random"] = rng.random((mesh.n_corners, 2))
    mesh.uv_maps["vertex"] = rng.random((mesh.n_vertices, 2))[mesh.corner_verts]
    mesh.corner_attributes["shade"] = rng.random((mesh.n_corners, 3)).astype(np.float32)
    weights = rng.uniform(0.1, 1.0, mesh.n_vertices)
    weights[mesh.positions[:, 0] <= -0.2] = np.nan
    weights[np.flatnonzero(~np.isnan(weights))[0]] = 0.0
    mesh.point_attributes[GROUP] = weights
    mesh.point_attributes["count"] = rng.integers(-5, 6, mesh.n_vertices).astype(np.int32)
    mesh.point_attributes["flag"] = rng.random(mesh.n_vertices) < 0.3
    mesh.face_attributes["base"] = np.arange(mesh.n_faces, dtype=np.int32)
    return mesh


def uniform_lookup(result, uniform, n_base):
    """For each result vertex its uniform vertex (same position), and for each
    result corner the uniform corner at that vertex in the same base face (UVs
    inside one base face are continuous, so any such corner has the reference UV)."""
    distance, vertex = cKDTree(uniform.positions).query(result.positions)
    assert distance.max() < 1e-9

    def keys(pm, verts):
        return verts * n_base + np.repeat(pm.face_attributes["base"], pm.face_sizes)
    theirs, ours = keys(uniform, uniform.corner_verts), keys(result, vertex[result.corner_verts])
    order = np.argsort(theirs, kind="stable")
    at = np.searchsorted(theirs[order], ours)
    assert (theirs[order][np.minimum(at, len(order) - 1)] == ours).all()
    return vertex, order[at]


def linear_reference(mesh, scheme, level, values):
    """Point values carried linearly inside the (triangulated) faces, by the
    uniform result's linear UV carry (``uv_smooth="none"``), and the uniform limit
    mesh; NaN (not a member) where the value is 0 and the point is not a base
    vertex that is a member (carry.py's rule)."""
    present = ~np.isnan(values)
    probe = mesh.copy()
    probe.uv_maps = {"w": np.stack([np.where(present, values, 0.0)[mesh.corner_verts],
                                    np.zeros(mesh.n_corners)], axis=1)}
    uniform = schemes.subdivide(probe, scheme, level, limit=True, uv_smooth="none")
    linear = np.zeros(uniform.n_vertices)
    linear[uniform.corner_verts] = uniform.uv_maps["w"][:, 0]
    keep = linear != 0
    keep[:mesh.n_vertices] |= present              # the base vertices keep their indices
    return uniform, np.where(keep, linear, np.nan)


DATA_MESHES = [("catmull_clark", cube), ("catmull_clark", mixed_closed),
               ("catmull_clark", suzanne),
               ("loop", lambda: triangulate(cube())), ("loop", mixed_closed)]


def adaptive_results(mesh, scheme):
    """Uniform (no camera) at levels 1 and 2, and mixed random levels up to 3
    (unbalanced: jumps of two levels too) with transition faces, each with the
    level its vertices are on."""
    tess = AdaptiveTessellator(mesh, scheme)
    out = [(tess.tessellate(tess.patch_levels(max_level=lv)), lv) for lv in (1, 2)]
    levels = np.random.default_rng(1).integers(tess.patch_level, 4, tess.n_patches)
    mixed = tess.tessellate(levels)
    assert (mixed.face_sizes > tess.k).any(), "no transition faces"
    return out + [(mixed, 3)]


@pytest.mark.parametrize("scheme,make", DATA_MESHES)
def test_uvs_are_linear_inside_each_patch(scheme, make):
    """Every output corner's UV is the linear interpolation of its base face's
    corner UVs at that corner's place: the uniform ``uv_smooth="none"`` result's
    UV at the same limit point in the same base face (transition corners too);
    float corner data likewise."""
    mesh = with_data(make())
    for result, level in adaptive_results(mesh, scheme):
        uniform = schemes.subdivide(mesh, scheme, level, limit=True, uv_smooth="none")
        _vertex, corner = uniform_lookup(result, uniform, mesh.n_faces)
        assert list(result.uv_maps) == ["random", "vertex"]
        for name, uv in result.uv_maps.items():
            assert uv.shape == (result.n_corners, 2)
            assert np.abs(uv - uniform.uv_maps[name][corner]).max() < 1e-12, name
        assert result.metadata["uv_smooth"] == "none"
        shade = result.corner_attributes["shade"]
        assert shade.dtype == np.float32 and shade.shape == (result.n_corners, 3)
        assert np.abs(shade - uniform.corner_attributes["shade"][corner]).max() < 1e-6


@pytest.mark.parametrize("scheme,make", DATA_MESHES)
def test_vertex_groups_are_linear_with_carry_membership(scheme, make):
    """Weights are linear inside each (triangulated) face; a point is a member
    where its weight is not 0 or where it is a member base vertex. Catmull-Clark:
    the uniform result's carried group, ints and bools included (Blender's rules,
    carry.py); Loop: the linear reference (Loop's uniform carry uses its masks)."""
    mesh = with_data(make())
    for result, level in adaptive_results(mesh, scheme):
        ours = result.point_attributes[GROUP]
        if scheme == "catmull_clark":
            uniform = schemes.subdivide(mesh, scheme, level, limit=True)
            expected = uniform.point_attributes[GROUP]
        else:
            uniform, expected = linear_reference(mesh, scheme, level, mesh.point_attributes[GROUP])
        vertex, _corner = uniform_lookup(result, uniform, mesh.n_faces)
        expected = expected[vertex]
        assert np.array_equal(np.isnan(ours), np.isnan(expected))
        assert np.abs(ours - expected)[~np.isnan(ours)].max() < 1e-12
        assert np.isnan(ours).any() and (ours == 0).any()       # non-members, a weight 0
        assert ours.dtype == mesh.point_attributes[GROUP].dtype
        assert result.point_attributes["flag"].dtype == np.bool_
        assert result.point_attributes["count"].dtype == np.int32
        if scheme == "catmull_clark" and make is cube:          # all quads: Blender's ints
            for name in ("count", "flag"):
                assert np.array_equal(result.point_attributes[name],
                                      uniform.point_attributes[name][vertex]), name
        assert np.array_equal(np.bincount(result.face_attributes["base"],
                                          minlength=mesh.n_faces) > 0,
                              np.ones(mesh.n_faces, bool))


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_uv_seams_stay_seams(scheme):
    """A cube whose UVs are continuous except around the top face's island: an
    output vertex has two UVs exactly where it lies on an output edge between
    the island and the rest, one elsewhere; the seam marks (``uv_seam``) follow
    their base edges onto exactly those output edges."""
    mesh = cube() if scheme == "catmull_clark" else triangulate(cube())
    mesh.face_attributes["base"] = np.arange(mesh.n_faces, dtype=np.int32)
    corner_face = np.repeat(np.arange(mesh.n_faces), mesh.face_sizes)
    low = mesh.positions[mesh.corner_verts][:, 2] < 0.99
    top = np.bincount(corner_face, weights=low, minlength=mesh.n_faces) == 0
    island = top[corner_face]
    mesh.uv_maps["map"] = (mesh.positions[mesh.corner_verts][:, :2] * 0.25 + 0.5
                           + np.where(island, 2.0, 0.0)[:, None])
    mesh.edge_attributes["uv_seam"] = np.bincount(mesh.corner_edges[island],
                                                  minlength=mesh.n_edges) == 1
    tess = AdaptiveTessellator(mesh, scheme)
    mixed = np.random.default_rng(2).integers(tess.patch_level, 4, tess.n_patches)
    for levels in (tess.patch_levels(max_level=2), mixed):
        result = tess.tessellate(levels)
        face_island = top[result.face_attributes["base"]]
        result_corner_face = np.repeat(np.arange(result.n_faces), result.face_sizes)
        island_faces = np.bincount(result.corner_edges, minlength=result.n_edges,
                                   weights=face_island[result_corner_face])
        crosses = island_faces == 1                       # one island face, one other
        assert crosses.any()
        assert np.array_equal(result.edge_attributes["uv_seam"], crosses)
        uv = np.round(result.uv_maps["map"], 9)
        pairs = np.unique(np.column_stack([result.corner_verts, uv]), axis=0)
        distinct = np.bincount(pairs[:, 0].astype(INDEX), minlength=result.n_vertices)
        expected = np.ones(result.n_vertices, INDEX)
        expected[np.unique(result.edges[crosses])] = 2
        assert np.array_equal(distinct, expected)


def test_uvs_on_a_flat_grid_are_the_positions():
    """On a flat regular grid with sharp corners the Catmull-Clark limit map is
    the bilinear one, so a UV map equal to the vertices' (x, y) stays equal to
    the output vertices' (x, y) at every corner, transition corners included."""
    mesh = open_grid(6, 5, bump=0.0)
    mesh.uv_maps["xy"] = mesh.positions[mesh.corner_verts][:, :2].copy()
    tess = AdaptiveTessellator(mesh, "catmull_clark", boundary="edge_and_corner")
    levels = np.random.default_rng(3).integers(0, 4, tess.n_patches)
    result = tess.tessellate(levels)
    assert (result.face_sizes > 4).any()
    xy = result.positions[result.corner_verts][:, :2]
    assert np.abs(result.uv_maps["xy"] - xy).max() < 1e-12


def test_a_given_evaluator_still_gives_linear_uvs():
    """A LimitEvaluator built with the default (smoothed) UVs: the level-1 patch
    UVs are made linear again, as with the adaptive's own evaluator."""
    mesh = with_data(mixed_closed())
    ours = adaptive_subdivide(mesh, "catmull_clark", max_level=2)
    given = adaptive_subdivide(mesh, "catmull_clark", max_level=2,
                               evaluator=evaluator_for(mesh, "catmull_clark"))
    assert evaluator_for(mesh, "catmull_clark").patch_mesh.metadata["uv_smooth"] != "none"
    for name, uv in ours.uv_maps.items():
        assert np.abs(given.uv_maps[name] - uv).max() < 1e-12


def test_meshes_without_data_get_none():
    result = adaptive_subdivide(cube(), "catmull_clark", max_level=2)
    assert result.uv_maps == {} and result.point_attributes == {}
    assert result.corner_attributes == {} and result.edge_attributes == {}
    assert result.metadata["uv_smooth"] == "none"
