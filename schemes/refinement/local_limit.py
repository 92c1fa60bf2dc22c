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
Catmull-Clark) to the power ``depth``.  ``LimitWalk`` keeps the steps: a first
evaluation carries the positions down them, and the stencil on the level's
vertices (``exact_limit_stencil``, cached like any other) is multiplied out
only when re-evaluation needs it.
"""

import numpy as np

from ..core.mesh import INDEX, ranges
from ..core.stencil import Stencil
from ..core.topology import Topology
from .level import Level

DEPTH = 30   # 0.6**30 ≈ 2e-7: well below the float32 precision Blender stores


def exact_limit_stencil(level, scheme, boundary, options, depth=DEPTH, masks_of=None):
    """Limit stencil on ``level``'s vertices: masks where exact, local refinement elsewhere.

    ``masks_of(level)`` gives the closed-form masks (default: the limit position
    masks; the limit tangents use the same walk with their own masks)."""
    return LimitWalk(level, scheme, boundary, options, depth, masks_of).stencil()


class LimitWalk:
    """The local refinement ``exact_limit_stencil`` makes, kept as its steps: the
    closed-form masks, each step's stencil around the vertices still pending,
    and the rows finished after each step.

    ``apply_columns`` carries values through those steps (no product of
    stencils: what a first evaluation needs); ``stencil()`` multiplies the
    finished rows back to the level's vertices once (for re-evaluation).  The
    two agree to round-off (the same sums, grouped differently)."""

    def __init__(self, level, scheme, boundary, options, depth=DEPTH, masks_of=None):
        masks_of = masks_of or (lambda lv: scheme.limit_masks(lv, boundary, options))
        self.masks = masks_of(level)
        self.n = n = level.topology.n_vertices
        active = np.flatnonzero(scheme.inexact_limit_vertices(level, boundary, options))
        self.finishing = []        # per step: (level vertices, their rows on the step's points)
        self.steps = []            # per step: (child-from-sub-level stencil, kept, parent size)
        self._stencil = None
        sub, local = level, active.copy()
        for step in range(depth + 1 if len(active) else 0):
            exact = ~scheme.inexact_limit_vertices(sub, boundary, options)[local]
            if step == depth:
                exact[:] = True
            finished = None
            if step > 0 and exact.any():
                finished = (active[exact], _rows_at(masks_of, sub, local[exact]))
                active, local = active[~exact], local[~exact]
            self.finishing.append(finished)
            if len(active) == 0:
                break
            sub, kept = sub_level(sub, local)             # the faces around what is left
            local = np.arange(len(active), dtype=INDEX)   # tracked come first in ``sub``
            sub, child_step, _ = scheme.refine(sub, boundary, options)
            self.steps.append((child_step, kept, level_size(self.steps, n)))

    def apply_columns(self, columns):
        """The limit of ``columns`` (k, level vertices) -> (k, level vertices)."""
        out = self.masks.apply_columns(columns)
        for step, finished in enumerate(self.finishing):
            if finished is not None:
                vertices, rows = finished
                out[:, vertices] = rows.apply_columns(columns)
            if step < len(self.steps):
                child, kept, _ = self.steps[step]
                columns = child.apply_columns(np.ascontiguousarray(columns[:, kept]))
        return out

    @property
    def stencil_made(self):
        return self._stencil is not None

    def stencil(self):
        """The limit stencil on the level's vertices (made once)."""
        if self._stencil is None:
            self._stencil = self._multiplied_out()
        return self._stencil

    def _multiplied_out(self):
        # Back to the level's vertices, last step first: the finished rows (few,
        # each with a small support) times each step's stencil, never the
        # product of the steps themselves.
        n, total = self.n, None
        for step in range(len(self.finishing) - 1, -1, -1):
            if self.finishing[step] is not None:
                vertices, rows = self.finishing[step]
                finished = Stencil(vertices[rows.rows], rows.cols, rows.weights, n, rows.n_cols)
                total = finished if total is None else Stencil.concatenate(
                    [(total.rows, total.cols, total.weights),
                     (finished.rows, finished.cols, finished.weights)], n, total.n_cols)
            if step > 0 and total is not None:
                child, kept, parent_size = self.steps[step - 1]
                through = child.premultiply(total)
                total = Stencil(through.rows, kept[through.cols], through.weights, n,
                                parent_size)
        if total is None:
            return self.masks
        return Stencil.concatenate(
            self.masks.parts_without_rows(np.unique(total.rows)) +
            [(total.rows, total.cols, total.weights)], self.masks.n_rows, self.masks.n_cols)


def _rows_at(masks_of, level, vertices):
    """``masks_of(level).take_rows(vertices)``, made on the faces around
    ``vertices`` only: a vertex's limit mask reads its own rule and 1-ring,
    which ``sub_level`` keeps whole (as the walk itself relies on)."""
    around, kept = sub_level(level, vertices)
    rows = masks_of(around).take_rows(np.arange(len(vertices)))
    return Stencil(rows.rows, kept[rows.cols], rows.weights, rows.n_rows,
                   level.topology.n_vertices)


class KnownLimit:
    """A limit stencil already made, as a limit operator (``LimitWalk``'s two methods)."""

    def __init__(self, stencil):
        self._stencil = stencil

    def apply_columns(self, columns):
        return self._stencil.apply_columns(columns)

    def stencil(self):
        return self._stencil


def _marked(size, indices, as_mask=False):
    """``np.unique(indices)`` of values in 0..size-1 (or its (size,) mask)."""
    mask = np.zeros(size, bool)
    mask[indices] = True
    return mask if as_mask else np.flatnonzero(mask)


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
    # sorted unique faces, vertices and edges from masks (no sorts: the same arrays)
    faces = topology.faces_around(vertices)
    sizes = topology.face_sizes[faces]
    starts = topology.face_offsets[faces]
    corners = ranges(starts, sizes)
    cv = topology.corner_verts[corners]
    others = _marked(topology.n_vertices, cv, as_mask=True)
    others[vertices] = False
    kept = np.concatenate([vertices, np.flatnonzero(others)]).astype(INDEX)
    vertex_map = np.full(topology.n_vertices, -1, INDEX)
    vertex_map[kept] = np.arange(len(kept))
    edges_here = topology.corner_edges[corners]
    used_edges = _marked(topology.n_edges, edges_here)
    edge_map = np.zeros(topology.n_edges, INDEX)
    edge_map[used_edges] = np.arange(len(used_edges))
    corner_edges = edge_map[edges_here]
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(INDEX)
    sub_topology = Topology(len(kept), offsets, vertex_map[cv],
                            vertex_map[topology.edges[used_edges]],
                            corner_edges.reshape(-1).astype(INDEX), check=False)
    sub = Level(sub_topology, level.edge_s[used_edges], level.vertex_s[kept],
                metadata=level.metadata)
    return sub, kept
