"""Modified butterfly (schemes/catalog/butterfly.py) against references we did not write.

- MeshLab (pymeshlab ``meshing_surface_subdivision_butterfly``, VCG's plain
  8-point ``MidPointButterfly``): on all-regular closed meshes and on edges whose
  two ends are regular interior vertices; with ``variant="classic"`` on closed
  meshes of any valence.
- Analytic facts (subdivision-rules.md §9): cubic precision on the regular
  three-direction lattice for any tension, interpolation, affine invariance,
  the designed spectrum 1, 1/2, 1/2, 1/4, 1/4, 0... of the extraordinary stencils.
- The triangle-scheme invariants: closed stays closed, Euler characteristic,
  faces x 4, flat stays flat, a fully creased cube stays that cube, a shared
  boundary polyline stays shared, fractional creases blend.
- A plain per-edge port of the rules (dictionary half-edges, one Python loop
  per edge) for whole meshes with boundaries and creases, which checks the
  vectorised gathering of the module.
"""

import math

import numpy as np
import pytest

import meshes
import schemes
from schemes.rules import sharpness as sh
from schemes.catalog.butterfly import extraordinary_weights
from schemes.refinement.triangulate import triangulate



# ------------------------------------------------------------------- meshes
def lattice(nx=10, ny=10, h=0.3, origin=(-1.5, -1.2)):
    """Open planar grid of (nx x ny) quads, each split along the same diagonal:
    an affine image of the three-direction lattice, every interior vertex valence 6."""
    i, j = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="ij")
    positions = np.stack([origin[0] + h * i, origin[1] + h * j, 0 * i], -1)
    positions = positions.reshape(-1, 3).astype(float)
    qi, qj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    a = qi * (ny + 1) + qj
    b, c, d = a + ny + 1, a + ny + 2, a + 1
    faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                            np.stack([a, c, d], -1).reshape(-1, 3)])
    return schemes.PolyMesh.from_faces(positions, faces)


def regular_torus(nu=14, nv=10, major=1.0, minor=0.4, jitter=0.0, seed=0, flips=0):
    """Closed torus grid with every quad split along the same diagonal: all valence 6.
    ``flips`` quads (chosen at random) take the other diagonal instead, which
    makes vertices of valence 5 and 7 (up to 8)."""
    rng = np.random.default_rng(seed)
    u = np.arange(nu) * 2 * np.pi / nu
    v = np.arange(nv) * 2 * np.pi / nv
    uu, vv = np.meshgrid(u, v, indexing="ij")
    ring = major + minor * np.cos(vv)
    positions = np.stack([ring * np.cos(uu), ring * np.sin(uu), minor * np.sin(vv)],
                         -1).reshape(-1, 3)
    positions = positions + jitter * rng.standard_normal(positions.shape)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = (i * nv + j).reshape(-1)
    b = (((i + 1) % nu) * nv + j).reshape(-1)
    c = (((i + 1) % nu) * nv + (j + 1) % nv).reshape(-1)
    d = (i * nv + (j + 1) % nv).reshape(-1)
    flip = np.zeros(len(a), dtype=bool)
    flip[rng.choice(len(a), flips, replace=False)] = True
    faces = np.concatenate([
        np.where(flip[:, None], np.stack([a, b, d], -1), np.stack([a, b, c], -1)),
        np.where(flip[:, None], np.stack([b, c, d], -1), np.stack([a, c, d], -1))])
    return schemes.PolyMesh.from_faces(positions, faces)


def triangulated(name):
    return triangulate(meshes.ALL[name]())


def meshlab_butterfly(mesh, levels=1):
    pymeshlab = pytest.importorskip("pymeshlab")
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(mesh.positions, np.array(mesh.faces())))
    ms.meshing_surface_subdivision_butterfly(
        iterations=levels, threshold=pymeshlab.PercentageValue(1e-9))
    return ms.current_mesh().vertex_matrix()


def nearest(reference, points):
    """Distance from each point to the nearest reference point, and its index."""
    spatial = pytest.importorskip("scipy.spatial")
    return spatial.cKDTree(reference).query(points)


