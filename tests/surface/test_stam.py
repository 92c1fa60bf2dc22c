"""schemes/surface/stam.py: Stam's eigenstructure and evaluation, checked
against what the module does not compute itself.

- The 1-ring block of each subdivision matrix against the matrix written in
  the test from the published masks (Catmull & Clark 1978 / Stam 1998;
  Loop 1987 with Loop's β), and its eigenvalues against the closed forms:
  Catmull-Clark λ = (5 + cos(2π/n) + cos(π/n)·√(2(9 + cos(2π/n))))/16 (the
  value OpenSubdiv's catmarkScheme.h computes as "lambda" for its limit
  tangents; subdivision-rules.md §3.2, §9.3 tabulates 0.4101, 0.5, 0.5500,
  0.5797), Loop λ_k = 3/8 + cos(2πk/n)/4 and 5/8 - nβ (§9.3).
- A V = V Λ, with 1 the simple dominant eigenvalue.
- ``stam_weights``: affine rows; at the extraordinary vertex the published
  limit masks (§2.3, §3.1); at the regular valences the uniform bicubic
  B-spline (closed form written here) and the quartic box spline (as the
  limit of regular Loop subdivision on a lattice, written here with arrays).
- ``child_frames``: child patches of a linear split reproduce the parent's
  bilinear / barycentric interpolation, and Stam's value on the parent at a
  child's corner is the limit position of that corner's vertex after deeper
  refinement (the closed-form limit masks of ``subdivide(..., limit=True)``).
"""

import numpy as np
import pytest

import meshes
import schemes
from schemes.core.topology import Topology
from schemes.surface.stam import RULES, child_frames, eigenstructure, stam_weights

QUADS, TRIS = RULES["catmull_clark"], RULES["loop"]


def cc_lambda(n):
    t = 2 * np.pi / n
    return (5 + np.cos(t) + np.cos(t / 2) * np.sqrt(2 * (9 + np.cos(t)))) / 16


def loop_beta(n):
    return (5 / 8 - (3 / 8 + np.cos(2 * np.pi / n) / 4) ** 2) / n


def cc_ring_matrix(n):
    """(2n+1)² Catmull-Clark step on [v, e_0, d_0, e_1, d_1, ...], face j = (v, e_j, d_j,
    e_{j+1}): v' = (1 - 7/(4n)) v + 3/(2n²) Σe + 1/(4n²) Σd; e_j' = 3/8 (v + e_j) +
    1/16 (e_{j-1} + e_{j+1} + d_{j-1} + d_j); d_j' = (v + e_j + d_j + e_{j+1})/4."""
    e = lambda j: 1 + 2 * (j % n)                # noqa: E731
    d = lambda j: 2 + 2 * (j % n)                # noqa: E731
    s = np.zeros((2 * n + 1, 2 * n + 1))
    s[0, 0] = 1 - 7 / (4 * n)
    for j in range(n):
        s[0, e(j)] = 3 / (2 * n * n)
        s[0, d(j)] = 1 / (4 * n * n)
        s[e(j), [0, e(j)]] = 3 / 8
        s[e(j), [e(j - 1), e(j + 1), d(j - 1), d(j)]] = 1 / 16
        s[d(j), [0, e(j), d(j), e(j + 1)]] = 1 / 4
    return s


def loop_ring_matrix(n):
    """(n+1)² Loop step on [v, e_0, ..., e_{n-1}]."""
    s = np.zeros((n + 1, n + 1))
    beta = loop_beta(n)
    s[0, 0] = 1 - n * beta
    s[0, 1:] = beta
    for j in range(n):
        s[1 + j, [0, 1 + j]] = 3 / 8
        s[1 + j, [1 + (j - 1) % n, 1 + (j + 1) % n]] = 1 / 8
    return s


RING = {"catmull_clark": (cc_ring_matrix, lambda n: 2 * n + 1),
        "loop": (loop_ring_matrix, lambda n: n + 1)}


