"""schemes/rules/sharpness.py on small hand-built meshes whose answer is known.

The expected values come from the rules as published, not from the code:
Blender's crease mapping (subdiv_inline.hh: s = 10 c², c = sqrt(0.1 s)) and its
two-edge vertex bonus (topology_refiner_factory.cc), OpenSubdiv's rule
classification, uniform decay and fractional weights (crease.cpp,
refinement.cpp), its boundary rules (topologyRefinerFactory.cpp) and the
limit and refinement masks of subdivision-rules.md §1-3.  Per-vertex answers
are found by brute force (Python loops over the mesh) where they are not
written out by hand.
"""

import numpy as np
import pytest

import meshes
import schemes
from schemes.core.topology import Topology
from schemes.rules import sharpness as sh


def topology_of(positions, faces):
    return Topology.of_mesh(schemes.PolyMesh.from_faces(positions, faces))


def disk(n):
    """Vertex 0 at the centre of n triangles (0, i, i+1); the rim is a boundary."""
    angles = 2 * np.pi * np.arange(n) / n
    positions = np.concatenate([[[0, 0, 0]], np.stack([np.cos(angles), np.sin(angles),
                                                       np.zeros(n)], 1)])
    faces = [[0, 1 + i, 1 + (i + 1) % n] for i in range(n)]
    return topology_of(positions, faces)


def edge_id(topology, a, b):
    matches = [e for e, (p, q) in enumerate(topology.edges.tolist()) if {p, q} == {a, b}]
    assert len(matches) == 1
    return matches[0]


def dense_of_parts(parts, n_rows, n_cols):
    """The matrix of stencil parts (rows, cols, w) or (local rows, cols, w, start, count)."""
    dense = np.zeros((n_rows, n_cols))
    for part in parts:
        rows, cols, weights = (np.asarray(x) for x in part[:3])
        start = part[3] if len(part) == 5 else 0
        weights = np.broadcast_to(weights, rows.shape)
        np.add.at(dense, (rows + start, cols), weights)
    return dense


def neighbours(topology, v):
    return sorted({int(b) for a, b in topology.edges.tolist() if a == v} |
                  {int(a) for a, b in topology.edges.tolist() if b == v})


def sharp_neighbours(topology, edge_s, v):
    return sorted(int(b if a == v else a) for (a, b), s in zip(topology.edges.tolist(), edge_s)
                  if v in (a, b) and s > 0)


def loop_beta(n):
    return (5.0 / 8.0 - (3.0 / 8.0 + 0.25 * np.cos(2 * np.pi / n)) ** 2) / n


def loop_limit_eps(n):
    """subdivision-rules.md §2.3: ε = 1/(n + 3/(8 β_n))."""
    return 1.0 / (n + 3.0 / (8.0 * loop_beta(n)))


# ------------------------------------------------------- crease <-> sharpness
def test_crease_to_sharpness_is_ten_c_squared():
    c = np.linspace(0.0, 1.0, 41)
    assert np.allclose(sh.crease_to_sharpness(c), 10.0 * c * c, rtol=0, atol=1e-12)
    assert sh.crease_to_sharpness(1.0) == 10.0 == sh.INFINITE
    assert sh.crease_to_sharpness(0.5) == pytest.approx(2.5)


def test_tiny_sharpness_is_ignored_like_blender():
    # Blender ignores sharpness below 1e-6: c = 3e-4 gives 9e-7, c = 4e-4 gives 1.6e-6
    assert sh.crease_to_sharpness(3e-4) == 0.0
    assert sh.crease_to_sharpness(4e-4) == pytest.approx(1.6e-6)


def test_sharpness_to_crease_inverts_the_mapping():
    c = np.random.default_rng(0).random(200)
    assert np.allclose(sh.sharpness_to_crease(10.0 * c * c), c, atol=1e-12)
    assert np.allclose(sh.sharpness_to_crease(np.array([0.0, 0.1, 2.5, 10.0])),
                       [0.0, 0.1, 0.5, 1.0])
    # out of range sharpness is clipped to the crease range 0..1
    assert np.allclose(sh.sharpness_to_crease(np.array([-3.0, 25.0])), [0.0, 1.0])


