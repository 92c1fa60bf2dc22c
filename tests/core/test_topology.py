"""schemes/core/topology.py against brute-force adjacency on random meshes.

The meshes are tori of quads with some quads split into triangles and some
pairs merged into hexagons, with faces shuffled, each face's first corner
rotated and the vertices renumbered (closed meshes); open meshes delete random
faces from them.  Every adjacency array is recomputed in the test with Python
dictionaries over the face lists, and the refusals are checked against the
message forms of the README's "Errors" section, with the named elements
confirmed by brute force.
"""

import re
from collections import defaultdict

import numpy as np
import pytest

import meshes
import schemes
from schemes.core.errors import TopologyError
from schemes.core.topology import Topology


# ---------------------------------------------------------------- meshes
def torus_faces(nu, nv):
    return [[i * nv + j, ((i + 1) % nu) * nv + j, ((i + 1) % nu) * nv + (j + 1) % nv,
             i * nv + (j + 1) % nv] for i in range(nu) for j in range(nv)]


def random_closed(seed, nu=7, nv=5):
    """(positions, faces) of a closed manifold, consistently oriented mixed mesh."""
    rng = np.random.default_rng(seed)
    quads = torus_faces(nu, nv)
    faces, used = [], set()
    for index, quad in enumerate(quads):
        if index in used:
            continue
        i, j = divmod(index, nv)
        right = ((i + 1) % nu) * nv + j          # the quad across edge (q1, q2)
        roll = rng.random()
        if roll < 0.25:                          # two triangles, either diagonal
            if rng.random() < 0.5:
                faces += [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]]
            else:
                faces += [[quad[1], quad[2], quad[3]], [quad[1], quad[3], quad[0]]]
        elif roll < 0.4 and right not in used and right > index and i + 1 < nu:
            other = quads[right]                 # shares (quad[1], quad[2]) reversed
            faces.append([quad[0], quad[1], other[1], other[2], quad[2], quad[3]])
            used.add(right)
        else:
            faces.append(list(quad))
        used.add(index)
    return shuffle(rng, torus_positions(nu, nv), faces)


def torus_positions(nu, nv):
    return meshes.torus_grid(nu, nv).positions


def shuffle(rng, positions, faces):
    """Renumber vertices, reorder faces and rotate each face's corners."""
    n = len(positions)
    new_of_old = rng.permutation(n)
    out_positions = np.empty_like(positions)
    out_positions[new_of_old] = positions
    out_faces = []
    for f in rng.permutation(len(faces)):
        face = [int(new_of_old[v]) for v in faces[f]]
        k = int(rng.integers(len(face)))
        out_faces.append(face[k:] + face[:k])
    return out_positions, out_faces


def random_open(seed):
    """A random closed mesh with 15-40 % of its faces deleted (loose vertices kept)."""
    rng = np.random.default_rng(1000 + seed)
    positions, faces = random_closed(seed)
    keep = rng.random(len(faces)) > rng.uniform(0.15, 0.4)
    return positions, [f for f, k in zip(faces, keep) if k]


# ----------------------------------------------------------- brute force
class Brute:
    """Adjacency from the face lists with dictionaries."""

    def __init__(self, n_vertices, faces):
        self.faces = faces
        self.corner_vertex, self.corner_face, self.next, self.prev = [], [], [], []
        for f, face in enumerate(faces):
            start = len(self.corner_vertex)
            m = len(face)
            for i, v in enumerate(face):
                self.corner_vertex.append(v)
                self.corner_face.append(f)
                self.next.append(start + (i + 1) % m)
                self.prev.append(start + (i - 1) % m)
        self.directed = {}                     # (a, b) -> corner running a -> b
        self.edge_faces = defaultdict(list)
        self.edge_corners = defaultdict(list)
        for c, v in enumerate(self.corner_vertex):
            w = self.corner_vertex[self.next[c]]
            self.directed.setdefault((v, w), c)
            self.edge_faces[frozenset((v, w))].append(self.corner_face[c])
            self.edge_corners[frozenset((v, w))].append(c)
        self.vertex_corners = defaultdict(list)
        for c, v in enumerate(self.corner_vertex):
            self.vertex_corners[v].append(c)
        self.neighbours = defaultdict(set)
        for edge in self.edge_faces:
            a, b = tuple(edge)
            self.neighbours[a].add(b)
            self.neighbours[b].add(a)
        self.n_vertices = n_vertices

    def twin(self, c):
        v, w = self.corner_vertex[c], self.corner_vertex[self.next[c]]
        return self.directed.get((w, v), -1)

    def fan_faces(self, v):
        """The groups of v's faces connected through edges at v."""
        corners = self.vertex_corners[v]
        parent = {c: c for c in corners}

        def find(c):
            while parent[c] != c:
                c = parent[c]
            return c
        by_edge = defaultdict(list)
        for c in corners:
            by_edge[self.corner_vertex[self.next[c]]].append(c)
            by_edge[self.corner_vertex[self.prev[c]]].append(c)
        for group in by_edge.values():
            for c in group[1:]:
                parent[find(c)] = find(group[0])
        groups = defaultdict(list)
        for c in corners:
            groups[find(c)].append(self.corner_face[c])
        return list(groups.values())

    def fans(self, v):
        return len(self.fan_faces(v))

    def is_boundary(self, a, b):
        return len(self.edge_faces[frozenset((a, b))]) == 1


