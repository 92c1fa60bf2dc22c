"""Crease sharpness, rule classification, decay and fractional weights.

One shared component for every scheme, like OpenSubdiv's ``sdc/crease.cpp``.
Sources: ../shared/reference/subdivision-rules.md §1.3-1.7 (OpenSubdiv
``crease.cpp``, ``refinement.cpp``; Blender ``subdiv_inline.hh``,
``topology_refiner_factory.cc``).
"""

import numpy as np

from ..core.mesh import INDEX, REAL

INFINITE = 10.0          # Sdc::Crease::SHARPNESS_INFINITE
IGNORED_BELOW = 1e-6     # Blender drops sharpness below this

SMOOTH, DART, CREASE, CORNER = 0, 1, 2, 3   # Sdc::Crease::Rule


def crease_to_sharpness(crease):
    """Blender: sharpness = 10 * c**2 (subdiv_inline.hh crease_to_sharpness)."""
    sharpness = 10.0 * np.square(np.asarray(crease, dtype=REAL))
    return np.where(sharpness < IGNORED_BELOW, 0.0, np.minimum(sharpness, INFINITE))


def sharpness_to_crease(sharpness):
    """Blender: c = sqrt(0.1 * s) (subdiv_inline.hh sharpness_to_crease)."""
    sharpness = np.asarray(sharpness, dtype=REAL)
    if sharpness.ndim == 1 and not sharpness.any():
        return np.zeros(len(sharpness))
    return np.sqrt(0.1 * np.clip(np.asarray(sharpness, dtype=REAL), 0.0, INFINITE))


def decrement(sharpness):
    """Uniform decay (refinement.cpp): s - 1 above 1, else 0; infinite stays."""
    s = np.asarray(sharpness, dtype=REAL)
    if s.ndim == 1 and not s.any():
        return np.zeros(len(s))
    return np.where(s >= INFINITE, INFINITE, np.where(s > 1.0, s - 1.0, 0.0))


def vertex_rules(vertex_sharpness, sharp_edge_count):
    """crease.cpp DetermineVertexVertexRule: corner, crease, dart or smooth."""
    rule = np.minimum(sharp_edge_count, CORNER).astype(np.int8)
    rule[vertex_sharpness > 0] = CORNER
    return rule


def count_sharp_edges(edges, edge_sharpness, n_vertices):
    """(N,) how many incident edges of each vertex have sharpness > 0."""
    sharp = edge_sharpness > 0
    return np.bincount(edges[sharp].reshape(-1), minlength=n_vertices)


def fractional_weights(edges, edge_sharpness, vertex_sharpness, n_vertices):
    """crease.cpp ComputeFractionalWeightAtVertex, uniform method.

    The mean parent sharpness of the features that become smooth in this step
    (the vertex itself and each incident edge with 0 < s <= 1), clamped to 1.
    """
    edge_ends = edge_sharpness > 0
    edge_ends &= decrement(edge_sharpness) <= 0
    ends = edges[edge_ends].reshape(-1)
    values = np.repeat(edge_sharpness[edge_ends], 2)
    total = np.bincount(ends, values, minlength=n_vertices).astype(REAL)
    count = np.bincount(ends, minlength=n_vertices).astype(REAL)
    vertex_goes = (vertex_sharpness > 0) & (decrement(vertex_sharpness) <= 0)
    total += np.where(vertex_goes, vertex_sharpness, 0.0)
    count += vertex_goes
    return np.minimum(np.divide(total, count, out=np.zeros(n_vertices), where=count > 0),
                      1.0)


def blender_base_sharpness(topology, edge_creases, vertex_creases, use_creases=True):
    """The crease-derived sharpness of the base mesh, as Blender hands it over.

    Creases map to 10 * c**2 (``crease_to_sharpness``), and Blender's converter
    adds, at every vertex with exactly two edges, the smaller crease sharpness
    of those two edges (topology_refiner_factory.cc), before OpenSubdiv
    sharpens boundaries.  Returns (edge_sharpness, vertex_sharpness); the
    boundary rules are added per level by ``effective_sharpness``.
    """
    n = topology.n_vertices
    if not use_creases:
        return np.zeros(topology.n_edges), np.zeros(n)
    edge_s = crease_to_sharpness(edge_creases)
    vertex_s = crease_to_sharpness(vertex_creases)
    vertex_s = np.minimum(vertex_s + two_edge_vertex_bonus(topology.edges, edge_s, n),
                          INFINITE)
    return edge_s, vertex_s


