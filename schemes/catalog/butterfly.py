"""Modified butterfly subdivision (Zorin, Schröder & Sweldens 1996), interpolating.

Sources: ../shared/reference/subdivision-rules.md §5 (and §1.3-1.6 for creases,
§9 for the facts the tests check); D. Zorin, P. Schröder, W. Sweldens,
"Interpolating subdivision for meshes with arbitrary topology", SIGGRAPH 1996
(ZSS); N. Dyn, D. Levin, J. A. Gregory, "A butterfly subdivision scheme for
surface interpolation with tension control", ACM TOG 9(2), 1990 (DLG 1990) and
"A 4-point interpolatory subdivision scheme for curve design", CAGD 4, 1987
(DLG 1987); OpenMesh ``Tools/Subdivider/Uniform/ModifiedButterFlyT.hh``.

The split is ``splits.triangle_split``: child points are [vertex points (N) |
edge points (E)].  Vertex points are the parent vertices themselves (weight 1):
the scheme interpolates, so original vertices never move.  Each edge point is
one of the masks below, picked per edge class; every mask is written once
and vectorised over its edges, with loops only over valence classes and ring
positions.

Which edges are "sharp".  The stencils treat an edge as a boundary when its
effective sharpness is >= 1 (``sharpness.effective_sharpness`` makes boundary
edges infinitely sharp).  A vertex with two or more sharp edges is a *sector
vertex* ("B" below): its sharp edges cut its ring into sectors the way a
boundary does.  A vertex with fewer is interior: regular ("R") at valence 6,
extraordinary ("X") otherwise.  A vertex with one sharp edge (a dart) uses the
interior rules; vertex sharpness alone does not cut a ring [choice: the scheme
already keeps every vertex, so vertex sharpness only acts on crease curves].

Edge points, by class:

- **Sharp edge (s >= 1), boundary or crease**: the 4-point rule along its
  polyline, 9/16 (a + b) - 1/16 (p_a + p_b) (§5.3, DLG 1987).  p_a, beyond a, is
  the far end of a's other sharp edge when a has exactly two sharp edges;
  otherwise (a dart end, a corner of >= 3 sharp edges) it is the
  extrapolation 2a - b (§8.3).  Vertex sharpness tau = min(s_v, 1) blends
  p_a = (1 - tau) far + tau (2a - b), so a sharp vertex ends the curve
  [choice: the Corner rule of crease.cpp with OpenSubdiv's fractional blend].
  A boundary edge point depends only on boundary vertices, so meshes sharing a
  boundary polyline still share it (unless an interior crease of s >= 1 makes
  one of its vertices a corner).
- **Smooth edge, neither end X** (R-R, R-B, B-B): the ten-point tension form
  E = (1/2 - w)(a1 + a2) + (1/8 + 2w)(b1 + b2) - (1/16 + w)(c1..c4) + w(d1 + d2)
  (§5.1, DLG 1990, ZSS), w = 0 the classic 8-point rule.  R-R is the regular
  rule; R-B and B-B follow OpenMesh, which uses the 8-point stencil when one end
  is a boundary vertex and the other is regular or also on the boundary (§5.3;
  Zorin's dedicated rules for edges next to boundary and crease vertices,
  thesis and SIGGRAPH 2000 notes, were not available, so they are not used).
  A wing c lying across a sharp edge P-Q of the triangle (P, Q, R) is
  reflected, c = P + Q - R, as OpenMesh reflects missing wings across a
  boundary [OpenMesh for boundaries; the same reflection across creases is our
  choice, which keeps every stencil inside the crease sector].  d_i, beyond
  a_i on the edge line, is a_i's ring neighbour opposite the edge at an R end
  and the extrapolation 2a_i - a_j at a B end [choice: only used for w != 0;
  OpenMesh has no tension].
- **Smooth edge with an X end**: ZSS's extraordinary stencil of each X end,
  E_a = 3/4 a + sum_j w_j s_j with s_0 the other end (K = 3: 5/12, -1/12, -1/12;
  K = 4: 3/8, 0, -1/8, 0; K >= 5: (1/4 + cos(2 pi j/K) + 1/2 cos(4 pi j/K))/K),
  averaged when both ends are X (§5.2, ZSS).  A B end contributes nothing,
  as in OpenMesh (§5.3).  The X ring never crosses a crease sector: an X vertex
  has at most one sharp edge, which does not split its ring.
- **Fractional crease (0 < s < 1)**: s * crease point + (1 - s) * smooth point,
  as OpenSubdiv blends its edge masks (§1.6).  The crease point is the 4-point
  rule above along the polyline of *all* crease edges (s > 0) at its ends,
  while a sharp edge's polyline follows only sharp edges [choice: so a weak
  crease touching a boundary or a sharp crease does not bend it, and the edge
  points of a crease of uniform sharpness s in (0, 1) are exactly
  s * (their points at s >= 1) + (1 - s) * (their points at s = 0)].  The
  smooth stencils treat a fractional edge as smooth.  Sharpness then decays
  per level (``OneToFourScheme.refine``).

These rules keep a fully creased cube a cube: every stencil of a smooth edge
gathers points only across smooth edges, or reflects across sharp ones, so it
stays in the plane of its face (a crease sector).

``variant="classic"`` uses the ten-point form for every smooth edge whatever
the valences (the original butterfly; for w = 0 MeshLab's ``MidPointButterfly``
on every edge that does not touch a boundary); d at a non-regular end is then
the extrapolation.

Limit: the butterfly interpolates, so the vertices of every level already lie
on the limit surface.  ``ButterflyScheme.limit`` returns the identity stencil.
"""