def build(positions, faces, check=True):
    mesh = schemes.PolyMesh.from_faces(positions, faces)
    return mesh, Topology.of_mesh(mesh, check=check)


CLOSED = [random_closed(seed) for seed in range(6)]
OPEN = [random_open(seed) for seed in range(12)]


def without_bow_ties(positions, faces):
    """Delete faces of all but the largest fan at each bow-tie vertex, until none is left."""
    while True:
        brute = Brute(len(positions), faces)
        bad = [v for v in sorted(brute.vertex_corners) if brute.fans(v) > 1]
        if not bad:
            return positions, faces
        v = bad[0]
        fan_faces = brute.fan_faces(v)
        largest = max(fan_faces, key=len)
        drop = {f for group in fan_faces if group is not largest for f in group}
        faces = [face for f, face in enumerate(faces) if f not in drop]


def manifold_open():
    return [without_bow_ties(positions, faces) for positions, faces in OPEN]


MANIFOLD = CLOSED + manifold_open() + [(m.positions, m.faces()) for m in
                                       (meshes.open_grid(4, 3), meshes.mixed_open(),
                                        meshes.mixed_closed(), meshes.cube())]


def test_the_random_meshes_cover_the_cases():
    with_bow_ties = [faces for p, faces in OPEN
                     if any(Brute(len(p), faces).fans(v) > 1 for v in range(len(p)))]
    assert 0 < len(with_bow_ties) < len(OPEN), "open meshes with and without bow-ties"
    sizes = {len(f) for _, faces in CLOSED for f in faces}
    assert sizes == {3, 4, 6}
    loose = [p for p, faces in manifold_open()
             if len({v for f in faces for v in f}) < len(p)]
    assert loose, "an open mesh with a loose vertex"


# ------------------------------------------------------------- adjacency
@pytest.mark.parametrize("case", range(len(MANIFOLD)))
def test_edges_and_edge_faces_match_brute_force(case):
    positions, faces = MANIFOLD[case]
    mesh, topology = build(positions, faces)
    brute = Brute(len(positions), faces)
    edges = [frozenset(e) for e in topology.edges.tolist()]
    assert len(edges) == len(set(edges)) == len(brute.edge_faces)
    assert set(edges) == set(brute.edge_faces)
    assert topology.n_edges == len(edges) and topology.n_faces == len(faces)
    assert topology.n_corners == sum(len(f) for f in faces)
    edge_faces = topology.edge_faces
    edge_corners = topology.edge_corners
    for e, key in enumerate(edges):
        expected = sorted(brute.edge_faces[key])
        assert topology.edge_face_count[e] == len(expected)
        assert topology.boundary_edges[e] == (len(expected) == 1)
        assert sorted(x for x in edge_faces[e].tolist() if x >= 0) == expected
        assert (edge_faces[e] < 0).sum() == 2 - len(expected)
        assert sorted(x for x in edge_corners[e].tolist() if x >= 0) == \
            sorted(brute.edge_corners[key])
    # each corner's edge runs from its vertex to the next corner's vertex
    for c, e in enumerate(topology.corner_edges.tolist()):
        assert edges[e] == frozenset((brute.corner_vertex[c],
                                      brute.corner_vertex[brute.next[c]]))


