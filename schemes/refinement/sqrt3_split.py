"""The √3 split (Kobbelt 2000): a point per triangle, the old edges flipped.

Topology only (the masks are in ``catalog/sqrt3.py`` and
``catalog/sqrt3_interpolating.py``).  ``sqrt3_split`` builds the child mesh by
index arithmetic: parent corner c gives child face c, so a step makes exactly
3F faces (more only where local sub-meshes have triangles with several sharp
edges); on odd generations sharp edges are trisected.  ``sharp_features``
classifies a level's vertices (corner, crease, dart, smooth); UVs go linearly
(``corner_stencil``).

Sources: ../shared/reference/subdivision-rules.md §6.
Design notes: docs/sqrt3.md.
"""

from dataclasses import dataclass

import numpy as np

from ..core.mesh import INDEX
from ..core.stencil import LevelStencil, Stencil
from ..core.topology import Topology
from .splits import Split

SHARP = 1.0          # effective sharpness from which an edge or vertex is sharp


# ------------------------------------------------------------- sharp features
@dataclass
class SharpFeatures:
    """Which edges are sharp (effective sharpness >= 1) and what that makes the
    vertices and faces of one level (docs/sqrt3.md)."""
    sharp_edge: np.ndarray        # (E,) bool
    corner: np.ndarray            # (N,) bool: vertex sharpness >= 1 or >= 3 sharp edges
    crease: np.ndarray            # (N,) bool: exactly two sharp edges, not a corner
    smooth: np.ndarray            # (N,) bool: fewer than two sharp edges, not a corner
    dart: np.ndarray              # (N,) bool: smooth with one sharp edge
    sharp_neighbour_sum: np.ndarray   # (N,) sum of the sharp neighbours' indices
    face_sharp_count: np.ndarray  # (F,) sharp edges per triangle

    def other_crease_neighbour(self, vertex, neighbour):
        """At a crease vertex, its sharp neighbour other than ``neighbour``."""
        return self.sharp_neighbour_sum[vertex] - neighbour


def sharp_features(topology, edge_s, vertex_s):
    """SharpFeatures from effective sharpness (boundary edges infinitely sharp)."""
    n = topology.n_vertices
    sharp = edge_s >= SHARP
    ends = topology.edges[sharp]
    count = np.bincount(ends.reshape(-1), minlength=n)
    neighbour_sum = np.zeros(n, INDEX)
    np.add.at(neighbour_sum, ends[:, 0], ends[:, 1])
    np.add.at(neighbour_sum, ends[:, 1], ends[:, 0])
    corner = (vertex_s >= SHARP) | (count >= 3)
    smooth = (count <= 1) & ~corner
    per_face = sharp[topology.corner_edges].reshape(-1, 3).sum(axis=1)
    return SharpFeatures(sharp, corner, (count == 2) & ~corner, smooth, smooth & (count == 1),
                         neighbour_sum, per_face)


# ---------------------------------------------------------------------- split
@dataclass
class Sqrt3Layout:
    """Where the child points of one step are: [old vertices (N) | one point per
    centroid triangle | two points per trisected edge]."""
    edges: np.ndarray
    face_point: np.ndarray        # (F,) child point of each triangle, -1 where none
    edge_point: np.ndarray        # (E,) first of the two points on a trisected edge, else -1
    n_points: int

    def near(self, edge, vertex):
        """The point on trisected ``edge`` next to its end ``vertex``."""
        return self.edge_point[edge] + (self.edges[edge, 0] != vertex)


SMOOTH_FACE, SHARP_CORNER, AFTER_SHARP, BEFORE_SHARP = 0, 1, 2, 3   # corner roles


def sqrt3_split(parent, features, refine_curves):
    """The √3 split of an all-triangle level; returns (Split, Sqrt3Layout).

    Child face c comes from parent corner c (docs/sqrt3.md); triangles with
    two or more sharp edges on a curve-refining step (only in sub-meshes) add
    two fan triangles per sharp edge after those.
    """
    return _SplitBuilder(parent, features, refine_curves).split()