def test_decrement_is_one_per_level_and_infinity_stays():
    s = np.array([0.0, 0.3, 1.0, 1.25, 2.5, 9.5, 10.0])
    assert np.allclose(sh.decrement(s), [0.0, 0.0, 0.0, 0.25, 1.5, 8.5, 10.0])
    # a feature of sharpness 2.5 is semi-sharp for exactly three steps
    steps, value = 0, np.array(2.5)
    while value > 0:
        value, steps = sh.decrement(value), steps + 1
    assert steps == 3


# ------------------------------------------------------ rule classification
def test_vertex_rules_follow_opensubdiv_classification():
    rng = np.random.default_rng(1)
    vertex_s = np.where(rng.random(300) < 0.3, rng.choice([0.2, 1.0, 4.0, 10.0], 300), 0.0)
    counts = rng.integers(0, 7, 300)
    rules = sh.vertex_rules(vertex_s, counts)
    for s, k, rule in zip(vertex_s, counts, rules):
        expected = (sh.CORNER if s > 0 else
                    {0: sh.SMOOTH, 1: sh.DART, 2: sh.CREASE}.get(int(k), sh.CORNER))
        assert rule == expected, (s, k)


def test_count_sharp_edges_brute_force():
    mesh = meshes.with_random_creases(meshes.mixed_closed(), seed=2)
    topology = Topology.of_mesh(mesh)
    edge_s = sh.crease_to_sharpness(mesh.edge_creases)
    counts = sh.count_sharp_edges(topology.edges, edge_s, topology.n_vertices)
    for v in range(topology.n_vertices):
        assert counts[v] == len(sharp_neighbours(topology, edge_s, v))


def test_fractional_weight_examples():
    """Per-vertex: the mean sharpness of the features that become smooth in this
    step (edges with 0 < s <= 1, the vertex if 0 < s_v <= 1), at most 1."""
    edges = np.array([[0, 1], [0, 2], [0, 3], [3, 4], [4, 5], [5, 6]])
    edge_s = np.array([2.5, 0.5, 0.0, 1.0, 0.4, 10.0])
    vertex_s = np.array([0.0, 0.0, 0.0, 0.0, 0.8, 1.5, 0.0])
    w = sh.fractional_weights(edges, edge_s, vertex_s, 7)
    expected = [0.5,            # {2.5, 0.5}: only 0.5 transitions (subdivision-rules §1.6)
                0.0,            # its one edge (2.5) does not transition
                0.5,            # edge 0.5
                1.0,            # edge 1.0 (decays to 0 in this step)
                (1.0 + 0.4 + 0.8) / 3,   # two edges and the vertex itself
                0.4,            # edge 0.4; vertex 1.5 and edge 10 do not transition
                0.0]            # only an infinite edge
    assert np.allclose(w, expected)


def test_fractional_weights_brute_force_on_random_sharpness():
    rng = np.random.default_rng(3)
    mesh = meshes.open_grid(5, 4)
    topology = Topology.of_mesh(mesh)
    edge_s = rng.choice([0.0, 0.0, 0.3, 0.9, 1.0, 1.7, 10.0], topology.n_edges)
    vertex_s = rng.choice([0.0, 0.0, 0.0, 0.6, 2.0], topology.n_vertices)
    w = sh.fractional_weights(topology.edges, edge_s, vertex_s, topology.n_vertices)
    for v in range(topology.n_vertices):
        going = [s for (a, b), s in zip(topology.edges.tolist(), edge_s)
                 if v in (a, b) and 0 < s <= 1]
        if 0 < vertex_s[v] <= 1:
            going.append(vertex_s[v])
        expected = min(sum(going) / len(going), 1.0) if going else 0.0
        assert w[v] == pytest.approx(expected), v


# -------------------------------------------------- Blender's base sharpness
def test_two_edge_vertex_bonus_on_a_lone_quad():
    quad = topology_of(np.eye(4, 3), [[0, 1, 2, 3]])
    edge_s = np.zeros(quad.n_edges)
    edge_s[edge_id(quad, 0, 1)] = 2.5
    edge_s[edge_id(quad, 1, 2)] = 10.0
    edge_s[edge_id(quad, 2, 3)] = 0.4
    bonus = sh.two_edge_vertex_bonus(quad.edges, edge_s, 4)
    # every corner of a lone quad has two edges: the bonus is the smaller sharpness
    assert np.allclose(bonus, [0.0, 2.5, 0.4, 0.0])


