"""Geometric figures of a PolyMesh: area, volume, dihedral angles, curvature.

Pure NumPy, vectorised; used to compare a scheme's result with Blender's
Catmull-Clark (``operators/compare.py``) and usable on their own.  Polygons
are measured through ``triangulation(mesh)``, a fan around each non-triangle's
centre.  ``surface_area``; ``signed_volume`` (positive outward, ``None`` for
an open mesh, see ``is_closed``); ``dihedral_angles`` (degrees, the bending
angle between face normals, interior edges only); ``angle_defects`` (summing
to 2*pi*chi); ``gaussian_curvature`` (NaN at boundary vertices);
``smoothness`` (the statistics ``compare`` reports, as dictionaries of plain
floats, ``nan`` when there is nothing to measure).

Design notes: docs/metrics.md.
"""

import numpy as np

from .mesh import INDEX, REAL

__all__ = ["triangulation", "triangle_areas", "surface_area",
           "signed_volume", "is_closed", "face_normals", "vertex_normals", "interior_edge_faces",
           "dihedral_angles", "corner_angles", "angle_defects", "gaussian_curvature",
           "vertex_areas", "boundary_vertices", "statistics", "dihedral_stats",
           "curvature_stats", "smoothness", "euler_characteristic"]


# ------------------------------------------------------------------ triangles
def triangulation(mesh):
    """(points (N + K, 3), triangles (T, 3), face (T,)): the mesh's positions
    followed by the centres of its K non-triangle faces; triangles kept, each
    other face split into a fan around its centre, orientation kept."""
    positions = np.asarray(mesh.positions, dtype=REAL)
    offsets = np.asarray(mesh.face_offsets, dtype=INDEX)
    cv = np.asarray(mesh.corner_verts, dtype=INDEX)
    sizes = np.diff(offsets)
    n_faces = len(sizes)
    corner_face = np.repeat(np.arange(n_faces, dtype=INDEX), sizes)
    position_in_face = np.arange(len(cv), dtype=INDEX) - offsets[:-1][corner_face]
    following = np.where(position_in_face + 1 == sizes[corner_face],
                         offsets[:-1][corner_face], np.arange(len(cv)) + 1)
    big = sizes > 3
    centre_index = np.full(n_faces, -1, dtype=INDEX)
    centre_index[big] = len(positions) + np.arange(int(big.sum()), dtype=INDEX)
    sums = np.zeros((n_faces, 3), dtype=REAL)
    _accumulate(sums, corner_face, positions[cv])
    centres = sums[big] / sizes[big, None]
    fan = big[corner_face]                                   # corners of fanned faces
    fanned = np.stack([cv[fan], cv[following[fan]], centre_index[corner_face[fan]]], 1)
    small = np.flatnonzero(sizes == 3)
    kept = cv[offsets[small][:, None] + np.arange(3)]
    triangles = np.concatenate([kept, fanned]).astype(INDEX)
    face = np.concatenate([small, corner_face[fan]]).astype(INDEX)
    return np.concatenate([positions, centres]), triangles, face


def _accumulate(out, index, values):
    """out[index] += values for (n, k) values, through bincount (faster than add.at)."""
    for k in range(values.shape[1]):
        out[:, k] += np.bincount(index, weights=values[:, k], minlength=len(out))


def _triangle_vectors(points, triangles):
    return points[triangles[:, 0]], points[triangles[:, 1]], points[triangles[:, 2]]


def triangle_areas(points, triangles):
    """(T,) areas of the triangles (T, 3) over ``points``."""
    a, b, c = _triangle_vectors(points, triangles)
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def surface_area(mesh):
    """Total area (``triangulation``)."""
    points, triangles, _ = triangulation(mesh)
    return float(triangle_areas(points, triangles).sum())


def edge_face_counts(mesh):
    """(E,) number of faces around each edge."""
    return np.bincount(np.asarray(mesh.corner_edges, dtype=INDEX), minlength=mesh.n_edges)