class _SplitBuilder:
    """The arrays of one √3 split, per parent corner c (vertex cv[c], edge ce[c]
    to the next corner, triangle cf[c]).

    On a curve-refining step a triangle with one sharp edge has no centroid; its
    corners have the roles SHARP_CORNER (the sharp edge's start a), AFTER_SHARP
    (its end b) and BEFORE_SHARP (the opposite vertex x); other corners are
    SMOOTH_FACE.  ``apex[c]`` is the child point that sees c's edge from c's
    triangle: the centroid, or pl (next to a) for x's edge x-a and pr (next to b)
    for b's edge b-x.

    Child edges are first laid out in a raw index space, and the ones that exist
    are then numbered in order: [per parent edge: the flipped edge, the kept
    edge or the middle third (E) | per parent edge: its two end thirds (2E) | per
    corner: the spoke from cv[c] to its triangle's centroid, or x-pr at a and x-pl
    at x (C) | per sharp corner of a fan triangle: centroid-pl, centroid-pr (2C)].
    """

    def __init__(self, parent, features, refine_curves):
        self.parent = parent
        n, n_faces = parent.n_vertices, parent.n_faces
        self.corners = np.arange(parent.n_corners, dtype=INDEX)
        self.cv, self.ce, self.cf = parent.corner_verts, parent.corner_edges, parent.corner_faces
        self.nxt, self.prv = parent.next_corners(), parent.prev_corners()
        self.twin = np.maximum(parent.corner_twins(), 0)      # used at smooth edges only
        self.sharp_edge = features.sharp_edge
        self.sharp_corner = features.sharp_edge[self.ce]
        k = features.face_sharp_count
        self.trisected = features.sharp_edge & refine_curves
        self.one_sharp = (k == 1) & refine_curves
        self.has_point = ~self.one_sharp
        n_face_points = int(self.has_point.sum())
        face_point = np.where(self.has_point, n + np.cumsum(self.has_point) - 1, -1)
        edge_point = np.where(self.trisected,
                              n + n_face_points + 2 * (np.cumsum(self.trisected) - 1), -1)
        self.layout = Sqrt3Layout(parent.edges, face_point, edge_point,
                                  n + n_face_points + 2 * int(self.trisected.sum()))
        self.kept = self.sharp_corner & ~self.trisected[self.ce]
        self.fan_corner = self.sharp_corner & ((k >= 2) & refine_curves)[self.cf]
        self.fans = self.corners[self.fan_corner]
        self._roles(n_faces)

    def _roles(self, n_faces):
        cv, ce, nxt, prv = self.cv, self.ce, self.nxt, self.prv
        near = self.layout.near
        first_sharp = 3 * np.arange(n_faces, dtype=INDEX) + \
            np.argmax(self.sharp_corner.reshape(n_faces, 3), axis=1)
        s = first_sharp[self.one_sharp]
        self.role = np.zeros(len(cv), np.int8)
        self.role[s], self.role[nxt[s]], self.role[prv[s]] = \
            SHARP_CORNER, AFTER_SHARP, BEFORE_SHARP
        self.face_edge = ce[first_sharp][self.cf]          # the triangle's sharp edge
        self.fp = self.layout.face_point[self.cf]
        self.own_pl, self.own_pr = near(ce, cv), near(ce, cv[nxt])   # on c's own edge
        self.apex = np.select([self.role == SMOOTH_FACE, self.role == AFTER_SHARP,
                               self.role == BEFORE_SHARP],
                              [self.fp, near(self.face_edge, cv), near(self.face_edge, cv[nxt])],
                              -1)

    def raw_edges(self):
        """(raw endpoints, exists) in the raw edge space (class docstring)."""
        layout, edges = self.layout, self.parent.edges
        pair = self.parent.edge_corners
        pieces = layout.edge_point[:, None] + [0, 1]
        flipped = np.stack([self.apex[pair[:, 0]], self.apex[pair[:, 1]]], 1)
        per_edge = np.where(~self.sharp_edge[:, None], flipped,
                            np.where(self.trisected[:, None], pieces, edges))
        end_thirds = np.stack([edges, pieces], -1).reshape(-1, 2)
        spoke_from = np.where(self.role == SHARP_CORNER, self.cv[self.prv], self.cv)
        spoke_to = np.select([self.role == SMOOTH_FACE, self.role == SHARP_CORNER],
                             [self.fp, self.apex[self.nxt]], self.apex)   # x-pr, x-pl
        fan_spokes = np.stack([np.stack([self.fp, self.own_pl], 1),
                               np.stack([self.fp, self.own_pr], 1)], 1).reshape(-1, 2)
        raw = np.concatenate([per_edge, end_thirds, np.stack([spoke_from, spoke_to], 1),
                              fan_spokes])
        exists = np.concatenate([np.ones(len(edges), bool), np.repeat(self.trisected, 2),
                                 self.role != AFTER_SHARP, np.repeat(self.fan_corner, 2)])
        return raw, exists

    def spokes(self):
        """Raw edges from cv[c] to the apex of c's outgoing and incoming edges."""
        o2, o3 = self.parent.n_edges, 3 * self.parent.n_edges
        role, corners = self.role, self.corners
        end_third = o2 + 2 * self.face_edge + (self.parent.edges[self.face_edge, 1] == self.cv)
        out = np.select([(role == SMOOTH_FACE) | (role == BEFORE_SHARP), role == AFTER_SHARP],
                        [o3 + corners, end_third], -1)
        into = np.select([role == SMOOTH_FACE, role == BEFORE_SHARP, role == SHARP_CORNER],
                         [o3 + corners, o3 + self.nxt, end_third], -1)
        return out, into

    def triangles(self):
        """(vertices, raw edges) of the child triangles, (F', 3) each."""
        cv, ce, nxt, prv, corners = self.cv, self.ce, self.nxt, self.prv, self.corners
        o2, o3 = self.parent.n_edges, 3 * self.parent.n_edges
        o4 = o3 + len(cv)
        kept, fan, sharp = self.kept, self.fan_corner, self.sharp_corner
        split_only = sharp & ~kept & ~fan
        spoke_out, spoke_in = self.spokes()
        flip_verts = np.stack([cv, self.apex[self.twin], self.apex], 1)
        flip_edges = np.stack([spoke_in[nxt[self.twin]], ce, spoke_out], 1)
        sharp_verts = np.stack([np.where(kept, cv, self.own_pl),
                                np.where(kept, cv[nxt], self.own_pr),
                                np.where(split_only, cv[prv], self.fp)], 1)
        sharp_edges = np.stack([ce, np.select([kept, split_only], [o3 + nxt, o3 + corners],
                                              o4 + 2 * corners + 1),
                                np.select([kept, split_only], [o3 + corners, o3 + prv],
                                          o4 + 2 * corners)], 1)
        verts = np.where(sharp[:, None], sharp_verts, flip_verts)
        tri_edges = np.where(sharp[:, None], sharp_edges, flip_edges)
        f = self.fans
        if len(f):                             # (a, pl, centroid) and (pr, b, centroid)
            at = self.parent.edges[ce[f], 1]
            extra_verts = np.stack([cv[f], self.own_pl[f], self.fp[f],
                                    self.own_pr[f], cv[nxt[f]], self.fp[f]], 1)
            extra_edges = np.stack([o2 + 2 * ce[f] + (at == cv[f]), o4 + 2 * f, o3 + f,
                                    o2 + 2 * ce[f] + (at == cv[nxt[f]]), o3 + nxt[f],
                                    o4 + 2 * f + 1], 1)
            verts = np.concatenate([verts, extra_verts.reshape(-1, 3)])
            tri_edges = np.concatenate([tri_edges, extra_edges.reshape(-1, 3)])
        return verts, tri_edges

    def split(self):
        layout = self.layout
        raw, exists = self.raw_edges()
        verts, tri_edges = self.triangles()
        number = np.cumsum(exists) - 1
        child = Topology(layout.n_points, 3 * np.arange(len(verts) + 1, dtype=INDEX),
                         verts.reshape(-1), raw[exists], number[tri_edges.reshape(-1)],
                         check=False)
        child.uniform_face_size = 3
        origins = _SplitOrigins(self.parent, layout.n_points, self.has_point, self.sharp_edge,
                                self.trisected, self.role, self.kept, self.fan_corner)
        return Split(child, origins.face_origin, origins.edge_origin, origins.point_origin,
                     origins.corner_origin, origins.corner_stencil, origins.edge_sources,
                     origins.point_sources), layout


