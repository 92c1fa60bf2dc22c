"""Interpolatory √3 subdivision (Labsik & Greiner 2000).

``InterpolatingSqrt3Scheme``: the split, the generation parity, the sharp
edges, the semi-sharp decay and the crease-curve ends are those of
``catalog/sqrt3.py``; old vertices never move, so ``limit=True`` is the
identity.  New points: the ternary 4-point rule on
trisected sharp edges, and triangle points by the class of their corners.

Sources: ../shared/reference/subdivision-rules.md §6.5 (U. Labsik, G. Greiner,
"Interpolatory √3-subdivision", Eurographics 2000; OpenMesh
``Tools/Subdivider/Uniform/Sqrt3InterpolatingSubdividerLabsikGreinerT.hh``).
Design notes: docs/sqrt3.md.
"""

import numpy as np

from ..core.mesh import INDEX
from .base import Interpolating
from .sqrt3 import Sqrt3SplitScheme, curve_point_parts

# subdivision-rules.md §6.5 (Labsik & Greiner 2000; OpenMesh)
FOUR_POINT_MASK = (-5.0 / 81.0, 20.0 / 27.0, 10.0 / 27.0, -4.0 / 81.0)   # on (P1, P2, P3, P4)
REGULAR_CORNER, REGULAR_TIP, REGULAR_OUTER = 32.0 / 81.0, -1.0 / 81.0, -2.0 / 81.0
ONE_EDGE_OPPOSITE, ONE_EDGE_END, ONE_EDGE_TIP = 0.5, 1.0 / 3.0, -1.0 / 12.0
TWO_EDGES_SHARED, TWO_EDGES_OTHER, TWO_EDGES_TIP = 7.0 / 24.0, 3.0 / 8.0, -1.0 / 24.0


class InterpolatingSqrt3Scheme(Interpolating, Sqrt3SplitScheme):
    """Labsik-Greiner interpolatory √3 on the √3 split (docs/sqrt3.md)."""
    name = "sqrt3_interpolating"

    def point_parts(self, topology, features, layout, refine_curves):
        n = topology.n_vertices
        rows = np.arange(n, dtype=INDEX)
        return ([(rows, rows, np.ones(n), 0, n)]
                + triangle_point_parts(topology, features, layout)
                + curve_point_parts(topology, features, layout, FOUR_POINT_MASK))



def vertex_weights(valence):
    """Labsik-Greiner's stencil of a vertex of valence K: (centre, w_0..w_{K-1})."""
    if valence == 3:
        return 8.0 / 9.0, np.array([4.0, -5.0, 4.0]) / 27.0
    if valence == 4:
        return 7.0 / 9.0, np.array([2.0, -1.0, -1.0, 2.0]) / 9.0
    a = 2.0 / 3.0 * np.cos(np.pi / valence)
    i = np.arange(valence)
    w = (a * a + 2.0 * a * np.cos((2 * i + 1) * np.pi / valence)
         + 2.0 * a * a * np.cos((4 * i + 2) * np.pi / valence)) / valence
    return 1.0 - a * a, w