# ------------------------------------------------------------ eigenstructure
def test_the_closed_forms_match_the_published_values_and_the_ring_matrices():
    """The formulas themselves, checked before they are used."""
    assert np.allclose([cc_lambda(n) for n in (3, 4, 5, 6)], [0.4101, 0.5, 0.5500, 0.5797],
                       atol=5e-5)
    for n in range(3, 10):
        cc = np.sort(np.abs(np.linalg.eigvals(cc_ring_matrix(n))))[::-1]
        assert cc[0] == pytest.approx(1) and cc[1] == pytest.approx(cc_lambda(n))
        loop = np.sort(np.linalg.eigvals(loop_ring_matrix(n)).real)[::-1]
        expected = sorted([1.0, 5 / 8 - n * loop_beta(n)] +
                          [3 / 8 + np.cos(2 * np.pi * k / n) / 4 for k in range(1, n)])[::-1]
        assert np.allclose(loop, expected, atol=1e-9)
        # Loop's β makes the ring-average mode λ_1² (its design condition)
        assert 5 / 8 - n * loop_beta(n) == pytest.approx((3 / 8 + np.cos(2 * np.pi / n) / 4) ** 2)


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 8])
@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_ring_block_of_the_subdivision_matrix_is_the_published_one(scheme, n):
    eig = eigenstructure(scheme, n)
    build, size = RING[scheme]
    k = size(n)
    assert np.allclose(eig.a[:k, :k], build(n), atol=1e-14)
    assert not eig.a[:k, k:].any(), "the 1-ring maps to itself"
    assert np.allclose(eig.a.sum(axis=1), 1.0), "every row is affine"


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 8, 10])
def test_catmull_clark_eigenvalues(n):
    eig = eigenstructure("catmull_clark", n)
    assert eig.lam[0] == 1.0 and np.sum(np.isclose(eig.lam, 1.0)) == 1
    assert eig.lambda1 == pytest.approx(cc_lambda(n), abs=1e-12)
    assert np.sum(np.isclose(eig.lam, cc_lambda(n), atol=1e-9)) == 2, "a pair"
    assert np.all(np.abs(eig.lam[3:]) < cc_lambda(n) - 1e-9)
    ring = np.linalg.eigvals(cc_ring_matrix(n)).real
    for value in ring:
        assert np.isclose(eig.lam, value, atol=1e-9).any()


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 8, 10])
def test_loop_eigenvalues(n):
    eig = eigenstructure("loop", n)
    lam1 = 3 / 8 + np.cos(2 * np.pi / n) / 4
    assert eig.lam.real[0] == pytest.approx(1.0) and np.sum(np.isclose(eig.lam, 1.0)) == 1
    assert eig.lambda1 == pytest.approx(lam1, abs=1e-12)
    assert np.sum(np.isclose(eig.lam, lam1, atol=1e-7)) == 2
    for k in range(2, n):
        assert np.isclose(eig.lam, 3 / 8 + np.cos(2 * np.pi * k / n) / 4, atol=1e-7).any()
    assert np.isclose(eig.lam, 5 / 8 - n * loop_beta(n), atol=1e-7).any()


@pytest.mark.parametrize("n", [3, 4, 5, 6, 8])
@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_eigenvectors_reconstruct_the_matrix(scheme, n):
    eig = eigenstructure(scheme, n)
    a = eig.a
    if eig.diagonal:
        v = np.linalg.inv(eig.vinv)
        assert np.allclose(a @ v, v * eig.lam, atol=1e-10)
        assert np.allclose((v * eig.lam) @ eig.vinv, a, atol=1e-10)

        def in_point_space(projector):         # the projectors act on eigen-coefficients
            return v @ projector @ eig.vinv
    else:                                      # Loop at valence 3: a Jordan block
        def in_point_space(projector):
            return projector
    for projector, value in ((eig.dominant_projector, 1.0),
                             (eig.subdominant_projector, eig.lambda1)):
        p = in_point_space(projector)
        assert np.allclose(p @ p, p, atol=1e-9)
        assert np.allclose(a @ p, value * p, atol=1e-9)
    assert np.linalg.matrix_rank(in_point_space(eig.subdominant_projector), tol=1e-8) == 2
    # the dominant part is the limit position of the vertex, the same for every
    # point of the patch: A^k converges to it
    dominant = in_point_space(eig.dominant_projector)
    assert np.allclose(dominant, dominant[0], atol=1e-9)
    assert np.allclose(np.linalg.matrix_power(a, 80)[0], dominant[0], atol=1e-9)


