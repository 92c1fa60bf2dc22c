# SPDX-License-Identifier: GPL-3.0-or-later
"""Exact point-to-triangle distances and their summaries.

The nearest triangle of each point is found elsewhere (Blender's float32 BVH,
``operators/compare.py``); ``point_triangle_distance`` then measures the
distance to it in float64, so identical meshes give exactly 0 and a known
offset gives that offset to 1e-15.

Surface distances are between surfaces: a vertex on no face (a loose or
stray vertex) is not a point of its mesh's surface. Its distance is NaN
(``on_faces`` tells which), summaries leave it out and count it.
"""

import numpy as np

__all__ = ["point_triangle_distance", "distances_to_triangles", "on_faces", "summarize",
           "two_sided", "bounding_diagonal"]


def _dot(u, v):
    return np.einsum("ij,ij->i", u, v)


def point_triangle_distance(p, a, b, c):
    """(N,) distance from p[i] to triangle (a[i], b[i], c[i]), float64, by the
    closest-point regions of Ericson, *Real-Time Collision Detection* 5.1.5.
    A degenerate triangle gives the distance to its nearest corner."""
    ab, ac, ap, bp, cp = b - a, c - a, p - a, p - b, p - c
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        closest = a + ab * (vb / denom)[:, None] + ac * (vc / denom)[:, None]   # inside
        regions = (   # highest priority last, so that it wins
            (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
            (vb <= 0) & (d2 >= 0) & (d6 <= 0),
            (d6 >= 0) & (d5 <= d6),
            (vc <= 0) & (d1 >= 0) & (d3 <= 0),
            (d3 >= 0) & (d4 <= d3),
            (d1 <= 0) & (d2 <= 0))
        values = (
            b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None],
            a + ac * (d2 / (d2 - d6))[:, None],
            c,
            a + ab * (d1 / (d1 - d3))[:, None],
            b,
            a)
        for where, value in zip(regions, values):
            closest = np.where(where[:, None], value, closest)
    distance = np.linalg.norm(p - closest, axis=1)
    bad = ~np.isfinite(distance)            # degenerate triangles: nearest corner
    if bad.any():
        corners = np.stack([a[bad], b[bad], c[bad]], 1)
        distance[bad] = np.linalg.norm(corners - p[bad][:, None], axis=2).min(1)
    return distance


def distances_to_triangles(points, positions, triangles, nearest):
    """(N,) float64 distance from ``points[i]`` to triangle ``nearest[i]`` of
    the surface (``positions`` (V, 3), ``triangles`` (T, 3))."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    tri = np.asarray(triangles)[np.asarray(nearest, dtype=np.int64)]
    return point_triangle_distance(points, positions[tri[:, 0]], positions[tri[:, 1]],
                                   positions[tri[:, 2]])


def on_faces(mesh):
    """(V,) True at the vertices of ``mesh`` (a PolyMesh) that some face uses."""
    return np.bincount(np.asarray(mesh.corner_verts, dtype=np.int64),
                       minlength=mesh.n_vertices)[:mesh.n_vertices] > 0


def bounding_diagonal(mesh):
    """Length of the diagonal of the bounding box of the vertices on faces
    (a stray vertex does not stretch it); 0 for a mesh without faces."""
    used = np.asarray(mesh.positions, dtype=np.float64)[on_faces(mesh)]
    return float(np.linalg.norm(used.max(0) - used.min(0))) if len(used) else 0.0


def summarize(values):
    """{"mean", "rms", "max"} of distances, NaN (points on no face) left out
    (zeros for none)."""
    values = np.asarray(values, dtype=np.float64)
    values = values[~np.isnan(values)]
    if len(values) == 0:
        return {"mean": 0.0, "rms": 0.0, "max": 0.0}
    return {"mean": float(values.mean()), "rms": float(np.sqrt(np.mean(values ** 2))),
            "max": float(values.max())}


def two_sided(forward, backward):
    """The summary of ``forward`` (a mesh's vertices to the other surface) with
    the two-sided Hausdorff distance of the vertex samples and the summary of
    ``backward`` (the other way) under "reverse"; each with ``samples`` (the
    vertices measured) and ``points_on_no_face`` (those left out, NaN)."""
    stats, reverse = _counted(forward), _counted(backward)
    stats["hausdorff"] = max(stats["max"], reverse["max"])
    stats["reverse"] = reverse
    return stats


def _counted(values):
    values = np.asarray(values, dtype=np.float64)
    missing = int(np.isnan(values).sum())
    return {**summarize(values), "samples": len(values) - missing,
            "points_on_no_face": missing}
