"""√3 subdivision (Kobbelt 2000): centroids, flips of the old edges, relaxation.

``Sqrt3SplitScheme`` (the base of both √3 schemes: the split of
``refinement/sqrt3_split.py`` with its generation parity) and ``Sqrt3Scheme``: a
centroid per triangle, the non-sharp old edges flipped, smooth vertices relaxed with
α_n = (4 - 2 cos(2π/n)) / 9; on odd generations sharp edges are trisected with
the ternary cubic B-spline.  The generation count is carried in
``metadata["sqrt3_step"]``, so subdividing a result again continues it.

Sources: ../shared/reference/subdivision-rules.md §6 (L. Kobbelt, "√3-subdivision",
SIGGRAPH 2000; OpenMesh ``Tools/Subdivider/Uniform/Sqrt3T.hh``; CGAL
``Subdivision_method_3`` ``Sqrt3_1step``), §1.3-1.6 for creases, §9 for the
facts the tests check.  The interpolatory variant is
``catalog/sqrt3_interpolating.py``.
Design notes: docs/sqrt3.md.
"""

import numpy as np

from ..core.checks import short
from ..core.errors import OptionError
from ..core.mesh import INDEX
from ..core.stencil import LevelStencil, Stencil
from ..refinement.local_limit import KnownLimit, sub_level
from ..refinement.sqrt3_split import SHARP, sharp_features, sqrt3_split
from ..rules import sharpness as sh
from .base import TriangleScheme

STEP_KEY = "sqrt3_step"
LIMIT_DEPTH = 48     # local refinement steps at darts, which converge by ~0.55 a step
LIMIT_RINGS = 1      # local_limit keeps the faces around the tracked vertices' 1-rings

# ternary cubic B-spline, subdivision-rules.md §6.2 (OpenMesh Sqrt3T.hh, CGAL Sqrt3_mask_3)
BSPLINE_EDGE_MASK = (1.0 / 27.0, 16.0 / 27.0, 10.0 / 27.0, 0.0)   # on (P1, P2, P3, P4)
BSPLINE_VERTEX_MASK = (4.0 / 27.0, 19.0 / 27.0)                   # (each neighbour, self)


class Sqrt3SplitScheme(TriangleScheme):
    """Schemes on the √3 split with its generation parity (docs/sqrt3.md); a
    subclass gives ``point_parts``, the stencil of the child points."""

    def predict_faces(self, topology, levels, options, budget=None):
        return topology.n_faces * 3 ** levels

    def base_level(self, mesh, topology, use_creases, options):
        level = super().base_level(mesh, topology, use_creases, options)
        level.metadata[STEP_KEY] = self.starting_step(mesh, topology, level.edge_s)
        return level

    def starting_step(self, mesh, topology, edge_s):
        """The input's generation (0 unless it is a result of this scheme), reset to
        0 where an odd step would meet a triangle with two or more sharp edges."""
        step = mesh.metadata.get(STEP_KEY, 0) if mesh.metadata.get("scheme") == self.name \
            else 0
        if isinstance(step, bool) or not isinstance(step, (int, np.integer)) or step < 0:
            raise OptionError(f"metadata[{STEP_KEY!r}] must be a whole number >= 0, "
                              f"got {short(step)}")
        if step % 2 == 1:
            sharp = topology.boundary_edges | (edge_s >= SHARP)
            if (sharp[topology.corner_edges].reshape(-1, 3).sum(axis=1) >= 2).any():
                step = 0
        return int(step)

    def refine(self, level, boundary, options):
        topology = level.topology
        step = level.metadata[STEP_KEY]
        refine_curves = step % 2 == 1
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        features = sharp_features(topology, edge_s, vertex_s)
        split, layout = sqrt3_split(topology, features, refine_curves)
        main = Stencil.concatenate(self.point_parts(topology, features, layout, refine_curves),
                                   layout.n_points, topology.n_vertices)
        decay = sh.decrement if refine_curves else np.asarray
        # a corner made by boundary="edge_and_corner" (one face, two edges) has two
        # faces after a √3 step: it stays a corner by carrying its sharpness
        vertex_s = np.where(topology.vertex_edge_count > 0, vertex_s, level.vertex_s)
        child = level.child(split.topology, split.inherit_edge_values(decay(level.edge_s)),
                            split.inherit_point_values(decay(vertex_s)), split)
        child.metadata[STEP_KEY] = step + 1
        return child, LevelStencil(main), split.corner_stencil