def test_loop_valence_three_has_a_jordan_block():
    eig = eigenstructure("loop", 3)
    assert not eig.diagonal
    assert np.isclose(eig.lam, 1 / 16, atol=1e-7).sum() >= 2


# ---------------------------------------------------------------- weights
def patch_params(rng, rules, count):
    q = rng.random((count, 2))
    if rules.size == 3:
        over = q.sum(axis=1) > 1
        q[over] = 1 - q[over]
    special = np.array([[0.0, 0.0], [0.5, 0.0], [0.0, 0.5], [1e-6, 2e-6], [0.25, 0.25]])
    return np.concatenate([q, special])


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7])
@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_weights_are_affine(scheme, n):
    rules = RULES[scheme]
    q = patch_params(np.random.default_rng(n), rules, 200)
    w, wu, wv = stam_weights(rules, eigenstructure(scheme, n), q)
    assert w.shape == (len(q), rules.ring_size(n))
    assert np.allclose(w.sum(axis=1), 1.0, atol=1e-10)
    assert np.allclose(wu.sum(axis=1), 0.0, atol=1e-8)
    assert np.allclose(wv.sum(axis=1), 0.0, atol=1e-8)


@pytest.mark.parametrize("n", [3, 4, 5, 6, 8])
def test_catmull_clark_value_at_the_vertex_is_the_limit_mask(n):
    """subdivision-rules.md §3.1: v∞ = [n² v + 4 Σ e_i + Σ d_i] / (n (n + 5))."""
    w, _, _ = stam_weights(QUADS, eigenstructure("catmull_clark", n), np.zeros((1, 2)))
    expected = np.zeros(QUADS.ring_size(n))
    expected[0] = n * n
    expected[1:2 * n + 1:2] = 4
    expected[2:2 * n + 1:2] = 1
    assert np.allclose(w[0], expected / (n * (n + 5)), atol=1e-12)


@pytest.mark.parametrize("n", [3, 4, 5, 6, 8])
def test_loop_value_at_the_vertex_is_the_limit_mask(n):
    """subdivision-rules.md §2.3: v∞ = (1 - nε) v + ε Σ e_i, ε = 1/(n + 3/(8β))."""
    w, _, _ = stam_weights(TRIS, eigenstructure("loop", n), np.zeros((1, 2)))
    eps = 1 / (n + 3 / (8 * loop_beta(n)))
    expected = np.zeros(TRIS.ring_size(n))
    expected[0] = 1 - n * eps
    expected[1:n + 1] = eps
    assert np.allclose(w[0], expected, atol=1e-12)


@pytest.mark.parametrize("n", [3, 5, 6, 7])
def test_tangents_at_the_vertex_span_the_published_tangent_masks(n):
    """At the vertex wu, wv are the subdominant (tangent-plane) components: they
    span the same plane as OpenSubdiv's smooth limit tangent masks (§3.2)."""
    w, wu, wv = stam_weights(QUADS, eigenstructure("catmull_clark", n), np.zeros((1, 2)))
    theta = 2 * np.pi / n
    lam = cc_lambda(n)
    t1 = np.zeros(QUADS.ring_size(n))
    for i in range(n):
        t1[1 + 2 * i] = 4 * np.cos(i * theta)
        t1[2 + 2 * i] = (np.cos(i * theta) + np.cos((i + 1) * theta)) / (4 * lam - 1)
    t2 = np.zeros_like(t1)
    for i in range(n):                           # T2 is T1 rotated one step
        t2[1 + 2 * i] = t1[1 + 2 * ((i - 1) % n)]
        t2[2 + 2 * i] = t1[2 + 2 * ((i - 1) % n)]
    ours = np.stack([wu[0], wv[0]])
    assert np.linalg.matrix_rank(ours, tol=1e-9) == 2
    assert np.linalg.matrix_rank(np.concatenate([ours, [t1, t2]]), tol=1e-9) == 2


