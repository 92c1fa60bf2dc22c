"""Patch rules for exact limit evaluation: control-point gathers, regular bases
and Stam's eigenstructure, for Catmull-Clark quads and Loop triangles.

``RULES`` maps each scheme to its patch rules (``QuadPatches``,
``TrianglePatches``); ``eigenstructure`` is cached per (scheme, valence,
options).  No mask is typed here: everything is read off the scheme's own
``refine``.  Control points of a patch seen from its corner c0 of valence N:
2N + 8 for quads, N + 6 for triangles (order: docs/limit-evaluation.md).

Sources: J. Stam, "Exact Evaluation of Catmull-Clark Subdivision Surfaces at
Arbitrary Parameter Values" (SIGGRAPH 1998) and "Evaluation of Loop
Subdivision Surfaces" (SIGGRAPH 1998 course notes); lecture notes
../shared/reference/lecture-subdivision-surfaces.txt ("Direct evaluation of
the limit surface"), subdivision-rules.md §9.1 and §9.3.
Design notes: docs/limit-evaluation.md.
"""

import numpy as np

from ..catalog import get_scheme
from ..core.mesh import INDEX, PolyMesh
from ..core.topology import Topology
from .eigen import (NULL_SPACE_SIZE, clusters_of, eigenspaces, projector,
                    rotational_eigenspaces)

_EIGEN_CACHE = {}
_CACHE_STATS = {"builds": 0, "hits": 0}


def _corner_maps(topology):
    """(corner_verts, next, prev, twin) of ``topology``, computed once per
    topology (patch gathering calls this per patch kind and corner; the
    arrays are only read)."""
    maps = topology.__dict__.get("_stam_corner_maps")
    if maps is None:
        maps = (topology.corner_verts, topology.next_corners(), topology.prev_corners(),
                topology.corner_twins())
        topology.__dict__["_stam_corner_maps"] = maps
    return maps


