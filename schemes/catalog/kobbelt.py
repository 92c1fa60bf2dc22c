"""Kobbelt's interpolatory quad scheme (Eurographics 1996), with tension.

``KobbeltScheme`` on Catmull-Clark's quad split (``refinement/splits.py``):
vertices stay, and every edge and face point is the 4-point rule
(½ + w)(p1 + p2) - w(p0 + p3) with ``tension`` w (default 1/16), its outer
points picked by the class of each end; sharp edges use
``rules/four_point.py``.  ``quadrangulate=True`` (default) first splits
non-quad input once linearly, ``False`` refuses it; ``limit`` is the identity.

Sources: ../shared/reference/subdivision-rules.md §7 (L. Kobbelt,
"Interpolatory subdivision on open quadrilateral nets with arbitrary
topology", Computer Graphics Forum 15(3), Eurographics 1996), §8.3 (Dyn,
Levin & Gregory, CAGD 4, 1987), §1.3-1.6 (creases, OpenSubdiv), §9.
Design notes: docs/kobbelt.md.
"""

import math

import numpy as np

from ..core.mesh import INDEX, ranges
from ..core.stencil import LevelStencil, Stencil
from ..refinement.splits import quad_split, split_beside
from ..rules.four_point import SHARP, four_point_entries
from ..rules.options import check_tension
from .base import AS_IS, QUADRANGULATE, Interpolating, QuadSplitScheme, check_face_size

TENSION_RANGE = (0.0, (math.sqrt(5.0) - 1.0) / 8.0)   # 4-point curve C1 for 0 < w < this (§8.3)


class KobbeltScheme(Interpolating, QuadSplitScheme):
    """Kobbelt's interpolatory scheme on the quad split (docs/kobbelt.md)."""
    name = "kobbelt"
    options = {"quadrangulate": True, "tension": 1.0 / 16.0}

    def check_options(self, options):
        options = super().check_options(options)
        w = check_tension(options["tension"], *TENSION_RANGE, "1/16 is the cubic 4-point rule")
        return {**options, "tension": w}

    def preparation(self, mesh, options):
        """One linear quad split when there are non-quads (and quadrangulate=True)."""
        if options["quadrangulate"] and mesh.n_faces and not (mesh.face_sizes == 4).all():
            return QUADRANGULATE
        return AS_IS

    def check_input(self, mesh, topology, options):
        check_face_size(topology, 4, f"{self.name} needs quads (use quadrangulate=True)")

    def refine_level(self, topology, edge_s, vertex_s, options):
        """One step on any topology from effective sharpness (also for UVs, fvar.py)."""
        return refine_level(topology, edge_s, vertex_s, options["tension"])


def refine_level(topology, edge_s, vertex_s, tension=1.0 / 16.0):
    """One Kobbelt step from effective sharpness; returns (Split, LevelStencil).

    The aux stage holds the edge points; the main stage reads [parent | edge points]."""
    pending = split_beside(quad_split, topology)
    n, n_edges, n_faces = topology.n_vertices, topology.n_edges, topology.n_faces
    sharp = (edge_s >= SHARP) | topology.boundary_edges
    aux = Stencil.concatenate(
        edge_point_entries(topology, edge_s, vertex_s, sharp, tension, (0, n_edges)),
        n_edges, n)
    main = Stencil.concatenate(
        [_identity(n, 0, 0), _identity(n_edges, n, n)]
        + face_point_entries(topology, sharp, tension, n, (n + n_edges, n_faces)),
        n + n_edges + n_faces, n + n_edges)
    return pending.result(), LevelStencil(main, aux)


def _identity(count, row_start, col_start):
    """Vertex points are the vertices (interpolation); edge points are copied."""
    rows = np.arange(count, dtype=INDEX)
    return rows, col_start + rows, np.ones(count), row_start, count


def edge_point_entries(topology, edge_s, vertex_s, sharp, w, place):
    """Edge points: s * crease point + (1 - s) * smooth point (docs/kobbelt.md)."""
    boundary = topology.boundary_edges
    share = np.where(boundary, 1.0, np.clip(edge_s, 0.0, 1.0))   # crease share s
    rows = np.arange(topology.n_edges, dtype=INDEX)
    creased = rows[share > 0]
    parts = crease_point_entries(topology, creased, share[creased], sharp, share > 0,
                                 vertex_s, w, place)
    smooth = rows[share < 1]
    return parts + smooth_point_entries(topology, smooth, 1.0 - share[smooth], sharp,
                                        w, place)


def crease_point_entries(topology, rows, scale, sharp, crease, vertex_s, w, place):
    """The 4-point curve rule with tension along the crease polyline (§8.3):
    (1 - 16w) * midpoint + 16w * the w = 1/16 rule of ``rules/four_point.py``."""
    edges = topology.edges
    half = 0.5 * (1.0 - 16.0 * w) * scale
    parts = [(rows, edges[rows, 0], half, *place), (rows, edges[rows, 1], half, *place)]
    if w != 0.0:
        parts += four_point_entries(topology, rows, 16.0 * w * scale, sharp, crease,
                                    vertex_s, place)
    return parts


def smooth_point_entries(topology, rows, scale, sharp, w, place):
    """(½ + w)(a + b) - w(p_a + p_b) along the edge's grid line (§7.1), the points
    beyond each end by the end's class (docs/kobbelt.md)."""
    cv = topology.corner_verts
    parts = []
    if w != 0.0:
        classes = EndClasses(topology, sharp)
    for side in (0, 1):
        corners = topology.edge_corners[rows, side]      # at one end, along the edge
        parts.append((rows, cv[corners], (0.5 + w) * scale, *place))
        if w != 0.0:
            parts += classes.beyond_entries(rows, corners, -w * scale, w, place)
    return parts