# -------------------------------------------------- regular valences: splines
def cubic_bspline(t):
    """Uniform cubic B-spline basis B_{-1..2}(t) and derivatives, written out."""
    t = np.asarray(t, float)
    b = np.stack([(1 - t) ** 3, 3 * t ** 3 - 6 * t ** 2 + 4,
                  -3 * t ** 3 + 3 * t ** 2 + 3 * t + 1, t ** 3], -1) / 6
    d = np.stack([-3 * (1 - t) ** 2, 9 * t ** 2 - 12 * t, -9 * t ** 2 + 6 * t + 3,
                  3 * t ** 2], -1) / 6
    return b, d


def grid_mesh(size, triangles=False):
    """A size x size vertex lattice, vertex (i, j) = i * size + j at (i, j, 0);
    quads (i, j)(i+1, j)(i+1, j+1)(i, j+1) or their two triangles along (1, 1)."""
    idx = lambda i, j: i * size + j              # noqa: E731
    positions = np.array([[i, j, 0.0] for i in range(size) for j in range(size)])
    faces = []
    for i in range(size - 1):
        for j in range(size - 1):
            a, b, c, d = idx(i, j), idx(i + 1, j), idx(i + 1, j + 1), idx(i, j + 1)
            faces += [[a, b, c], [a, c, d]] if triangles else [[a, b, c, d]]
    return schemes.PolyMesh.from_faces(positions, faces), idx


def test_regular_catmull_clark_patch_is_the_bicubic_b_spline():
    mesh, idx = grid_mesh(6)
    topology = Topology.of_mesh(mesh)
    i0, j0 = 2, 2
    face = next(f for f, face in enumerate(mesh.faces()) if face[0] == idx(i0, j0))
    control = np.random.default_rng(1).normal(size=(6, 6))       # one value per vertex
    gathered = QUADS.gather(topology, np.array([topology.face_offsets[face]]), 4)[0]
    q = patch_params(np.random.default_rng(2), QUADS, 60)
    w, wu, wv = stam_weights(QUADS, eigenstructure("catmull_clark", 4), q)
    values = control.reshape(-1)[gathered]
    bu, du = cubic_bspline(q[:, 0])
    bv, dv = cubic_bspline(q[:, 1])
    block = control[i0 - 1:i0 + 3, j0 - 1:j0 + 3]
    expected = np.einsum("na,nb,ab->n", bu, bv, block)
    assert np.allclose(w @ values, expected, atol=1e-11)
    away = q[:, 0] + q[:, 1] > 0                 # at the vertex wu, wv are tangents
    assert np.allclose((wu @ values)[away], np.einsum("na,nb,ab->n", du, bv, block)[away],
                       atol=1e-8)
    assert np.allclose((wv @ values)[away], np.einsum("na,nb,ab->n", bu, dv, block)[away],
                       atol=1e-8)


def loop_lattice_step(p):
    """One regular Loop step on lattice values p[i, j] (neighbours (±1, 0), (0, ±1),
    ±(1, 1)); child (2i, 2j) is the vertex point, (2i+1, 2j), (2i, 2j+1) and
    (2i+1, 2j+1) the edge points of the edges along (1, 0), (0, 1) and (1, 1).
    Only values away from the array border are meaningful."""
    s = lambda di, dj: np.roll(np.roll(p, -di, 0), -dj, 1)      # noqa: E731  p[i+di, j+dj]
    n = p.shape[0]
    child = np.zeros((2 * n, 2 * n))
    ring = s(1, 0) + s(-1, 0) + s(0, 1) + s(0, -1) + s(1, 1) + s(-1, -1)
    child[0::2, 0::2] = 5 / 8 * p + ring / 16
    child[1::2, 0::2] = 3 / 8 * (p + s(1, 0)) + (s(1, 1) + s(0, -1)) / 8
    child[0::2, 1::2] = 3 / 8 * (p + s(0, 1)) + (s(1, 1) + s(-1, 0)) / 8
    child[1::2, 1::2] = 3 / 8 * (p + s(1, 1)) + (s(1, 0) + s(0, 1)) / 8
    return child


