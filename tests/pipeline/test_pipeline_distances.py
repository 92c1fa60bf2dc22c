"""pipeline/distances.py: exact point-triangle distances and their summaries,
without Blender (the BVH search that finds the triangle is in
tests/blender/test_compare_blender.py)."""

import math

import numpy as np
import pytest

from subdivision_schemes import schemes
from subdivision_schemes.pipeline.distances import (bounding_diagonal, distances_to_triangles,
                                                    on_faces, point_triangle_distance,
                                                    summarize, two_sided)


def test_point_triangle_distance_regions():
    """Each Voronoi region of a triangle against its closed form."""
    a, b, c = np.array([[0.0, 0, 0]]), np.array([[1.0, 0, 0]]), np.array([[0.0, 1, 0]])
    cases = {(0.2, 0.2, 0.5): 0.5, (-1, -1, 0): math.sqrt(2), (2, -1, 0): math.sqrt(2),
             (-1, 2, 1): math.sqrt(3), (0.5, -2, 0): 2.0, (-3, 0.5, 0): 3.0,
             (1, 1, 0): math.sqrt(2) / 2}
    for point, expected in cases.items():
        got = point_triangle_distance(np.array([point], float), a, b, c)[0]
        assert got == pytest.approx(expected, abs=1e-15), point


def brute_force(points, a, b, c, n=120):
    """Distance to a dense sampling of each triangle (barycentric grid)."""
    u, v = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    keep = u + v <= 1
    u, v = u[keep], v[keep]
    samples = (a[:, None] + (b - a)[:, None] * u[None, :, None]
               + (c - a)[:, None] * v[None, :, None])
    return np.linalg.norm(samples - points[:, None], axis=2).min(axis=1)


def test_point_triangle_distance_against_brute_force():
    rng = np.random.default_rng(7)
    a, b, c, p = (rng.normal(size=(200, 3)) for _ in range(4))
    exact = point_triangle_distance(p, a, b, c)
    sampled = brute_force(p, a, b, c)
    assert (exact <= sampled + 1e-12).all()               # never above any surface point
    scale = np.linalg.norm(np.stack([b - a, c - a]), axis=2).max(axis=0)
    assert (sampled - exact <= 0.02 * scale).all()        # and the grid's spacing from it


def test_degenerate_triangle_gives_the_nearest_corner():
    a = b = c = np.array([[1.0, 2.0, 3.0]])
    assert point_triangle_distance(np.array([[1.0, 2.0, 5.0]]), a, b, c)[0] == 2.0


def test_distances_to_chosen_triangles_and_summaries():
    positions = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    triangles = np.array([[0, 1, 2], [0, 1, 3]])
    points = np.array([[0.25, 0.25, 0.5], [0.25, 0.5, 0.25]])
    got = distances_to_triangles(points, positions, triangles, [0, 1])
    np.testing.assert_allclose(got, [0.5, 0.5])
    assert summarize(np.array([3.0, 4.0])) == {"mean": 3.5, "rms": math.sqrt(12.5), "max": 4.0}
    assert summarize(np.array([])) == {"mean": 0.0, "rms": 0.0, "max": 0.0}
    stats = two_sided(np.array([1.0, 2.0]), np.array([5.0]))
    assert stats["hausdorff"] == 5.0 and stats["max"] == 2.0 and stats["reverse"]["max"] == 5.0


def test_points_on_no_face_are_left_out_and_counted():
    mesh = schemes.PolyMesh.from_faces([[0, 0, 0], [1, 0, 0], [0, 1, 0], [50, 50, 50]],
                                       [[0, 1, 2]])
    assert on_faces(mesh).tolist() == [True, True, True, False]
    assert bounding_diagonal(mesh) == pytest.approx(math.sqrt(2))     # not stretched to 50
    assert summarize(np.array([1.0, np.nan, 3.0])) == {"mean": 2.0, "rms": math.sqrt(5.0),
                                                       "max": 3.0}
    stats = two_sided(np.array([1.0, np.nan]), np.array([np.nan, np.nan, 0.5]))
    assert (stats["max"], stats["hausdorff"]) == (1.0, 1.0)
    assert (stats["samples"], stats["points_on_no_face"]) == (1, 1)
    assert (stats["reverse"]["samples"], stats["reverse"]["points_on_no_face"]) == (1, 2)