class _SplitOrigins:
    """Where each child element of a √3 split comes from, made on request from a
    few per-element flags (so a level does not keep the split's work arrays)."""

    def __init__(self, parent, n_points, has_point, sharp_edge, trisected, role, kept,
                 fan_corner):
        self.parent, self.n_points = parent, n_points
        self.has_point, self.sharp_edge, self.trisected = has_point, sharp_edge, trisected
        self.role, self.kept, self.fan_corner = role, kept, fan_corner
        self._sources = None

    def face_origin(self):
        cf = self.parent.corner_faces
        return np.concatenate([cf, np.repeat(cf[self.fan_corner], 2)])

    def edge_origin(self):
        """Kept edges and the thirds of trisected ones keep their parent; flipped
        and new edges are -1 (the raw layout of ``_SplitBuilder``, filtered)."""
        ids = np.arange(self.parent.n_edges, dtype=INDEX)
        pieces = np.repeat(self.trisected, 2)
        spokes = self.role != AFTER_SHARP
        return np.concatenate([np.where(self.sharp_edge, ids, -1), np.repeat(ids, 2)[pieces],
                               np.full(int(spokes.sum()) + 2 * int(self.fan_corner.sum()), -1,
                                       INDEX)])

    def point_origin(self):
        parent = self.parent
        return np.concatenate([np.arange(parent.n_vertices, dtype=INDEX),
                               parent.corner_verts[3 * np.flatnonzero(self.has_point)],
                               parent.edges[self.trisected].reshape(-1)])

    def edge_sources(self, values):
        origin = self.edge_origin()
        return np.where(origin >= 0, np.asarray(values)[np.maximum(origin, 0)], 0.0)

    def point_sources(self, values):
        return np.concatenate([values, np.zeros(self.n_points - self.parent.n_vertices)])

    def corner_origin(self):
        return self.corner_sources()[0]

    def corner_stencil(self):
        ref, weights = self.corner_sources()
        rows = np.arange(len(ref), dtype=INDEX)
        nxt, prv = self.parent.next_corners(), self.parent.prev_corners()
        return LevelStencil(Stencil.concatenate(
            [(rows, ref, weights[:, 0]), (rows, nxt[ref], weights[:, 1]),
             (rows, prv[ref], weights[:, 2])], len(ref), self.parent.n_corners))

    def corner_sources(self):
        """Per child corner: a parent corner r and weights on (r, next r, prev r),
        the linear face-varying value there (docs/sqrt3.md)."""
        if self._sources is not None:
            return self._sources
        parent = self.parent
        corners = np.arange(parent.n_corners, dtype=INDEX)
        twin = np.maximum(parent.corner_twins(), 0)
        third = 1.0 / 3.0
        mean, own, nxt_w, prv_w = (np.array(w) for w in ([third] * 3, [1.0, 0, 0], [0, 1.0, 0],
                                                          [0, 0, 1.0]))
        at_pl, at_pr = np.array([2 * third, third, 0.0]), np.array([third, 2 * third, 0.0])
        role = self.role[:, None]
        apex = np.select([role == SMOOTH_FACE, role == AFTER_SHARP],
                         [mean, [2 * third, 0.0, third]], [0.0, 2 * third, third])
        ref = np.stack([corners, twin, corners], 1)
        weights = np.stack([np.broadcast_to(own, apex.shape), apex[twin], apex], 1)
        kept = self.kept
        cut = self.sharp_edge[parent.corner_edges] & ~kept
        ref[kept, 1] = parent.next_corners()[kept]
        weights[kept] = [own, own, mean]
        ref[cut, 1] = corners[cut]
        weights[cut] = [at_pl, at_pr, prv_w]
        weights[self.fan_corner, 2] = mean
        fans = corners[self.fan_corner]
        if len(fans):                          # (a, pl, centroid) and (pr, b, centroid)
            ref = np.concatenate([ref, np.repeat(fans, 6).reshape(-1, 3)])
            extra = np.broadcast_to([[own, at_pl, mean], [at_pr, nxt_w, mean]],
                                    (len(fans), 2, 3, 3))
            weights = np.concatenate([weights, extra.reshape(-1, 3, 3)])
        self._sources = ref.reshape(-1), weights.reshape(-1, 3)
        return self._sources
