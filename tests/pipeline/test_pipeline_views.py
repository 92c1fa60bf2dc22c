"""pipeline/views.py: the report's cameras and what they see, without Blender."""

import numpy as np
import pytest

from subdivision_schemes import schemes
from subdivision_schemes.pipeline import views

CUBE = schemes.PolyMesh.from_faces(
    [(x, y, z) for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)],
    [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)])


@pytest.mark.parametrize("direction", [views.FRONT, views.BACK, (0, 0, 1), (0, 0, -1),
                                       (1, 2, -3)])
def test_every_point_is_in_the_frame(direction):
    points = np.random.default_rng(2).normal(size=(200, 3)) * [3.0, 1.0, 0.5] + [5, -2, 1]
    camera = views.frame(points, direction)
    size = 100
    at = np.array([views.project(camera, p, size) for p in points])
    assert (at >= 0).all() and (at <= size).all()
    assert at.min() < 0.1 * size or at.max() > 0.9 * size       # and the frame is not loose
    assert np.allclose(np.cross(camera.forward, -np.asarray(direction, float)), 0, atol=1e-12)
    depth = (points - camera.location) @ camera.forward
    assert camera.clip_start < depth.min() and depth.max() < camera.clip_end
    centre = (points.min(0) + points.max(0)) / 2
    assert views.project(camera, centre, size) == pytest.approx((size / 2, size / 2))


def test_up_is_up_and_right_is_right():
    camera = views.frame(CUBE.positions, (0, -1, 0))            # from the front, Blender's -Y
    size = 64
    top = views.project(camera, (0, 0, 1), size)
    right = views.project(camera, (1, 0, 0), size)
    assert top[0] < size / 2 and right[1] > size / 2


def test_a_vertex_behind_the_surface_is_hidden():
    positions, triangles, _ = schemes.metrics.triangulation(CUBE)
    camera = views.frame(CUBE.positions, (0, -1, 0))
    assert views.is_visible(camera, (-1, -1, 1), positions, triangles)     # a front corner
    assert not views.is_visible(camera, (-1, 1, 1), positions, triangles)  # a back corner
    assert views.project(views.frame(CUBE.positions, (0, -1, 0)), (0, 100, 0), 10) is not None


def test_the_second_view_faces_the_largest_distance_or_shows_the_back():
    positions, triangles, _ = schemes.metrics.triangulation(CUBE)
    normals = schemes.metrics.vertex_normals(CUBE)
    back_corner = 2                                                  # (-1, 1, -1)
    direction, kind, seen = views.second_view(CUBE.positions, positions, triangles,
                                              CUBE.positions[back_corner], normals[back_corner])
    assert kind == "max" and seen == (False, True)
    assert np.allclose(direction, normals[back_corner])
    assert views.is_visible(views.frame(CUBE.positions, direction), CUBE.positions[back_corner],
                            positions, triangles)
    front_corner = 4                                                  # (1, -1, -1)
    direction, kind, seen = views.second_view(CUBE.positions, positions, triangles,
                                              CUBE.positions[front_corner],
                                              normals[front_corner])
    assert kind == "back" and seen == (True, False)
    assert np.allclose(direction, views.BACK)


def test_candidate_directions_start_at_the_normal_and_stay_on_its_side():
    normal = np.array([0.0, 0.6, 0.8])
    found = views.candidate_directions(normal)
    assert np.allclose(found[0], normal)
    dots = [d @ normal for d in found[1:]]
    assert all(d > 0 for d in dots) and dots == sorted(dots, reverse=True)
    assert len(views.candidate_directions(np.zeros(3))) == 26