@pytest.mark.parametrize("case", range(len(MANIFOLD)))
def test_corner_maps_and_counts_match_brute_force(case):
    positions, faces = MANIFOLD[case]
    _, topology = build(positions, faces)
    brute = Brute(len(positions), faces)
    assert topology.corner_faces.tolist() == brute.corner_face
    assert topology.next_corners().tolist() == brute.next
    assert topology.prev_corners().tolist() == brute.prev
    assert topology.opposite_corners().tolist() == \
        [brute.next[brute.next[c]] for c in range(len(brute.next))]
    assert topology.corner_twins().tolist() == [brute.twin(c) for c in range(len(brute.next))]
    rotate = topology.rotate_corners().tolist()
    for c, v in enumerate(brute.corner_vertex):
        # the next face around v: its outgoing edge is c's incoming edge v -> prev
        assert rotate[c] == brute.directed.get((v, brute.corner_vertex[brute.prev[c]]), -1)
    for v in range(len(positions)):
        assert topology.vertex_face_count[v] == len(brute.vertex_corners[v])
        assert topology.vertex_edge_count[v] == len(brute.neighbours[v])
    sizes = {len(f) for f in faces}
    assert topology.uniform_face_size == (sizes.pop() if len(sizes) == 1 else 0)
    for size in (3, 4):
        assert topology.is_all(size) == all(len(f) == size for f in faces)


@pytest.mark.parametrize("case", range(len(MANIFOLD)))
def test_vertex_rings_walk_each_fan_once_in_order(case):
    positions, faces = MANIFOLD[case]
    _, topology = build(positions, faces)
    brute = Brute(len(positions), faces)
    vertices = np.arange(len(positions))
    rings, count = topology.vertex_rings(vertices)
    first = topology.vertex_first_corners()
    cv, nxt, prv = brute.corner_vertex, brute.next, brute.prev
    for v in vertices:
        corners = brute.vertex_corners[v]
        assert count[v] == len(corners)
        if not corners:
            assert first[v] == -1
            continue
        ring = rings[v, :count[v]].tolist()
        assert (rings[v, count[v]:] == -1).all()
        assert ring[0] == first[v] and sorted(ring) == sorted(corners)
        for a, b in zip(ring, ring[1:]):
            # face i + 1 follows across face i's incoming edge (OpenSubdiv's order)
            assert cv[nxt[b]] == cv[prv[a]]
        boundary = any(brute.is_boundary(v, w) for w in brute.neighbours[v])
        if boundary:
            assert brute.is_boundary(v, cv[nxt[ring[0]]]), "starts at the leading boundary"
            assert brute.is_boundary(v, cv[prv[ring[-1]]]), "ends at the trailing boundary"
        else:
            assert cv[nxt[ring[0]]] == cv[prv[ring[-1]]], "an interior ring closes"


def test_rings_turn_counter_clockwise_on_a_flat_grid():
    """open_grid's faces run counter-clockwise seen from +z: the outgoing edges of
    a ring's corners turn counter-clockwise around an interior vertex."""
    grid = meshes.open_grid(4, 4, bump=0.0)
    topology = Topology.of_mesh(grid)
    interior = np.flatnonzero(topology.vertex_edge_count == 4)
    rings, count = topology.vertex_rings(interior)
    nxt = topology.next_corners()
    p = grid.positions
    for v, ring in zip(interior, rings):
        d = p[topology.corner_verts[nxt[ring]]] - p[v]
        angles = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
        assert np.allclose(np.diff(angles), np.pi / 2)


def test_subset_of_vertex_rings():
    positions, faces = CLOSED[0]
    _, topology = build(positions, faces)
    full, full_count = topology.vertex_rings(np.arange(len(positions)))
    some = np.array([5, 0, 17, 5])
    rings, count = topology.vertex_rings(some)
    assert np.array_equal(count, full_count[some])
    assert rings.shape[1] == full_count[some].max()
    for i, v in enumerate(some):
        assert np.array_equal(rings[i, :count[i]], full[v, :count[i]])


# ------------------------------------------------------------- refusals
EDGE_MESSAGE = r"edge \((\d+), (\d+)\) has (\d+) faces; non-manifold edges cannot be subdivided"
FAN_MESSAGE = (r"vertex (\d+) joins (\d+) separate fans of faces "
               r"\(a non-manifold 'bow-tie' vertex\)")
