"""Loop subdivision with OpenSubdiv's rules (subdivision-rules.md §2).

Masks from OpenSubdiv ``sdc/loopScheme.h``; creases, corners and darts are the
Hoppe et al. 1994 rules as OpenSubdiv implements them, through the shared
``vertex_point_parts`` (``rules/sharpness.py``).  The split is
``triangle_split`` (``refinement/splits.py``).
"""

import numpy as np

from ..core.mesh import INDEX
from ..core.stencil import LevelStencil, Stencil
from ..refinement.local_limit import exact_limit_stencil
from ..refinement.splits import split_beside, triangle_split
from ..rules import sharpness as sh
from ..rules.options import check_choice
from .base import OneToFourScheme


def loop_beta(valence):
    """Loop's original β_n = (1/n)[5/8 − (3/8 + ¼ cos(2π/n))²] (loopScheme.h)."""
    n = np.maximum(valence, 1).astype(float)
    return (0.625 - (0.375 + 0.25 * np.cos(2.0 * np.pi / n)) ** 2) / n


def warren_beta(valence):
    """Warren's β: 3/16 at n = 3, 3/(8n) above (subdivision-rules.md §2.1)."""
    n = np.maximum(valence, 1).astype(float)
    return np.where(n == 3, 3.0 / 16.0, 3.0 / (8.0 * n))


BETAS = {"loop": loop_beta, "warren": warren_beta}


class LoopScheme(OneToFourScheme):
    """Loop subdivision (OpenSubdiv's rules), Loop's β or Warren's."""
    name = "loop"
    options = {"triangulate": True, "beta": "loop"}

    def check_options(self, options):
        options = super().check_options(options)
        check_choice(options["beta"], "beta", BETAS)
        return options

    def refine_level(self, topology, edge_s, vertex_s, options):
        return refine_level(topology, edge_s, vertex_s, options["beta"])

    def limit_masks(self, level, boundary, options):
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        return limit_stencil(level.topology, edge_s, vertex_s, options["beta"])

    def tangent_masks(self, level, boundary, options):
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        return tangent_stencils(level.topology, edge_s, vertex_s)

    def limit_tangents(self, level, boundary, options):
        """(T1, T2) stencils on the level's vertices, exact as the limit positions."""
        return tuple(exact_limit_stencil(
            level, self, boundary, options,
            masks_of=lambda lv, k=k: self.tangent_masks(lv, boundary, options)[k])
            for k in (0, 1))


def refine_level(topology, edge_s, vertex_s, beta="loop"):
    """One Loop step from effective sharpness; returns (Split, LevelStencil)."""
    pending = split_beside(triangle_split, topology)
    n, n_edges = topology.n_vertices, topology.n_edges
    main = Stencil.concatenate(
        vertex_point_entries(topology, edge_s, vertex_s, BETAS[beta])
        + edge_point_entries(topology, edge_s, row_offset=n),
        n + n_edges, n)
    return pending.result(), LevelStencil(main)


def vertex_point_entries(topology, edge_s, vertex_s, beta):
    """Smooth: (1 − nβ) v + β Σ e_i; crease, corner and blending are shared."""
    valence = topology.vertex_edge_count
    b = beta(valence)
    parts, _ = sh.vertex_point_parts(topology, edge_s, vertex_s, 1.0 - valence * b, b)
    return parts


def edge_point_entries(topology, edge_s, row_offset):
    """Smooth ⅜(a + b) + ⅛(c + d), c and d opposite the edge; crease ½(a + b);
    blended by s for 0 < s < 1 (scheme.h ComputeEdgeVertexMask)."""
    corners = topology.edge_corners
    opposite = topology.corner_verts[topology.prev_corners()][np.maximum(corners, 0)]
    opposite = np.where(corners >= 0, opposite, -1)
    return sh.edge_point_parts(topology, edge_s, row_offset, 0.375, opposite, 0.125)


def limit_stencil(topology, edge_s, vertex_s, beta="loop"):
    """Limit positions (loopScheme.h): smooth (1 − nε) v + ε Σ e_i with
    ε = 1/(n + 3/(8β)); crease (1/6, 2/3, 1/6); corner v."""
    def eps(k):
        return 1.0 / (k + 3.0 / (8.0 * BETAS[beta](k)))
    parts, _smooth, _valence = sh.limit_point_parts(topology, edge_s, vertex_s,
                                                    lambda k: 1.0 - k * eps(k), eps)
    n = topology.n_vertices
    return Stencil.concatenate(parts, n, n)