import numpy as np

from ..core.errors import OptionError
from ..core.mesh import INDEX
from ..core.stencil import LevelStencil, Stencil
from ..refinement.splits import triangle_split
from ..rules.four_point import SHARP, four_point_entries
from ..rules.options import check_tension
from .base import Interpolating, OneToFourScheme

VARIANTS = ("modified", "classic")
TENSION_RANGE = (-1.0 / 16.0, 1.0 / 8.0)


class ButterflyScheme(Interpolating, OneToFourScheme):
    """The modified butterfly on the 1-to-4 split (see the module docstring)."""
    name = "butterfly"
    options = {"triangulate": True, "tension": 0.0, "variant": "modified"}

    def check_options(self, options):
        options = super().check_options(options)
        w = check_tension(options["tension"], *TENSION_RANGE, "0 is the classic 8-point rule")
        if options["variant"] not in VARIANTS:
            raise OptionError(f"variant must be one of {VARIANTS}, "
                              f"got {options['variant']!r}")
        return {**options, "tension": w}

    def refine_level(self, topology, edge_s, vertex_s, options):
        return refine_level(topology, edge_s, vertex_s, options["tension"],
                            options["variant"])



def refine_level(topology, edge_s, vertex_s, tension=0.0, variant="modified"):
    """One butterfly step from effective sharpness; returns (Split, LevelStencil)."""
    split = triangle_split(topology)
    n, n_edges = topology.n_vertices, topology.n_edges
    main = Stencil.concatenate(
        [vertex_point_entries(n)]
        + edge_point_entries(topology, edge_s, vertex_s, tension, variant, row_offset=n),
        n + n_edges, n)
    return split, LevelStencil(main)


def vertex_point_entries(n):
    """Interpolation: each vertex keeps its position (ZSS 1996, §5)."""
    rows = np.arange(n, dtype=INDEX)
    return rows, rows, np.ones(n)


def edge_point_entries(topology, edge_s, vertex_s, tension, variant, row_offset):
    """Edge points (E rows from ``row_offset``): classify the edges and their ends
    and apply each mask to its class (module docstring)."""
    n_edges = topology.n_edges
    boundary = topology.boundary_edges
    sharp = (edge_s >= SHARP) | boundary
    share = np.where(boundary, 1.0, np.clip(edge_s, 0.0, 1.0))   # crease share s
    sector = np.bincount(topology.edges[sharp].reshape(-1),
                         minlength=topology.n_vertices) >= 2          # B vertices
    regular = ~sector & (topology.vertex_edge_count == 6)            # R vertices
    extraordinary = ~sector & ~regular                               # X vertices
    rows = np.arange(n_edges, dtype=INDEX)
    place = (row_offset, n_edges)

    creased = rows[share > 0]
    parts = four_point_entries(topology, creased, share[creased], sharp, share > 0,
                               vertex_s, place)

    smooth = rows[share < 1]
    c0, c1 = topology.edge_corners[smooth, 0], topology.edge_corners[smooth, 1]
    u, v = topology.corner_verts[c0], topology.corner_verts[c1]
    scale = 1.0 - share[smooth]
    if variant == "classic":
        ten = np.ones(len(smooth), dtype=bool)
    else:
        ten = ~extraordinary[u] & ~extraordinary[v]
    parts += ten_point_entries(topology, smooth[ten], scale[ten], sharp, regular,
                               tension, place)
    if not ten.all():
        x_u, x_v = extraordinary[u] & ~ten, extraordinary[v] & ~ten
        ends = x_u.astype(float) + x_v
        half = np.divide(scale, ends, out=np.zeros_like(scale), where=ends > 0)  # mean
        corners = np.concatenate([c0[x_u], c1[x_v]])      # at the X end, along the edge
        parts += extraordinary_entries(topology, np.concatenate([smooth[x_u], smooth[x_v]]),
                                       corners, np.concatenate([half[x_u], half[x_v]]),
                                       place)
    return parts


