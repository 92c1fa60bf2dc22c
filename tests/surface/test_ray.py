"""schemes/surface/ray.py without Blender: hits against a brute-force ray cast on a
deep limit subdivision, batches against single rays.

The allowed error is derived as in test_ray_blender.py: our hit is within
``tolerance`` of the limit surface along the flat piece's normal, the deep
mesh within its chordal error ``chord`` (max edge length x dihedral angle / 4),
so the distances along the ray differ by at most (tolerance + chord) / |cos|.
Rays whose hit/miss flips when the origin moves by twice that are grazing and
may disagree.
"""

import numpy as np
import pytest

import meshes
import schemes
from schemes.core.metrics import chordal_error
from ray_helpers import is_grazing, random_rays
from schemes.surface.ray import RayIntersector

LIMIT = {"catmull_clark": True, "loop": True, "doo_sabin": True}
CASES = [("cube", "catmull_clark", 5), ("cube", "loop", 4), ("open_grid", "catmull_clark", 5),
         ("creased", "catmull_clark", 5), ("mixed_open", "doo_sabin", 5),
         ("creased", "loop", 4)]


def _mesh(name):
    if name == "creased":
        return meshes.with_random_creases(meshes.mixed_closed(), seed=3)
    return getattr(meshes, name)()


def _triangles(mesh):
    off, cv, p = mesh.face_offsets, mesh.corner_verts, mesh.positions
    k = np.diff(off) - 2
    first = np.repeat(off[:-1], k)
    step = np.arange(int(k.sum())) - np.repeat(np.cumsum(k) - k, k)
    return p[cv[first]], p[cv[first + step + 1]], p[cv[first + step + 2]]


def _brute_cast(tris, origin, unit):
    """(t, unit normal) of the nearest triangle hit, or None (Moller-Trumbore)."""
    a, b, c = tris
    e1, e2 = b - a, c - a
    q = np.cross(unit, e2)
    det = np.einsum("ij,ij->i", e1, q)
    ok = np.abs(det) > 1e-14
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
    s = origin - a
    u = np.einsum("ij,ij->i", s, q) * inv
    r = np.cross(s, e1)
    v = (r @ unit) * inv
    t = np.einsum("ij,ij->i", e2, r) * inv
    inside = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    if not inside.any():
        return None
    i = int(np.flatnonzero(inside)[np.argmin(t[inside])])
    n = np.cross(e1[i], e2[i])
    return float(t[i]), n / np.linalg.norm(n)


@pytest.mark.parametrize("name, scheme, levels", CASES)
def test_agrees_with_deep_mesh(name, scheme, levels):
    mesh = _mesh(name)
    deep = schemes.subdivide(mesh, scheme, levels, limit=LIMIT[scheme])
    tris, chord = _triangles(deep), chordal_error(deep)
    caster = RayIntersector(mesh, scheme)
    allowed = caster.tolerance + chord
    origins, directions = map(np.array, zip(*random_rays(mesh, 40, seed=len(name) + levels)))
    hits = grazing = 0
    for origin, direction in zip(origins, directions):
        unit = direction / np.linalg.norm(direction)
        ours, theirs = caster.intersect(origin, direction), _brute_cast(tris, origin, unit)
        if (ours is None) != (theirs is None):
            assert is_grazing(lambda o, u: _brute_cast(tris, o, u), origin, unit, 2 * allowed), \
                (origin, direction)
            grazing += 1
            continue
        if ours is None:
            continue
        hits += 1
        cos = abs(float(unit @ theirs[1]))
        if cos > 0.05:
            assert abs(ours.t - theirs[0]) <= allowed / cos + 1e-9, (ours.t, theirs[0])
        assert np.allclose(ours.point, origin + ours.t * unit)
        assert 0 <= ours.face < mesh.n_faces
        assert abs(np.linalg.norm(ours.normal) - 1) < 1e-9
    assert hits >= 5
    assert grazing <= 2


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_batch_matches_single_rays(scheme):
    """intersect_many gives what one intersect per ray gives (fresh or warm)."""
    mesh = meshes.torus_grid(24, 16)
    origins, directions = map(np.array, zip(*random_rays(mesh, 25, seed=7)))
    batch = RayIntersector(mesh, scheme).intersect_many(origins, directions)
    warm = RayIntersector(mesh, scheme)
    for origin, direction, together in zip(origins, directions, batch):
        alone = schemes.intersect_ray(mesh, scheme, origin, direction)
        again = warm.intersect(origin, direction)
        for other in (alone, again):
            assert (other is None) == (together is None)
            if other is not None:
                assert abs(other.t - together.t) <= 1e-9
                assert other.face == together.face and other.depth == together.depth
                assert np.allclose(other.normal, together.normal, atol=1e-9)
    assert sum(h is not None for h in batch) >= 5


def test_rays_from_inside_and_away():
    torus = meshes.torus_grid(24, 16)
    caster = RayIntersector(torus, "catmull_clark")
    hits = caster.intersect_many([[1.0, 0.0, 0.0], [-3.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                                 [[0.0, 0.3, 1.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    assert hits[0] is not None and 0.15 < hits[0].t < 0.5
    assert hits[1] is None and hits[2] is None
    with pytest.raises(schemes.OptionError):
        caster.intersect_many([[0.0, 0, 5], [0.0, 0, 5]], [[0.0, 0, -1], [0.0, 0, 0]])


# ------------------------------------------------------------------ budget
def test_a_cast_past_its_face_budget_refuses():
    """Butterfly at tension 0.1 is rough: its sound bound (L = 13.4) keeps the
    parts' boxes wide, so the parts double per level and a cast would not end.
    It refuses once it would refine more than ``max_faces``."""
    with pytest.raises(schemes.BudgetError, match=r"more than 200,000 faces .*L = 13\.4"):
        schemes.intersect_ray(meshes.cube(), "butterfly", [0, 0, 5], [0, 0, -1],
                              tension=0.1, max_faces=200_000)
    for bad in (0, 2.5, float("nan"), True):
        with pytest.raises(schemes.OptionError, match="max_faces"):
            RayIntersector(meshes.cube(), "loop", max_faces=bad)


def test_the_default_budget_is_per_ray(monkeypatch):
    from schemes.surface import ray
    monkeypatch.setattr(ray, "FACES_PER_RAY", 40_000)
    caster = RayIntersector(meshes.cube(), "butterfly", tension=0.1)
    with pytest.raises(schemes.BudgetError, match=r"more than 40,000 faces"):
        caster.intersect([0, 0, 5], [0, 0, -1])
    origins, directions = np.array([[0, 0, 5.0]] * 3), np.array([[0, 0, -1.0]] * 3)
    with pytest.raises(schemes.BudgetError, match=r"more than 120,000 faces"):
        RayIntersector(meshes.cube(), "butterfly", tension=0.1).intersect_many(origins,
                                                                               directions)
    assert caster.intersect([5, 5, 5], [1, 1, 1]) is None        # misses: nothing refined
    # max_faces replaces the per-ray default (the default tension needs about 74k)
    hit = RayIntersector(meshes.cube(), "butterfly", max_faces=200_000).intersect(
        [0, 0, 5], [0, 0, -1])
    assert hit is not None and hit.point[2] > 1.0