class QuadPatches:
    """Catmull-Clark patches on quads.  Parameters (u, v) in [0, 1]²: u runs
    from corner 0 to corner 1, v from corner 0 to corner 3 (OpenSubdiv's and
    Ptex's quad convention)."""
    scheme = "catmull_clark"
    size = 4
    regular = 4
    sector = 2          # ring points per face around corner 0 (edge, diagonal)
    children = 4
    # child i of a face (the quad at parent corner i, quad_split's child face
    # offsets[f] + i, whose corner 0 is the vertex point): p_child = M p + o
    CHILD_M = np.array([[[2, 0], [0, 2]], [[0, 2], [-2, 0]],
                        [[-2, 0], [0, -2]], [[0, -2], [2, 0]]], float)
    CHILD_O = np.array([[0, 0], [0, 2], [2, 2], [2, 0]], float)
    # the same face seen from corner r (u toward corner r+1, v toward r-1)
    ROT_M = CHILD_M / 2
    ROT_O = CHILD_O / 2
    CORNER_PARAMS = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    # at an extraordinary corner: parameters whose sub-patches give the two
    # limit tangent directions (along the u edge and the v edge)
    EDGE_PARAMS = ((0.5, 0.0), (0.0, 0.5))

    @staticmethod
    def ring_size(n):
        return 2 * n + 8

    @staticmethod
    def which_child(p):
        u, v = p[:, 0], p[:, 1]
        return np.where(u < 0.5, np.where(v < 0.5, 0, 3), np.where(v < 0.5, 1, 2))

    @staticmethod
    def measure(p):
        """The size that fixes Stam's level k: k - 1 = floor(-log2 max(u, v))."""
        return np.maximum(p[:, 0], p[:, 1])

    @staticmethod
    def child_face(topology, faces, i):
        return topology.face_offsets[faces] + i

    @staticmethod
    def in_domain(u, v, tol):
        return (u >= -tol) & (u <= 1 + tol) & (v >= -tol) & (v <= 1 + tol)

    @staticmethod
    def clip(u, v):
        return np.clip(u, 0.0, 1.0), np.clip(v, 0.0, 1.0)

    @staticmethod
    def gather(topology, c0, n):
        """(len(c0), 2n + 8) vertex indices of the patch seen from corners c0."""
        cv, nxt, prv, twin = _corner_maps(topology)
        cols = [cv[c0]]
        r = c0
        for _ in range(n):
            cols += [cv[nxt[r]], cv[nxt[nxt[r]]]]
            r = twin[prv[r]]
        c1 = nxt[c0]
        c2 = nxt[c1]
        c3 = nxt[c2]
        t1, t2, t3 = twin[c1], twin[c2], twin[c3]
        cols += [cv[nxt[nxt[t1]]], cv[prv[t1]], cv[nxt[nxt[t2]]], cv[prv[t2]],
                 cv[prv[twin[nxt[t1]]]], cv[prv[twin[nxt[t2]]]], cv[prv[twin[nxt[t3]]]]]
        return np.stack(cols, axis=1)

    @staticmethod
    def synthetic_faces(n):
        """The N + 5 quads of a patch whose corner 0 has valence n, numbered as ``gather``."""
        e = lambda j: 1 + 2 * (j % n)          # noqa: E731
        d = lambda j: 2 + 2 * (j % n)          # noqa: E731
        o = [2 * n + 1 + i for i in range(7)]
        faces = [[0, e(j), d(j), e(j + 1)] for j in range(n)]
        faces += [[d(0), e(0), o[0], o[1]], [e(1), d(0), o[2], o[3]],
                  [o[0], e(0), d(n - 1), o[4]], [o[2], d(0), o[1], o[5]],
                  [d(1), e(1), o[3], o[6]]]
        return faces

    # grid position (iu, iv) of each point of the regular (n = 4) gather
    _GRID = np.array([(1, 1), (2, 1), (2, 2), (1, 2), (0, 2), (0, 1), (0, 0), (1, 0),
                      (2, 0), (3, 1), (3, 2), (2, 3), (1, 3), (3, 0), (3, 3), (0, 3)])

    def basis(self, p, options=None):
        """Uniform bicubic B-spline weights on the 16 regular control points and
        their u and v derivatives, each (n, 16)."""
        bu, du = _cubic_bspline(p[:, 0])
        bv, dv = _cubic_bspline(p[:, 1])
        iu, iv = self._GRID[:, 0], self._GRID[:, 1]
        return (bu[:, iu] * bv[:, iv], du[:, iu] * bv[:, iv], bu[:, iu] * dv[:, iv])

    # ------------------------------------------- boundary / crease patches (ghosts)
    def boundary_patches(self, topology, sharp_e, rule, clean, smooth_regular):
        """(faces,) bool and (faces,) corner: quads that are regular B-spline
        patches once ghost points replace what lies across their infinitely
        sharp edges.  Per corner of the face: no face edge sharp -> the vertex is
        smooth, interior, valence 4; one face edge sharp -> a crease vertex (two
        sharp edges) with two faces on this side; both face edges sharp -> a
        corner (rule CORNER, interpolated).  ``clean`` (vertices): no semi-sharp
        edge or vertex sharpness there (those decay first, by refinement)."""
        cv, nxt, prv, twin = _corner_maps(topology)
        ce = topology.corner_edges
        sizes = topology.face_sizes
        quad = sizes == 4
        start = np.where(quad, topology.face_offsets[:-1], 0)
        c = start[:, None] + np.arange(4)
        se = sharp_e[ce[c]]                                  # edge i: corner i -> i + 1
        s_in = np.roll(se, 1, axis=1)                        # edge i - 1
        vert = cv[c]
        tw_prev = np.maximum(twin[np.roll(c, 1, axis=1)], 0)  # across edge i - 1, at v_i
        tw_cur = np.maximum(twin[c], 0)                        # across edge i, at v_i+1
        crease = (rule[vert] == 2)
        out_ok = crease & sharp_e[ce[prv[tw_prev]]]
        in_ok = crease & sharp_e[ce[nxt[tw_cur]]]
        ok = np.select([~se & ~s_in, se & ~s_in, ~se & s_in],
                       [smooth_regular[vert], out_ok, in_ok], rule[vert] == 3)
        good = quad & se.any(axis=1) & ok.all(axis=1) & clean[vert].all(axis=1)
        return good, np.zeros(len(sizes), INDEX)

    def boundary_control(self, topology, positions, faces, corner, sharp_e):
        """(len(faces), 16, 3) control points in ``basis`` order, with ghosts.

        Ghost rule (derived from the crease rules: boundary / crease edge points are
        midpoints, crease vertex points ⅛ ¾ ⅛, corners fixed): reflect the inner
        row through the boundary row, P_ghost = 2 P_boundary − P_inner, first
        across sharp u-edges (columns), then across sharp v-edges (rows), so a
        corner ghost is 4 C − 2 B_u − 2 B_v + I.  With it the tensor-product cubic
        B-spline rules reproduce Catmull-Clark's boundary rules exactly, the
        boundary curve is the cubic B-spline of the boundary points, and a corner
        (2 C − B for the ghost) is interpolated."""
        cv, nxt, prv, twin = _corner_maps(topology)
        tw = lambda x: np.maximum(twin[x], 0)          # noqa: E731
        c0 = topology.face_offsets[faces]
        c = [c0, c0 + 1, c0 + 2, c0 + 3]
        t = [tw(ci) for ci in c]
        idx = np.empty((len(faces), 4, 4), INDEX)
        idx[:, 1, 1], idx[:, 2, 1], idx[:, 2, 2], idx[:, 1, 2] = (cv[ci] for ci in c)
        idx[:, 1, 0], idx[:, 2, 0] = cv[nxt[nxt[t[0]]]], cv[prv[t[0]]]
        idx[:, 3, 1], idx[:, 3, 2] = cv[nxt[nxt[t[1]]]], cv[prv[t[1]]]
        idx[:, 2, 3], idx[:, 1, 3] = cv[nxt[nxt[t[2]]]], cv[prv[t[2]]]
        idx[:, 0, 2], idx[:, 0, 1] = cv[nxt[nxt[t[3]]]], cv[prv[t[3]]]
        idx[:, 3, 0] = cv[prv[tw(nxt[t[1]])]]
        idx[:, 3, 3] = cv[prv[tw(nxt[t[2]])]]
        idx[:, 0, 3] = cv[prv[tw(nxt[t[3]])]]
        idx[:, 0, 0] = cv[prv[tw(nxt[t[0]])]]
        g = positions[idx]                                   # (n, iu, iv, 3)
        se = [sharp_e[topology.corner_edges[ci]][:, None, None] for ci in c]
        g[:, 0] = np.where(se[3], 2 * g[:, 1] - g[:, 2], g[:, 0])
        g[:, 3] = np.where(se[1], 2 * g[:, 2] - g[:, 1], g[:, 3])
        g[:, :, 0] = np.where(se[0], 2 * g[:, :, 1] - g[:, :, 2], g[:, :, 0])
        g[:, :, 3] = np.where(se[2], 2 * g[:, :, 2] - g[:, :, 1], g[:, :, 3])
        return g[:, self._GRID[:, 0], self._GRID[:, 1]]