def is_closed(mesh):
    """True when the mesh has faces and every edge has exactly two faces (a
    closed 2-manifold surface, possibly of several components)."""
    return mesh.n_faces > 0 and mesh.n_edges > 0 and bool(np.all(edge_face_counts(mesh) == 2))


def signed_volume(mesh):
    """Enclosed volume of a closed mesh (positive when faces wind counter-
    clockwise seen from outside); ``None`` for an open (or non-manifold) mesh,
    whose volume is not defined."""
    if not is_closed(mesh):
        return None
    points, triangles, _ = triangulation(mesh)
    a, b, c = _triangle_vectors(points, triangles)
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def euler_characteristic(mesh):
    """V - E + F, counting only vertices used by a face."""
    used = np.unique(np.asarray(mesh.corner_verts))
    return int(len(used) - mesh.n_edges + mesh.n_faces)


# ------------------------------------------------------------- dihedral angles
def face_normals(mesh):
    """(F, 3) unit normals: the normalised vector area (Newell's normal, the
    same for any triangulation of the face); zero for degenerate faces."""
    points, triangles, face = triangulation(mesh)
    a, b, c = _triangle_vectors(points, triangles)
    normals = np.zeros((mesh.n_faces, 3), dtype=REAL)
    _accumulate(normals, face, np.cross(b - a, c - a))
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def vertex_normals(mesh):
    """(N, 3) unit area-weighted vertex normals: the vector areas of the fan
    triangles (``triangulation``) summed at their corners; zero where none."""
    points, triangles, _ = triangulation(mesh)
    a, b, c = _triangle_vectors(points, triangles)
    area = np.cross(b - a, c - a)
    normals = np.zeros((len(points), 3), dtype=REAL)     # face centres follow the vertices
    for k in range(3):
        _accumulate(normals, triangles[:, k], area)
    normals = normals[:mesh.n_vertices]
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def interior_edge_faces(mesh):
    """((M,) edge indices, (M, 2) the two faces) of the edges with exactly two
    faces, in edge order."""
    corner_edges = np.asarray(mesh.corner_edges, dtype=INDEX)
    counts = np.bincount(corner_edges, minlength=mesh.n_edges)
    order = np.argsort(corner_edges, kind="stable")
    starts = np.cumsum(counts) - counts
    edges = np.flatnonzero(counts == 2).astype(INDEX)
    corner_face = mesh.corner_faces()
    first, second = order[starts[edges]], order[starts[edges] + 1]
    return edges, np.stack([corner_face[first], corner_face[second]], axis=1)


def dihedral_angles(mesh):
    """(M,) the angle in degrees between the normals of the two faces of each
    interior edge (0 where flat, 90 on a cube), in the order of
    ``interior_edge_faces``."""
    _, pairs = interior_edge_faces(mesh)
    normals = face_normals(mesh)
    n1, n2 = normals[pairs[:, 0]], normals[pairs[:, 1]]
    sine = np.linalg.norm(np.cross(n1, n2), axis=1)
    cosine = np.einsum("ij,ij->i", n1, n2)
    return np.degrees(np.arctan2(sine, cosine))


def chordal_error(mesh):
    """Max over interior edges of length x dihedral angle (radians) / 4: a
    bound on how far a fine mesh lies from the smooth surface it samples (an
    arc's sagitta is length x angle / 8; a factor 2 to spare)."""
    edges, _ = interior_edge_faces(mesh)
    if len(edges) == 0:
        return 0.0
    ends = mesh.positions[np.asarray(mesh.edges)[edges]]
    length = np.linalg.norm(ends[:, 0] - ends[:, 1], axis=1)
    return float((length * np.radians(dihedral_angles(mesh))).max() / 4)


# ------------------------------------------------------------------- curvature
def corner_angles(points, triangles):
    """(T, 3) the interior angle (radians) at each corner of each triangle."""
    a, b, c = _triangle_vectors(points, triangles)
    out = np.empty((len(a), 3), dtype=REAL)
    for k, (p, q, r) in enumerate(((a, b, c), (b, c, a), (c, a, b))):
        u, v = q - p, r - p
        out[:, k] = np.arctan2(np.linalg.norm(np.cross(u, v), axis=1),
                               np.einsum("ij,ij->i", u, v))
    return out