def effective_sharpness(topology, edge_s, vertex_s, boundary):
    """Add what OpenSubdiv's boundary rules make sharp (subdivision-rules.md §1.4).

    Every boundary edge is infinitely sharp in every boundary mode; with
    ``edge_and_corner`` every vertex with one face and two edges is too.
    A vertex with no edges (a loose vertex) is a corner and never moves.
    """
    edge_s = np.where(topology.boundary_edges, INFINITE, edge_s)
    fixed = topology.vertex_edge_count == 0
    if boundary == "edge_and_corner":
        fixed |= (topology.vertex_face_count == 1) & (topology.vertex_edge_count == 2)
    vertex_s = np.where(fixed, INFINITE, vertex_s)
    return edge_s, vertex_s


def two_edge_vertex_bonus(edges, edge_sharpness, n_vertices):
    """(N,) min sharpness of the two edges at vertices with exactly two edges, else 0."""
    if not np.any(edge_sharpness):
        return np.zeros(n_vertices)
    ends = edges.reshape(-1)
    values = np.repeat(edge_sharpness, 2)
    count = np.bincount(ends, minlength=n_vertices)
    lowest = np.full(n_vertices, np.inf)
    np.minimum.at(lowest, ends, values)
    return np.where(count == 2, lowest, 0.0)


def carried_vertex_sharpness(child_vertex_s, child_edges, child_edge_s, n_vertices):
    """The child vertex sharpness to store as crease, so that subdividing the
    result again (which re-adds the two-edge bonus) equals one deeper call."""
    if not np.any(child_vertex_s):
        return np.zeros(n_vertices)
    bonus = two_edge_vertex_bonus(child_edges, child_edge_s, n_vertices)
    return np.maximum(child_vertex_s - bonus, 0.0)


def limit_point_parts(topology, edge_s, vertex_s, smooth_self, smooth_edge):
    """(stencil parts, smooth mask, valence) of the limit masks the primal schemes
    share (subdivision-rules.md §3; OpenSubdiv ``sdc`` limit masks): a crease
    vertex goes to (1/6, 2/3, 1/6) on its sharp edges, a corner stays, a smooth
    or dart vertex takes the scheme's ``smooth_self(n)`` on itself and
    ``smooth_edge(n)`` on each edge neighbour (valence n; a smooth vertex of
    valence <= 2 is a corner).  A scheme adds what else it reads."""
    n = topology.n_vertices
    edges = topology.edges
    rule = vertex_rules(vertex_s, count_sharp_edges(edges, edge_s, n))
    valence = topology.vertex_edge_count.astype(float)
    rule = np.where((rule <= DART) & (valence <= 2), CORNER, rule)
    smooth = rule <= DART
    crease = rule == CREASE
    at = np.where(smooth, valence, 3.0)            # the smooth weights where they apply
    rows = np.arange(n, dtype=INDEX)
    self_w = np.select([smooth, crease], [smooth_self(at), 2.0 / 3.0], 1.0)
    edge_w = np.where(smooth, smooth_edge(at), 0.0)
    crease_w = np.where(crease, 1.0 / 6.0, 0.0)
    sharp = edge_s > 0
    parts = [(rows, rows, self_w)]
    for end, other in ((0, 1), (1, 0)):
        v, w = topology.edge_ends[end], topology.edge_ends[other]
        parts.append((v, w, edge_w[v] + crease_w[v] * sharp if sharp.any() else edge_w[v]))
    return parts, smooth, at


def limit_mask_is_inexact(topology, edge_s, vertex_s):
    """(N,) vertices whose closed-form limit mask is not the exact limit.

    Semi-sharp vertices or incident edges still decay; darts and interior
    vertices of valence 2 have no closed-form mask in OpenSubdiv's set.
    """
    n = topology.n_vertices
    edges = topology.edges
    semi_edge = (edge_s > 0) & (edge_s < INFINITE)
    semi = np.bincount(edges[semi_edge].reshape(-1), minlength=n) > 0
    semi |= (vertex_s > 0) & (vertex_s < INFINITE)
    rule = vertex_rules(vertex_s, count_sharp_edges(edges, edge_s, n))
    dart = rule == DART
    low_valence = (rule <= DART) & (topology.vertex_edge_count == 2)
    return semi | dart | low_valence