def _cubic_bspline(t):
    """Uniform cubic B-spline basis on [0, 1] and its derivative, (n, 4) each."""
    s = 1.0 - t
    b = np.stack([s ** 3, 3 * t ** 3 - 6 * t ** 2 + 4, -3 * t ** 3 + 3 * t ** 2 + 3 * t + 1,
                  t ** 3], axis=1) / 6.0
    d = np.stack([-0.5 * s ** 2, 1.5 * t ** 2 - 2 * t, -1.5 * t ** 2 + t + 0.5,
                  0.5 * t ** 2], axis=1)
    return b, d


class TrianglePatches:
    """Loop patches on triangles.  Barycentric (u, v), u + v <= 1: the point
    (1 - u - v)·p0 + u·p1 + v·p2 of the parameter triangle, so (0, 0) is corner 0,
    (1, 0) corner 1 and (0, 1) corner 2."""
    scheme = "loop"
    size = 3
    regular = 6
    sector = 1          # ring points per face around corner 0
    children = 4
    # children of triangle_split: 4f + i, i = 0, 1, 2 the corner triangles
    # (corner 0 = the vertex point), 3 the middle one
    CHILD_M = np.array([[[2, 0], [0, 2]], [[0, 2], [-2, -2]],
                        [[-2, -2], [2, 0]], [[2, 2], [-2, 0]]], float)
    CHILD_O = np.array([[0, 0], [0, 2], [2, 0], [-1, 1]], float)
    ROT_M = np.array([[[1, 0], [0, 1]], [[0, 1], [-1, -1]], [[-1, -1], [1, 0]]], float)
    ROT_O = np.array([[0, 0], [0, 1], [1, 0]], float)
    CORNER_PARAMS = np.array([[0, 0], [1, 0], [0, 1]], float)
    EDGE_PARAMS = ((0.5, 0.0), (0.0, 0.5))

    @staticmethod
    def ring_size(n):
        return n + 6

    @staticmethod
    def which_child(p):
        u, v = p[:, 0], p[:, 1]
        return np.where(u >= 0.5, 1, np.where(v >= 0.5, 2, np.where(u + v < 0.5, 0, 3)))

    @staticmethod
    def measure(p):
        return p[:, 0] + p[:, 1]

    @staticmethod
    def child_face(topology, faces, i):
        return 4 * faces + i

    @staticmethod
    def in_domain(u, v, tol):
        return (u >= -tol) & (v >= -tol) & (u + v <= 1 + tol)

    @staticmethod
    def clip(u, v):
        u, v = np.maximum(u, 0.0), np.maximum(v, 0.0)
        total = u + v
        over = total > 1.0
        return np.where(over, u / np.where(over, total, 1), u), \
            np.where(over, v / np.where(over, total, 1), v)

    @staticmethod
    def gather(topology, c0, n):
        """(len(c0), n + 6) vertex indices of the patch seen from corners c0."""
        cv, nxt, prv, twin = _corner_maps(topology)
        cols = [cv[c0]]
        r = c0
        for _ in range(n):
            cols.append(cv[nxt[r]])
            r = twin[prv[r]]
        c1 = nxt[c0]
        c2 = nxt[c1]
        q = twin[prv[c1]]
        for _ in range(3):
            q = twin[prv[q]]
            cols.append(cv[prv[q]])
        w = twin[prv[c2]]
        for _ in range(2):
            w = twin[prv[w]]
            cols.append(cv[prv[w]])
        return np.stack(cols, axis=1)

    @staticmethod
    def synthetic_faces(n):
        e = lambda j: 1 + (j % n)              # noqa: E731
        o = [n + 1 + i for i in range(5)]
        faces = [[0, e(j), e(j + 1)] for j in range(n)]
        faces += [[1, e(n - 1), o[0]], [1, o[0], o[1]], [1, o[1], o[2]], [1, o[2], 2],
                  [2, o[2], o[3]], [2, o[3], o[4]], [2, o[4], e(2)]]
        return faces

    def basis(self, p, options=None):
        """Quartic box-spline weights on the 12 regular control points and
        their u and v derivatives, each (n, 12)."""
        coeff = _loop_regular_coefficients(_beta_key(options))
        u, v = p[:, 0:1], p[:, 1:2]
        a, b = _MONOMIALS[:, 0], _MONOMIALS[:, 1]
        mono = u ** a * v ** b
        mu = a * u ** np.maximum(a - 1, 0) * v ** b
        mv = b * u ** a * v ** np.maximum(b - 1, 0)
        return mono @ coeff, mu @ coeff, mv @ coeff

    # ------------------------------------------- boundary / crease patches (ghosts)
    def boundary_patches(self, topology, sharp_e, rule, clean, smooth_regular):
        """(faces,) bool and (faces,) apex corner r: triangles with exactly one
        infinitely sharp edge (the one opposite r), whose end vertices are crease
        vertices (two sharp edges) with three faces on this side and whose apex is
        smooth, interior, valence 6: quartic box-spline patches with ghosts.
        Everything else near sharp features is refined (corners included)."""
        cv, nxt, prv, twin = _corner_maps(topology)
        ce = topology.corner_edges
        sizes = topology.face_sizes
        tri = sizes == 3
        start = np.where(tri, topology.face_offsets[:-1], 0)
        c = start[:, None] + np.arange(3)
        se = sharp_e[ce[c]]
        count = se.sum(axis=1)
        r = np.argmax(np.roll(se, -1, axis=1), axis=1)      # edge r + 1 is the sharp one
        rows = np.arange(len(sizes))
        c_r = c[rows, r]
        c1, c2 = nxt[c_r], nxt[nxt[c_r]]
        v0, v1, v2 = cv[c_r], cv[c1], cv[c2]
        # walk around v1 (and v2) to the third face on this side; a missing twin
        # means fewer faces there (a boundary vertex with 2 faces is no patch)
        beside_1 = prv[np.maximum(twin[c_r], 0)]       # the second face's edge at v1
        beside_2 = nxt[np.maximum(twin[c2], 0)]        # the second face's edge at v2
        three_1 = (twin[c_r] >= 0) & (twin[beside_1] >= 0) & ~sharp_e[ce[beside_1]]
        three_2 = (twin[c2] >= 0) & (twin[beside_2] >= 0) & ~sharp_e[ce[beside_2]]
        q = np.maximum(twin[beside_1], 0)
        w = np.maximum(twin[beside_2], 0)
        good = (tri & (count == 1) & smooth_regular[v0] & (rule[v1] == 2) & (rule[v2] == 2)
                & three_1 & three_2 & sharp_e[ce[prv[q]]] & sharp_e[ce[nxt[w]]]
                & clean[v0] & clean[v1] & clean[v2])
        return good, r.astype(INDEX)

    def boundary_control(self, topology, positions, faces, corner, sharp_e):
        """(len(faces), 12, 3) control points seen from the apex ``corner``, with the
        3 points beyond the sharp edge as ghosts.  Ghost rule (derived from the
        crease rules as for Catmull-Clark, checked on the smooth masks: boundary
        vertex ⅝ v + 1/16 Σ ring = ¾ v + ⅛ Σ boundary neighbours, edge point ½,
        and the new ghosts follow the same rule): the parallelogram across each
        boundary edge (a, b) from the inner apex I, P_ghost = a + b − I.  The
        boundary curve is then the cubic B-spline of the boundary points."""
        cv, nxt, prv, twin = _corner_maps(topology)
        c0 = topology.face_offsets[faces] + corner
        c2 = nxt[nxt[c0]]
        cols = [cv[c0]]
        r = c0
        for _ in range(6):
            cols.append(cv[nxt[r]])
            r = twin[prv[r]]
        q = twin[prv[twin[c0]]]
        w = twin[nxt[twin[c2]]]
        cols += [cv[prv[q]], cols[1], cols[1], cols[1], cv[prv[w]]]
        p = positions[np.stack(cols, axis=1)]
        p[:, 8] = p[:, 1] + p[:, 7] - p[:, 6]
        p[:, 9] = p[:, 1] + p[:, 2] - p[:, 0]
        p[:, 10] = p[:, 2] + p[:, 11] - p[:, 3]
        return p


