"""√3 (Kobbelt 2000) and interpolatory √3 (Labsik & Greiner 2000).

No library with √3 is installed (OpenMesh and CGAL are the references of
subdivision-rules.md §6; pymeshlab has none), so the references here are:
a slow step written from §6 with dicts and loops, independent of the
vectorised split (``reference_step``); the analytic facts of §6 and §9 (the
ternary cubic B-spline on the boundary, against SciPy's B-spline; cubic
reproduction of the interpolatory scheme on a regular lattice; the α_n
eigenvalue; the limit weights β_n against deep subdivision); and small
hand-checked cases.  The invariants every triangle scheme keeps are also in
test_triangle_invariants.py.
"""

import numpy as np
import pytest

import meshes
import schemes
from schemes.catalog import sqrt3
from schemes.catalog import get_scheme
from schemes.refinement.level import Level
from schemes.rules.sharpness import crease_to_sharpness
from schemes.catalog.sqrt3_interpolating import vertex_weights
from schemes.core.stencil import compose_levels
from schemes.core.topology import Topology
from schemes.refinement.triangulate import triangulate

SCHEMES = ["sqrt3", "sqrt3_interpolating"]


# ------------------------------------------------------------------ meshes
def lattice(nx, ny, size=1.0):
    """A parallelogram of the regular three-direction lattice (interior valence 6)."""
    h = np.sqrt(3.0) / 2.0
    i, j = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="ij")
    positions = np.stack([i + j / 2.0, j * h, 0.0 * i], -1).reshape(-1, 3) * size / nx
    a = (i[:-1, :-1] * (ny + 1) + j[:-1, :-1]).reshape(-1)
    faces = np.concatenate([np.stack([a, a + ny + 1, a + 1], 1),
                            np.stack([a + ny + 1, a + ny + 2, a + 1], 1)])
    return schemes.PolyMesh.from_faces(positions, faces)


def bipyramid(n):
    """Two apexes of valence n over an n-gon ring, all triangles."""
    angles = 2 * np.pi * np.arange(n) / n
    ring = np.stack([np.cos(angles), np.sin(angles), 0.1 * np.cos(3 * angles)], 1)
    faces = [[k, (k + 1) % n, n] for k in range(n)] + [[(k + 1) % n, k, n + 1]
                                                        for k in range(n)]
    return schemes.PolyMesh.from_faces(np.vstack([ring, [[0, 0, 1], [0, 0, -1.2]]]), faces)


def tube(rings, around=8, seed=0):
    """An open cylinder of ``rings`` rings of vertices (z = 0, 1, ...), triangulated."""
    rng = np.random.default_rng(seed)
    angle = 2 * np.pi * np.arange(around) / around
    z, a = np.meshgrid(np.arange(rings), angle, indexing="ij")
    radius = 1.0 + 0.2 * rng.standard_normal(z.shape)
    positions = np.stack([radius * np.cos(a), radius * np.sin(a), z.astype(float)],
                         -1).reshape(-1, 3)
    faces = []
    for r in range(rings - 1):
        for k in range(around):
            p, q = r * around + k, r * around + (k + 1) % around
            faces += [[p, q, q + around], [p, q + around, p + around]]
    return schemes.PolyMesh.from_faces(positions, faces)


def creased(mesh, seed, values=(0.2, 0.5, 1.0)):
    """Random creases, some smooth (10c² < 1), some semi-sharp, some infinite."""
    rng = np.random.default_rng(seed)
    out = mesh.copy()
    out.edge_creases = np.where(rng.random(mesh.n_edges) < 0.35,
                                rng.choice(values, mesh.n_edges), 0.0)
    out.vertex_creases = np.where(rng.random(mesh.n_vertices) < 0.1,
                                  rng.choice([0.2, 1.0], mesh.n_vertices), 0.0)
    return out


def euler(mesh):
    return mesh.n_vertices - mesh.n_edges + mesh.n_faces


def boundary_loop(mesh, start):
    """The boundary loop through ``start``, in order, with the faces on the left."""
    topology = Topology.of_mesh(mesh)
    boundary = np.flatnonzero(topology.corner_twins() < 0)
    following = dict(zip(mesh.corner_verts[boundary].tolist(),
                         mesh.corner_verts[topology.next_corners()[boundary]].tolist()))
    loop = [start]
    while following[loop[-1]] != start:
        loop.append(following[loop[-1]])
    return np.array(loop)


BASE = {"open_grid": lambda: triangulate(meshes.open_grid(4, 3)),
        "mixed_open": lambda: triangulate(meshes.mixed_open()),
        "cube": lambda: triangulate(meshes.cube()),
        "lattice": lambda: lattice(4, 3),
        "tube": lambda: tube(4)}


