"""Catmull-Clark with OpenSubdiv's rules as Blender configures them.

Masks: ../shared/reference/subdivision-rules.md §1 (OpenSubdiv
``sdc/catmarkScheme.h``, ``sdc/scheme.h``), limit masks §3.  Creases use the
shared rules in ``rules/sharpness.py``; the split is ``quad_split``
(``refinement/splits.py``).
"""

import numpy as np

from ..core.mesh import INDEX
from ..core.stencil import LevelStencil, Stencil
from ..refinement.splits import face_point_stencil, quad_split, split_beside
from ..rules import sharpness as sh
from .base import QuadSplitScheme


class CatmullClarkScheme(QuadSplitScheme):
    """Catmull-Clark as Blender's Subdivision Surface modifier computes it."""
    name = "catmull_clark"

    def refine_level(self, topology, edge_s, vertex_s, options):
        return refine_level(topology, edge_s, vertex_s)

    def limit_masks(self, level, boundary, options):
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        return limit_stencil(level.topology, edge_s, vertex_s)


def refine_level(topology, edge_s, vertex_s):
    """One Catmull-Clark step from effective sharpness; returns (Split, LevelStencil).

    ``edge_s`` and ``vertex_s`` already include the boundary rules.  The aux
    stage holds the face points; the main stage reads [parent | face points].
    """
    pending = split_beside(quad_split, topology)
    n, n_edges, n_faces = topology.n_vertices, topology.n_edges, topology.n_faces
    aux = Stencil(*face_point_stencil(topology), n_faces, n)
    main = Stencil.concatenate(
        vertex_point_entries(topology, edge_s, vertex_s)
        + edge_point_entries(topology, edge_s, row_offset=n)
        + [_copy_face_points(n, n_edges, n_faces)],
        n + n_edges + n_faces, n + n_faces)
    return pending.result(), LevelStencil(main, aux)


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
    parts, smooth, valence = sh.limit_point_parts(
        topology, edge_s, vertex_s, lambda k: k * k / (k * (k + 5.0)),
        lambda k: 4.0 / (k * (k + 5.0)))
    diagonal_w = np.where(smooth, 1.0 / (valence * (valence + 5.0)), 0.0)
    cv = topology.corner_verts
    parts.append((cv, cv[topology.opposite_corners()], diagonal_w[cv]))
    n = topology.n_vertices
    return Stencil.concatenate(parts, n, n)