def test_two_edge_vertex_bonus_skips_vertices_with_more_edges():
    grid = Topology.of_mesh(meshes.open_grid(3, 3))
    edge_s = np.full(grid.n_edges, 0.7)
    bonus = sh.two_edge_vertex_bonus(grid.edges, edge_s, grid.n_vertices)
    for v in range(grid.n_vertices):
        assert bonus[v] == (0.7 if grid.vertex_edge_count[v] == 2 else 0.0)
    assert (bonus > 0).sum() == 4                    # the grid's four corners
    loose = open_grid_with_loose_vertex()            # vertex 12 has no edge at all
    bonus = sh.two_edge_vertex_bonus(loose.edges, np.full(loose.n_edges, 0.7),
                                     loose.n_vertices)
    assert bonus[12] == 0.0 and (bonus > 0).sum() == 4


def test_blender_base_sharpness_adds_the_bonus_and_caps_it():
    mesh = schemes.PolyMesh.from_faces(np.eye(4, 3), [[0, 1, 2, 3]],
                                       edge_creases={(0, 1): 0.5, (1, 2): 1.0},
                                       vertex_creases={1: 0.9, 2: 0.5, 3: 0.2})
    topology = Topology.of_mesh(mesh)
    edge_s, vertex_s = sh.blender_base_sharpness(topology, mesh.edge_creases,
                                                 mesh.vertex_creases)
    assert edge_s[edge_id(topology, 0, 1)] == pytest.approx(2.5)
    assert edge_s[edge_id(topology, 1, 2)] == pytest.approx(10.0)
    assert vertex_s[0] == 0.0                          # edges 2.5 and 0: min 0
    assert vertex_s[1] == 10.0                         # 8.1 + min(2.5, 10), capped
    assert vertex_s[2] == pytest.approx(2.5)           # 2.5 + min(10, 0)
    assert vertex_s[3] == pytest.approx(0.4)           # 0.4 + 0
    off = sh.blender_base_sharpness(topology, mesh.edge_creases, mesh.vertex_creases,
                                    use_creases=False)
    assert not np.any(off[0]) and not np.any(off[1])


def test_lone_quad_corner_is_sharp_only_when_both_edges_are_creased():
    """blender-notes / subdivision-rules §1.7: a corner of a lone quad (edge_only)
    stays put only if both its edges are fully creased."""
    positions = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]], float)
    for creases, fixed in [({(0, 1): 1.0, (3, 0): 1.0}, True), ({(0, 1): 1.0}, False)]:
        mesh = schemes.PolyMesh.from_faces(positions, [[0, 1, 2, 3]], edge_creases=creases)
        result = schemes.subdivide(mesh, "catmull_clark", 2)
        assert np.allclose(result.positions[0], positions[0]) == fixed


# ---------------------------------------------------------- boundary rules
def open_grid_with_loose_vertex():
    grid = meshes.open_grid(3, 2)
    positions = np.concatenate([grid.positions, [[9.0, 9.0, 9.0]]])
    return topology_of(positions, grid.faces())


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
def test_effective_sharpness_makes_boundaries_infinite(boundary):
    topology = open_grid_with_loose_vertex()
    rng = np.random.default_rng(4)
    edge_s = rng.choice([0.0, 0.5, 3.0], topology.n_edges)
    vertex_s = rng.choice([0.0, 0.0, 1.5], topology.n_vertices)
    eff_e, eff_v = sh.effective_sharpness(topology, edge_s, vertex_s, boundary)
    faces_of_edge = {}
    for face in topology_faces(topology):
        for a, b in zip(face, face[1:] + face[:1]):
            faces_of_edge[frozenset((a, b))] = faces_of_edge.get(frozenset((a, b)), 0) + 1
    for e, (a, b) in enumerate(topology.edges.tolist()):
        on_boundary = faces_of_edge[frozenset((a, b))] == 1
        assert eff_e[e] == (10.0 if on_boundary else edge_s[e])
    for v in range(topology.n_vertices):
        n_faces = sum(v in face for face in topology_faces(topology))
        n_edges = len(neighbours(topology, v))
        pinned = n_edges == 0 or (boundary == "edge_and_corner" and n_faces == 1
                                  and n_edges == 2)
        assert eff_v[v] == (10.0 if pinned else vertex_s[v]), v
    if boundary == "edge_and_corner":
        assert (eff_v == 10.0).sum() >= 5              # 4 grid corners + the loose vertex


