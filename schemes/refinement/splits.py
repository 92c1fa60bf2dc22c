"""Split patterns: the child topology of one refinement step.

A split builds the child mesh from the parent's structure by index
arithmetic alone (no sorting), so refined levels cost O(corners).  Each split
also returns where every child element comes from (for attributes and
creases) and the linear face-varying stencil that carries UVs.
"""

import numpy as np

from ..core.mesh import INDEX
from ..core.stencil import LevelStencil, Stencil
from ..core.threads import beside
from ..core.topology import Topology


class Split:
    """The child topology of one step, and where each child element comes from.

    The origin maps (``face_origin()`` etc.) and the per-corner stencil are
    made on request: most calls carry no attributes.
    """

    def __init__(self, topology, face_origin, edge_origin, point_origin, corner_origin,
                 corner_stencil, child_edge_sources, child_point_sources):
        self.topology = topology
        self.face_origin = face_origin          # () -> (F',) parent face of each child face
        self.edge_origin = edge_origin          # () -> (E',) parent edge, -1 if new
        self.point_origin = point_origin        # () -> (N',) one parent vertex per point
        self.corner_origin = corner_origin      # () -> (C',) one parent corner per corner
        self.corner_stencil = corner_stencil    # () -> LevelStencil for per-corner data
        self._edge_sources = child_edge_sources    # (parent edge values) -> child values
        self._point_sources = child_point_sources  # (parent vertex values) -> child values

    def inherit_edge_values(self, values):
        """Per-edge values for the child edges: halves inherit, new edges get 0."""
        if not np.any(values):
            return np.zeros(self.topology.n_edges)
        return self._edge_sources(values)

    def inherit_point_values(self, values):
        """Per-vertex values for the child points: vertex points inherit, others 0."""
        if not np.any(values):
            return np.zeros(self.topology.n_vertices)
        return self._point_sources(values)


def split_beside(split, parent):
    """``split(parent)`` on a worker thread while the caller assembles the
    level's stencil (a Future; computed now on small levels).  The parent's
    adjacency both read is made first, so neither computes it twice."""
    for name in ("corner_faces", "edge_face_count", "vertex_edge_count", "edge_ends"):
        getattr(parent, name)
    return beside(split, parent, size=parent.n_corners)


def face_point_stencil(topology, row_offset=0):
    """Face centroids as a stencil on the face's vertices (subdivision-rules.md §1.1)."""
    weights = 1.0 / np.repeat(topology.face_sizes, topology.face_sizes)
    return (topology.corner_faces + row_offset, topology.corner_verts, weights)


def _halved_edges(parent, n_extra):
    """(2E + n_extra, 2) child edges, the first 2E filled: parent edge e = (a, b)
    becomes 2e = (a, edge point) and 2e + 1 = (edge point, b); edge points are
    numbered N + e (both splits)."""
    n_edges = parent.n_edges
    edges = np.empty((2 * n_edges + n_extra, 2), INDEX)
    halves = edges[:2 * n_edges].reshape(n_edges, 4)
    halves[:, 0] = parent.edges[:, 0]
    np.add(np.arange(n_edges, dtype=INDEX), parent.n_vertices, out=halves[:, 1])
    halves[:, 2] = halves[:, 1]
    halves[:, 3] = parent.edges[:, 1]
    return edges


def _half_at(parent, edge, vertex):
    """The half of parent ``edge`` (per corner) that touches ``vertex``."""
    return 2 * edge + (parent.edges[edge, 0] != vertex)