class EndClasses:
    """The classes of a level's vertices as ends of smooth edges: sector (B),
    regular (R) or extraordinary (X), and the sector neighbours of B vertices."""

    def __init__(self, topology, sharp):
        self.topology = topology
        self.sharp = sharp
        self.sharp_count = np.bincount(topology.edges[sharp].reshape(-1),
                                       minlength=topology.n_vertices)
        self.sector = self.sharp_count >= 2
        self.regular = ~self.sector & (topology.vertex_edge_count == 4)
        self._sectors = None

    def beyond_entries(self, rows, corners, weight, w, place):
        """weight * (the point beyond a = cv[corners] on the line b -> a)."""
        a = self.topology.corner_verts[corners]
        parts = []
        for kind, entries in ((self.regular, opposite_entries),
                              (~self.regular & ~self.sector, virtual_point_entries)):
            pick = kind[a]
            parts += entries(self.topology, rows[pick], corners[pick], weight[pick], w,
                             place)
        pick = self.sector[a]
        if pick.any():
            parts += self.extrapolated_entries(rows[pick], corners[pick], weight[pick],
                                               place)
        return parts

    def extrapolated_entries(self, rows, corners, weight, place):
        """2a - mean of a's neighbours across smooth edges in the edge's sector (§7.3)."""
        corner_key, member_key, member = self.sector_neighbours()
        key = corner_key[corners]
        start = np.searchsorted(member_key, key, side="left")
        count = np.searchsorted(member_key, key, side="right") - start   # >= 1: the edge
        pick = np.repeat(np.arange(len(rows)), count)
        gathered = member[ranges(start, count)]
        a = self.topology.corner_verts[corners]
        return [(rows, a, 2.0 * weight, *place),
                (rows[pick], gathered, -(weight / count)[pick], *place)]

    def sector_neighbours(self):
        """Sector keys of the corners at B vertices (-1 elsewhere), and the sorted
        (key, neighbour) pairs of their smooth edges.  Around a vertex's ring
        (face i between edge i and edge i + 1) the sector of face i counts the
        sharp edges among edges 1..i, modulo the vertex's sharp-edge count."""
        if self._sectors is None:
            topology = self.topology
            vertices = np.flatnonzero(self.sector)
            rings, _ = topology.vertex_rings(vertices)
            live = rings >= 0
            corner = np.maximum(rings, 0)
            cut = self.sharp[topology.corner_edges[corner]] & live
            sector = (np.cumsum(cut, axis=1) - cut[:, :1]) % \
                self.sharp_count[vertices][:, None]
            key = np.arange(len(vertices))[:, None] * max(rings.shape[1], 1) + sector
            corner_key = np.full(topology.n_corners, -1, dtype=INDEX)
            corner_key[rings[live]] = key[live]
            smooth = live & ~cut
            member_key = key[smooth]
            member = topology.corner_verts[topology.next_corners()[rings[smooth]]]
            order = np.argsort(member_key, kind="stable")
            self._sectors = corner_key, member_key[order], member[order]
        return self._sectors


def opposite_entries(topology, rows, corners, weight, w, place):
    """The regular grid (§7.1): beyond a, the ring neighbour opposite the edge."""
    rotate = topology.rotate_corners()
    opposite = rotate[rotate[corners]]
    return [(rows, topology.corner_verts[topology.next_corners()[opposite]], weight, *place)]


def virtual_point_entries(topology, rows, corners, weight, w, place):
    """Kobbelt's virtual point behind an extraordinary vertex (§7.2 formula,
    [unverified against the paper]), per valence class."""
    cv, nxt = topology.corner_verts, topology.next_corners()
    opp, rotate = topology.opposite_corners(), topology.rotate_corners()
    valence = topology.vertex_edge_count[cv[corners]]
    parts = []
    for k in np.unique(valence):
        pick = valence == k
        r, s, corner = rows[pick], weight[pick], corners[pick]
        on_q, on_r = virtual_point_weights(int(k), w)
        for i in range(int(k)):
            parts += [(r, cv[nxt[corner]], s * on_q[i], *place),
                      (r, cv[opp[corner]], s * on_r[i], *place)]
            corner = rotate[corner]
    return parts


def virtual_point_weights(n, w):
    """Weights of the virtual point on q_0..q_{n-1} and r_0..r_{n-1} for the edge
    to q_0 (§7.2): 4/n - [i in {-1, 0, 1}] on q_i, c [i in {-2..1}] - 4c/n on r_i."""
    c = 4.0 * w / (1.0 + 4.0 * w)
    on_q = np.full(n, 4.0 / n)
    np.add.at(on_q, np.array([-1, 0, 1]) % n, -1.0)
    on_r = np.full(n, -4.0 * c / n)
    np.add.at(on_r, np.array([-2, -1, 0, 1]) % n, c)
    return on_q, on_r


def face_point_entries(topology, sharp, w, n, place):
    """Face points: the mean over the quad's two directions of the 4-point rule on
    edge points (§7.1, §7.2), the outer point 2E_e - E_e' across a sharp edge e.
    Per corner c of the face: its outgoing edge e, the opposite edge e' and the
    edge opposite e in the quad across e; columns are n + edge."""
    ce = topology.corner_edges
    faces = topology.corner_faces
    opp = topology.opposite_corners()
    twin = topology.corner_twins()
    edge, facing = ce, ce[opp]
    flat = sharp[edge]
    across = ce[opp[np.maximum(twin, 0)]]
    read = ~flat
    return [(faces, n + edge, 0.5 * (0.5 + w) - w * flat, *place),
            (faces[flat], n + facing[flat], np.full(int(flat.sum()), 0.5 * w), *place),
            (faces[read], n + across[read], np.full(int(read.sum()), -0.5 * w), *place)]