# ----------------------------------------------- the reference step (slow)
def reference_step(mesh, scheme, step, boundary="edge_only"):
    """One step written from subdivision-rules.md §6 with dicts: (points, faces),
    points a dict key -> position, faces a list of key triples (counter-clockwise).
    Keys: ("v", i) old vertex, ("f", f) triangle point, ("e", a, b) the point of
    edge (a, b) next to a."""
    faces = [tuple(f) for f in mesh.faces()]
    p = mesh.positions
    third = {}                                 # directed edge (x, y) -> z of face (x, y, z)
    face_of = {}
    for f, (a, b, c) in enumerate(faces):
        for x, y, z in ((a, b, c), (b, c, a), (c, a, b)):
            third[(x, y)], face_of[(x, y)] = z, f
    neighbours = {v: set() for v in range(mesh.n_vertices)}
    for (x, y) in third:
        neighbours[x].add(y)
        neighbours[y].add(x)
    crease_s = {frozenset(e): s for e, s in zip(mesh.edges.tolist(),
                                                crease_to_sharpness(mesh.edge_creases))}
    vertex_s = crease_to_sharpness(mesh.vertex_creases).copy()
    for v in range(mesh.n_vertices):               # Blender's two-edge vertex bonus
        if len(neighbours[v]) == 2:
            vertex_s[v] += min(crease_s[frozenset((v, w))] for w in neighbours[v])

    def sharp(x, y):
        return (x, y) not in third or (y, x) not in third or crease_s[frozenset((x, y))] >= 1.0

    sharp_nbrs = {v: [w for w in sorted(neighbours[v]) if sharp(v, w)] for v in neighbours}
    face_count = {v: 0 for v in neighbours}
    for f in faces:
        for v in f:
            face_count[v] += 1
    corner = {v: vertex_s[v] >= 1.0 or len(sharp_nbrs[v]) >= 3 or not neighbours[v]
              or (boundary == "edge_and_corner" and face_count[v] == 1
                  and len(neighbours[v]) == 2) for v in neighbours}
    crease = {v: not corner[v] and len(sharp_nbrs[v]) == 2 for v in neighbours}
    smooth = {v: not corner[v] and len(sharp_nbrs[v]) <= 1 for v in neighbours}
    odd = step % 2 == 1
    k = [sum(sharp(x, y) for x, y in ((a, b), (b, c), (c, a))) for a, b, c in faces]
    has_point = [not (odd and kf == 1) for kf in k]

    def beyond(end, inner):
        if crease[end]:
            return p[[w for w in sharp_nbrs[end] if w != inner][0]]
        return 2 * p[end] - p[inner]

    points = {}
    for v in neighbours:
        if scheme == "sqrt3_interpolating" or corner[v] or (crease[v] and not odd):
            points[("v", v)] = p[v]
        elif crease[v]:
            a, b = sharp_nbrs[v]
            points[("v", v)] = (4 * p[a] + 19 * p[v] + 4 * p[b]) / 27
        else:
            n = len(neighbours[v])
            alpha = (4 - 2 * np.cos(2 * np.pi / n)) / 9
            points[("v", v)] = (1 - alpha) * p[v] + alpha * np.mean(p[list(neighbours[v])], 0)
    mask = ((1, 16, 10, 0) if scheme == "sqrt3" else (-5 / 3, 20, 10, -4 / 3))
    for (x, y) in list(third) + [(y, x) for (x, y) in third if (y, x) not in third]:
        if odd and sharp(x, y):
            p1, p4 = beyond(x, y), beyond(y, x)
            points[("e", x, y)] = (mask[0] * p1 + mask[1] * p[x] + mask[2] * p[y]
                                   + mask[3] * p4) / 27
    ring_class = {v: ("S" if not smooth[v] else "R" if len(neighbours[v]) == 6 else "X")
                  for v in neighbours}

    def ring(v, f):                      # s_0 = v's previous vertex in f, then CCW
        s = [faces[f][(faces[f].index(v) + 2) % 3]]
        while len(s) < len(neighbours[v]):
            s.append(third[(v, s[-1])])
        return s

    def vertex_stencil(v, f):
        K = len(neighbours[v])
        if K == 3:
            centre, w = 8 / 9, np.array([4, -5, 4]) / 27
        elif K == 4:
            centre, w = 7 / 9, np.array([2, -1, -1, 2]) / 9
        else:
            aH = 2 / 3 * np.cos(np.pi / K)
            i = np.arange(K)
            centre = 1 - aH ** 2
            w = (aH ** 2 + 2 * aH * np.cos(2 * i * np.pi / K + np.pi / K)
                 + 2 * aH ** 2 * np.cos(4 * i * np.pi / K + 2 * np.pi / K)) / K
        return centre * p[v] + w @ p[ring(v, f)]

    def tip(x, y):
        return p[third[(y, x)]]

    for f, (a, b, c) in enumerate(faces):
        if not has_point[f]:
            continue
        corners = (a, b, c)
        if scheme == "sqrt3" or k[f] == 3:
            points[("f", f)] = p[list(corners)].mean(0)
        elif k[f] == 0:
            classes = [ring_class[v] for v in corners]
            if classes == ["R"] * 3:
                point = np.zeros(3)
                for v in corners:
                    s = ring(v, f)
                    point += 32 / 81 * p[v] - 2 / 81 * (p[s[2]] + p[s[3]])
                point -= sum(tip(x, y) for x, y in ((a, b), (b, c), (c, a))) / 81
                points[("f", f)] = point
            else:
                use = "X" if "X" in classes else "R" if "R" in classes else None
                chosen = [v for v in corners if ring_class[v] == use]
                points[("f", f)] = (np.mean([vertex_stencil(v, f) for v in chosen], 0)
                                    if chosen else p[list(corners)].mean(0))
        else:
            rot = corners.index(next(x for x, y in ((a, b), (b, c), (c, a)) if
                                     (sharp(x, y) if k[f] == 1 else not sharp(x, y))))
            u, w, x = corners[rot:] + corners[:rot]
            if k[f] == 1:                  # sharp (u, w), x opposite
                points[("f", f)] = (vertex_stencil(x, f) if ring_class[x] == "X" else
                                    p[x] / 2 + (p[u] + p[w]) / 3
                                    - (tip(w, x) + tip(x, u)) / 12)
            else:                          # smooth (u, w); sharp (w, x), (x, u)
                points[("f", f)] = (7 / 24 * p[x] + 3 / 8 * (p[u] + p[w])
                                    - tip(u, w) / 24)

    def apex(f, x, y):                  # the point of face f that sees its edge x -> y
        if has_point[f]:
            return ("f", f)
        a, b = next((s, t) for s, t in zip(faces[f], faces[f][1:] + faces[f][:1])
                    if sharp(s, t))
        return ("e", a, b) if (x, y) == (third[(a, b)], a) else ("e", b, a)

    children = []
    for f, corners in enumerate(faces):
        for i in range(3):
            x, y = corners[i], corners[(i + 1) % 3]
            z = corners[(i + 2) % 3]
            if not sharp(x, y):
                children.append((("v", x), apex(face_of[(y, x)], y, x), apex(f, x, y)))
            elif not odd:
                children.append((("v", x), ("v", y), ("f", f)))
            elif k[f] == 1:
                children.append((("e", x, y), ("e", y, x), ("v", z)))
            else:
                children += [(("v", x), ("e", x, y), ("f", f)),
                             (("e", x, y), ("e", y, x), ("f", f)),
                             (("e", y, x), ("v", y), ("f", f))]
    return points, children


