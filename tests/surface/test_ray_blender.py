"""Ray intersection by recursive splitting against a mathutils
BVH ray cast on a deep uniform subdivision.

Accuracy that is asserted, derived: our hit lies within ``tolerance`` of the
limit surface along the flat piece's normal (schemes/surface/ray.py); the deep mesh
lies within its chordal error ``chord`` of the limit surface (estimated per
mesh below as max over edges of edge length x dihedral angle / 4, twice the
sagitta of an arc), so our hit point is within ``tolerance + chord`` of the
deep mesh, and the two distances along the ray differ by at most
``(tolerance + chord) / |cos|`` of the angle between ray and normal.  Rays that
come within that distance of a silhouette (an origin shifted by it flips the
BVH's hit/miss) are "grazing": hit/miss may differ for them; they are counted
and bounded (at most 3 %).
"""

import numpy as np
import pytest

import meshes
import schemes
from ray_helpers import is_grazing, random_rays
from schemes.core.metrics import chordal_error
from schemes.surface.ray import RayIntersector, intersect_ray

pytestmark = pytest.mark.blender

bpy = pytest.importorskip("bpy")
import mathutils  # noqa: E402
from mathutils.bvhtree import BVHTree  # noqa: E402

LIMIT = {"catmull_clark": True, "loop": True, "doo_sabin": True, "butterfly": False}
# Suzanne's triangle schemes at 6 levels make 4M triangles (several GB as
# mathutils lists); 5 levels keep the chordal error near the tolerance
DEEP = {"suzanne": 5, "torus": 6}
N_RAYS = 200
_cache = {}


def _mesh(name):
    return meshes.suzanne() if name == "suzanne" else meshes.torus_grid()


def _deep(name, scheme):
    key = (name, scheme)
    if key not in _cache:
        mesh = _mesh(name)
        deep = schemes.subdivide(mesh, scheme, DEEP[name], limit=LIMIT[scheme])
        tree = BVHTree.FromPolygons(deep.positions.tolist(),
                                    np.split(deep.corner_verts,
                                             deep.face_offsets[1:-1]) if
                                    not (deep.face_sizes == deep.face_sizes[0]).all()
                                    else deep.corner_verts.reshape(
                                        deep.n_faces, -1).tolist())
        _cache[key] = mesh, deep, tree, chordal_error(deep)
    return _cache[key]


def _cast(tree, origin, direction):
    unit = direction / np.linalg.norm(direction)
    loc, normal, _, dist = tree.ray_cast(mathutils.Vector(origin), mathutils.Vector(unit))
    return None if loc is None else (dist, np.array(normal))


@pytest.mark.slow
@pytest.mark.parametrize("scheme", list(LIMIT))
@pytest.mark.parametrize("name", ["suzanne", "torus"])
def test_agrees_with_deep_bvh(scheme, name):
    mesh, deep, tree, chord = _deep(name, scheme)
    caster = RayIntersector(mesh, scheme)
    allowed = caster.tolerance + chord
    disagree, grazing, hits, worst = 0, 0, 0, 0.0
    for origin, direction in random_rays(mesh, N_RAYS, seed=len(name) + len(scheme)):
        ours = caster.intersect(origin, direction)
        theirs = _cast(tree, origin, direction)
        if (ours is None) != (theirs is None):
            disagree += 1
            assert is_grazing(lambda o, u: _cast(tree, o, u), origin,
                              direction / np.linalg.norm(direction), 2 * allowed), (origin, direction)
            grazing += 1
            continue
        if ours is None:
            continue
        hits += 1
        # our point is within tolerance + chord of the deep surface ...
        _, _, _, gap = tree.find_nearest(mathutils.Vector(ours.point))
        assert gap <= allowed, (gap, allowed)
        worst = max(worst, gap)
        # ... and on the same (front) layer
        unit = direction / np.linalg.norm(direction)
        cos = abs(float(unit @ theirs[1]))
        if cos > 0.05:
            assert abs(ours.t - theirs[0]) <= allowed / cos + 1e-9, (ours.t, theirs[0])
        assert 0 <= ours.face < mesh.n_faces
        assert abs(np.linalg.norm(ours.normal) - 1) < 1e-9
    assert hits > N_RAYS // 4 and hits < N_RAYS      # some hit, some miss
    assert grazing <= 0.03 * N_RAYS
    print(f"{scheme} {name}: {hits} hits, {grazing} grazing, worst gap {worst:.2e} "
          f"<= {allowed:.2e} (tolerance {caster.tolerance:.2e} + chord {chord:.2e})")


def test_front_layer_first_and_from_inside():
    """A ray through the torus crosses four walls and returns the first; a ray
    from inside the tube hits the tube; a ray pointing away returns None."""
    torus = meshes.torus_grid()
    caster = RayIntersector(torus, "catmull_clark")
    _, _, tree, chord = _deep("torus", "catmull_clark")
    hit = caster.intersect([-3.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    assert hit is not None
    dist, _ = _cast(tree, np.array([-3.0, 0, 0]), np.array([1.0, 0, 0]))
    assert abs(hit.t - dist) <= caster.tolerance + chord
    assert hit.point[0] < -1.0                        # the outer wall at x < 0
    assert hit.normal[0] < 0                          # facing the ray's origin
    inside = caster.intersect([1.0, 0.0, 0.0], [0.0, 0.3, 1.0])
    assert inside is not None and 0.15 < inside.t < 0.5
    dist, _ = _cast(tree, np.array([1.0, 0, 0]), np.array([0.0, 0.3, 1.0]))
    assert abs(inside.t - dist) <= 2 * (caster.tolerance + chord)
    assert intersect_ray(torus, "catmull_clark", [-3.0, 0, 0], [-1.0, 0, 0]) is None
    assert intersect_ray(torus, "catmull_clark", [0.0, 0, 0], [0.0, 0, 1.0]) is None


def test_tolerance_and_errors():
    cube = meshes.cube()
    hit = intersect_ray(cube, "catmull_clark", [0.0, 0.0, 5.0], [0.0, 0.0, -1.0],
                        tolerance=1e-6)
    limit_top = schemes.subdivide(cube, "catmull_clark", 6, limit=True).positions[:, 2].max()
    assert abs(hit.point[2] - limit_top) < 1e-5
    with pytest.raises(schemes.OptionError):
        intersect_ray(cube, "catmull_clark", [0, 0, 5], [0, 0, 0])
    with pytest.raises(schemes.OptionError):
        intersect_ray(cube, "catmull_clark", [0, 0, 5], [0, 0, -1], tolerance=0)