def boundary_vertices(mesh):
    """(N,) bool: the vertex lies on an edge with one face."""
    counts = edge_face_counts(mesh)
    out = np.zeros(mesh.n_vertices, dtype=bool)
    out[np.asarray(mesh.edges)[counts == 1].ravel()] = True
    return out


def angle_defects(mesh, *, centres=False):
    """(N,) 2*pi - angle sum at interior vertices, pi - angle sum at boundary
    vertices, 0 at vertices no face uses; ``centres=True``: (N + K,), the
    defects of the K face centres of ``triangulation`` appended (see the
    docs/metrics.md)."""
    points, triangles, _ = triangulation(mesh)
    angles = corner_angles(points, triangles)
    total = np.bincount(triangles.ravel(), weights=angles.ravel(), minlength=len(points))
    used = np.bincount(triangles.ravel(), minlength=len(points)) > 0
    full = np.full(len(points), 2.0 * np.pi)
    full[:mesh.n_vertices][boundary_vertices(mesh)] = np.pi
    defects = np.where(used, full - total, 0.0)
    return defects if centres else defects[:mesh.n_vertices]


def vertex_areas(mesh):
    """(N,) each face's area shared equally among its corners (the
    barycentric cells for triangles); they sum to the surface area."""
    points, triangles, face = triangulation(mesh)
    face_area = np.bincount(face, weights=triangle_areas(points, triangles),
                            minlength=mesh.n_faces)
    sizes = np.diff(np.asarray(mesh.face_offsets))
    share = np.repeat(face_area / np.maximum(sizes, 1), sizes)
    return np.bincount(np.asarray(mesh.corner_verts), weights=share, minlength=mesh.n_vertices)


def gaussian_curvature(mesh):
    """(N,) angle defect / barycentric area at interior vertices; NaN at
    boundary vertices, unused vertices and vertices with no area."""
    defects = angle_defects(mesh)
    area = vertex_areas(mesh)
    interior = ~boundary_vertices(mesh) & (area > 0)
    return np.divide(defects, area, out=np.full(mesh.n_vertices, np.nan), where=interior)


# ------------------------------------------------------------------ statistics
def statistics(values):
    """{"mean", "rms", "max", "p99", "count"} of the finite values (NaN when
    none); ``p99``, the 99th percentile, is what one outlier cannot move."""
    values = np.asarray(values, dtype=REAL).ravel()
    values = values[np.isfinite(values)]
    if len(values) == 0:
        return {"mean": float("nan"), "rms": float("nan"), "max": float("nan"),
                "p99": float("nan"), "count": 0}
    return {"mean": float(values.mean()), "rms": float(np.sqrt(np.mean(values ** 2))),
            "max": float(values.max()), "p99": float(np.percentile(values, 99)),
            "count": int(len(values))}


def dihedral_stats(mesh):
    """Statistics of ``dihedral_angles`` (degrees) over the interior edges."""
    return statistics(dihedral_angles(mesh))


def curvature_stats(mesh):
    """Statistics of |Gaussian curvature| over interior vertices, plus the
    total absolute angle defect (radians) and the Gauss-Bonnet sum
    (``angle_defect_sum`` = 2*pi*chi)."""
    defects = angle_defects(mesh, centres=True)
    stats = statistics(np.abs(gaussian_curvature(mesh)))
    interior = ~boundary_vertices(mesh)
    stats["total_abs_angle_defect"] = float(np.abs(defects[:mesh.n_vertices][interior]).sum())
    stats["angle_defect_sum"] = float(defects.sum())
    return stats


def smoothness(mesh):
    """{"dihedral_deg": statistics of the dihedral angles (degrees),
    "gaussian_curvature": ``curvature_stats``}: the smaller the dihedral
    angles at a given resolution, the smoother the surface; the curvature
    figures show where bending concentrates (extraordinary vertices, creases)."""
    return {"dihedral_deg": dihedral_stats(mesh), "gaussian_curvature": curvature_stats(mesh)}
