# SPDX-License-Identifier: GPL-3.0-or-later
"""The report's views: where each panel's camera stands and what it can see.

Every camera frames the whole cage (each of its vertices on a face inside
the square frame, 5% margin) from a direction: ``FRONT`` (Blender's front is
-Y: from the front right, a little above) for the cage, Catmull-Clark and
the first heat panel. The second heat panel faces the result's largest
distance (``second_view``): the first direction, nearest the normal there,
from which that vertex is not hidden; or ``BACK`` when the front view
already shows it. A vertex is hidden when the segment from the camera to it
crosses a triangle of the surface (``is_visible``, NumPy, Moller-Trumbore).
"""

from dataclasses import dataclass
from itertools import product

import numpy as np

__all__ = ["FRONT", "BACK", "LENS_MM", "SENSOR_MM", "Camera", "frame", "project",
           "is_visible", "second_view", "candidate_directions"]

FRONT = (0.55, -1.0, 0.35)
BACK = (-0.55, 1.0, 0.35)
LENS_MM, SENSOR_MM = 50.0, 36.0
_MARGIN = 0.95
_UP = np.array([0.0, 0.0, 1.0])


@dataclass
class Camera:
    """A perspective camera looking along ``forward`` from ``location``; its
    ``right`` and ``up`` span the image (square, ``SENSOR_MM``/``LENS_MM``)."""
    location: np.ndarray
    forward: np.ndarray
    right: np.ndarray
    up: np.ndarray
    clip_start: float
    clip_end: float

    @property
    def tangent(self):
        """Half the frame's width over the focal length."""
        return SENSOR_MM / 2 / LENS_MM


def frame(points, direction):
    """The ``Camera`` seeing ``points`` ((N, 3)) from ``direction`` (from the
    centre of their bounding box towards the camera), every point inside the
    frame."""
    points = np.asarray(points, float).reshape(-1, 3)
    lo, hi = points.min(0), points.max(0)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
    toward = np.asarray(direction, float)
    toward = toward / np.linalg.norm(toward)
    up_hint = _UP if abs(toward @ _UP) < 0.99 else np.array([0.0, 1.0, 0.0])
    right = np.cross(-toward, up_hint)
    right /= np.linalg.norm(right)
    up = np.cross(right, -toward)
    tangent = SENSOR_MM / 2 / LENS_MM
    offsets = points - centre
    sideways = np.maximum(np.abs(offsets @ right), np.abs(offsets @ up))
    distance = float(np.max(offsets @ toward + sideways / (_MARGIN * tangent)))
    distance = max(distance, 1.5 * radius)
    return Camera(location=centre + distance * toward, forward=-toward, right=right, up=up,
                  clip_start=max(distance - 2 * radius, distance * 1e-3),
                  clip_end=distance + 2 * radius)


def project(camera, point, size):
    """(row, column) in a ``size`` x ``size`` picture of ``point`` (rows from
    the top), or None behind the camera."""
    offset = np.asarray(point, float) - camera.location
    depth = offset @ camera.forward
    if depth <= 0:
        return None
    x = offset @ camera.right / (depth * camera.tangent)
    y = offset @ camera.up / (depth * camera.tangent)
    return (size / 2) * (1 - y), (size / 2) * (1 + x)


def is_visible(camera, point, positions, triangles, tolerance=1e-6):
    """True when no triangle of (``positions``, ``triangles``) crosses the
    segment from the camera to ``point`` (a vertex of that surface: triangles
    touching it within ``tolerance`` of its end do not count)."""
    origin = camera.location
    segment = np.asarray(point, float) - origin
    a = positions[triangles[:, 0]]
    e1, e2 = positions[triangles[:, 1]] - a, positions[triangles[:, 2]] - a
    with np.errstate(all="ignore"):              # degenerate triangles: det 0, no hit
        p = np.cross(segment, e2)
        det = np.einsum("ij,ij->i", e1, p)
        inv = 1.0 / det
        s = origin - a
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = (q @ segment) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        hit = (np.abs(det) > 1e-15) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > tolerance) \
            & (t < 1 - tolerance)
    return not hit.any()


def candidate_directions(normal):
    """The 26 directions of a cube's faces, edges and corners, nearest
    ``normal`` first, with ``normal`` itself in front; only those on its side."""
    normal = np.asarray(normal, float)
    cube = np.array([d for d in product((-1, 0, 1), repeat=3) if any(d)], float)
    cube /= np.linalg.norm(cube, axis=1)[:, None]
    found = [normal] if np.linalg.norm(normal) > 0 else []
    order = np.argsort(-(cube @ normal), kind="stable")
    return found + [cube[i] for i in order if cube[i] @ normal > 0 or not found]


def second_view(points, positions, triangles, point, normal):
    """(direction, "max" or "back", seen) of the second heat panel, framing
    ``points`` (the cage's): ``BACK``
    when the ``FRONT`` view already shows ``point`` (the largest distance),
    else the first of ``candidate_directions(normal)`` (``normal``: the
    surface's there) from which it is visible, or ``normal`` when none is (a
    spot inside a cavity). ``seen``: (from the front, from the second view)."""
    in_front = is_visible(frame(points, FRONT), point, positions, triangles)
    if in_front:
        back = np.asarray(BACK, float)
        return back, "back", (True, is_visible(frame(points, back), point, positions,
                                                triangles))
    candidates = candidate_directions(normal)
    for direction in candidates:
        if is_visible(frame(points, direction), point, positions, triangles):
            return direction, "max", (False, True)
    return (candidates[0] if candidates else np.asarray(BACK, float)), "max", (False, False)