_MONOMIALS = np.array([(a, b) for a in range(5) for b in range(5 - a)], float)
_LOOP_REGULAR = {}


def _beta_key(options):
    return (options or {}).get("beta", "loop")


def _loop_regular_coefficients(beta):
    """(15, 12) monomial coefficients of the 12 box-spline basis functions over
    one regular triangle, from the scheme's own masks: two Loop steps of the
    regular synthetic patch and the limit masks give the exact limit at the 15
    points (i/4, j/4), which fix a quartic."""
    if beta in _LOOP_REGULAR:
        return _LOOP_REGULAR[beta]
    rules = TrianglePatches()
    options = {"triangulate": True, "beta": beta}
    scheme = get_scheme("loop")
    faces = rules.synthetic_faces(6)
    k = rules.ring_size(6)
    mesh = PolyMesh.from_faces(np.zeros((k, 3)), faces)
    level = scheme.base_level(mesh, Topology.of_mesh(mesh), False, options)
    total = np.eye(k)
    frames = [(np.array([0]), np.eye(2)[None], np.zeros((1, 2)))]
    for _ in range(2):
        level, step, _ = scheme.refine(level, "edge_only", options)
        total = step.to_stencil().to_dense() @ total
        frames.append(child_frames(rules, *frames[-1]))
    total = scheme.limit_masks(level, "edge_only", options).to_dense() @ total
    faces, a, b = frames[-1]
    topo = level.topology
    corner_p = np.einsum("fij,cj->fci", a, rules.CORNER_PARAMS) + b[:, None, :]
    verts = topo.corner_verts[topo.face_offsets[faces][:, None] + np.arange(3)]
    verts, first = np.unique(verts.reshape(-1), return_index=True)
    params = corner_p.reshape(-1, 2)[first]
    assert len(verts) == 15
    u, v = params[:, 0:1], params[:, 1:2]
    mono = u ** _MONOMIALS[:, 0] * v ** _MONOMIALS[:, 1]
    weights = total[verts]
    coeff = np.linalg.solve(mono, weights)
    _LOOP_REGULAR[beta] = coeff
    return coeff


