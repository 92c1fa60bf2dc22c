"""Many regions of one mesh at once, for the ray intersector (``ray.py``).

A set of parts is a sorted array of keys ``set * F + face``: ``grow`` adds
vertex rings to each set (and grows it past bow-tie vertices, as
``region.grow_rings`` does for one), ``cut_regions`` cuts every set out as
one mesh of disjoint pieces, ``join_meshes`` joins meshes in order.  Helpers:
``ranges`` (concatenated index ranges) and ``member`` (membership in a
sorted array).
"""

from dataclasses import dataclass

import numpy as np

from ..core.mesh import INDEX, PolyMesh
from ..core.mesh import ranges as index_ranges
from ..core.topology import Topology
from .region import cut_metadata, join_metadata


def ranges(starts, counts):
    """(indices, owner): ``core.mesh.ranges`` and, per index, which range it is in."""
    counts = np.asarray(counts, dtype=INDEX)
    owner = np.repeat(np.arange(len(counts), dtype=INDEX), counts)
    return index_ranges(np.asarray(starts, dtype=INDEX), counts), owner


def member(sorted_keys, keys):
    """(k,) bool: which keys are in the sorted unique array."""
    at = np.minimum(np.searchsorted(sorted_keys, keys), len(sorted_keys) - 1)
    return sorted_keys[at] == keys if len(sorted_keys) else np.zeros(len(keys), bool)


class Adjacency:
    """A mesh with what ring growth needs: the corners at each vertex (sorted
    by vertex) and each corner's twin across its incoming edge."""

    def __init__(self, mesh, topology=None):
        if topology is None:
            topology = Topology.of_mesh(mesh, check=False)
        self.mesh = mesh
        self.corner_faces = topology.corner_faces
        self.by_vertex = np.argsort(mesh.corner_verts, kind="stable")
        counts = np.bincount(mesh.corner_verts, minlength=mesh.n_vertices)
        self.vertex_start = np.cumsum(counts) - counts
        self.vertex_count = counts
        self.incoming_twin = topology.corner_twins()[topology.prev_corners()]
        self.face_size = topology.uniform_face_size
        self.faces_by_vertex = self.corner_faces[self.by_vertex]

    def faces_at(self, sets, vertices):
        """(set, face) pairs of every face at each (set, vertex)."""
        index, owner = ranges(self.vertex_start[vertices], self.vertex_count[vertices])
        return sets[owner], self.faces_by_vertex[index]

    def corners_of(self, faces):
        """(corners, owner) of some faces."""
        offsets = self.mesh.face_offsets
        return ranges(offsets[faces], offsets[faces + 1] - offsets[faces])

    def face_min(self, values):
        """Per face the min of its vertices' values."""
        mesh = self.mesh
        if self.face_size:                    # all faces alike: no segments
            corners = values[mesh.corner_verts].reshape(-1, self.face_size)
            out = corners[:, 0].copy()
            for j in range(1, self.face_size):
                np.minimum(out, corners[:, j], out=out)
            return out
        return np.minimum.reduceat(values[mesh.corner_verts], mesh.face_offsets[:-1])

    def vertex_min(self, values):
        """Per vertex the min of its faces' values (inf where it has none)."""
        out = np.full(self.mesh.n_vertices, np.inf)
        used = self.vertex_count > 0
        out[used] = np.minimum.reduceat(values[self.faces_by_vertex], self.vertex_start[used])
        return out