def same_as_reference(result, points, children, tolerance=1e-12):
    spatial = pytest.importorskip("scipy.spatial")
    keys = list(points)
    reference = np.array([points[key] for key in keys])
    distance, index = spatial.cKDTree(result.positions).query(reference)
    assert distance.max() <= tolerance, distance.max()
    assert len(np.unique(index)) == len(keys) == result.n_vertices
    number = dict(zip(keys, index.tolist()))

    def cyclic(face):
        i = int(np.argmin(face))
        return tuple(face[i:]) + tuple(face[:i])

    theirs = sorted(cyclic([number[key] for key in face]) for face in children)
    assert sorted(cyclic(list(face)) for face in result.faces()) == theirs


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("name", list(BASE))
@pytest.mark.parametrize("scheme", SCHEMES)
def test_each_step_matches_the_reference_step(scheme, name, boundary):
    """Even step from the base mesh, then the odd step from its result (which
    carries the step count): points, triangles and their orientation."""
    mesh = creased(BASE[name](), seed=len(name))
    for step in (0, 1, 2):
        result = schemes.subdivide(mesh, scheme, 1, boundary=boundary)
        same_as_reference(result, *reference_step(mesh, scheme, step, boundary))
        assert result.metadata["sqrt3_step"] == step + 1
        mesh = result


# ------------------------------------------------------- topology and counts
@pytest.mark.parametrize("name", ["cube", "mixed_open", "open_grid", "suzanne"])
@pytest.mark.parametrize("scheme", SCHEMES)
def test_face_count_triples_and_predict_faces_is_exact(scheme, name):
    mesh = creased(triangulate(meshes.ALL[name]()), seed=1)
    for levels in range(5 if name != "suzanne" else 3):
        refiner = schemes.Refiner(mesh, scheme, levels)
        predicted = refiner.scheme.predict_faces(Topology.of_mesh(mesh), levels, {})
        assert refiner.topology.n_faces == predicted == mesh.n_faces * 3 ** levels
        result = schemes.subdivide(mesh, scheme, levels)
        Topology.of_mesh(result)                            # full manifold checks
        assert euler(result) == euler(mesh)


def test_boundary_is_refined_on_every_second_step_only():
    """Step 1 keeps the boundary polygon (its edges, its vertices where they
    were); step 2 trisects every boundary edge."""
    mesh = triangulate(meshes.open_grid(4, 3))
    loop = boundary_loop(mesh, 0)
    for levels, pieces in ((1, 1), (2, 3), (3, 3), (4, 9)):
        result = schemes.subdivide(mesh, "sqrt3", levels)
        refined = boundary_loop(result, 0)
        assert len(refined) == pieces * len(loop)
        assert np.array_equal(refined[::pieces], loop)      # old vertices keep their order
    one = schemes.subdivide(mesh, "sqrt3", 1)
    assert np.array_equal(one.positions[loop], mesh.positions[loop])


def test_sharp_edges_are_kept_and_fractional_creases_are_smooth():
    """Edges of sharpness >= 1 stay edges on an even step; an edge with
    0 < s < 1 is flipped and its result equals that of crease 0."""
    mesh = triangulate(meshes.open_grid(4, 4, seed=2))
    inner = np.flatnonzero(Topology.of_mesh(mesh).edge_face_count == 2)
    sharp, weak = inner[:6], inner[6:12]
    mesh.edge_creases[sharp] = 0.4                  # s = 1.6
    result = schemes.subdivide(mesh, "sqrt3", 1)
    kept = result.edge_index(mesh.edges[sharp])
    assert (kept >= 0).all()
    assert np.allclose(result.edge_creases[kept], 0.4)
    assert (result.edge_index(mesh.edges[inner[12:]]) < 0).all()   # smooth: flipped
    weak_mesh = mesh.copy()
    weak_mesh.edge_creases[weak] = 0.3              # s = 0.9 < 1
    for levels in (1, 2, 3):
        a = schemes.subdivide(mesh, "sqrt3", levels)
        b = schemes.subdivide(weak_mesh, "sqrt3", levels)
        assert np.array_equal(a.positions, b.positions)
        assert np.array_equal(a.corner_verts, b.corner_verts)