def loop_lattice_limit(p):
    s = lambda di, dj: np.roll(np.roll(p, -di, 0), -dj, 1)      # noqa: E731
    ring = s(1, 0) + s(-1, 0) + s(0, 1) + s(0, -1) + s(1, 1) + s(-1, -1)
    return p / 2 + ring / 12


def test_regular_loop_patch_is_the_box_spline_limit_of_loop_on_a_lattice():
    size, levels = 12, 3
    mesh, idx = grid_mesh(size, triangles=True)
    topology = Topology.of_mesh(mesh)
    i0, j0 = 5, 5
    face = next(f for f, face in enumerate(mesh.faces())
                if face == (idx(i0, j0), idx(i0 + 1, j0), idx(i0 + 1, j0 + 1)))
    control = np.random.default_rng(3).normal(size=(size, size))
    gathered = TRIS.gather(topology, np.array([topology.face_offsets[face]]), 6)[0]
    lattice = control.copy()
    for _ in range(levels):
        lattice = loop_lattice_step(lattice)
    limit = loop_lattice_limit(lattice)
    k = 2 ** levels
    # lattice point (i0, j0) + u (1, 0) + v (1, 1) is the patch's (u, v)
    params, expected = [], []
    for b in range(k + 1):
        for a in range(b, k + 1):
            u, v = (a - b) / k, b / k
            params.append((u, v))
            expected.append(limit[k * i0 + a, k * j0 + b])
    params = np.array(params)
    w, _, _ = stam_weights(TRIS, eigenstructure("loop", 6), params)
    assert np.allclose(w @ control.reshape(-1)[gathered], expected, atol=1e-11)


# ------------------------------------------------------------ child frames
def identity_frames(faces):
    faces = np.asarray(faces)
    return faces, np.repeat(np.eye(2)[None], len(faces), 0), np.zeros((len(faces), 2))


def descend(rules, faces, levels):
    frames = identity_frames(faces)
    for _ in range(levels):
        frames = child_frames(rules, *frames)
    return frames


def test_child_frames_of_the_quad_split_are_its_quadrants():
    faces, a, b = child_frames(QUADS, *identity_frames([0]))
    assert faces.tolist() == [0, 1, 2, 3]
    corners = np.einsum("fij,cj->fci", a, QUADS.CORNER_PARAMS) + b[:, None]
    # child i: (parent corner i, its outgoing edge's midpoint, centre, incoming midpoint)
    for i in range(4):
        c = QUADS.CORNER_PARAMS
        expected = [c[i], (c[i] + c[(i + 1) % 4]) / 2, [0.5, 0.5], (c[i] + c[i - 1]) / 2]
        assert np.allclose(corners[i], expected)
    # child 0 is the corner quadrant at scale 1/2: (u, v) there is (2u, 2v) locally
    assert np.allclose(a[0], np.eye(2) / 2) and np.allclose(b[0], 0)


def test_child_frames_of_the_triangle_split():
    faces, a, b = child_frames(TRIS, *identity_frames([2]))
    assert faces.tolist() == [8, 9, 10, 11]
    c = TRIS.CORNER_PARAMS
    corners = np.einsum("fij,cj->fci", a, c) + b[:, None]
    mid = lambda x, y: (c[x] + c[y]) / 2           # noqa: E731
    for i in range(3):                             # corner children: parent corner first
        assert np.allclose(corners[i, 0], c[i])
        assert {tuple(np.round(p, 12)) for p in corners[i, 1:]} == \
            {tuple(mid(i, (i + 1) % 3)), tuple(mid(i, (i + 2) % 3))}
    assert {tuple(np.round(p, 12)) for p in corners[3]} == \
        {tuple(mid(0, 1)), tuple(mid(1, 2)), tuple(mid(2, 0))}
    assert np.allclose(np.abs(np.linalg.det(a)), 1 / 4)


def bilinear(corners, p):
    u, v = p[..., 0:1], p[..., 1:2]
    return ((1 - u) * (1 - v) * corners[0] + u * (1 - v) * corners[1] + u * v * corners[2]
            + (1 - u) * v * corners[3])