def child_frames(rules, faces, a, b):
    """Refine face frames one level: for each child face, p_patch = a p_local + b."""
    inv = np.linalg.inv(rules.CHILD_M)                      # p_parent = inv (p_child - o)
    n_off = -np.einsum("cij,cj->ci", inv, rules.CHILD_O)
    child_faces = (faces[:, None] * rules.children + np.arange(rules.children)).reshape(-1)
    ca = np.einsum("fij,cjk->fcik", a, inv).reshape(-1, 2, 2)
    cb = (np.einsum("fij,cj->fci", a, n_off) + b[:, None, :]).reshape(-1, 2)
    return child_faces, ca, cb


RULES = {"catmull_clark": QuadPatches(), "loop": TrianglePatches()}


class Eigenstructure:
    """Stam's eigenstructure for one scheme and valence.

    ``lam`` (K,) eigenvalues of the subdivision matrix A (K x K), largest first;
    ``vinv`` (K, K) = V^-1 (maps control points to eigen-coefficients);
    ``phi[b]`` (R, K) = P_b Ā V for the regular sub-patches b = 1, 2, 3 (R
    regular control points), so that a sub-patch at level k has control points
    phi[b] Λ^(k-1) V^-1 C.  ``dominant`` and ``subdominant`` mark λ = 1 and
    λ = λ1 (the tangent plane at the extraordinary vertex).
    """

    def __init__(self, rules, n, options):
        scheme = get_scheme(rules.scheme)
        options = scheme.check_options(dict(options))
        k = rules.ring_size(n)
        mesh = PolyMesh.from_faces(np.zeros((k, 3)), rules.synthetic_faces(n))
        topology = Topology.of_mesh(mesh)
        assert (rules.gather(topology, np.array([0]), n)[0] == np.arange(k)).all()
        level = scheme.base_level(mesh, topology, False, options)
        child, step, _ = scheme.refine(level, "edge_only", options)
        s = step.to_stencil().to_dense()
        ct = child.topology
        first = lambda i: ct.face_offsets[rules.child_face(topology, np.array([0]), i)]  # noqa
        a = s[rules.gather(ct, first(0), n)[0]]
        picks = {b: s[rules.gather(ct, first(b), rules.regular)[0]]
                 for b in range(1, rules.children)}
        self.n, self.a = n, a
        # above NULL_SPACE_SIZE control points: by the ring's rotational symmetry,
        # not an SVD per eigenvalue (eigen.py; a 400-gon's centre took minutes)
        found = rotational_eigenspaces(a, n, 1, rules.sector) if k > NULL_SPACE_SIZE else None
        lam, spaces = found if found is not None else eigenspaces(a)
        clusters = clusters_of(lam)
        self.diagonal = spaces is not None and all(b.shape[1] == c for _, c, b in spaces)
        vectors = [b for _, _, b in spaces] if self.diagonal else []
        mu1 = clusters[1][0]
        if self.diagonal:
            vec = np.concatenate(vectors, axis=1)
            lam = np.concatenate([np.full(c, mu) for mu, c in clusters])
            self.lam = np.where(np.abs(lam - 1.0) < 1e-9, 1.0, lam)
            self.vinv = np.linalg.inv(vec)
            self.error = float(np.abs((vec * self.lam) @ self.vinv - a).max())
            self.phi = {b: pick @ vec for b, pick in picks.items()}
            self.dominant_projector = np.diag((self.lam == 1.0).astype(float))
            self.subdominant_projector = np.diag((np.abs(self.lam - mu1) < 1e-7).astype(float))
        else:
            # a Jordan block (Loop at valence 3, eigenvalue 1/16): powers of A itself
            self.lam = lam
            self.vinv = np.eye(k)
            self.error = 0.0
            self.phi = dict(picks)
            self.dominant_projector = projector(a, 1.0)
            self.subdominant_projector = projector(a, mu1)
            self._powers = {}
        if self.error > 1e-9:
            raise ArithmeticError(f"{rules.scheme} valence {n}: eigen-decomposition "
                                  f"error {self.error:.2e}")
        self.lambda1 = float(mu1)

    def power(self, j, coeffs):
        """Λ^j applied to eigen-coefficients (n, K, d), j (n,) whole numbers."""
        if self.diagonal:
            return self.lam[None, :, None] ** j[:, None, None] * coeffs
        out = np.empty_like(coeffs)
        for level in np.unique(j):
            pick = j == level
            if level not in self._powers:
                self._powers[level] = np.linalg.matrix_power(self.a, int(level))
            out[pick] = np.einsum("ik,nkd->nid", self._powers[level], coeffs[pick])
        return out