def euler(mesh):
    return mesh.n_vertices - mesh.n_edges + mesh.n_faces


def boundary_vertices(topology):
    on = np.zeros(topology.n_vertices, dtype=bool)
    on[topology.edges[topology.boundary_edges].reshape(-1)] = True
    return on


def regular_interior(topology):
    return ~boundary_vertices(topology) & (topology.vertex_edge_count == 6)


# ------------------------------------------------------------------ MeshLab
@pytest.mark.parametrize("levels", [1, 2])
def test_all_regular_torus_matches_meshlab_everywhere(levels):
    """Every vertex valence 6 and no boundary: every edge uses the regular
    8-point rule, which is all MeshLab does.  The whole results coincide."""
    mesh = regular_torus(jitter=0.03)
    assert (schemes.Topology.of_mesh(mesh).vertex_edge_count == 6).all()
    ours = schemes.subdivide(mesh, "butterfly", levels)
    theirs = meshlab_butterfly(mesh, levels)
    assert len(theirs) == ours.n_vertices
    distance, index = nearest(theirs, ours.positions)
    assert distance.max() < 1e-12
    assert len(np.unique(index)) == len(theirs)          # a one-to-one match


MIXED = {"suzanne": lambda: triangulated("suzanne"),
         "torus with flips": lambda: regular_torus(jitter=0.03, seed=1, flips=25)}


@pytest.mark.parametrize("name", list(MIXED))
def test_edges_between_regular_interior_vertices_match_meshlab(name):
    """Mixed meshes (valences 3..8, Suzanne with boundaries): only edges whose two
    ends are regular interior vertices use the regular rule in both
    implementations; there the points coincide."""
    mesh = MIXED[name]()
    topology = schemes.Topology.of_mesh(mesh)
    regular = regular_interior(topology)
    assert (~regular).sum() > 20
    rr = regular[topology.edges[:, 0]] & regular[topology.edges[:, 1]]
    assert rr.sum() > 100
    ours = schemes.subdivide(mesh, "butterfly", 1).positions[mesh.n_vertices:]
    theirs = meshlab_butterfly(mesh)
    distance, _ = nearest(theirs, ours[rr])
    assert distance.max() < 1e-12
    # elsewhere the modified rules differ from MeshLab's plain 8-point rule
    distance, _ = nearest(theirs, ours[~rr])
    assert distance.max() > 1e-3


@pytest.mark.parametrize("name", ["cube", "mixed_closed", "torus with flips"])
def test_classic_variant_matches_meshlab_on_closed_meshes(name):
    """variant="classic" is the 8-point rule on every interior edge, as MeshLab."""
    mesh = MIXED[name]() if name in MIXED else triangulated(name)
    ours = schemes.subdivide(mesh, "butterfly", 1, variant="classic")
    distance, index = nearest(meshlab_butterfly(mesh), ours.positions)
    assert distance.max() < 1e-12
    assert len(np.unique(index)) == ours.n_vertices


def test_meshlab_disagrees_next_to_boundaries_and_loses_linear_precision():
    """Why MeshLab is no reference next to a boundary.

    VCG's ``MidPointButterfly`` finds a wing tip by FlipF across the wing edge;
    on a border edge FlipF does nothing, so the "wing tip" becomes the third
    vertex of the edge's own triangle (checked: it matches MeshLab on all 84 such
    edges of Suzanne).  That point is not the lattice point across the border,
    so MeshLab's interior edge points next to a boundary of a flat regular
    lattice are not the edge midpoints: linear functions are not reproduced.
    OpenMesh (and we) reflect the missing wing, c = P + Q - R, which is the
    lattice point, so linear precision holds there (for both variants).
    (Boundary edges at the grid's corners are left out: there the 4-point rule
    follows the boundary around the corner.)"""
    mesh = lattice(6, 5)
    topology = schemes.Topology.of_mesh(mesh)
    on_boundary = boundary_vertices(topology)
    e = topology.edges
    touching = ~topology.boundary_edges & (on_boundary[e[:, 0]] | on_boundary[e[:, 1]])
    midpoints = 0.5 * (mesh.positions[e[:, 0]] + mesh.positions[e[:, 1]])
    interior = ~topology.boundary_edges
    assert touching.sum() > 20
    for variant in ("modified", "classic"):
        ours = schemes.subdivide(mesh, "butterfly", 1, variant=variant)
        new = ours.positions[mesh.n_vertices:]
        assert np.abs(new[interior] - midpoints[interior]).max() < 1e-14
    distance, _ = nearest(meshlab_butterfly(mesh), midpoints[touching])
    assert distance.min() > 1e-3