def grow(adjacency, keys, rings):
    """Sorted unique keys set * F + face: each set's faces (``keys``, sorted)
    plus ``rings`` vertex rings, grown further around bow-tie vertices
    (region.grow_rings, per set)."""
    nf, nv = adjacency.mesh.n_faces, adjacency.mesh.n_vertices
    for _ in range(rings):
        keys = np.union1d(keys, around(adjacency, keys))
    while True:
        at = pinched(adjacency, keys)
        if not len(at):
            return keys
        s, f = adjacency.faces_at(at // nv, at % nv)
        grown = np.union1d(keys, s * nf + f)
        if len(grown) == len(keys):       # a bow-tie of the mesh itself: nothing to add
            return keys
        keys = grown


def around(adjacency, keys):
    """Keys of the faces sharing a vertex with the faces ``keys`` (one ring)."""
    nf, nv = adjacency.mesh.n_faces, adjacency.mesh.n_vertices
    corners, owner = adjacency.corners_of(keys % nf)
    vertex_keys = np.unique((keys // nf)[owner] * nv + adjacency.mesh.corner_verts[corners])
    s, f = adjacency.faces_at(vertex_keys // nv, vertex_keys % nv)
    return s * nf + f


def pinched(adjacency, keys):
    """(set, vertex) keys where a set's faces form more than one fan: an open
    fan has one corner whose incoming edge has no kept face on its other side
    (region._bow_tie_vertices)."""
    nf, nv = adjacency.mesh.n_faces, adjacency.mesh.n_vertices
    corners, owner = adjacency.corners_of(keys % nf)
    sets = (keys // nf)[owner]
    twin = adjacency.incoming_twin[corners]
    across = sets * nf + adjacency.corner_faces[np.maximum(twin, 0)]
    open_side = (twin < 0) | ~member(keys, across)
    vertex_keys = sets[open_side] * nv + adjacency.mesh.corner_verts[corners[open_side]]
    found, fans = np.unique(vertex_keys, return_counts=True)
    return found[fans > 1]


@dataclass
class Regions:
    """Regions of one mesh: region k is the faces ``faces[start[k]:start[k + 1]]``
    (sorted), ``core`` marks its core faces."""
    mesh: PolyMesh
    faces: np.ndarray
    start: np.ndarray
    core: np.ndarray

    def entries(self, index):
        """(entries, owner): the rows of ``faces`` of the regions ``index``."""
        return ranges(self.start[index], self.start[index + 1] - self.start[index])

    def corners(self):
        """(corners, first corner of each region) of every region's faces, in order."""
        offsets = self.mesh.face_offsets
        sizes = offsets[self.faces + 1] - offsets[self.faces]
        corners, _ = ranges(offsets[self.faces], sizes)
        first = np.zeros(len(self.faces) + 1, dtype=INDEX)
        np.cumsum(sizes, out=first[1:])
        return corners, first[self.start]


def cut_regions(mesh, sets, faces):
    """The regions (set, face) of ``mesh`` (sorted by set, then face) cut as one
    mesh of disjoint pieces, every relative order kept (region.cut per set)."""
    nv, ne = mesh.n_vertices, mesh.n_edges
    sizes = mesh.face_offsets[faces + 1] - mesh.face_offsets[faces]
    offsets = np.zeros(len(faces) + 1, dtype=INDEX)
    np.cumsum(sizes, out=offsets[1:])
    corners, owner = ranges(mesh.face_offsets[faces], sizes)
    corner_sets = sets[owner]
    vertex_keys, corner_verts = np.unique(corner_sets * nv + mesh.corner_verts[corners],
                                          return_inverse=True)
    edge_keys, corner_edges = np.unique(corner_sets * ne + mesh.corner_edges[corners],
                                        return_inverse=True)
    vertices, edge_ids = vertex_keys % nv, edge_keys % ne
    edges = np.searchsorted(vertex_keys, (edge_keys // ne)[:, None] * nv + mesh.edges[edge_ids])
    return PolyMesh(mesh.positions[vertices], offsets, corner_verts.reshape(-1),
                    edges=edges, corner_edges=corner_edges.reshape(-1),
                    edge_creases=mesh.edge_creases[edge_ids],
                    vertex_creases=mesh.vertex_creases[vertices],
                    metadata=cut_metadata(mesh.metadata, vertices), validate=False)


def join_meshes(meshes):
    """One PolyMesh of several (disjoint, in order)."""
    if len(meshes) == 1:
        return meshes[0]
    nv = np.cumsum([0] + [m.n_vertices for m in meshes])
    ne = np.cumsum([0] + [m.n_edges for m in meshes])
    nc = np.cumsum([0] + [m.n_corners for m in meshes])
    cat = np.concatenate
    return PolyMesh(cat([m.positions for m in meshes]),
                    cat([m.face_offsets[:-1] + c for m, c in zip(meshes, nc)] + [nc[-1:]]),
                    cat([m.corner_verts + v for m, v in zip(meshes, nv)]),
                    edges=cat([m.edges + v for m, v in zip(meshes, nv)]),
                    corner_edges=cat([m.corner_edges + e for m, e in zip(meshes, ne)]),
                    edge_creases=cat([m.edge_creases for m in meshes]),
                    vertex_creases=cat([m.vertex_creases for m in meshes]),
                    metadata=join_metadata([m.metadata for m in meshes], nv[:-1]),
                    validate=False)


__all__ = ["Adjacency", "Regions", "grow", "around", "pinched", "cut_regions", "join_meshes",
           "ranges", "member"]
