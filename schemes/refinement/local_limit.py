"""Exact limit positions where a scheme's closed-form limit masks do not apply.

Limit masks (subdivision-rules.md §3) are exact for smooth, crease and corner
vertices whose own sharpness and incident edges are smooth or infinitely
sharp.  They are not exact at darts, at interior vertices of valence 2, or
where semi-sharp features have not yet decayed (OpenSubdiv's masks, and
Blender's patches, approximate there).

At such a vertex the limit is reached by subdividing on: a vertex's next
1-ring depends only on its current 1-ring (its vertex point, the edge points
of its edges and the face points of its faces), so we refine only the faces
around those vertices, drop everything else after each step, and apply the
masks after ``depth`` steps, when semi-sharp features are gone and the
remaining error has shrunk by the subdominant eigenvalue (at most 0.6 for
Catmull-Clark) to the power ``depth``.  The result is a stencil on the level's
vertices, so it is cached like any other.
"""

import numpy as np

from ..core.mesh import INDEX
from ..core.stencil import Stencil
from ..core.topology import Topology
from .level import Level

DEPTH = 30   # 0.6**30 ≈ 2e-7: well below the float32 precision Blender stores


def exact_limit_stencil(level, scheme, boundary, options, depth=DEPTH, masks_of=None):
    """Limit stencil on ``level``'s vertices: masks where exact, local refinement elsewhere.

    ``masks_of(level)`` gives the closed-form masks (default: the limit position
    masks; the limit tangents use the same walk with their own masks)."""
    masks_of = masks_of or (lambda lv: scheme.limit_masks(lv, boundary, options))
    masks = masks_of(level)
    active = np.flatnonzero(scheme.inexact_limit_vertices(level, boundary, options))
    if len(active) == 0:
        return masks
    n = level.topology.n_vertices
    sub, local = level, active.copy()
    finishing = []             # per step: (stencil rows of the vertices finished there)
    steps = []                 # per step: (child-from-sub-level stencil, kept)
    for step in range(depth + 1):
        exact = ~scheme.inexact_limit_vertices(sub, boundary, options)[local]
        if step == depth:
            exact[:] = True
        finished = None
        if step > 0 and exact.any():
            rows = masks_of(sub).take_rows(local[exact])      # on this step's vertices
            finished = Stencil(active[exact][rows.rows], rows.cols, rows.weights, n,
                               rows.n_cols)
            active, local = active[~exact], local[~exact]
        finishing.append(finished)
        if len(active) == 0:
            break
        sub, kept = sub_level(sub, local)             # the faces around what is left
        local = np.arange(len(active), dtype=INDEX)   # tracked come first in ``sub``
        sub, child_step, _ = scheme.refine(sub, boundary, options)
        steps.append((child_step, kept, level_size(steps, n)))
    # Back to the level's vertices, last step first: the finished rows (few,
    # each with a small support) times each step's stencil, never the
    # product of the steps themselves.
    total = None
    for step in range(len(finishing) - 1, -1, -1):
        if finishing[step] is not None:
            total = finishing[step] if total is None else Stencil.concatenate(
                [(total.rows, total.cols, total.weights),
                 (finishing[step].rows, finishing[step].cols, finishing[step].weights)],
                n, total.n_cols)
        if step > 0 and total is not None:
            child, kept, parent_size = steps[step - 1]
            through = child.premultiply(total)
            total = Stencil(through.rows, kept[through.cols], through.weights, n,
                            parent_size)
    return Stencil.concatenate(
        masks.parts_without_rows(np.unique(total.rows)) +
        [(total.rows, total.cols, total.weights)], masks.n_rows, masks.n_cols)


def level_size(steps, n):
    """Vertices of the sub-level a step starts from: the level's, or the child
    level of the previous step."""
    return n if not steps else steps[-1][0].n_child


def sub_level(level, vertices):
    """The faces around ``vertices`` as a Level of their own.

    Returns (sub, kept): ``kept`` lists the parent vertices of the sub-level in
    its order, starting with ``vertices`` themselves.
    """
    topology = level.topology
    faces = np.unique(topology.corner_faces[np.isin(topology.corner_verts, vertices)])
    sizes = topology.face_sizes[faces]
    starts = topology.face_offsets[faces]
    corners = np.repeat(starts - np.cumsum(sizes) + sizes, sizes) + np.arange(sizes.sum())
    cv = topology.corner_verts[corners]
    others = np.setdiff1d(np.unique(cv), vertices)
    kept = np.concatenate([vertices, others]).astype(INDEX)
    vertex_map = np.full(topology.n_vertices, -1, INDEX)
    vertex_map[kept] = np.arange(len(kept))
    used_edges, corner_edges = np.unique(topology.corner_edges[corners], return_inverse=True)
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(INDEX)
    sub_topology = Topology(len(kept), offsets, vertex_map[cv],
                            vertex_map[topology.edges[used_edges]],
                            corner_edges.reshape(-1).astype(INDEX), check=False)
    sub = Level(sub_topology, level.edge_s[used_edges], level.vertex_s[kept],
                metadata=level.metadata)
    return sub, kept
