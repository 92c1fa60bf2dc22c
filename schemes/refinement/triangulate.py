"""Triangulation that keeps the original vertices, for the triangle schemes.

The rule (stated in the README): triangles stay; each quad is split along its
shorter diagonal (the other one where the shorter is already an edge or is
taken by a neighbouring quad); each n-gon with n >= 5 is split into a fan from its first
corner.  No vertex is added or moved.  The new diagonal edges are smooth
(crease 0); corner data (UVs) follows its corners, face data its face, and
edge data its edge, with new edges getting zero/False.
"""

import numpy as np

from ..core.checks import huge_exponent

from ..core.mesh import INDEX, PolyMesh, build_edges, edge_keys, take_or_zero


def triangulate(mesh):
    """A PolyMesh of triangles with the same vertices; ``mesh`` itself if it is one."""
    sizes = mesh.face_sizes
    if len(sizes) == 0 or (sizes == 3).all():
        return mesh
    corners = _triangle_corners(mesh, sizes)            # (T, 3) parent corner indices
    face_origin = np.repeat(np.arange(mesh.n_faces, dtype=INDEX), sizes - 2)
    corner_verts = mesh.corner_verts[corners].reshape(-1)
    offsets = 3 * np.arange(len(corners) + 1, dtype=INDEX)
    edges, corner_edges = build_edges(offsets, corner_verts, mesh.n_vertices)
    old_edge = mesh.edge_index(edges)
    kept = old_edge >= 0
    edge_creases = np.where(kept, mesh.edge_creases[np.maximum(old_edge, 0)], 0.0)
    flat = corners.reshape(-1)
    out = PolyMesh(mesh.positions, offsets, corner_verts, edges=edges,
                   corner_edges=corner_edges, edge_creases=edge_creases,
                   vertex_creases=mesh.vertex_creases,
                   uv_maps={k: np.asarray(v)[flat] for k, v in mesh.uv_maps.items()},
                   point_attributes=mesh.point_attributes,
                   corner_attributes={k: np.asarray(v)[flat]
                                      for k, v in mesh.corner_attributes.items()},
                   face_attributes={k: np.asarray(v)[face_origin]
                                    for k, v in mesh.face_attributes.items()},
                   edge_attributes={k: take_or_zero(v, old_edge)
                                    for k, v in mesh.edge_attributes.items()},
                   metadata=mesh.metadata, validate=False)
    return out


def _triangle_corners(mesh, sizes):
    """(T, 3) corners of the triangles, faces in order, each face's triangles together."""
    parts = []
    starts = mesh.face_offsets[:-1]
    order = np.empty(0, INDEX)
    for size in np.unique(sizes):
        faces = np.flatnonzero(sizes == size)
        first = starts[faces][:, None]
        if size == 3:
            tris = first + np.arange(3)[None, :]
            tris = tris[:, None, :]
        elif size == 4:
            tris = _split_quads(mesh, first + np.arange(4)[None, :])
        else:
            k = np.arange(1, size - 1)
            tris = np.stack([np.broadcast_to(first, (len(faces), size - 2)),
                             first + k, first + k + 1], axis=-1)
        parts.append(tris.reshape(-1, 3))
        order = np.concatenate([order, np.repeat(faces, size - 2)])
    corners = np.concatenate(parts)
    return corners[np.argsort(order, kind="stable")]


def _split_quads(mesh, quad):
    """Each quad (q0, q1, q2, q3) along its shorter diagonal, unless that diagonal
    is already an edge of the mesh (it would make a doubled triangle): (F, 2, 3)."""
    verts = mesh.corner_verts[quad]
    p = mesh.positions[verts]
    p = np.ldexp(p, -huge_exponent(p))    # lengths near 1e308 overflow: compare them scaled
    d02 = np.linalg.norm(p[:, 0] - p[:, 2], axis=1)
    d13 = np.linalg.norm(p[:, 1] - p[:, 3], axis=1)
    taken02 = mesh.edge_index(verts[:, [0, 2]]) >= 0
    taken13 = mesh.edge_index(verts[:, [1, 3]]) >= 0
    use02 = np.where(taken02 != taken13, taken13, d02 <= d13)
    # two quads sharing two edges (around a valence-2 vertex) must not pick the
    # same new diagonal: the later one takes its other diagonal
    chosen = edge_keys(np.where(use02[:, None], verts[:, [0, 2]], verts[:, [1, 3]]),
                       mesh.n_vertices)
    _, first = np.unique(chosen, return_index=True)
    repeated = np.ones(len(chosen), bool)
    repeated[first] = False
    use02 = use02 ^ repeated
    along_02 = np.stack([quad[:, [0, 1, 2]], quad[:, [0, 2, 3]]], axis=1)
    along_13 = np.stack([quad[:, [1, 2, 3]], quad[:, [1, 3, 0]]], axis=1)
    return np.where(use02[:, None, None], along_02, along_13)