def topology_faces(topology):
    off, cv = topology.face_offsets.tolist(), topology.corner_verts.tolist()
    return [cv[a:b] for a, b in zip(off[:-1], off[1:])]


def test_carried_vertex_sharpness_survives_the_bonus_being_added_again():
    """Storing carried_vertex_sharpness as crease and reading it back with Blender's
    rule (which re-adds the two-edge bonus) gives the child vertex sharpness."""
    mesh = schemes.PolyMesh.from_faces(np.eye(4, 3), [[0, 1, 2, 3]],
                                       edge_creases={(0, 1): 0.8, (1, 2): 0.9, (2, 3): 0.6})
    topology = Topology.of_mesh(mesh)
    edge_s = sh.crease_to_sharpness(mesh.edge_creases)
    child_vertex_s = np.array([0.0, 7.0, 4.0, 0.0])     # >= each vertex's bonus
    carried = sh.carried_vertex_sharpness(child_vertex_s, topology.edges, edge_s, 4)
    again = schemes.PolyMesh.from_faces(np.eye(4, 3), [[0, 1, 2, 3]],
                                        edge_creases={(0, 1): 0.8, (1, 2): 0.9, (2, 3): 0.6},
                                        vertex_creases=sh.sharpness_to_crease(carried))
    _, vertex_s = sh.blender_base_sharpness(Topology.of_mesh(again), again.edge_creases,
                                            again.vertex_creases)
    assert np.allclose(vertex_s, child_vertex_s, atol=1e-9)
    # and nothing when there is no vertex sharpness
    assert not np.any(sh.carried_vertex_sharpness(np.zeros(4), topology.edges, edge_s, 4))


# --------------------------------------------------------------- limit masks
def limit_dense(topology, edge_s, vertex_s):
    parts, smooth, at = sh.limit_point_parts(topology, edge_s, vertex_s,
                                             lambda n: 1.0 - n * loop_limit_eps(n),
                                             loop_limit_eps)
    n = topology.n_vertices
    return dense_of_parts(parts, n, n), smooth, at


def pillow():
    """Two quads glued along all four edges: a closed mesh of interior valence-2 vertices."""
    return topology_of(np.eye(4, 3), [[0, 1, 2, 3], [3, 2, 1, 0]])


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
def test_limit_rows_on_an_open_grid(boundary):
    topology = Topology.of_mesh(meshes.open_grid(4, 3))
    edge_s, vertex_s = sh.effective_sharpness(topology, np.zeros(topology.n_edges),
                                              np.zeros(topology.n_vertices), boundary)
    dense, smooth, at = limit_dense(topology, edge_s, vertex_s)
    assert np.allclose(dense.sum(axis=1), 1.0), "rows are affine"
    for v in range(topology.n_vertices):
        ring = neighbours(topology, v)
        row = dense[v]
        if topology.vertex_edge_count[v] == 4:              # interior, smooth
            eps = loop_limit_eps(4)
            assert smooth[v] and at[v] == 4
            assert row[v] == pytest.approx(1 - 4 * eps)
            assert np.allclose(row[ring], eps)
        elif topology.vertex_edge_count[v] == 2 and boundary == "edge_and_corner":
            assert np.array_equal(row, np.eye(topology.n_vertices)[v]), "corner: v"
        else:                                                # boundary crease
            sharp = sharp_neighbours(topology, edge_s, v)
            assert len(sharp) == 2 and not smooth[v] and at[v] == 3
            assert row[v] == pytest.approx(2 / 3)
            assert np.allclose(row[sharp], 1 / 6)
        assert np.count_nonzero(row) == 1 + (4 if smooth[v] else 2 * (row[v] != 1.0))


