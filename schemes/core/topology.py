"""Topology derived from a PolyMesh: edge-face adjacency, valences, boundaries.

Computed once per level with whole-array operations.  The base level is
checked here (non-manifold edges and vertices, inconsistent orientation);
refined levels of a valid mesh are valid by construction, so schemes build
their child ``Topology`` directly from the parent's structure with
``Topology(..., check=False)``.
"""

from functools import cached_property

import numpy as np

from .errors import TopologyError
from .mesh import INDEX, next_corner, prev_corner


class Topology:
    """Adjacency of a polygon mesh, all arrays indexed as in PolyMesh."""

    def __init__(self, n_vertices, face_offsets, corner_verts, edges, corner_edges,
                 *, check=True, loose_edges=False):
        self.n_vertices = int(n_vertices)
        self.face_offsets = face_offsets
        self.corner_verts = corner_verts
        self.edges = edges
        self.corner_edges = corner_edges
        self.face_sizes = np.diff(face_offsets)
        if check:
            self._check_edges(loose_edges)
            self._check_orientation()
            self._check_vertex_fans()

    @classmethod
    def of_mesh(cls, mesh, check=True, loose_edges=False):
        """``check``: refuse what cannot be subdivided; ``loose_edges=True`` allows
        edges of no face (a Blender mesh's wire edges), which stay as they are."""
        return cls(mesh.n_vertices, mesh.face_offsets, mesh.corner_verts,
                   mesh.edges, mesh.corner_edges, check=check, loose_edges=loose_edges)

    # ---------------------------------------------------------------- sizes
    @property
    def n_faces(self):
        return len(self.face_offsets) - 1

    @property
    def n_edges(self):
        return len(self.edges)

    @property
    def n_corners(self):
        return len(self.corner_verts)

    # ------------------------------------------- derived arrays, made on first use
    @cached_property
    def corner_faces(self):
        """(C,) the face of each corner."""
        faces = np.arange(self.n_faces, dtype=INDEX)
        size = self.uniform_face_size
        return np.repeat(faces, size if size else self.face_sizes)

    @cached_property
    def uniform_face_size(self):
        """The size shared by every face, or 0 when sizes differ."""
        sizes = self.face_sizes
        return int(sizes[0]) if len(sizes) and (sizes == sizes[0]).all() else 0

    @cached_property
    def edge_face_count(self):
        return np.bincount(self.corner_edges, minlength=self.n_edges)

    @cached_property
    def edge_corners(self):
        """(E, 2) the corners whose outgoing edge is e (-1 where missing), without sorting."""
        corners = np.arange(self.n_corners, dtype=INDEX)
        first = np.full(self.n_edges, -1, dtype=INDEX)
        first[self.corner_edges] = corners
        second = np.full(self.n_edges, -1, dtype=INDEX)
        others = corners[first[self.corner_edges] != corners]
        second[self.corner_edges[others]] = others
        return np.stack([first, second], axis=1)

    @cached_property
    def edge_ends(self):
        """(first ends, second ends): the two columns of ``edges``, each contiguous."""
        return (np.ascontiguousarray(self.edges[:, 0], dtype=INDEX),
                np.ascontiguousarray(self.edges[:, 1], dtype=INDEX))

    @cached_property
    def vertex_edge_count(self):
        return np.bincount(self.edges.reshape(-1), minlength=self.n_vertices)

    @cached_property
    def vertex_face_count(self):
        return np.bincount(self.corner_verts, minlength=self.n_vertices)

    # ------------------------------------------------------------- queries
    @property
    def boundary_edges(self):
        """(E,) bool: edges with exactly one face."""
        return self.edge_face_count == 1

    @property
    def edge_faces(self):
        """(E, 2) the faces at each edge, -1 where there is none."""
        faces = np.where(self.edge_corners >= 0,
                         self.corner_faces[np.maximum(self.edge_corners, 0)], -1)
        return faces

    def faces_around(self, vertices):
        """Sorted faces with a corner at any of ``vertices``."""
        return _through_corners(vertices, self.corner_verts, self.n_vertices,
                                self.corner_faces, self.n_faces)

    def face_vertices(self, faces):
        """Sorted vertices of ``faces``."""
        return _through_corners(faces, self.corner_faces, self.n_faces,
                                self.corner_verts, self.n_vertices)

    def next_corners(self):
        return self._next_corners

    @cached_property
    def _next_corners(self):
        return _read_only(next_corner(self.face_offsets))

    def opposite_corners(self):
        """(C,) the corner two steps on in the same face (the opposite corner of a quad)."""
        if self.uniform_face_size == 4:
            return np.arange(self.n_corners, dtype=INDEX) ^ 2
        nxt = self.next_corners()
        return nxt[nxt]

    def prev_corners(self):
        return self._prev_corners

    @cached_property
    def _prev_corners(self):
        return _read_only(prev_corner(self.face_offsets))

    def corner_twins(self):
        """(C,) the corner of the neighbouring face that runs along c's outgoing
        edge the other way (it starts at c's next vertex); -1 on boundary edges."""
        return self._corner_twins

    @cached_property
    def _corner_twins(self):
        pair = self.edge_corners[self.corner_edges]
        corners = np.arange(self.n_corners, dtype=INDEX)
        return _read_only(np.where(pair[:, 0] == corners, pair[:, 1], pair[:, 0]))

    def rotate_corners(self):
        """(C,) around c's vertex, counter-clockwise: the corner of the next face,
        whose outgoing edge is c's incoming edge; -1 where that edge is a boundary.

        Following it from a vertex's first corner lists its ring in OpenSubdiv's
        order: face i lies between edge i (its outgoing edge) and edge i + 1."""
        return self.corner_twins()[self.prev_corners()]

    def vertex_first_corners(self):
        """(N,) a corner at each vertex, the one after the leading boundary edge on a
        boundary (so rotating from it visits every face once); -1 for loose vertices."""
        first = np.full(self.n_vertices, -1, dtype=INDEX)
        first[self.corner_verts] = np.arange(self.n_corners, dtype=INDEX)
        starts = np.flatnonzero(self.corner_twins() < 0)     # outgoing edge on a boundary
        first[self.corner_verts[starts]] = starts
        return first

    def vertex_rings(self, vertices):
        """Ordered rings of some vertices: (corners (k, m), count (k,)), with m the
        largest face count among them and -1 past each vertex's last face."""
        vertices = np.asarray(vertices, dtype=INDEX)
        count = self.vertex_face_count[vertices]
        width = int(count.max()) if len(vertices) else 0
        rings = np.full((len(vertices), width), -1, dtype=INDEX)
        corner = self.vertex_first_corners()[vertices]
        rotate = self.rotate_corners()
        for i in range(width):
            live = i < count
            rings[live, i] = corner[live]
            corner = np.where(live, rotate[np.maximum(corner, 0)], -1)
        return rings, count

    def is_all(self, size):
        return bool(len(self.face_sizes)) and bool((self.face_sizes == size).all())

    # ----------------------------------------------------------- internals
    def _check_edges(self, loose_edges=False):
        if self.n_edges and self.edge_face_count.max() > 2:
            e = int(np.argmax(self.edge_face_count))
            a, b = self.edges[e]
            raise TopologyError(f"edge ({a}, {b}) has {self.edge_face_count[e]} faces; "
                                f"non-manifold edges cannot be subdivided")
        bad = np.flatnonzero(self.edge_face_count == 0)
        if len(bad) and not loose_edges:
            a, b = self.edges[bad[0]]
            raise TopologyError(f"edge ({a}, {b}) belongs to no face")

    def _check_orientation(self):
        """Two faces at an edge must run along it in opposite directions."""
        both = np.flatnonzero(self.edge_corners[:, 1] >= 0)
        c0, c1 = self.edge_corners[both, 0], self.edge_corners[both, 1]
        same = self.corner_verts[c0] == self.corner_verts[c1]
        if same.any():
            i = int(np.flatnonzero(same)[0])
            a, b = self.edges[both[i]]
            f0, f1 = self.corner_faces[c0[i]], self.corner_faces[c1[i]]
            raise TopologyError(f"faces {f0} and {f1} are oriented inconsistently "
                                f"across edge ({a}, {b}); recalculate normals first")

    def _check_vertex_fans(self):
        """Each vertex's faces must form a single fan (no 'bow-tie' vertices).

        Rotate around a vertex from corner c to the corner of the neighbouring
        face across c's incoming edge; each fan is one chain or one cycle of that
        map.  A fan's representative is its chain end or its smallest corner.
        """
        if self.n_corners == 0:
            return
        corners = np.arange(self.n_corners, dtype=INDEX)
        prv = self.prev_corners()
        incoming = self.corner_edges[prv]
        pair = self.edge_corners[incoming]
        across = np.where(pair[:, 0] == prv, pair[:, 1], pair[:, 0])
        rotate = np.where(across >= 0, across, corners)
        label, jump = corners.copy(), rotate.copy()
        steps = int(np.ceil(np.log2(max(int(self.vertex_face_count.max()), 2)))) + 1
        for _ in range(steps):
            label = np.minimum(label, label[jump])
            jump = jump[jump]
        in_chain = rotate[jump] == jump
        representative = np.where(in_chain, jump == corners, label == corners)
        fans = np.bincount(self.corner_verts[representative], minlength=self.n_vertices)
        bad = np.flatnonzero(fans > 1)
        if len(bad):
            raise TopologyError(f"vertex {bad[0]} joins {fans[bad[0]]} separate fans of "
                                f"faces (a non-manifold 'bow-tie' vertex)")


def _through_corners(chosen, corner_from, n_from, corner_to, n_to):
    """Sorted distinct ``corner_to`` of the corners whose ``corner_from`` is
    among ``chosen`` (both numbered from 0; masks, no sort)."""
    picked = np.zeros(n_from, bool)
    picked[chosen] = True
    reached = np.zeros(n_to, bool)
    reached[corner_to[picked[corner_from]]] = True
    return np.flatnonzero(reached)


def _read_only(array):
    """``array``, made read-only: the cached corner maps are shared by every caller."""
    array.flags.writeable = False
    return array