# -------------------------------------------------------- analytic facts
def random_cubic(seed):
    coefficients = np.random.default_rng(seed).uniform(-1, 1, (4, 4))

    def p(x, y):
        return sum(coefficients[i, j] * x ** i * y ** j
                   for i in range(4) for j in range(4 - i))
    return p


@pytest.mark.parametrize("tension", [0.0, 0.04, -1.0 / 16.0, 0.1])
@pytest.mark.parametrize("seed", [0, 1])
def test_regular_rule_reproduces_cubics(tension, seed):
    """§5.1/§9.2: on the regular lattice the ten-point rule reproduces cubic
    polynomials for any tension w (d on the edge line).  Checked at every new
    point whose edge joins two regular interior vertices (its whole stencil is
    then interior), and along the straight parts of the boundary, where the
    4-point rule reproduces the cubic restricted to the boundary line."""
    p = random_cubic(seed)
    mesh = lattice()
    mesh.positions[:, 2] = p(mesh.positions[:, 0], mesh.positions[:, 1])
    topology = schemes.Topology.of_mesh(mesh)
    e = topology.edges
    regular = regular_interior(topology)
    out = schemes.subdivide(mesh, "butterfly", 1, tension=tension).positions
    new = out[mesh.n_vertices:]
    midpoints = 0.5 * (mesh.positions[e[:, 0]] + mesh.positions[e[:, 1]])
    rr = regular[e[:, 0]] & regular[e[:, 1]]
    assert rr.sum() > 200
    assert np.abs(new[rr, :2] - midpoints[rr, :2]).max() < 1e-13
    assert np.abs(new[rr, 2] - p(new[rr, 0], new[rr, 1])).max() < 1e-12
    # boundary edges with no grid corner (valence <= 3) at either end: their
    # 4-point stencils lie on one straight boundary line
    corner = topology.vertex_edge_count <= 3
    straight = topology.boundary_edges & ~corner[e[:, 0]] & ~corner[e[:, 1]]
    assert straight.sum() > 20
    assert np.abs(new[straight, 2] - p(new[straight, 0], new[straight, 1])).max() < 1e-12


def test_interpolation_keeps_original_vertices_exactly():
    for name in meshes.ALL:
        mesh = meshes.with_random_creases(triangulated(name), seed=3)
        for levels in (1, 2):
            out = schemes.subdivide(mesh, "butterfly", levels, tension=0.03)
            assert np.array_equal(out.positions[:mesh.n_vertices], mesh.positions)


@pytest.mark.parametrize("variant", ["modified", "classic"])
def test_rows_sum_to_one_and_limit_is_identity(variant):
    mesh = meshes.with_random_creases(triangulated("suzanne"), seed=5)
    refiner = schemes.Refiner(mesh, "butterfly", 2, tension=0.02, variant=variant)
    assert np.allclose(refiner.stencil().row_sums(), 1.0, atol=1e-13)
    limit = schemes.subdivide(mesh, "butterfly", 2, limit=True, variant=variant)
    plain = schemes.subdivide(mesh, "butterfly", 2, variant=variant)
    assert np.array_equal(limit.positions, plain.positions)