class Sqrt3Scheme(Sqrt3SplitScheme):
    """Kobbelt's √3 subdivision (docs/sqrt3.md)."""
    name = "sqrt3"

    def point_parts(self, topology, features, layout, refine_curves):
        """Stencil parts of every child point (Kobbelt's masks)."""
        return (vertex_point_parts(topology, features, refine_curves)
                + centroid_parts(topology, layout)
                + curve_point_parts(topology, features, layout, BSPLINE_EDGE_MASK))

    def limit_operator(self, level, boundary, options):
        return KnownLimit(local_limit(level, self, boundary, options, depth=LIMIT_DEPTH))

    def limit_masks(self, level, boundary, options):
        features = sharp_features(level.topology, *self.level_sharpness(level, boundary))
        return limit_stencil(level.topology, features)

    def inexact_limit_vertices(self, level, boundary, options):
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        features = sharp_features(level.topology, edge_s, vertex_s)
        return inexact_limit_vertices(level.topology, features, edge_s, vertex_s,
                                      level.metadata[STEP_KEY])


# --------------------------------------------------------------------- masks
def sqrt3_alpha(valence):
    """α_n = (4 - 2 cos(2π/n)) / 9 (Kobbelt 2000; subdivision-rules.md §6.1)."""
    n = np.maximum(valence, 1).astype(float)
    return (4.0 - 2.0 * np.cos(2.0 * np.pi / n)) / 9.0


def sqrt3_beta(valence):
    """Limit weight β_n = 3α_n / (1 + 3α_n) on the ring average (§6.3)."""
    alpha = sqrt3_alpha(valence)
    return 3.0 * alpha / (1.0 + 3.0 * alpha)


def vertex_point_parts(topology, features, refine_curves):
    """Old vertices: smooth and dart (1 - α_n) v + (α_n/n) Σ e_i (§6.1); crease
    (4, 19, 4)/27 along its curve on curve-refining steps, else fixed (§6.2);
    corner fixed."""
    n = topology.n_vertices
    valence = topology.vertex_edge_count
    alpha = sqrt3_alpha(valence)
    moving_crease = features.crease & refine_curves
    neighbour, own = BSPLINE_VERTEX_MASK
    rows = np.arange(n, dtype=INDEX)
    self_w = np.select([features.smooth, moving_crease], [1.0 - alpha, own], 1.0)
    ring_w = np.where(features.smooth, alpha / np.maximum(valence, 1), 0.0)
    return [(rows, rows, self_w, 0, n)] + ring_parts(topology, ring_w, moving_crease,
                                                     features.sharp_edge, neighbour)


def ring_parts(topology, ring_w, crease, sharp_edge, crease_w):
    """Parts on each vertex's edge neighbours: ``ring_w`` (N,) on every one, plus
    ``crease_w`` on the sharp neighbours of the ``crease`` vertices."""
    n = topology.n_vertices
    parts = []
    for end, other in ((0, 1), (1, 0)):
        v = np.ascontiguousarray(topology.edges[:, end])
        parts.append((v, topology.edges[:, other],
                      ring_w[v] + np.where(crease[v] & sharp_edge, crease_w, 0.0), 0, n))
    return parts


def centroid_parts(topology, layout):
    """The point of a triangle: its centroid (§6.1)."""
    corners = np.flatnonzero(layout.face_point[topology.corner_faces] >= 0)
    return [(layout.face_point[topology.corner_faces[corners]],
             topology.corner_verts[corners], np.full(len(corners), 1.0 / 3.0))]


def curve_point_parts(topology, features, layout, mask):
    """The two points on each trisected edge (P2, P3): mask (w1, w2, w3, w4) on
    (P1, P2, P3, P4) for the point next to P2, mirrored for the other.  P1 and P4
    continue the crease curve, or are 2 P2 - P3 (2 P3 - P2) where it ends."""
    edges = np.flatnonzero(layout.edge_point >= 0)
    w1, w2, w3, w4 = mask
    parts = []
    for end in (0, 1):
        rows = layout.edge_point[edges] + end
        p2, p3 = topology.edges[edges, end], topology.edges[edges, 1 - end]
        parts += [(rows, p2, np.full(len(rows), w2)), (rows, p3, np.full(len(rows), w3))]
        parts += beyond_parts(features, rows, p2, p3, w1)
        parts += beyond_parts(features, rows, p3, p2, w4)
    return parts


def beyond_parts(features, rows, end, inner, weight):
    """``weight`` on the point beyond ``end`` on the curve from ``inner``: the other
    sharp neighbour of a crease vertex, else the reflection 2 end - inner."""
    goes_on = features.crease[end]
    beyond = np.where(goes_on, features.other_crease_neighbour(end, inner), end)
    return [(rows, beyond, np.where(goes_on, weight, 2.0 * weight)),
            (rows, inner, np.where(goes_on, 0.0, -weight))]


