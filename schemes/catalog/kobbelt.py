"""Kobbelt's interpolatory quad scheme (Eurographics 1996), with tension.

Sources: ../shared/reference/subdivision-rules.md §7 (L. Kobbelt,
"Interpolatory subdivision on open quadrilateral nets with arbitrary
topology", Computer Graphics Forum 15(3), Eurographics 1996), §8.3 (N. Dyn,
D. Levin, J. A. Gregory, "A 4-point interpolatory subdivision scheme for curve
design", CAGD 4, 1987), §1.3-1.6 (creases, OpenSubdiv), §9 (the facts the
tests check).  The crease-curve rule is ``rules/four_point.py``, so
the two interpolating schemes treat boundaries and creases alike.

The split is Catmull-Clark's ``splits.quad_split`` on an all-quad mesh: child
points are [vertex points (N) | edge points (E) | face points (F)].  Every mask
below is the 4-point rule (½ + w)(p1 + p2) - w(p0 + p3) with tension w
(default 1/16, the cubic (-1, 9, 9, -1)/16 rule); they differ only in where
p0 and p3 come from.

- **Vertex points**: the vertex itself.  The scheme interpolates.
- **Sharp edge** (effective sharpness >= 1; boundary edges are infinitely
  sharp): the 4-point curve rule along its boundary or crease polyline
  (§7.3, §8.3), with the polyline continuation, the 2a - b extrapolation at
  polyline ends and corners and the vertex-sharpness blend of
  ``rules/four_point.py``.  Its tension form is exactly
  (1 - 16w) * midpoint + 16w * (that 9/16, -1/16 rule).  A boundary edge point
  depends only on boundary vertices (§7.3, C0 joins).
- **Smooth edge (a, b)**: the 4-point rule along the edge's grid line,
  p0 beyond a and p3 beyond b, each picked by the class of its end (the
  vertex classes of ``butterfly.py``: a vertex with two or more sharp edges is
  a *sector* vertex B; otherwise, dart included, it is regular R at valence
  4 and extraordinary X else):
  - R: the ring neighbour opposite b (the regular grid, §7.1).
  - X of valence n, b = q_j: the virtual point (§7.2)
    v = (4/n) Σ q_i - (q_{j-1} + q_j + q_{j+1}) + c (r_{j-2} + r_{j-1} + r_j + r_{j+1})
    - (4c/n) Σ r_i, with c = 4w/(1 + 4w), q_i the edge neighbours and r_i the
    diagonal vertex of the quad between q_i and q_{i+1}.  At n = 4 it is
    q_{j+2}.  **[unverified against the paper]**: the formula is the one of a
    third-party geometry-central implementation (§7.2).
  - B: the extrapolation 2a - (mean of a's neighbours across smooth edges in
    the sector of (a, b)), §7.3 (geometry-central's "2b - average of b's interior
    neighbours").  [choice: the neighbours are taken across smooth edges within
    the edge's own crease sector, so that a crease is a boundary for each side
    and the mean is defined wherever those neighbours are themselves on the
    boundary; geometry-central averages the neighbours that are not boundary
    vertices.]  A regular boundary or crease vertex gives 2a - b.
  **[implementation practice; unverified against the paper]** for B.
- **Fractional crease** (0 < s < 1): s * crease point + (1 - s) * smooth point
  (OpenSubdiv's edge blend, §1.6, as in ``butterfly.py``).  Every other stencil
  treats such an edge as smooth.  Sharpness decays per level with the shared
  ``sharpness.decrement`` (``QuadSplitScheme``).
- **Face points**: the 4-point rule on the *new edge points* (§7.1): in the
  direction of each pair of opposite edges (e, e') of the quad, on E_e, E_e'
  and the edge points of the edges opposite e and e' in the quads across
  them; where e is sharp (or a boundary) that outer point is the extrapolation
  2E_e - E_e' instead (§7.3's (8 - ω, 8 + 2ω, -ω)/16 rule for faces at a
  boundary).  The face point is the average of its two directions, which agree
  on a regular grid (tensor product); near extraordinary vertices and
  boundaries they differ, and the average is symmetric [choice, §7.2;
  unverified against the paper].

So the edge points are an aux stage (``LevelStencil``) and the main stage reads
[parent | edge points].  On a regular grid the scheme is the tensor product of
the 4-point rule and reproduces bicubics at w = 1/16 (bilinear functions only
at other w, §9.2).  A fully creased cube stays the cube: every stencil of a
face's points reads only points of that face's plane, and the rules reproduce
the linear parametrisation there.

Non-quad input: with ``quadrangulate=True`` (default) ``preparation`` asks for
one linear quad split first (Simple subdivision: the original vertices stay;
the Refiner's ``quadrangulate`` does it and keeps its stencil, so
``Refiner.evaluate`` still takes the cage's positions).  The split carries creases unchanged (it is not a smoothing level,
so sharpness does not decay in it).  ``quadrangulate=False`` refuses non-quads.

Limit: interpolating, so every vertex of every level is on the limit surface;
``limit`` is the identity stencil.
"""

import math

import numpy as np

from ..core.errors import OptionError
from ..core.mesh import INDEX
from ..core.stencil import LevelStencil, Stencil
from ..refinement.splits import quad_split
from ..rules.four_point import SHARP, four_point_entries
from ..rules.options import check_tension
from .base import AS_IS, QUADRANGULATE, Interpolating, QuadSplitScheme, check_face_size

TENSION_RANGE = (0.0, (math.sqrt(5.0) - 1.0) / 8.0)   # 4-point curve C1 for 0 < w < this (§8.3)


class KobbeltScheme(Interpolating, QuadSplitScheme):
    """Kobbelt's interpolatory scheme on the quad split (see the module docstring)."""
    name = "kobbelt"
    options = {"quadrangulate": True, "tension": 1.0 / 16.0}

    def check_options(self, options):
        options = super().check_options(options)
        w = check_tension(options["tension"], *TENSION_RANGE, "1/16 is the cubic 4-point rule")
        if not isinstance(options["quadrangulate"], (bool, np.bool_)):
            raise OptionError(f"quadrangulate must be True or False, "
                              f"got {options['quadrangulate']!r}")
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
    split = quad_split(topology)
    n, n_edges, n_faces = topology.n_vertices, topology.n_edges, topology.n_faces
    sharp = (edge_s >= SHARP) | topology.boundary_edges
    aux = Stencil.concatenate(
        edge_point_entries(topology, edge_s, vertex_s, sharp, tension, (0, n_edges)),
        n_edges, n)
    main = Stencil.concatenate(
        [_identity(n, 0, 0), _identity(n_edges, n, n)]
        + face_point_entries(topology, sharp, tension, n, (n + n_edges, n_faces)),
        n + n_edges + n_faces, n + n_edges)
    return split, LevelStencil(main, aux)


def _identity(count, row_start, col_start):
    """Vertex points are the vertices (interpolation); edge points are copied."""
    rows = np.arange(count, dtype=INDEX)
    return rows, col_start + rows, np.ones(count), row_start, count


def edge_point_entries(topology, edge_s, vertex_s, sharp, w, place):
    """Edge points: s * crease point + (1 - s) * smooth point (module docstring)."""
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
    beyond each end by the end's class (module docstring)."""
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
        first = np.repeat(start - np.cumsum(count) + count, count)
        gathered = member[first + np.arange(len(pick))]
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