def edge_point_parts(topology, edge_s, row_offset, smooth_end, side_points, side_weight):
    """Stencil parts of the edge points with OpenSubdiv's uniform creasing
    (scheme.h ComputeEdgeVertexMask): the smooth rule ``smooth_end`` (a + b)
    + ``side_weight`` Σ sides, the crease rule ½ (a + b), blended by the
    edge's sharpness s clipped to [0, 1].  ``side_points`` (E, 2): each
    side's point column (a face point, or the vertex opposite the edge), -1
    where the edge has no face on that side."""
    n_edges = topology.n_edges
    rows = np.arange(n_edges, dtype=INDEX)
    t = np.clip(edge_s, 0.0, 1.0)
    end_weight = 0.5 * t + smooth_end * (1.0 - t)
    first, second = topology.edge_ends
    parts = [(rows, first, end_weight, row_offset, n_edges),
             (rows, second, end_weight, row_offset, n_edges)]
    for side in (0, 1):
        has = (side_points[:, side] >= 0) & (t < 1.0)
        if has.all():            # no boundary and no crease: every edge, no selection
            parts.append((rows, side_points[:, side], side_weight * (1.0 - t),
                          row_offset, n_edges))
            continue
        parts.append((rows[has], side_points[has, side], side_weight * (1.0 - t[has]),
                      row_offset, n_edges))
    return parts


def vertex_point_parts(topology, smooth_edge_s, vertex_s, smooth_self, smooth_edge):
    """Stencil parts of the vertex points for any scheme, with OpenSubdiv's rules
    (scheme.h ComputeVertexVertexMask, subdivision-rules.md §1.2-1.6).

    The scheme gives its smooth mask as per-vertex weights: ``smooth_self`` on the
    vertex and ``smooth_edge`` on each edge neighbour.  Crease: ¾ v + ⅛ on each
    of the two sharp-edge neighbours; corner: v; smooth and dart: the smooth mask.
    Where the rule changes in this step the mask is w·M(parent) + (1-w)·M(child)
    (``fractional_weights``).  Returns (parts, smooth_share): ``smooth_share`` (N,)
    is how much of the smooth mask each vertex uses, for the scheme to scale
    any further smooth terms (Catmull-Clark's face points) by.
    """
    n = topology.n_vertices
    edges = topology.edges
    edge_s = smooth_edge_s
    child_edge_s, child_vertex_s = decrement(edge_s), decrement(vertex_s)
    parent_rule = vertex_rules(vertex_s, count_sharp_edges(edges, edge_s, n))
    child_rule = vertex_rules(child_vertex_s, count_sharp_edges(edges, child_edge_s, n))
    keep_parent = (parent_rule <= DART) | (child_rule == parent_rule)
    alpha = np.where(keep_parent, 1.0, fractional_weights(edges, edge_s, vertex_s, n))

    def self_weight(rule):
        return np.select([rule <= DART, rule == CREASE], [smooth_self, 0.75], 1.0)

    smooth_share = (parent_rule <= DART) * alpha + (child_rule <= DART) * (1.0 - alpha)
    crease_p = (parent_rule == CREASE) * alpha
    crease_c = (child_rule == CREASE) * (1.0 - alpha)
    rows = np.arange(n, dtype=np.int64)
    self_w = alpha * self_weight(parent_rule) + (1.0 - alpha) * self_weight(child_rule)
    parts = [(rows, rows, self_w, 0, n)]
    sharp_p, sharp_c = edge_s > 0, child_edge_s > 0
    smooth_w = smooth_share * smooth_edge
    for end, other in ((0, 1), (1, 0)):
        v, w = topology.edge_ends[end], topology.edge_ends[other]
        weight = smooth_w[v]
        if sharp_p.any() or sharp_c.any():
            weight = weight + 0.125 * (crease_p[v] * sharp_p + crease_c[v] * sharp_c)
        parts.append((v, w, weight, 0, n))
    return parts, smooth_share