# --------------------------------------------------------------------- limit
def limit_stencil(topology, features):
    """Limit positions (§6.3): smooth and dart (1 - β_n) v + (β_n/n) Σ e_i,
    crease (1/6, 2/3, 1/6) along its curve, corner v."""
    n = topology.n_vertices
    valence = topology.vertex_edge_count
    beta = sqrt3_beta(valence)
    rows = np.arange(n, dtype=INDEX)
    self_w = np.select([features.smooth, features.crease], [1.0 - beta, 2.0 / 3.0], 1.0)
    ring_w = np.where(features.smooth, beta / np.maximum(valence, 1), 0.0)
    parts = [(rows, rows, self_w, 0, n)] + ring_parts(topology, ring_w, features.crease,
                                                      features.sharp_edge, 1.0 / 6.0)
    return Stencil.concatenate(parts, n, n)


def inexact_limit_vertices(topology, features, edge_s, vertex_s, step):
    """(N,) vertices whose closed-form limit is not exact at this level: darts,
    vertices with a sharp vertex sharpness or sharp incident edge that will still
    decay, and, before a curve-refining (odd) step, smooth vertices opposite a
    sharp edge (their next ring holds pl and pr instead of a centroid)."""
    n = topology.n_vertices
    decaying = (edge_s >= SHARP) & (edge_s < sh.INFINITE)
    inexact = np.bincount(topology.edges[decaying].reshape(-1), minlength=n) > 0
    inexact |= (vertex_s >= SHARP) & (vertex_s < sh.INFINITE)
    inexact |= features.dart
    if step % 2 == 1:
        near_sharp = np.repeat(features.face_sharp_count > 0, 3)
        opposite = np.bincount(topology.corner_verts[near_sharp], minlength=n) > 0
        inexact |= opposite & features.smooth
    return inexact


def local_limit(level, scheme, boundary, options, depth=LIMIT_DEPTH, rings=LIMIT_RINGS):
    """Limit stencil on the level's vertices: ``scheme.limit_masks`` where exact,
    and at the other vertices the masks after refining on until they are exact
    (or ``depth`` steps), keeping only the faces within ``rings`` rings of them.

    This is ``limit.exact_limit_stencil`` with a wider neighbourhood: a √3
    vertex's next ring depends on more than its current ring (the curve points
    pl, pr of a sharp edge read the curve beyond it, and the sub-mesh's cut edges
    count as boundary), so the faces of the tracked vertices alone (``rings`` = 0,
    what local_limit.py keeps) are not enough.  With ``rings`` = 1, the faces around
    their 1-rings, the result equals refining the whole mesh (tests/catalog/test_sqrt3.py
    compares the two, with creases, darts and both boundary modes).
    """
    masks = scheme.limit_masks(level, boundary, options)
    active = np.flatnonzero(scheme.inexact_limit_vertices(level, boundary, options))
    if len(active) == 0:
        return masks
    sub, local = level, active.copy()
    to_parent = Stencil.identity(level.topology.n_vertices)  # sub's parent from the level
    last_step = None                  # sub from its parent, composed only for the rows kept
    finished = []
    for step in range(depth + 1):
        if step > 0:
            exact = ~scheme.inexact_limit_vertices(sub, boundary, options)[local]
            if step == depth:
                exact[:] = True
            if exact.any():
                rows = scheme.limit_masks(sub, boundary, options).take_rows(local[exact])
                rows = rows.compose(last_step).compose(to_parent)
                finished.append((active[exact][rows.rows], rows.cols, rows.weights))
                active, local = active[~exact], local[~exact]
        if len(active) == 0:
            break
        sub, kept = sub_level(sub, with_rings(sub.topology, local, rings))
        to_parent = (to_parent.take_rows(kept) if last_step is None
                     else last_step.take_rows(kept).compose(to_parent))
        local = np.arange(len(active), dtype=INDEX)      # tracked come first in ``sub``
        sub, child_step, _ = scheme.refine(sub, boundary, options)
        last_step = child_step.to_stencil()
    keep = ~np.isin(masks.rows, np.concatenate([part[0] for part in finished]))
    return Stencil.concatenate(
        [(masks.rows[keep], masks.cols[keep], masks.weights[keep])] + finished,
        masks.n_rows, masks.n_cols)


def with_rings(topology, vertices, rings):
    """``vertices`` followed by every other vertex within ``rings`` edges of them."""
    inside = np.zeros(topology.n_vertices, bool)
    inside[vertices] = True
    tracked = inside.copy()
    edges = topology.edges
    for _ in range(rings):
        touch = inside[edges[:, 0]] | inside[edges[:, 1]]
        inside[edges[touch].reshape(-1)] = True
    return np.concatenate([vertices, np.flatnonzero(inside & ~tracked)]).astype(INDEX)