@pytest.mark.parametrize("k", range(3, 16))
def test_extraordinary_stencils_have_the_designed_spectrum(k):
    """ZSS designed the valence-K stencils so that the ring's Fourier modes scale
    by 1/2 (m = 1, K - 1), 1/4 (m = 2, K - 2) and 0 otherwise, the centre keeping
    3/4 (rows sum to 1) (§9.3)."""
    w = extraordinary_weights(k)
    assert abs(w.sum() - 0.25) < 1e-15
    j = np.arange(k)
    for m in range(k):
        mode = (w * np.cos(2 * np.pi * j * m / k)).sum()
        expected = {1: 0.5, k - 1: 0.5}.get(m, 0.25 if m in (2, k - 2) else 0.0)
        if m == 0:
            expected = 0.25
        assert abs(mode - expected) < 1e-14, (k, m)


# -------------------------------------------------------------- invariants
@pytest.mark.parametrize("name", list(meshes.ALL))
def test_topology_invariants(name):
    mesh = triangulated(name)
    closed = not schemes.Topology.of_mesh(mesh).boundary_edges.any()
    for levels in (1, 2):
        out = schemes.subdivide(mesh, "butterfly", levels)
        topology = schemes.Topology.of_mesh(out)          # full manifold checks
        assert out.n_faces == mesh.n_faces * 4 ** levels
        assert euler(out) == euler(mesh)
        assert (not topology.boundary_edges.any()) == closed


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
def test_flat_mesh_stays_flat(boundary):
    """Any plane, any in-plane jitter, creases included: affine weights keep it."""
    rng = np.random.default_rng(2)
    mesh = triangulated("mixed_open")
    mesh = meshes.with_random_creases(mesh, seed=1)
    normal = np.array([0.3, -0.5, 0.8])
    xy = mesh.positions[:, :2] + 0.05 * rng.standard_normal((mesh.n_vertices, 2))
    mesh.positions = np.column_stack([xy, (1.0 - xy @ normal[:2]) / normal[2]])
    for tension in (0.0, 0.05):
        out = schemes.subdivide(mesh, "butterfly", 3, boundary=boundary, tension=tension)
        assert np.abs(out.positions @ normal - 1.0).max() < 1e-12


@pytest.mark.parametrize("tension", [0.0, 0.06])
@pytest.mark.parametrize("levels", [1, 2, 3])
def test_fully_creased_cube_stays_the_cube(levels, tension):
    """Every cube edge at crease 1 (the triangulation's diagonals are smooth):
    each face is a crease sector, so every new point stays on its face."""
    cube = meshes.cube()
    cube.edge_creases[:] = 1.0
    out = schemes.subdivide(cube, "butterfly", levels, tension=tension).positions
    assert np.abs(np.abs(out).max(axis=1) - 1.0).max() < 1e-12
    assert np.array_equal(out.min(axis=0), cube.positions.min(axis=0))
    assert np.array_equal(out.max(axis=0), cube.positions.max(axis=0))
    # and the points spread over the faces (not all kept on the edges)
    inside = (np.abs(out) < 1 - 1e-9).sum(axis=1) == 2
    assert inside.sum() >= 6 * 4 ** (levels - 1)


def piece(mesh, faces):
    """The sub-mesh of some faces, with compact vertex numbering."""
    faces = np.asarray(faces)
    used, local = np.unique(faces, return_inverse=True)
    return schemes.PolyMesh.from_faces(mesh.positions[used], local.reshape(faces.shape)), used


def shared_points(out, select):
    topology = schemes.Topology.of_mesh(out)
    points = out.positions[boundary_vertices(topology)]
    return points[select(points)]


def assert_same_points(a, b):
    assert len(a) == len(b) > 0
    distance, index = nearest(a, b)
    assert distance.max() < 1e-12
    assert len(np.unique(index)) == len(a)