def test_semi_sharp_crease_decays_once_per_curve_refinement():
    """s = 2.5 on a closed crease loop: kept at step 1, trisected with s = 1.5 at
    step 2, kept at step 3, trisected with s = 0.5 at step 4, flipped at step 5."""
    torus = triangulate(meshes.torus_grid(8, 6))
    loop_edges = torus.edge_index([[6 * k, 6 * ((k + 1) % 8)] for k in range(8)])
    assert (loop_edges >= 0).all()
    torus.edge_creases[loop_edges] = np.sqrt(0.25)  # 10 c² = 2.5
    expected = {1: (8, 2.5), 2: (24, 1.5), 3: (24, 1.5), 4: (72, 0.5), 5: (0, None)}
    for levels, (count, s) in expected.items():
        result = schemes.subdivide(torus, "sqrt3", levels)
        sharpness = crease_to_sharpness(result.edge_creases)
        assert (sharpness > 1e-9).sum() == count
        if count:
            assert np.allclose(sharpness[sharpness > 1e-9], s)


def test_triangles_with_several_sharp_edges_on_an_odd_step_get_fans():
    """Only sub-meshes of the limit evaluation meet this (a result never has
    such triangles before an odd step, and an edited one restarts the count):
    a centroid and 3 + 2k triangles, a valid manifold."""
    mesh = schemes.PolyMesh.from_faces([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.5]],
                                       [[0, 1, 2], [1, 3, 2]])
    topology = Topology.of_mesh(mesh)
    scheme = get_scheme("sqrt3")
    level = Level(topology, np.zeros(topology.n_edges), np.zeros(4),
                  metadata={"scheme": "sqrt3", "sqrt3_step": 1})
    child, step, corner_step = scheme.refine(level, "edge_only", {})
    assert child.topology.n_faces == 2 * (3 + 2 * 2)
    positions = step.apply(mesh.positions)
    result = schemes.PolyMesh(positions, child.topology.face_offsets,
                              child.topology.corner_verts)
    Topology.of_mesh(result)
    assert euler(result) == euler(mesh)
    assert corner_step().n_child == 3 * child.topology.n_faces


# ------------------------------------------------------------- step parity
@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("scheme", SCHEMES)
def test_subdividing_a_result_again_continues_the_count(scheme, boundary):
    mesh = creased(triangulate(meshes.mixed_open()), seed=7, values=(0.2, 0.6, 1.0))
    once = schemes.subdivide(mesh, scheme, 4, boundary=boundary)
    for split in ((1, 3), (2, 2), (3, 1), (1, 1, 1, 1)):
        result = mesh
        for levels in split:
            result = schemes.subdivide(result, scheme, levels, boundary=boundary)
        assert result.metadata["sqrt3_step"] == 4
        assert np.array_equal(result.corner_verts, once.corner_verts)
        assert np.allclose(result.positions, once.positions, atol=1e-12, rtol=0)


def test_the_count_is_read_only_from_this_schemes_results():
    fresh = schemes.subdivide(triangulate(meshes.open_grid(3, 3)), "sqrt3", 1)
    unmarked = fresh.copy()
    unmarked.metadata = {}
    from_zero = schemes.subdivide(unmarked, "sqrt3", 1)
    assert schemes.subdivide(fresh, "sqrt3", 1).n_vertices > from_zero.n_vertices
    other = fresh.copy()
    other.metadata["scheme"] = "loop"            # e.g. Loop applied to a √3 result
    assert np.array_equal(schemes.subdivide(other, "sqrt3", 1).positions, from_zero.positions)
    result = schemes.subdivide(fresh, "sqrt3_interpolating", 1)   # another scheme: from 0
    assert result.metadata == {"scheme": "sqrt3_interpolating", "sqrt3_step": 1,
                               "uv_smooth": "none"}      # UVs are carried linearly
    assert result.n_vertices == from_zero.n_vertices
    for bad in ("one", -1, 1.5, True):
        broken = fresh.copy()
        broken.metadata["sqrt3_step"] = bad
        with pytest.raises(schemes.OptionError, match="sqrt3_step"):
            schemes.subdivide(broken, "sqrt3", 1)


def test_an_edited_result_restarts_the_count():
    """A mesh that says "after step 1" but has a triangle with two boundary edges
    (a result edited since, say faces deleted) cannot take the odd step's split:
    the count restarts at 0."""
    edited = triangulate(meshes.open_grid(3, 3))
    edited.metadata = {"scheme": "sqrt3", "sqrt3_step": 1}
    topology = Topology.of_mesh(edited)
    assert (topology.boundary_edges[topology.corner_edges].reshape(-1, 3).sum(1) == 2).any()
    two = schemes.subdivide(edited, "sqrt3", 1)
    assert two.metadata["sqrt3_step"] == 1
    assert two.n_faces == 3 * edited.n_faces
    fresh = edited.copy()
    fresh.metadata = {}
    assert np.array_equal(two.positions, schemes.subdivide(fresh, "sqrt3", 1).positions)


