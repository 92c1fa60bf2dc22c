"""Catmull-Clark with OpenSubdiv's rules as Blender configures them, and Simple.

Masks: ../shared/reference/subdivision-rules.md §1 (OpenSubdiv
``sdc/catmarkScheme.h``, ``sdc/scheme.h``), limit masks §3.  Creases use the
shared rules in ``sharpness.py``; the split is ``splits.quad_split``.
"""

import numpy as np

from . import sharpness as sh
from .mesh import INDEX
from .splits import face_point_stencil, quad_split
from .stencil import LevelStencil, Stencil


def refine_level(topology, edge_s, vertex_s):
    """One Catmull-Clark step from effective sharpness; returns (Split, LevelStencil).

    ``edge_s`` and ``vertex_s`` already include the boundary rules.  The aux
    stage holds the face points; the main stage reads [parent | face points].
    """
    split = quad_split(topology)
    n, n_edges, n_faces = topology.n_vertices, topology.n_edges, topology.n_faces
    aux = Stencil(*face_point_stencil(topology), n_faces, n)
    main = Stencil.concatenate(
        vertex_point_entries(topology, edge_s, vertex_s)
        + edge_point_entries(topology, edge_s, row_offset=n)
        + [_copy_face_points(n, n_edges, n_faces)],
        n + n_edges + n_faces, n + n_faces)
    return split, LevelStencil(main, aux)


def edge_point_entries(topology, edge_s, row_offset):
    """Edge points: smooth ¼(a + b) + ¼(F0 + F1), crease ½(a + b), blended by
    s for 0 < s < 1 (scheme.h ComputeEdgeVertexMask, uniform creasing).  The
    face points F are the columns after the vertices."""
    faces = topology.edge_faces
    face_points = np.where(faces >= 0, topology.n_vertices + faces, -1)
    return sh.edge_point_parts(topology, edge_s, row_offset, 0.25, face_points, 0.25)


def vertex_point_entries(topology, edge_s, vertex_s):
    """Vertex points: smooth/dart ((n-2)/n) v + (1/n²) Σ e_i + (1/n²) Σ F_i
    (catmarkScheme.h assignSmoothMaskForVertex), with the shared crease, corner
    and blending rules of ``sharpness.vertex_point_parts``."""
    n = topology.n_vertices
    valence = topology.vertex_edge_count.astype(float)
    inv_n2 = np.divide(1.0, valence * valence, out=np.zeros(n), where=valence > 0)
    smooth_self = np.divide(valence - 2.0, valence, out=np.zeros(n), where=valence > 0)
    parts, smooth_share = sh.vertex_point_parts(topology, edge_s, vertex_s,
                                                smooth_self, inv_n2)
    cv = topology.corner_verts
    face_w = smooth_share * inv_n2
    parts.append((cv, n + topology.corner_faces, face_w[cv], 0, n))
    return parts


def _copy_face_points(n, n_edges, n_faces):
    rows = np.arange(n_faces, dtype=INDEX)
    return (rows, n + rows, np.ones(n_faces), n + n_edges, n_faces)


def limit_stencil(topology, edge_s, vertex_s):
    """Push every vertex of an all-quad level to the limit (subdivision-rules.md §3.1).

    Smooth/dart valence n: [n² v + 4 Σ e_i + Σ d_i] / (n (n + 5)), d_i the
    diagonal vertex of each quad; crease (1/6, 2/3, 1/6); corner: v.  The rule
    is the vertex's rule at this level.
    """
    n = topology.n_vertices
    edges = topology.edges
    rule = sh.vertex_rules(vertex_s, sh.count_sharp_edges(edges, edge_s, n))
    valence = topology.vertex_edge_count.astype(float)
    rule = np.where((rule <= sh.DART) & (valence <= 2), sh.CORNER, rule)
    smooth = rule <= sh.DART
    denom = np.where(smooth, valence * (valence + 5.0), 1.0)
    rows = np.arange(n, dtype=INDEX)
    self_w = np.select([smooth, rule == sh.CREASE],
                       [valence * valence / denom, 2.0 / 3.0], 1.0)
    parts = [(rows, rows, self_w)]
    smooth_edge_w = np.where(smooth, 4.0 / denom, 0.0)
    crease_edge_w = np.where(rule == sh.CREASE, 1.0 / 6.0, 0.0)
    sharp = edge_s > 0
    for end, other in ((0, 1), (1, 0)):
        v = np.ascontiguousarray(edges[:, end])
        parts.append((v, edges[:, other], smooth_edge_w[v] + crease_edge_w[v] * sharp))
    cv = topology.corner_verts
    parts.append((cv, cv[topology.opposite_corners()], np.where(smooth, 1.0 / denom, 0.0)[cv]))
    return Stencil.concatenate(parts, n, n)