@pytest.mark.parametrize("levels", [1, 2])
def test_shared_boundary_polyline_stays_shared(levels):
    """Boundary edge points depend only on boundary vertices.

    A bumpy grid cut into an inner block and the ring around it: the two pieces
    share a closed boundary loop, whose points coincide after subdivision."""
    grid = meshes.open_grid(8, 8, bump=0.4, seed=4)
    faces = np.array(triangulate(grid).faces())
    centre = grid.positions[faces].mean(axis=1)
    inner = (np.abs(centre[:, 0] - 4) < 2) & (np.abs(centre[:, 1] - 4) < 2)
    inside, outside = (schemes.subdivide(piece(grid, faces[f])[0], "butterfly", levels)
                       for f in (inner, ~inner))
    loop = inside.positions[boundary_vertices(schemes.Topology.of_mesh(inside))]
    assert len(loop) == 16 * 2 ** levels                 # the whole shared loop
    ring = outside.positions[boundary_vertices(schemes.Topology.of_mesh(outside))]
    distance, _ = nearest(ring, loop)
    assert distance.max() < 1e-12


def test_shared_open_polyline_stays_shared_when_its_ends_are_marked():
    """Two halves of a grid share an open polyline.  Inside it the points
    coincide; at its two ends each half continues the 4-point rule around its
    own corner, so the ends are marked with a vertex crease in both halves,
    which makes the rule extrapolate there (module docstring)."""
    grid = meshes.open_grid(8, 6, bump=0.4, seed=7)
    faces = np.array(triangulate(grid).faces())
    left = grid.positions[faces].mean(axis=1)[:, 0] < 4

    def on_line(p):
        return np.abs(p[:, 0] - 4) < 1e-9
    results = []
    for half in (left, ~left):
        mesh, used = piece(grid, faces[half])
        ends = on_line(mesh.positions) & np.isin(mesh.positions[:, 1], (0, 6))
        mesh.vertex_creases = np.where(ends, 1.0, 0.0)
        results.append(shared_points(schemes.subdivide(mesh, "butterfly", 2), on_line))
    assert len(results[0]) == 6 * 4 + 1
    assert_same_points(*results)


# ----------------------------------------------------------------- creases
def loop_edges(mesh, j):
    """The edges of the torus ring of vertices with second index j (a closed loop)."""
    nv = 10
    ring = {i * nv + j for i in range(14)}
    return np.array([e for e, (a, b) in enumerate(mesh.edges) if a in ring and b in ring])


@pytest.mark.parametrize("tension", [0.0, 0.05])
def test_fractional_crease_blends_smooth_and_crease_points(tension):
    """Crease 0 is the smooth surface, crease 1 the 4-point rule along the loop,
    and sharpness 0.5 (crease sqrt(0.05)) lies exactly halfway at the loop's
    own edge points (§1.6)."""
    mesh = regular_torus(jitter=0.05, seed=3)
    loop = loop_edges(mesh, 2)
    assert len(loop) == 14
    out = {}
    for crease in (0.0, math.sqrt(0.05), 1.0):
        m = mesh.copy()
        m.edge_creases[loop] = crease
        out[crease] = schemes.subdivide(m, "butterfly", 1, tension=tension).positions
    rows = mesh.n_vertices + loop
    smooth, half, sharp = (out[c][rows] for c in (0.0, math.sqrt(0.05), 1.0))
    assert np.abs(half - 0.5 * (smooth + sharp)).max() < 1e-14
    assert np.abs(sharp - smooth).max() > 1e-3
    # crease 1: the 4-point rule along the loop, from the loop's own vertices
    e = mesh.edges[loop]
    ring = {}
    for a, b in e:
        ring.setdefault(a, []).append(b)
        ring.setdefault(b, []).append(a)
    p = mesh.positions
    expected = [9 / 16 * (p[a] + p[b])
                - 1 / 16 * (p[[x for x in ring[a] if x != b][0]]
                            + p[[x for x in ring[b] if x != a][0]]) for a, b in e]
    assert np.abs(sharp - np.array(expected)).max() < 1e-14
    # away from the loop nothing changes at sharpness 0.5
    others = np.setdiff1d(np.arange(mesh.n_vertices, len(out[0.0])), rows)
    assert np.array_equal(out[math.sqrt(0.05)][others], out[0.0][others])