# ----------------------------------------------------------- vertex masks
@pytest.mark.parametrize("n", [3, 4, 5, 6, 7, 9, 12])
def test_alpha_makes_the_ring_average_eigenvalue_the_square(n):
    """From the step's stencil: the apex row is (1 - α_n) v + (α_n/n) Σ e_i; its
    (vertex, ring average) map has eigenvalues 1 and ((2/3) cos(π/n))² (§6.4); the
    ring's first Fourier mode maps with modulus (2/3) cos(π/n); the limit weight
    β_n is the left eigenvector for 1 (§6.3)."""
    mesh = bipyramid(n)
    refiner = schemes.Refiner(mesh, "sqrt3", 1)
    dense = refiner.steps[0].to_stencil().to_dense()
    apex, ring = n, np.arange(n)
    alpha = (4 - 2 * np.cos(2 * np.pi / n)) / 9
    assert np.isclose(dense[apex, apex], 1 - alpha)
    assert np.allclose(dense[apex, ring], alpha / n)
    child = refiner.topology
    around = np.unique(child.edges[(child.edges == apex).any(axis=1)])
    around = around[around != apex]                  # the apex's child ring
    assert len(around) == n
    rows = dense[around]
    m = np.array([[dense[apex, apex], dense[apex, ring].sum()],
                  [rows[:, apex].mean(), rows[:, ring].sum(axis=1).mean()]])
    assert np.allclose(m, [[1 - alpha, alpha], [1 / 3, 2 / 3]])
    eigenvalues = np.sort(np.linalg.eigvals(m).real)
    assert np.allclose(eigenvalues, [(2 / 3 * np.cos(np.pi / n)) ** 2, 1.0], atol=1e-14)
    mode = np.exp(2j * np.pi * ring / n)            # the first Fourier mode of the ring
    assert np.allclose(np.abs(rows[:, ring] @ mode), 2 / 3 * np.cos(np.pi / n))
    beta = sqrt3.sqrt3_beta(n)
    left = np.array([1 - beta, beta])
    assert np.allclose(left @ m, left)
    masks = refiner.scheme.limit_masks(refiner.level, "edge_only", {}).to_dense()
    assert np.isclose(masks[apex, apex], 1 - beta)
    assert np.allclose(masks[apex, around], beta / n)


def test_boundary_masks_are_the_ternary_cubic_bspline():
    """Two steps of the boundary, as the composed stencil: old boundary vertices
    (4, 19, 4)/27, new ones (1, 16, 10)/27 and (10, 16, 1)/27, on boundary
    vertices only (§6.2)."""
    mesh = triangulate(meshes.open_grid(4, 3))
    loop = boundary_loop(mesh, 0)
    refiner = schemes.Refiner(mesh, "sqrt3", 2)
    dense = refiner.stencil().to_dense()
    refined = boundary_loop(refiner.result(), 0)
    n = len(loop)
    for i in range(n):
        prev, here, nxt, after = loop[i - 1], loop[i], loop[(i + 1) % n], loop[(i + 2) % n]
        expected = np.zeros(mesh.n_vertices)
        expected[[prev, here, nxt]] = [4 / 27, 19 / 27, 4 / 27]
        assert np.allclose(dense[here], expected, atol=1e-15)
        left, right = refined[3 * i + 1], refined[3 * i + 2]
        expected = np.zeros(mesh.n_vertices)
        np.add.at(expected, [prev, here, nxt], [1 / 27, 16 / 27, 10 / 27])
        assert np.allclose(dense[left], expected, atol=1e-15)
        expected = np.zeros(mesh.n_vertices)
        np.add.at(expected, [here, nxt, after], [10 / 27, 16 / 27, 1 / 27])
        assert np.allclose(dense[right], expected, atol=1e-15)


def ternary_refine(polygon, mask):
    """One ternary step of a closed polygon: p[i] adds mask[t] to new[3i + t - centre]."""
    n = len(polygon)
    out = np.zeros((3 * n,) + polygon.shape[1:])
    center = len(mask) // 2
    for t, w in enumerate(mask):
        offset = t - center                          # new index 3i + offset reads p[i]
        out[(3 * np.arange(n) + offset) % (3 * n)] += w * polygon
    return out


@pytest.mark.parametrize("scheme, mask", [
    ("sqrt3", np.array([1, 4, 10, 16, 19, 16, 10, 4, 1]) / 27),
    ("sqrt3_interpolating", np.array([-4, -5, 0, 30, 60, 81, 60, 30, 0, -5, -4]) / 81)])
def test_boundary_polygon_is_its_ternary_refinement(scheme, mask):
    """After 2m steps the boundary polygon is the m-fold ternary refinement of the
    base boundary polygon (√3: the cubic B-spline mask; interpolatory √3: the
    ternary 4-point rule -5/81, 20/27, 10/27, -4/81 with the old points kept)."""
    mesh = triangulate(meshes.open_grid(5, 3, bump=0.5))
    polygon = mesh.positions[boundary_loop(mesh, 0)]
    for m in (1, 2):
        result = schemes.subdivide(mesh, scheme, 2 * m)
        polygon = ternary_refine(polygon, mask)
        assert np.allclose(result.positions[boundary_loop(result, 0)], polygon,
                           atol=1e-13, rtol=0)


def test_interpolating_four_point_mask_reproduces_cubics():
    t = np.array([-1.0, 0.0, 1.0, 2.0])
    from schemes.catalog.sqrt3_interpolating import FOUR_POINT_MASK
    for degree in range(4):
        assert np.isclose(np.dot(FOUR_POINT_MASK, t ** degree), (1 / 3) ** degree)