def test_limit_rows_for_darts_corners_and_valence_two():
    n = 6
    topology = disk(n)
    edge_s, vertex_s = sh.effective_sharpness(topology, np.zeros(topology.n_edges),
                                              np.zeros(topology.n_vertices), "edge_only")
    edge_s[edge_id(topology, 0, 1)] = 10.0                   # one sharp edge: a dart
    dense, smooth, _ = limit_dense(topology, edge_s, vertex_s)
    eps = loop_limit_eps(n)
    assert smooth[0] and dense[0, 0] == pytest.approx(1 - n * eps)
    assert np.allclose(dense[0, 1:], eps), "a dart takes the smooth limit mask"
    # vertex 1 now has three sharp edges: a corner, the identity row
    assert np.array_equal(dense[1], np.eye(n + 1)[1])
    edge_s[edge_id(topology, 0, 4)] = 10.0                   # two sharp edges: a crease
    dense, _, _ = limit_dense(topology, edge_s, vertex_s)
    assert dense[0, 0] == pytest.approx(2 / 3)
    assert np.allclose(dense[0, [1, 4]], 1 / 6) and dense[0, [2, 3, 5, 6]].sum() == 0
    edge_s[edge_id(topology, 0, 2)] = 0.5                    # three sharp edges: a corner
    dense, _, _ = limit_dense(topology, edge_s, vertex_s)
    assert np.array_equal(dense[0], np.eye(n + 1)[0])
    # a smooth interior vertex of valence 2 has no smooth limit mask: it is kept
    p = pillow()
    dense, smooth, _ = limit_dense(p, np.zeros(p.n_edges), np.zeros(4))
    assert not smooth.any() and np.array_equal(dense, np.eye(4))


def test_limit_mask_is_inexact_where_features_still_decay():
    n = 6
    topology = disk(n)
    base_e, base_v = sh.effective_sharpness(topology, np.zeros(topology.n_edges),
                                            np.zeros(n + 1), "edge_only")

    def inexact_at_centre(edge_changes=(), vertex_s=0.0):
        edge_s, v_s = base_e.copy(), base_v.copy()
        for (a, b), s in edge_changes:
            edge_s[edge_id(topology, a, b)] = s
        v_s[0] = vertex_s
        return bool(sh.limit_mask_is_inexact(topology, edge_s, v_s)[0])

    assert not inexact_at_centre()                                 # smooth
    assert not inexact_at_centre([((0, 1), 10.0), ((0, 4), 10.0)])  # infinite crease
    assert not inexact_at_centre(vertex_s=10.0)                    # infinite corner
    assert inexact_at_centre([((0, 1), 10.0)])                     # a dart
    assert inexact_at_centre([((0, 1), 2.5), ((0, 4), 10.0)])      # semi-sharp edge
    assert inexact_at_centre(vertex_s=3.0)                         # semi-sharp vertex
    p = pillow()
    assert sh.limit_mask_is_inexact(p, np.zeros(p.n_edges), np.zeros(4)).all()
    # the rim of the disk: infinite boundary creases, exact
    assert not sh.limit_mask_is_inexact(topology, base_e, base_v)[1:].any()


# ---------------------------------------------------------- refinement masks
def test_edge_points_blend_midpoint_and_smooth_rule_by_sharpness():
    """E = s·midpoint + (1 - s)·E_smooth for s in [0, 1] (scheme.h), with Loop's
    smooth rule ⅜(a + b) + ⅛(c + d) on the vertices opposite the edge."""
    topology = disk(5)
    n_edges = topology.n_edges
    rng = np.random.default_rng(5)
    edge_s = rng.choice([0.0, 0.25, 0.6, 1.0, 3.0], n_edges)
    opposite = np.full((n_edges, 2), -1)
    for face in topology_faces(topology):
        for i in range(3):
            a, b, c = face[i], face[(i + 1) % 3], face[(i + 2) % 3]
            e = edge_id(topology, a, b)
            opposite[e, 0 if opposite[e, 0] < 0 else 1] = c
    parts = sh.edge_point_parts(topology, edge_s, 7, 3.0 / 8.0, opposite, 1.0 / 8.0)
    dense = dense_of_parts(parts, 7 + n_edges, topology.n_vertices)
    assert not dense[:7].any(), "rows start at row_offset"
    for e, (a, b) in enumerate(topology.edges.tolist()):
        t = min(edge_s[e], 1.0)
        expected = np.zeros(topology.n_vertices)
        expected[[a, b]] += t * 0.5 + (1 - t) * 3 / 8
        for c in opposite[e]:
            if c >= 0:
                expected[c] += (1 - t) / 8
        assert np.allclose(dense[7 + e], expected), (e, edge_s[e])