def test_semi_sharp_crease_decays_over_levels():
    """Crease 0.5 is sharpness 2.5: two sharp levels, then halfway, then smooth;
    refining in steps equals refining at once (the result carries its creases)."""
    mesh = regular_torus(jitter=0.05, seed=3)
    mesh.edge_creases[loop_edges(mesh, 2)] = 0.5
    once = schemes.subdivide(mesh, "butterfly", 3)
    stepped = mesh
    for _ in range(3):
        stepped = schemes.subdivide(stepped, "butterfly", 1)
    assert np.abs(once.positions - stepped.positions).max() < 1e-13


def test_sharp_crease_through_a_smooth_region_is_a_4_point_curve():
    """A sharp crease loop behaves as a boundary for its own edges: the same
    points as the 4-point curve on its vertices alone, whatever the surface."""
    mesh = regular_torus(jitter=0.05, seed=8)
    loop = loop_edges(mesh, 5)
    mesh.edge_creases[loop] = 1.0
    a = schemes.subdivide(mesh, "butterfly", 1).positions[mesh.n_vertices + loop]
    moved = mesh.copy()
    off_loop = np.setdiff1d(np.arange(mesh.n_vertices), mesh.edges[loop].ravel())
    moved.positions[off_loop] += 0.3
    b = schemes.subdivide(moved, "butterfly", 1).positions[mesh.n_vertices + loop]
    assert np.abs(a - b).max() < 1e-14


# ------------------------------------------------------ a plain per-edge port
def reference_butterfly(mesh, tension=0.0, variant="modified", boundary="edge_only"):
    """Level-1 positions from the rules in the module docstring, one Python loop
    per edge over dictionary half-edges (independent of the corner arrays)."""
    p = mesh.positions
    topology = schemes.Topology.of_mesh(mesh)
    edge_s, vertex_s = sh.blender_base_sharpness(topology, mesh.edge_creases,
                                                 mesh.vertex_creases)
    edge_s, vertex_s = sh.effective_sharpness(topology, edge_s, vertex_s, boundary)
    s_of = {frozenset(map(int, e)): s for e, s in zip(mesh.edges, edge_s)}
    third = {}
    for f in mesh.faces():
        for k in range(3):
            third[(f[k], f[(k + 1) % 3])] = f[(k + 2) % 3]
    neighbours = {}
    for a, b in mesh.edges:
        neighbours.setdefault(int(a), []).append(int(b))
        neighbours.setdefault(int(b), []).append(int(a))

    def sharp(a, b):
        return s_of[frozenset((a, b))] >= 1

    def kind(v):
        if sum(sharp(v, x) for x in neighbours[v]) >= 2:
            return "B"
        return "R" if len(neighbours[v]) == 6 else "X"

    def wing(x, y, z):       # across edge x-y of triangle (x, y, z)
        if (y, x) in third and not sharp(x, y):
            return p[third[(y, x)]]
        return p[x] + p[y] - p[z]

    def beyond_line(a, b):   # d beyond a on the line b-a
        if kind(a) != "R":
            return 2 * p[a] - p[b]
        x = b
        for _ in range(3):
            x = third[(a, x)]
        return p[x]

    def ten_point(a, b):
        w = tension
        b0, b1 = third[(a, b)], third[(b, a)]
        wings = wing(b, b0, a) + wing(b0, a, b) + wing(a, b1, b) + wing(b1, b, a)
        return ((0.5 - w) * (p[a] + p[b]) + (0.125 + 2 * w) * (p[b0] + p[b1])
                - (1 / 16 + w) * wings + w * (beyond_line(a, b) + beyond_line(b, a)))

    def extraordinary(a, b):
        k = len(neighbours[a])
        w = extraordinary_weights(k)
        point, x = (1 - w.sum()) * p[a], b
        for j in range(k):
            point = point + w[j] * p[x]
            x = third[(a, x)]
        return point

    def four_point(a, b, own_sharp):
        def beyond(a, b):
            chain = [x for x in neighbours[a] if x != b
                     and (sharp(a, x) if own_sharp else s_of[frozenset((a, x))] > 0)]
            tau = min(max(vertex_s[a], 0.0), 1.0) if len(chain) == 1 else 1.0
            far = p[chain[0]] if len(chain) == 1 else 0.0
            return (1 - tau) * far + tau * (2 * p[a] - p[b])
        return 9 / 16 * (p[a] + p[b]) - 1 / 16 * (beyond(a, b) + beyond(b, a))

    new = []
    for a, b in map(tuple, mesh.edges.tolist()):
        s = min(max(s_of[frozenset((a, b))], 0.0), 1.0)
        point = s * four_point(a, b, sharp(a, b)) if s > 0 else 0.0
        if s < 1:
            ka, kb = kind(a), kind(b)
            if variant == "classic" or "X" not in (ka, kb):
                smooth = ten_point(a, b) if (a, b) in third else ten_point(b, a)
            else:
                ends = [extraordinary(x, y) for x, y, kx in ((a, b, ka), (b, a, kb))
                        if kx == "X"]
                smooth = sum(ends) / len(ends)
            point = point + (1 - s) * smooth
        new.append(point)
    return np.concatenate([p, np.array(new)])