def test_boundary_converges_to_the_cubic_bspline_of_its_polygon():
    """With limit=True the boundary vertices after 2m steps lie on SciPy's
    periodic cubic B-spline of the base boundary polygon at parameters j/3^m,
    and the control polygon approaches it by about 9x per curve refinement."""
    interpolate = pytest.importorskip("scipy.interpolate")
    mesh = triangulate(meshes.open_grid(5, 4, bump=0.5))
    polygon = mesh.positions[boundary_loop(mesh, 0)]
    n = len(polygon)
    curve = interpolate.BSpline(np.arange(-3, n + 4, dtype=float),
                                polygon[(np.arange(n + 3) - 1) % n], 3)
    gaps = []
    for m in (1, 2, 3):
        at = np.arange(n * 3 ** m) / 3 ** m
        limit = schemes.subdivide(mesh, "sqrt3", 2 * m, limit=True)
        assert np.allclose(limit.positions[boundary_loop(limit, 0)], curve(at),
                           atol=1e-12, rtol=0)
        control = schemes.subdivide(mesh, "sqrt3", 2 * m)
        gaps.append(np.abs(control.positions[boundary_loop(control, 0)] - curve(at)).max())
    assert gaps[1] < gaps[0] / 8 and gaps[2] < gaps[1] / 8


def test_crease_curves_end_at_corners_by_reflection():
    """On the fully creased cube every crease runs corner to corner: the
    reflected ends make both schemes trisect each cube edge at 1/3 and 2/3."""
    cube = triangulate(meshes.cube())
    original = {tuple(sorted(e)) for e in meshes.cube().edges.tolist()}
    cube.edge_creases = np.array([float(tuple(sorted(e)) in original)
                                  for e in cube.edges.tolist()])
    for scheme in SCHEMES:
        result = schemes.subdivide(cube, scheme, 2)
        for a, b in original:
            for t in (1 / 3, 2 / 3):
                point = (1 - t) * cube.positions[a] + t * cube.positions[b]
                assert np.abs(result.positions - point).max(axis=1).min() < 1e-14
        assert np.array_equal(result.positions[:8], cube.positions)   # corners stay


# ---------------------------------------------------- interpolatory masks
def test_vertex_stencils_of_labsik_greiner():
    assert np.allclose(vertex_weights(3)[1], [4 / 27, -5 / 27, 4 / 27])
    assert np.allclose(vertex_weights(4)[1], [2 / 9, -1 / 9, -1 / 9, 2 / 9])
    centre, w = vertex_weights(6)
    assert np.isclose(centre, 2 / 3)
    assert np.allclose(w, [5 / 18, -1 / 18, -1 / 18, -1 / 18, -1 / 18, 5 / 18])
    for K in range(3, 16):
        centre, w = vertex_weights(K)
        assert np.isclose(centre + w.sum(), 1.0)
        assert np.allclose(w, w[::-1])                 # symmetric about the triangle


@pytest.mark.parametrize("levels", [1, 2, 3])
def test_interpolating_reproduces_cubics_on_the_regular_lattice(levels):
    """z = P(x, y) cubic sampled on the lattice: new points away from the
    boundary lie on it (§6.5, §9.2)."""
    mesh = lattice(15, 15)
    x, y = mesh.positions[:, 0], mesh.positions[:, 1]

    def cubic(x, y):
        return 0.7 * x ** 3 - 1.1 * x * x * y + 0.4 * y ** 3 + 0.5 * x * y - x + 0.3 * y * y + 2

    mesh.positions[:, 2] = cubic(x, y)
    result = schemes.subdivide(mesh, "sqrt3_interpolating", levels)
    x, y, z = result.positions.T
    j = y / (np.sqrt(3) / 2)
    i = x - j / 2
    inside = np.minimum.reduce([i, 1 - i, j, 1 - j]) > 4 / 15     # 4 rings from the edge
    assert inside.sum() > 100
    assert np.abs(z - cubic(x, y))[inside].max() < 1e-12


def test_interpolating_keeps_the_old_vertices_at_every_level():
    mesh = creased(triangulate(meshes.suzanne()), seed=3)
    result = schemes.subdivide(mesh, "sqrt3_interpolating", 3, boundary="edge_and_corner")
    assert np.array_equal(result.positions[:mesh.n_vertices], mesh.positions)


# --------------------------------------------------------------------- limit
@pytest.mark.parametrize("name", ["cube", "bipyramid"])
def test_smooth_limit_matches_deep_subdivision(name):
    """β_n: the limit of each base vertex, against deep subdivision (the error
    shrinks by λ = ((2/3) cos(π/n))² per step)."""
    mesh = triangulate(meshes.cube()) if name == "cube" else bipyramid(5)
    limit = schemes.subdivide(mesh, "sqrt3", 1, limit=True).positions[:mesh.n_vertices]
    refiner = schemes.Refiner(mesh, "sqrt3", 9)
    columns = mesh.positions.T.copy()
    errors = []
    for step in refiner.steps:
        columns = step.apply_columns(columns)
        errors.append(np.abs(columns[:, :mesh.n_vertices].T - limit).max())
    assert errors[-1] < 1e-4
    assert all(later < earlier * 0.5 for earlier, later in zip(errors[2::2], errors[4::2]))