ORIENTATION_MESSAGE = (r"faces (\d+) and (\d+) are oriented inconsistently across edge "
                       r"\((\d+), (\d+)\); recalculate normals first")


def refusal(positions, faces):
    with pytest.raises(TopologyError) as info:
        build(positions, faces)
    return str(info.value)


@pytest.mark.parametrize("extra", [1, 2])
def test_non_manifold_edge_is_refused_naming_it(extra):
    positions, faces = CLOSED[1]
    a, b = faces[3][0], faces[3][1]
    apexes = [len(positions) + i for i in range(extra)]
    positions = np.concatenate([positions, np.random.default_rng(2).random((extra, 3))])
    faces = faces + [[a, b, apex] if i % 2 else [b, a, apex] for i, apex in enumerate(apexes)]
    message = refusal(positions, faces)
    match = re.fullmatch(EDGE_MESSAGE, message)
    assert match, message
    p, q, k = map(int, match.groups())
    brute = Brute(len(positions), faces)
    assert p < q and k == len(brute.edge_faces[frozenset((p, q))]) == 2 + extra
    with pytest.raises(schemes.SubdivisionError, match=re.escape(message)):
        schemes.subdivide(schemes.PolyMesh.from_faces(positions, faces), "catmull_clark")


@pytest.mark.parametrize("case", range(len(OPEN)))
def test_bow_tie_vertices_are_refused_exactly_when_brute_force_finds_them(case):
    positions, faces = OPEN[case]
    brute = Brute(len(positions), faces)
    fans = {v: brute.fans(v) for v in brute.vertex_corners}
    bad = sorted(v for v, k in fans.items() if k > 1)
    if not bad:
        build(positions, faces)
        return
    message = refusal(positions, faces)
    match = re.fullmatch(FAN_MESSAGE, message)
    assert match, message
    v, k = map(int, match.groups())
    assert v in bad and k == fans[v]


def test_bow_tie_of_three_fans():
    rng = np.random.default_rng(3)
    positions = rng.random((7, 3))
    faces = [[0, 1, 2], [0, 3, 4], [0, 5, 6]]
    assert re.fullmatch(FAN_MESSAGE.replace(r"(\d+) separate", "3 separate")
                        .replace(r"vertex (\d+)", "vertex 0"), refusal(positions, faces))
    # the same three triangles joined into one fan are accepted
    build(positions, [[0, 1, 2], [0, 2, 3], [0, 3, 4]])


@pytest.mark.parametrize("seed", range(4))
def test_flipped_faces_are_refused_naming_a_bad_pair(seed):
    positions, faces = CLOSED[seed % len(CLOSED)]
    rng = np.random.default_rng(seed)
    flipped = set(rng.choice(len(faces), 1 + seed, replace=False).tolist())
    faces = [f[::-1] if i in flipped else f for i, f in enumerate(faces)]
    message = refusal(positions, faces)
    match = re.fullmatch(ORIENTATION_MESSAGE, message)
    assert match, message
    f0, f1, a, b = map(int, match.groups())
    assert f0 != f1 and (f0 in flipped) != (f1 in flipped)
    assert a < b, "edges are named smaller vertex first, as in the README"

    def runs(face, x, y):
        return any((face[i], face[(i + 1) % len(face)]) == (x, y) for i in range(len(face)))
    same = (runs(faces[f0], a, b) and runs(faces[f1], a, b)) or \
        (runs(faces[f0], b, a) and runs(faces[f1], b, a))
    assert same, "the named faces run along the named edge the same way"


def test_edge_without_a_face_is_refused():
    mesh = meshes.open_grid(2, 2)
    edges = np.concatenate([mesh.edges, [[0, 8]]])
    with pytest.raises(TopologyError, match=r"^edge \(0, 8\) belongs to no face$"):
        Topology(mesh.n_vertices, mesh.face_offsets, mesh.corner_verts, edges,
                 mesh.corner_edges)


def test_check_false_skips_the_checks():
    positions = np.random.default_rng(4).random((5, 3))
    _, topology = build(positions, [[0, 1, 2], [0, 3, 4]], check=False)
    assert topology.vertex_face_count[0] == 2