def ten_point_entries(topology, rows, scale, sharp, regular, tension, place):
    """(1/2 - w) a + (1/8 + 2w) b - (1/16 + w) c + w d over the edge's butterfly,
    wings across sharp edges reflected (DLG 1990 / ZSS 10-point; OpenMesh reflection)."""
    cv, ce = topology.corner_verts, topology.corner_edges
    nxt, prv = topology.next_corners(), topology.prev_corners()
    twin = topology.corner_twins()
    w = tension
    wing_weight = -(1.0 / 16.0 + w) * scale
    parts = []
    for side in (topology.edge_corners[rows, 0], topology.edge_corners[rows, 1]):
        parts += [(rows, cv[side], (0.5 - w) * scale, *place),
                  (rows, cv[prv[side]], (0.125 + 2.0 * w) * scale, *place)]
        for wing in (nxt[side], prv[side]):          # the triangle's other two edges
            across = twin[wing]
            flat = (across < 0) | sharp[ce[wing]]
            keep = ~flat
            parts.append((rows[keep], cv[prv[across[keep]]], wing_weight[keep], *place))
            f, weight = wing[flat], wing_weight[flat]
            parts += [(rows[flat], cv[f], weight, *place),
                      (rows[flat], cv[nxt[f]], weight, *place),
                      (rows[flat], cv[prv[f]], -weight, *place)]
        if w != 0.0:
            parts += line_beyond_entries(topology, rows, side, w * scale, regular, place)
    return parts


def line_beyond_entries(topology, rows, corners, weight, regular, place):
    """d beyond a = cv[corners] on the edge line: a's ring neighbour opposite the
    edge at a regular interior vertex, else 2a - b (§5.1; extrapolation [choice])."""
    cv, nxt = topology.corner_verts, topology.next_corners()
    rotate = topology.rotate_corners()
    a, b = cv[corners], cv[nxt[corners]]
    ring = regular[a]
    opposite = corners[ring]
    for _ in range(3):
        opposite = rotate[opposite]
    flat = ~ring
    return [(rows[ring], cv[nxt[opposite]], weight[ring], *place),
            (rows[flat], a[flat], 2.0 * weight[flat], *place),
            (rows[flat], b[flat], -weight[flat], *place)]


def extraordinary_entries(topology, rows, corners, scale, place):
    """E_a = 3/4 a + sum_j w_j s_j around an interior vertex a = cv[corners] of
    valence K, s_0 along the edge (ZSS 1996; OpenMesh init_weights)."""
    cv, nxt = topology.corner_verts, topology.next_corners()
    rotate = topology.rotate_corners()
    centre = cv[corners]
    valence = topology.vertex_edge_count[centre]
    parts = []
    for k in np.unique(valence):
        pick = valence == k
        r, s, corner = rows[pick], scale[pick], corners[pick]
        weights = extraordinary_weights(int(k))
        parts.append((r, centre[pick], s * (1.0 - weights.sum()), *place))
        for j in range(int(k)):
            parts.append((r, cv[nxt[corner]], s * weights[j], *place))
            corner = rotate[corner]
    return parts


def extraordinary_weights(k):
    """ZSS's ring weights w_0..w_{K-1} of a valence-K vertex (§5.2); they sum to 1/4
    for K >= 3 (the centre takes the rest)."""
    if k == 3:
        return np.array([5.0, -1.0, -1.0]) / 12.0
    if k == 4:
        return np.array([3.0, 0.0, -1.0, 0.0]) / 8.0
    j = np.arange(k)
    return (0.25 + np.cos(2.0 * np.pi * j / k) + 0.5 * np.cos(4.0 * np.pi * j / k)) / k