CREASED_LIMIT = {
    "dart": lambda: (bipyramid(6), {(0, 6): 1.0}),
    "semi-sharp": lambda: (triangulate(meshes.cube()), {(0, 1): 0.5, (1, 3): 0.5, (0, 2): 0.3}),
    "boundary": lambda: (triangulate(meshes.open_grid(3, 3)), {}),
}


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("case", list(CREASED_LIMIT))
def test_creased_limit_is_where_deep_subdivision_goes(case, boundary):
    """Darts, semi-sharp creases and boundaries (local refinement where the masks
    are not exact): the whole mesh refined 5, 7 and 9 times approaches our limit
    geometrically (a wrong limit would leave a floor), and a deeper local
    refinement does not move it."""
    mesh, creases = CREASED_LIMIT[case]()
    mesh = schemes.PolyMesh.from_faces(mesh.positions, mesh.faces(), edge_creases=creases)
    ours = schemes.subdivide(mesh, "sqrt3", 1, boundary=boundary, limit=True)
    refiner = schemes.Refiner(mesh, "sqrt3", 9, boundary=boundary)
    columns = mesh.positions.T.copy()
    errors = []
    for step in refiner.steps:
        columns = step.apply_columns(columns)
        errors.append(np.abs(columns[:, :ours.n_vertices].T - ours.positions).max())
    assert errors[8] < 1e-3
    assert errors[8] < 0.4 * errors[6] < 0.16 * errors[4]
    one = schemes.Refiner(mesh, "sqrt3", 1, boundary=boundary)
    deeper = sqrt3.local_limit(one.level, one.scheme, boundary, {}, depth=2 * sqrt3.LIMIT_DEPTH)
    assert np.allclose(deeper.apply(one.evaluate(mesh.positions)), ours.positions,
                       atol=1e-12, rtol=0)


@pytest.mark.parametrize("name", ["torus", "open_grid", "mixed_open"])
def test_limit_is_the_same_from_every_level(name):
    mesh = creased(triangulate(meshes.ALL[name]()), seed=2)
    for boundary in ("edge_only", "edge_and_corner"):
        limits = [schemes.subdivide(mesh, "sqrt3", levels, boundary=boundary, limit=True)
                  .positions[:mesh.n_vertices] for levels in (1, 2, 3)]
        assert np.allclose(limits[0], limits[1], atol=1e-12, rtol=0)
        assert np.allclose(limits[1], limits[2], atol=1e-12, rtol=0)


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("name", ["mixed_open", "cube"])
def test_local_limit_equals_refining_the_whole_mesh(name, boundary):
    """local_limit after d steps equals the masks after refining the whole mesh
    d steps: exactness where it stops early, and a faithful neighbourhood.  The
    faces of the tracked vertices alone (rings = 0, what local_limit.py keeps) are
    not enough for √3."""
    mesh = creased(triangulate(meshes.ALL[name]()), seed=5)
    mesh.edge_creases[:3] = [1.0, 0.6, 0.5]
    scheme = get_scheme("sqrt3")
    for levels in (0, 1):
        base = schemes.Refiner(mesh, "sqrt3", levels, boundary=boundary)
        deep = schemes.Refiner(mesh, "sqrt3", levels + 6, boundary=boundary)
        whole = scheme.limit_masks(deep.level, boundary, {}).compose(
            compose_levels(deep.steps[levels:])).to_dense()[:base.topology.n_vertices]
        for rings, same in ((sqrt3.LIMIT_RINGS, True), (0, False)):
            local = sqrt3.local_limit(base.level, scheme, boundary, {}, depth=6, rings=rings)
            gap = np.abs(local.to_dense() - whole).max()
            assert (gap < 1e-14) if same else (gap > 1e-3), (rings, gap)


def test_interpolating_limit_is_the_identity():
    mesh = creased(triangulate(meshes.mixed_open()), seed=1)
    a = schemes.subdivide(mesh, "sqrt3_interpolating", 2, limit=True)
    b = schemes.subdivide(mesh, "sqrt3_interpolating", 2)
    assert np.array_equal(a.positions, b.positions)


# ------------------------------------------------------------- invariants
@pytest.mark.parametrize("scheme", SCHEMES)
def test_fully_creased_cube_stays_the_cube_with_limit(scheme):
    cube = triangulate(meshes.cube())
    original = {tuple(sorted(e)) for e in meshes.cube().edges.tolist()}
    cube.edge_creases = np.array([float(tuple(sorted(e)) in original)
                                  for e in cube.edges.tolist()])
    for levels in (1, 4):
        result = schemes.subdivide(cube, scheme, levels, limit=True)
        assert np.allclose(np.abs(result.positions).max(axis=1), 1.0, atol=1e-12)
        assert np.allclose(result.positions.min(0), -1) and np.allclose(result.positions.max(0), 1)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_flat_grid_stays_flat_with_creases(scheme):
    grid = creased(triangulate(meshes.open_grid(5, 4, bump=0.0)), seed=4)
    for boundary in ("edge_only", "edge_and_corner"):
        result = schemes.subdivide(grid, scheme, 4, boundary=boundary,
                                   limit=scheme == "sqrt3")
        assert np.abs(result.positions[:, 2]).max() < 1e-12