CREASED = {
    "suzanne": lambda: triangulated("suzanne"),
    "suzanne creased": lambda: meshes.with_random_creases(triangulated("suzanne"), 11),
    "mixed_open creased": lambda: meshes.with_random_creases(triangulated("mixed_open"), 2),
    "cube creased": lambda: meshes.with_random_creases(triangulated("cube"), 4, 0.5),
    "torus creased": lambda: meshes.with_random_creases(regular_torus(jitter=0.05), 6),
    "open grid creased": lambda: meshes.with_random_creases(triangulated("open_grid"), 9),
}


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("variant, tension", [("modified", 0.0), ("modified", 0.05),
                                              ("classic", 0.0), ("classic", -0.03)])
@pytest.mark.parametrize("case", list(CREASED))
def test_vectorised_masks_equal_a_plain_per_edge_port(case, variant, tension, boundary):
    mesh = CREASED[case]()
    ours = schemes.subdivide(mesh, "butterfly", 1, boundary=boundary, tension=tension,
                             variant=variant)
    expected = reference_butterfly(mesh, tension, variant, boundary)
    assert np.abs(ours.positions - expected).max() < 1e-13


def test_modified_port_agrees_with_meshlab_where_both_are_regular():
    """The port itself is anchored: on the all-regular torus it is MeshLab."""
    mesh = regular_torus(jitter=0.03)
    distance, _ = nearest(meshlab_butterfly(mesh), reference_butterfly(mesh))
    assert distance.max() < 1e-12


# ------------------------------------------------------- options and input
def test_quads_are_refused_without_triangulation():
    with pytest.raises(schemes.TopologyError, match=r"face 0 has 4 corners; butterfly"):
        schemes.subdivide(meshes.cube(), "butterfly", 1, triangulate=False)
    out = schemes.subdivide(meshes.cube(), "butterfly", 1)   # triangulated by default
    assert out.n_faces == 12 * 4


@pytest.mark.parametrize("options, message", [
    ({"tension": 0.5}, "tension must be in"),
    ({"tension": "high"}, "tension must be a number"),
    ({"tension": float("nan")}, "tension must be a number"),
    ({"tension": True}, "tension must be a number"),
    ({"variant": "loop"}, "variant must be one of"),
    ({"beta": "loop"}, "butterfly has no option 'beta'"),
])
def test_bad_options_are_refused(options, message):
    with pytest.raises(schemes.OptionError, match=message):
        schemes.subdivide(triangulated("cube"), "butterfly", 1, **options)


def test_registered_and_has_no_tangent_masks():
    assert "butterfly" in schemes.SCHEMES
    refiner = schemes.Refiner(triangulated("cube"), "butterfly", 1)
    with pytest.raises(schemes.OptionError, match="no limit tangent masks"):
        refiner.limit_normals()