def barycentric(corners, p):
    u, v = p[..., 0:1], p[..., 1:2]
    return (1 - u - v) * corners[0] + u * corners[1] + v * corners[2]


def face_corners(mesh, face):
    start = mesh.face_offsets[face]
    return mesh.positions[mesh.corner_verts[start:start + mesh.face_sizes[face]]]


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_child_frames_follow_a_linear_split(scheme):
    """Under a linear split (Simple's quad split; Loop with every edge fully
    creased, whose 1-4 split keeps vertices and takes edge midpoints) the child
    faces' own interpolation equals the parent's at the mapped parameters."""
    rules = RULES[scheme]
    if scheme == "catmull_clark":
        cage = meshes.mixed_closed()
        base = schemes.subdivide(cage, "simple", 1)           # all quads
        refine = lambda m, k: schemes.subdivide(m, "simple", k)   # noqa: E731
        interpolate = bilinear
    else:
        base = schemes.refinement.triangulate.triangulate(meshes.mixed_closed())
        base.edge_creases = np.ones(base.n_edges)
        refine = lambda m, k: schemes.subdivide(m, "loop", k)     # noqa: E731
        interpolate = barycentric
    rng = np.random.default_rng(4)
    base.positions = base.positions + rng.normal(0, 0.2, base.positions.shape)
    for levels in (1, 2):
        fine = refine(base, levels)
        faces, a, b = descend(rules, np.arange(base.n_faces), levels)
        parent = faces // rules.children ** levels
        local = patch_params(rng, rules, 5)
        for child, f, am, bm in zip(faces, parent, a, b):
            mapped = local @ am.T + bm
            assert np.allclose(interpolate(face_corners(fine, child), local),
                               interpolate(face_corners(base, f), mapped), atol=1e-12)


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_stam_on_the_parent_is_the_limit_of_the_child_corners(scheme):
    """Stam's value on a patch at a child face's corner parameters (from
    child_frames) is the limit position of that corner's vertex after refining
    (closed-form limit masks).  The patches are the faces of a once-refined
    closed mesh, each with at most one extraordinary vertex, at its corner 0."""
    rules = RULES[scheme]
    if scheme == "catmull_clark":
        quads = schemes.subdivide(meshes.mixed_closed(), "simple", 1)   # valences 3 to 5
        base = schemes.subdivide(quads, "catmull_clark", 1)
    else:
        base = schemes.subdivide(meshes.mixed_closed(), "loop", 1)      # valences 4 to 6
    rng = np.random.default_rng(5)
    base.positions = base.positions + rng.normal(0, 0.05, base.positions.shape)
    topology = Topology.of_mesh(base)
    valence = topology.vertex_edge_count
    first = topology.face_offsets[:-1]
    corners = topology.corner_verts[first[:, None] + np.arange(rules.size)]
    regular_rest = (valence[corners[:, 1:]] == rules.regular).all(axis=1)
    assert regular_rest.all(), "one extraordinary vertex per patch, at corner 0"
    valences = valence[corners[:, 0]]
    assert len(set(valences.tolist()) - {rules.regular}) >= 1
    for levels in (1, 2):
        refiner = schemes.Refiner(base, scheme, levels, limit=True)
        limit = refiner.evaluate(base.positions)
        fine = refiner.level.topology
        faces, a, b = descend(rules, np.arange(base.n_faces), levels)
        parent = faces // rules.children ** levels
        for n in np.unique(valences):
            eig = eigenstructure(scheme, n)
            pick = np.flatnonzero(valences[parent] == n)
            params = (np.einsum("fij,cj->fci", a[pick], rules.CORNER_PARAMS)
                      + b[pick, None]).reshape(-1, 2)
            owner = np.repeat(parent[pick], rules.size)
            control = base.positions[rules.gather(topology, first[owner], n)]
            w, _, _ = stam_weights(rules, eig, params)
            ours = np.einsum("nk,nkd->nd", w, control)
            vertex = fine.corner_verts[fine.face_offsets[faces[pick]][:, None]
                                       + np.arange(rules.size)].reshape(-1)
            assert np.allclose(ours, limit[vertex], atol=1e-11), (levels, n)