def stam_weights(rules, eig, q, options=None):
    """Stam's evaluation (1998) as weights on a patch's control points seen from
    its extraordinary corner at (0, 0): (w, wu, wv), each (len(q), K).

    A point lies in regular sub-patch b of ring level k = j + 1 (j from
    ``rules.measure``); its weights are the regular basis there times
    Φ_b Λ^j V^-1.  The dominant (λ = 1) part is constant, so it is left out of
    the derivatives (its round-off would grow like 2^j).  At the vertex itself
    w is the dominant eigen-component and wu / wv the limit tangents along the
    patch's u and v edges (the subdominant components, scaled as a regular
    patch's): the parametric derivatives vanish or diverge there.  Loops run
    over sub-patches and ring levels, not points."""
    out = [np.zeros((len(q), eig.vinv.shape[1])) for _ in range(3)]
    measure = rules.measure(q)
    at_vertex = measure <= 0.0
    _, exponent = np.frexp(measure)
    j = np.maximum(-exponent, 0)                       # k - 1
    s = np.ldexp(q, j[:, None])                        # scaled into level k's ring
    which = rules.which_child(s)
    varying = eig.vinv - eig.dominant_projector @ eig.vinv
    for child in range(1, rules.children):
        inside = (which == child) & ~at_vertex
        mm = rules.CHILD_M[child]
        for level in np.unique(j[inside]):
            pick = np.flatnonzero(inside & (j == level))
            t = s[pick] @ mm.T + rules.CHILD_O[child]
            w, wu, wv = (basis @ eig.phi[child] for basis in rules.basis(t, options))
            power = np.array([level])
            out[0][pick] = w @ eig.power(power, eig.vinv[None])[0]
            moving = eig.power(power, varying[None])[0]
            yu, yv = wu @ moving, wv @ moving
            scale = np.ldexp(1.0, int(level))
            out[1][pick] = scale * (mm[0, 0] * yu + mm[1, 0] * yv)
            out[2][pick] = scale * (mm[0, 1] * yu + mm[1, 1] * yv)
    pick = np.flatnonzero(at_vertex)
    if len(pick):
        for axis, param in enumerate(rules.EDGE_PARAMS):
            point = np.array([param])
            child = int(rules.which_child(point)[0])
            mm = rules.CHILD_M[child]
            t = point @ mm.T + rules.CHILD_O[child]
            w, wu, wv = (basis @ eig.phi[child] for basis in rules.basis(t, options))
            if axis == 0:
                out[0][pick] = w[0] @ eig.dominant_projector @ eig.vinv
            deriv = mm[0, axis] * wu[0] + mm[1, axis] * wv[0]
            out[1 + axis][pick] = deriv @ eig.subdominant_projector @ eig.vinv
    return tuple(out)


def eigenstructure(scheme, n, options=None):
    """The cached ``Eigenstructure`` of ``scheme`` ("catmull_clark" or "loop") at valence n."""
    options = {} if options is None else options
    key = (scheme, int(n), _beta_key(options) if scheme == "loop" else None)
    if key in _EIGEN_CACHE:
        _CACHE_STATS["hits"] += 1
        return _EIGEN_CACHE[key]
    _CACHE_STATS["builds"] += 1
    opts = {"beta": key[2]} if scheme == "loop" else {}
    value = _EIGEN_CACHE[key] = Eigenstructure(RULES[scheme], int(n), opts)
    return value


def eigen_cache_info():
    """{"builds": eigen-decompositions computed, "hits": cache hits, "size": entries}."""
    return {**_CACHE_STATS, "size": len(_EIGEN_CACHE)}


__all__ = ["QuadPatches", "TrianglePatches", "RULES", "Eigenstructure", "eigenstructure",
           "eigen_cache_info", "INDEX"]