@pytest.mark.parametrize("limit", [False, True])
@pytest.mark.parametrize("scheme", SCHEMES)
def test_tubes_sharing_a_boundary_ring_stay_joined(scheme, limit):
    """Two open tubes made from one: their shared ring is a whole boundary loop of
    each, so nothing needs pinning; no crack at any level."""
    whole = tube(5, seed=3)
    halves = []
    for rows in ((0, 3), (2, 5)):
        keep = [f for f in whole.faces() if all(rows[0] <= v // 8 < rows[1] for v in f)]
        used = sorted({v for f in keep for v in f})
        remap = {v: i for i, v in enumerate(used)}
        halves.append(schemes.PolyMesh.from_faces(whole.positions[used],
                                                  [[remap[v] for v in f] for f in keep]))
    for levels in (1, 2, 4):
        rings = []
        for half, start in zip(halves, (16, 0)):        # the ring z = 2 in each half
            result = schemes.subdivide(half, scheme, levels, limit=limit and scheme == "sqrt3")
            loop = boundary_loop(result, start)
            assert len(loop) == 8 * 3 ** (levels // 2)
            rings.append(np.round(result.positions[loop], 12))
        assert sorted(map(tuple, rings[0])) == sorted(map(tuple, rings[1]))


def test_keep_corners_pins_the_grid_corners_at_every_level():
    mesh = triangulate(meshes.open_grid(4, 3))
    topology = Topology.of_mesh(mesh)
    corners = np.flatnonzero((topology.vertex_face_count == 1) & (topology.vertex_edge_count == 2))
    assert len(corners) >= 2
    for levels in (1, 2, 3, 4):
        result = schemes.subdivide(mesh, "sqrt3", levels, boundary="edge_and_corner",
                                   limit=True)
        assert np.array_equal(result.positions[corners], mesh.positions[corners])
        assert np.allclose(result.vertex_creases[corners], 1.0)


# -------------------------------------------------------------- attributes
@pytest.mark.parametrize("scheme", SCHEMES)
def test_uvs_are_carried_linearly_without_tearing(scheme):
    mesh = triangulate(meshes.open_grid(4, 3, bump=0.0))
    mesh.uv_maps["UVMap"] = mesh.positions[mesh.corner_verts, :2] * [0.25, 1 / 3]
    for levels in (1, 2, 3):
        result = schemes.subdivide(mesh, scheme, levels)
        uv = result.uv_maps["UVMap"]
        per_vertex = np.zeros((result.n_vertices, 2))
        per_vertex[result.corner_verts] = uv
        assert np.allclose(uv, per_vertex[result.corner_verts], atol=1e-15)   # continuous
        assert np.allclose(per_vertex[:mesh.n_vertices],
                           mesh.positions[:, :2] * [0.25, 1 / 3])             # old: kept
    centroids = schemes.subdivide(mesh, "sqrt3", 1)
    uv = np.zeros((centroids.n_vertices, 2))
    uv[centroids.corner_verts] = centroids.uv_maps["UVMap"]
    new = np.arange(mesh.n_vertices, centroids.n_vertices)
    assert np.allclose(uv[new], centroids.positions[new, :2] * [0.25, 1 / 3])


def test_uv_seams_at_old_vertices_stay_seams():
    mesh = triangulate(meshes.open_grid(4, 3, bump=0.0))
    centroid_x = np.repeat(mesh.positions[mesh.corner_verts, 0].reshape(-1, 3).mean(1), 3)
    uv = mesh.positions[mesh.corner_verts, :2].copy()
    uv[centroid_x > 2] += 10.0                        # a second island right of x = 2
    mesh.uv_maps["UVMap"] = uv
    result = schemes.subdivide(mesh, "sqrt3", 2)
    seam = np.flatnonzero(np.isclose(mesh.positions[:, 0], 2))
    for v in seam:
        values = {tuple(np.round(t, 9)) for t in
                  result.uv_maps["UVMap"][result.corner_verts == v]}
        assert len(values) == 2


def test_face_and_point_attributes_follow_their_origin():
    mesh = triangulate(meshes.mixed_open())
    mesh.face_attributes["material_index"] = np.arange(mesh.n_faces) % 3
    mesh.point_attributes["height"] = mesh.positions[:, 2].copy()
    mesh.point_attributes["id"] = np.arange(mesh.n_vertices)
    boundary = Topology.of_mesh(mesh).boundary_edges
    mesh.edge_attributes["seam"] = boundary | (np.arange(mesh.n_edges) == np.argmin(boundary))
    one = schemes.subdivide(mesh, "sqrt3", 1)
    assert np.array_equal(one.face_attributes["material_index"],
                          np.repeat(mesh.face_attributes["material_index"], 3))
    two = schemes.subdivide(mesh, "sqrt3", 2)
    assert np.array_equal(two.face_attributes["material_index"],
                          np.repeat(mesh.face_attributes["material_index"], 9))
    assert np.allclose(two.point_attributes["height"], two.positions[:, 2])
    assert np.array_equal(two.point_attributes["id"][:mesh.n_vertices],
                          np.arange(mesh.n_vertices))
    for result, pieces in ((one, 1), (two, 3)):         # boundary edges kept, then trisected
        seam = result.edge_attributes["seam"]
        assert seam.sum() == pieces * boundary.sum()
        assert np.array_equal(seam, Topology.of_mesh(result).boundary_edges)


def test_options_and_input_checks():
    cube = meshes.cube()
    with pytest.raises(schemes.OptionError, match="has no option 'beta'"):
        schemes.subdivide(cube, "sqrt3", 1, beta="loop")
    with pytest.raises(schemes.TopologyError, match="face 0 has 4 corners"):
        schemes.subdivide(cube, "sqrt3_interpolating", 1, triangulate=False)
    assert schemes.subdivide(cube, "sqrt3", 2).n_faces == 12 * 9
    with pytest.raises(schemes.OptionError, match="no limit tangent masks"):
        schemes.subdivide(triangulate(cube), "sqrt3", 1, limit_normals=True)