def triangle_point_parts(topology, features, layout):
    """Stencil parts of the triangle points (docs/sqrt3.md), by triangle class."""
    n_faces = topology.n_faces
    cv, cf = topology.corner_verts, topology.corner_faces
    nxt, prv = topology.next_corners(), topology.prev_corners()
    tip = cv[prv[np.maximum(topology.corner_twins(), 0)]]     # across each corner's edge
    valence = topology.vertex_edge_count
    regular = features.smooth & (valence == 6)
    irregular = features.smooth & (valence != 6)
    n_regular = regular[cv].reshape(-1, 3).sum(axis=1)
    n_irregular = irregular[cv].reshape(-1, 3).sum(axis=1)
    k = features.face_sharp_count
    has_point = layout.face_point >= 0
    inner = has_point & (k == 0)
    sharp_corner = features.sharp_edge[topology.corner_edges].reshape(-1, 3)
    first = 3 * np.arange(n_faces, dtype=INDEX)
    sharp_one = first + np.argmax(sharp_corner, axis=1)       # a sharp corner (k = 1)
    smooth_one = first + np.argmin(sharp_corner, axis=1)      # the smooth corner (k = 2)

    def face_corners(faces, vertex_class=None):
        corners = np.flatnonzero(faces[cf])
        return corners if vertex_class is None else corners[vertex_class[cv[corners]]]

    regular_corners = face_corners(inner & (n_regular == 3))
    stencil_corners = [face_corners(inner & (n_irregular > 0), irregular),
                       face_corners(inner & (n_irregular == 0) & (n_regular > 0)
                                    & (n_regular < 3), regular)]
    shares = [1.0 / np.maximum(n_irregular, 1), 1.0 / np.maximum(n_regular, 1)]
    one = sharp_one[has_point & (k == 1)]
    opposite = prv[one]
    by_vertex = irregular[cv[opposite]]
    stencil_corners.append(opposite[by_vertex])
    shares.append(np.ones(n_faces))
    corners = np.concatenate(stencil_corners)
    scale = np.concatenate([share[cf[c]] for share, c in zip(shares, stencil_corners)])

    parts = regular_parts(topology, regular_corners, layout, tip)
    parts += vertex_stencil_parts(topology, corners, layout.face_point[cf[corners]], scale)
    parts += one_sharp_edge_parts(topology, one[~by_vertex], layout, tip)
    two = smooth_one[has_point & (k == 2)]
    rows = layout.face_point[cf[two]]
    parts += [(rows, cv[prv[two]], np.full(len(two), TWO_EDGES_SHARED)),
              (rows, cv[two], np.full(len(two), TWO_EDGES_OTHER)),
              (rows, cv[nxt[two]], np.full(len(two), TWO_EDGES_OTHER)),
              (rows, tip[two], np.full(len(two), TWO_EDGES_TIP))]
    centroid = face_corners(has_point & (((k == 0) & (n_regular + n_irregular == 0)) | (k >= 3)))
    parts.append((layout.face_point[cf[centroid]], cv[centroid],
                  np.full(len(centroid), 1.0 / 3.0)))
    return parts


def regular_parts(topology, corners, layout, tip):
    """32/81 on each corner, -1/81 on each tip, -2/81 on each corner's two outer
    ring neighbours s_2, s_3 (Labsik & Greiner's regular stencil)."""
    cv, prv, rotate = topology.corner_verts, topology.prev_corners(), topology.rotate_corners()
    rows = layout.face_point[topology.corner_faces[corners]]
    second = rotate[rotate[corners]]
    parts = [(rows, cv[corners], np.full(len(rows), REGULAR_CORNER)),
             (rows, tip[corners], np.full(len(rows), REGULAR_TIP))]
    for ring_corner in (second, rotate[second]):
        parts.append((rows, cv[prv[ring_corner]], np.full(len(rows), REGULAR_OUTER)))
    return parts


def vertex_stencil_parts(topology, corners, rows, scale):
    """``scale`` times the vertex stencil of each corner's (interior) vertex, on its
    ring s_m = the previous vertex of the m-th face counter-clockwise from the
    corner's own (so s_0 precedes the vertex in the triangle)."""
    cv, prv, rotate = topology.corner_verts, topology.prev_corners(), topology.rotate_corners()
    valence = topology.vertex_edge_count[cv[corners]]
    parts = []
    for K in np.unique(valence):
        pick = valence == K
        walk, r, s = corners[pick], rows[pick], scale[pick]
        centre, weights = vertex_weights(int(K))
        parts.append((r, cv[walk], s * centre))
        for w in weights:
            parts.append((r, cv[prv[walk]], s * w))
            walk = rotate[walk]
    return parts


def one_sharp_edge_parts(topology, sharp, layout, tip):
    """1/2 x + 1/3 (a + b) - 1/12 on the tips across (b, x) and (x, a), for the
    triangles (a, b, x) whose sharp edge starts at corner ``sharp``."""
    cv, nxt, prv = topology.corner_verts, topology.next_corners(), topology.prev_corners()
    rows = layout.face_point[topology.corner_faces[sharp]]
    count = len(sharp)
    return [(rows, cv[prv[sharp]], np.full(count, ONE_EDGE_OPPOSITE)),
            (rows, cv[sharp], np.full(count, ONE_EDGE_END)),
            (rows, cv[nxt[sharp]], np.full(count, ONE_EDGE_END)),
            (rows, tip[nxt[sharp]], np.full(count, ONE_EDGE_TIP)),
            (rows, tip[prv[sharp]], np.full(count, ONE_EDGE_TIP))]