def vertex_row(topology, edge_changes, vertex_s_centre=0.0):
    """Row 0 of vertex_point_parts on ``disk`` with Loop's smooth vertex mask."""
    n = topology.n_vertices
    edge_s = np.zeros(topology.n_edges)
    for (a, b), s in edge_changes:
        edge_s[edge_id(topology, a, b)] = s
    vertex_s = np.zeros(n)
    vertex_s[0] = vertex_s_centre
    valence = topology.vertex_edge_count.astype(float)
    beta = loop_beta(valence)
    parts, share = sh.vertex_point_parts(topology, edge_s, vertex_s,
                                         1.0 - valence * beta, beta)
    return dense_of_parts(parts, n, n)[0], share[0]


def masks(n, crease_ends=(1, 4)):
    smooth = np.full(n + 1, loop_beta(n))
    smooth[0] = 1 - n * loop_beta(n)
    crease = np.zeros(n + 1)
    crease[0] = 0.75
    crease[list(crease_ends)] = 0.125
    return smooth, crease, np.eye(n + 1)[0]


def test_vertex_point_masks_for_each_rule():
    n = 6
    topology = disk(n)
    smooth, crease, corner = masks(n)
    cases = [
        ([], 0.0, smooth, 1.0),                                   # smooth
        ([((0, 1), 10.0)], 0.0, smooth, 1.0),                     # dart: smooth mask
        ([((0, 1), 10.0), ((0, 4), 10.0)], 0.0, crease, 0.0),     # crease ¾ ⅛ ⅛
        ([((0, 1), 3.0), ((0, 4), 2.0)], 0.0, crease, 0.0),       # stays a crease
        ([((0, 1), 10.0), ((0, 3), 10.0), ((0, 5), 10.0)], 0.0, corner, 0.0),
        ([], 10.0, corner, 0.0),                                  # sharp vertex
        ([], 2.3, corner, 0.0),                                   # still sharp next level
    ]
    for changes, vertex_s, expected, share in cases:
        row, got_share = vertex_row(topology, changes, vertex_s)
        assert np.allclose(row, expected), (changes, vertex_s)
        assert got_share == pytest.approx(share)


def test_vertex_point_masks_blend_where_the_rule_changes():
    """mask = w·M(parent rule) + (1 - w)·M(child rule), w from fractional_weights
    (subdivision-rules.md §1.6 step 4)."""
    n = 6
    topology = disk(n)
    smooth, crease, corner = masks(n)
    # crease {2.5, 0.5} -> dart (smooth): w = 0.5 (the worked example)
    row, share = vertex_row(topology, [((0, 1), 2.5), ((0, 4), 0.5)])
    assert np.allclose(row, 0.5 * crease + 0.5 * smooth) and share == pytest.approx(0.5)
    # crease {1.0, 1.0} -> smooth: w = 1, still the crease mask in this step
    row, share = vertex_row(topology, [((0, 1), 1.0), ((0, 4), 1.0)])
    assert np.allclose(row, crease) and share == pytest.approx(0.0)
    # crease {0.3, 0.3} -> smooth: w = 0.3
    row, _ = vertex_row(topology, [((0, 1), 0.3), ((0, 4), 0.3)])
    assert np.allclose(row, 0.3 * crease + 0.7 * smooth)
    # vertex sharpness 0.7, no sharp edges: corner -> smooth with w = 0.7
    row, share = vertex_row(topology, [], 0.7)
    assert np.allclose(row, 0.7 * corner + 0.3 * smooth) and share == pytest.approx(0.3)
    # corner of three edges {10, 10, 0.5} -> crease of the two infinite ones, w = 0.5
    row, _ = vertex_row(topology, [((0, 1), 10.0), ((0, 4), 10.0), ((0, 2), 0.5)])
    assert np.allclose(row, 0.5 * corner + 0.5 * crease)
    assert np.allclose(row.sum(), 1.0)