def quad_split(parent):
    """Catmull-Clark's split: every m-gon becomes m quads.

    Child points are numbered [vertex points (N) | edge points (E) | face points (F)],
    so the original vertices keep their indices.  Child face c comes from parent
    corner c and is (vertex, edge point of its outgoing edge, face point,
    edge point of its incoming edge).  Child edges are the two halves of each
    parent edge (2e at edges[e, 0], 2e + 1 at edges[e, 1]) followed by one
    edge per corner from the outgoing edge's point to the face point.
    """
    n, n_edges, n_faces, n_corners = (parent.n_vertices, parent.n_edges,
                                      parent.n_faces, parent.n_corners)
    corners = np.arange(n_corners, dtype=INDEX)
    prv = parent.prev_corners()
    cv, ce, cf = parent.corner_verts, parent.corner_edges, parent.corner_faces
    out_edge, in_edge = ce, ce[prv]
    face_point = n + n_edges + cf

    # each (C, 4) or (E', 2) table is written column by column into one array
    corner_verts = np.empty((n_corners, 4), INDEX)
    corner_verts[:, 0] = cv
    np.add(out_edge, n, out=corner_verts[:, 1])
    corner_verts[:, 2] = face_point
    np.add(in_edge, n, out=corner_verts[:, 3])
    corner_edges = np.empty((n_corners, 4), INDEX)
    corner_edges[:, 0] = _half_at(parent, out_edge, cv)
    np.add(corners, 2 * n_edges, out=corner_edges[:, 1])
    np.add(prv, 2 * n_edges, out=corner_edges[:, 2])
    corner_edges[:, 3] = _half_at(parent, in_edge, cv)

    edges = _halved_edges(parent, n_corners)
    edges[2 * n_edges:, 0] = corner_verts[:, 1]
    edges[2 * n_edges:, 1] = face_point

    child = Topology(n + n_edges + n_faces, 4 * np.arange(n_corners + 1, dtype=INDEX),
                     corner_verts.reshape(-1), edges, corner_edges.reshape(-1), check=False)
    child.uniform_face_size = 4
    # counts known from the parent (the same integers bincount would give)
    child.edge_face_count = np.concatenate([np.repeat(parent.edge_face_count, 2),
                                            np.full(n_corners, 2, INDEX)])
    child.vertex_edge_count = np.concatenate([parent.vertex_edge_count,
                                              parent.edge_face_count + 2, parent.face_sizes])
    extra_points = n_edges + n_faces

    def edge_origin():
        return np.concatenate([np.repeat(np.arange(n_edges, dtype=INDEX), 2),
                               np.full(n_corners, -1, INDEX)])

    def point_origin():
        return np.concatenate([np.arange(n, dtype=INDEX), parent.edges[:, 0],
                               cv[parent.face_offsets[:-1]]])

    return Split(child, lambda: cf, edge_origin, point_origin,
                 lambda: np.repeat(corners, 4), lambda: _quad_corner_stencil(parent, prv),
                 lambda values: np.concatenate([np.repeat(values, 2), np.zeros(n_corners)]),
                 lambda values: np.concatenate([values, np.zeros(extra_points)]))


def _quad_corner_stencil(parent, prv):
    """Per-corner data, linearly: the child corners of corner c read
    (c, midpoint of c and next, face mean, midpoint of prev and c)."""
    n_corners = parent.n_corners
    corners = np.arange(n_corners, dtype=INDEX)
    nxt = parent.next_corners()
    child = 4 * corners
    half = np.full(n_corners, 0.5)
    one = np.ones(n_corners)
    means = (parent.corner_faces, corners, 1.0 / np.repeat(parent.face_sizes,
                                                          parent.face_sizes))
    aux = Stencil(*means, parent.n_faces, n_corners)
    main = Stencil.concatenate([
        (child, corners, one),
        (child + 1, corners, half), (child + 1, nxt, half),
        (child + 2, n_corners + parent.corner_faces, one),
        (child + 3, prv, half), (child + 3, corners, half),
    ], 4 * n_corners, n_corners + parent.n_faces)
    return LevelStencil(main, aux)