def tangent_stencils(topology, edge_s, vertex_s):
    """Limit tangents (T1, T2) as two stencils (loopScheme.h assign*LimitTangentMasks).

    Smooth: T1 = Σ cos(2πi/n) e_i, T2 = Σ sin(2πi/n) e_i over the ordered ring;
    crease: T1 = 1.5 (e_A − e_B) and T2 by the number of interior edges between
    them; corner: T1 = 3 (e_0 − v), T2 = 3 (e_1 − v).  Their cross product is the
    limit normal.
    """
    n = topology.n_vertices
    rule = sh.vertex_rules(vertex_s, sh.count_sharp_edges(topology.edges, edge_s, n))
    vertices = np.flatnonzero(topology.vertex_face_count > 0)
    rings, faces = topology.vertex_rings(vertices)
    neighbours, sharp = _ring_neighbours(topology, rings, faces, edge_s)
    width = neighbours.shape[1]
    t1 = np.zeros((len(vertices), width + 1))       # last column: weight on v itself
    t2 = np.zeros_like(t1)
    count = faces + (neighbours[np.arange(len(vertices)), faces] >= 0)  # edges in ring
    for r, fill in ((sh.SMOOTH, _smooth_tangents), (sh.DART, _smooth_tangents),
                    (sh.CREASE, _crease_tangents), (sh.CORNER, _corner_tangents)):
        pick = np.flatnonzero(rule[vertices] == r)
        if len(pick):
            fill(t1, t2, pick, count, sharp)
    cols = np.concatenate([neighbours, vertices[:, None]], axis=1)
    rows = np.broadcast_to(vertices[:, None], cols.shape)
    keep = cols >= 0
    return tuple(Stencil(rows[keep], cols[keep], t[keep], n, n) for t in (t1, t2))


def _ring_neighbours(topology, rings, faces, edge_s):
    """(k, m + 1) ordered edge neighbours e_0..e_n (-1 past the end) and whether
    each ring edge is sharp; on a boundary e_n is the trailing boundary edge."""
    k, width = rings.shape
    neighbours = np.full((k, width + 1), -1, dtype=INDEX)
    sharp = np.zeros((k, width + 1), dtype=bool)
    nxt, prv = topology.next_corners(), topology.prev_corners()
    cv, ce = topology.corner_verts, topology.corner_edges
    live = rings >= 0
    safe = np.maximum(rings, 0)
    neighbours[:, :width][live] = cv[nxt[safe]][live]
    sharp[:, :width][live] = (edge_s[ce[safe]] > 0)[live]
    rows = np.arange(k)
    last = safe[rows, np.maximum(faces - 1, 0)]
    open_ring = topology.corner_twins()[prv[last]] < 0          # trailing edge is a boundary
    neighbours[rows[open_ring], faces[open_ring]] = cv[prv[last]][open_ring]
    sharp[rows[open_ring], faces[open_ring]] = True
    return neighbours, sharp


def _smooth_tangents(t1, t2, pick, count, sharp):
    n = count[pick][:, None].astype(float)
    i = np.arange(t1.shape[1] - 1)[None, :]
    inside = i < n
    t1[pick, :-1] = np.where(inside, np.cos(2 * np.pi * i / n), 0.0)
    t2[pick, :-1] = np.where(inside, np.sin(2 * np.pi * i / n), 0.0)


def _crease_tangents(t1, t2, pick, count, sharp):
    """OpenSubdiv's crease tangents; the crease edges are the first and last sharp
    edges of the ring, and m counts the interior edges between them."""
    for row in pick:
        edges = np.flatnonzero(sharp[row, :count[row]])
        a, b = edges[0], edges[-1]
        interior = list(range(a + 1, b))
        m = len(interior)
        t1[row, a], t1[row, b] = 1.5, -1.5
        if m == 0:
            t2[row, -1] = -6.0
            t2[row, a] = t2[row, b] = 3.0
        elif m == 1:
            t2[row, -1] = -3.0
            t2[row, interior[0]] = 3.0
        elif m == 2:
            r3 = np.sqrt(3.0)
            t2[row, -1] = -r3
            t2[row, a] = t2[row, b] = -r3 / 2
            t2[row, interior] = r3
        else:
            theta = np.pi / (m + 1)
            t2[row, a] = t2[row, b] = -3.0 * np.sin(theta)
            for j, e in enumerate(interior, 1):
                t2[row, e] = -6.0 * (np.cos(theta) - 1.0) * np.sin(j * theta)


def _corner_tangents(t1, t2, pick, count, sharp):
    t1[pick, 0], t1[pick, -1] = 3.0, -3.0
    t2[pick, 1], t2[pick, -1] = 3.0, -3.0
