"""Modified butterfly subdivision (Zorin, Schröder & Sweldens 1996), interpolating.

``ButterflyScheme`` on the 1-to-4 split (``refinement/splits.py``): vertices
stay, each edge point is a mask picked by its edge class (the 4-point rule of
``rules/four_point.py`` on sharp edges, the ten-point tension form, ZSS's
extraordinary stencils, the fractional crease blend).  Options: ``tension`` w
(0, the 8-point rule), ``variant`` ("modified" or "classic"); ``limit`` is the
identity.

Sources: ../shared/reference/subdivision-rules.md §5 (and §1.3-1.6 for creases,
§9 for the facts the tests check); D. Zorin, P. Schröder, W. Sweldens,
SIGGRAPH 1996; N. Dyn, D. Levin, J. A. Gregory, ACM TOG 9(2), 1990 and CAGD 4,
1987; OpenMesh ``Tools/Subdivider/Uniform/ModifiedButterFlyT.hh``.
Design notes: docs/butterfly.md.
"""

import numpy as np

from ..core.mesh import INDEX
from ..core.stencil import LevelStencil, Stencil
from ..refinement.splits import split_beside, triangle_split
from ..rules.four_point import SHARP, four_point_entries
from ..rules.options import check_choice, check_tension
from .base import Interpolating, OneToFourScheme

VARIANTS = ("modified", "classic")
TENSION_RANGE = (-1.0 / 16.0, 1.0 / 8.0)


class ButterflyScheme(Interpolating, OneToFourScheme):
    """The modified butterfly on the 1-to-4 split (docs/butterfly.md)."""
    name = "butterfly"
    options = {"triangulate": True, "tension": 0.0, "variant": "modified"}

    def check_options(self, options):
        options = super().check_options(options)
        w = check_tension(options["tension"], *TENSION_RANGE, "0 is the classic 8-point rule")
        check_choice(options["variant"], "variant", VARIANTS)
        return {**options, "tension": w}

    def refine_level(self, topology, edge_s, vertex_s, options):
        return refine_level(topology, edge_s, vertex_s, options["tension"],
                            options["variant"])



def refine_level(topology, edge_s, vertex_s, tension=0.0, variant="modified"):
    """One butterfly step from effective sharpness; returns (Split, LevelStencil)."""
    pending = split_beside(triangle_split, topology)
    n, n_edges = topology.n_vertices, topology.n_edges
    main = Stencil.concatenate(
        [vertex_point_entries(n)]
        + edge_point_entries(topology, edge_s, vertex_s, tension, variant, row_offset=n),
        n + n_edges, n)
    return pending.result(), LevelStencil(main)


def vertex_point_entries(n):
    """Interpolation: each vertex keeps its position (ZSS 1996, §5)."""
    rows = np.arange(n, dtype=INDEX)
    return rows, rows, np.ones(n)


def edge_point_entries(topology, edge_s, vertex_s, tension, variant, row_offset):
    """Edge points (E rows from ``row_offset``): classify the edges and their ends
    and apply each mask to its class (docs/butterfly.md)."""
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

    smooth = _subset(rows, share < 1)
    c0, c1 = topology.edge_corners[smooth, 0], topology.edge_corners[smooth, 1]
    u, v = topology.corner_verts[c0], topology.corner_verts[c1]
    scale = 1.0 - share[smooth]
    if variant == "classic":
        ten = np.ones(len(smooth), dtype=bool)
    else:
        ten = ~extraordinary[u] & ~extraordinary[v]
    parts += ten_point_entries(topology, _subset(smooth, ten), _subset(scale, ten), sharp,
                               regular, tension, place)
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
            if not flat.any():                       # no wing reflected (a smooth patch)
                parts.append((rows, cv[prv[across]], wing_weight, *place))
                continue
            keep = ~flat
            parts.append((rows[keep], cv[prv[across[keep]]], wing_weight[keep], *place))
            f, weight = wing[flat], wing_weight[flat]
            parts += [(rows[flat], cv[f], weight, *place),
                      (rows[flat], cv[nxt[f]], weight, *place),
                      (rows[flat], cv[prv[f]], -weight, *place)]
        if w != 0.0:
            parts += line_beyond_entries(topology, rows, side, w * scale, regular, place)
    return parts


def _subset(values, keep):
    """values[keep], without the copy when everything is kept."""
    return values if keep.all() else values[keep]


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