def triangle_split(parent):
    """Loop's 1-to-4 split of an all-triangle mesh.

    Child points are [vertex points (N) | edge points (E)].  Parent face f with
    corners c0, c1, c2 gives child faces 4f + i = (v_i, edge point of c_i's
    outgoing edge, edge point of c_i's incoming edge) for i = 0, 1, 2 and
    4f + 3 = the middle triangle of the three edge points.  Child edges are the
    halves of each parent edge (2e at edges[e, 0], 2e + 1 at edges[e, 1]) and,
    per corner c, the edge across c's corner triangle (2E + c).
    """
    n, n_edges, n_faces, n_corners = (parent.n_vertices, parent.n_edges,
                                      parent.n_faces, parent.n_corners)
    corners = np.arange(n_corners, dtype=INDEX)
    prv, nxt = parent.prev_corners(), parent.next_corners()
    cv, ce = parent.corner_verts, parent.corner_edges
    out_edge, in_edge = ce, ce[prv]
    # child face 4f + i (i < 3) is corner triangle i, 4f + 3 the middle one:
    # written slot by slot into (F, 4, 3) tables
    corner_verts = np.empty((n_faces, 4, 3), INDEX)
    corner_edges = np.empty((n_faces, 4, 3), INDEX)
    tris, tri_edges = corner_verts[:, :3, :], corner_edges[:, :3, :]
    tris[..., 0] = cv.reshape(n_faces, 3)
    np.add(out_edge.reshape(n_faces, 3), n, out=tris[..., 1])
    np.add(in_edge.reshape(n_faces, 3), n, out=tris[..., 2])
    tri_edges[..., 0] = _half_at(parent, out_edge, cv).reshape(n_faces, 3)
    tri_edges[..., 1] = (2 * n_edges + corners).reshape(n_faces, 3)
    tri_edges[..., 2] = _half_at(parent, in_edge, cv).reshape(n_faces, 3)
    corner_verts[:, 3, :] = tris[..., 1]
    np.add(nxt.reshape(n_faces, 3), 2 * n_edges, out=corner_edges[:, 3, :])
    corner_verts, corner_edges = corner_verts.reshape(-1), corner_edges.reshape(-1)

    edges = _halved_edges(parent, n_corners)
    np.add(out_edge, n, out=edges[2 * n_edges:, 0])
    np.add(in_edge, n, out=edges[2 * n_edges:, 1])
    child = Topology(n + n_edges, 3 * np.arange(4 * n_faces + 1, dtype=INDEX),
                     corner_verts, edges, corner_edges, check=False)
    child.uniform_face_size = 3
    # counts known from the parent (the same integers bincount would give)
    child.edge_face_count = np.concatenate([np.repeat(parent.edge_face_count, 2),
                                            np.full(n_corners, 2, INDEX)])
    child.vertex_edge_count = np.concatenate([parent.vertex_edge_count,
                                              2 + 2 * parent.edge_face_count])

    def face_origin():
        return np.repeat(np.arange(n_faces, dtype=INDEX), 4)

    def edge_origin():
        return np.concatenate([np.repeat(np.arange(n_edges, dtype=INDEX), 2),
                               np.full(n_corners, -1, INDEX)])

    def point_origin():
        return np.concatenate([np.arange(n, dtype=INDEX), parent.edges[:, 0]])

    def corner_origin():
        base = corners.reshape(n_faces, 3)
        return np.concatenate([np.repeat(base, 3, axis=1).reshape(n_faces, 3, 3),
                               base.reshape(n_faces, 1, 3)], axis=1).reshape(-1)

    return Split(child, face_origin, edge_origin, point_origin, corner_origin,
                 lambda: _triangle_corner_stencil(parent, prv, nxt),
                 lambda values: np.concatenate([np.repeat(values, 2), np.zeros(n_corners)]),
                 lambda values: np.concatenate([values, np.zeros(n_edges)]))


def _triangle_corner_stencil(parent, prv, nxt):
    """Per-corner data, linearly: corner triangle of c reads (c, mid(c, next),
    mid(prev, c)); the middle triangle reads the three edge midpoints."""
    n_corners, n_faces = parent.n_corners, parent.n_faces
    corners = np.arange(n_corners, dtype=INDEX)
    local = corners % 3
    face = corners // 3
    corner_tri = 12 * face + 3 * local          # first child corner of c's corner triangle
    middle = 12 * face + 9 + local              # c's slot in the middle triangle
    half = np.full(n_corners, 0.5)
    return LevelStencil(Stencil.concatenate([
        (corner_tri, corners, np.ones(n_corners)),
        (corner_tri + 1, corners, half), (corner_tri + 1, nxt, half),
        (corner_tri + 2, prv, half), (corner_tri + 2, corners, half),
        (middle, corners, half), (middle, nxt, half),
    ], 12 * n_faces, n_corners))
