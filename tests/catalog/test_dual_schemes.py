"""Doo-Sabin and Mid-Edge: invariants, the biquadratic B-spline, Chaikin
boundaries and creases, pymeshlab's Doo-Sabin filter, the four-direction box spline.

References (../shared/reference/subdivision-rules.md §4, §8, §9):
- On a regular grid Doo-Sabin is knot insertion of the biquadratic B-spline (§9.1);
  checked against scipy's B-spline evaluation of the original control grid.
- A boundary polygon (or a crease polyline at crease 1.0) refines as Chaikin's
  ¼[1, 3, 3, 1] (§8.2): exactly once per Doo-Sabin step, once per two Mid-Edge steps.
- pymeshlab's ``meshing_surface_subdivision_doo_sabin`` (looked up with
  ``dir(pymeshlab.MeshSet)``; its one parameter is ``iterations``) has Doo-Sabin's
  connectivity but places each new point at (vertex + face centroid)/2, which
  equals Doo-Sabin's weights (2/3, 1/6, 1/6) on triangles only, and it runs one
  level whatever ``iterations`` says (both checked below).  It also never returns
  on some inputs (Suzanne, a triangulated 6 x 5 torus), so only meshes it
  handles are used here.
- Mid-Edge on a regular quad grid: each step turns the grid by 45 degrees and
  shrinks it by 1/sqrt(2); two steps are the refinement of the four-direction
  (Zwart-Powell) box spline, (1/4, 1/2, 1/4) over the three vertices of a quad at
  one corner (§8.1, §9.1).
"""

import numpy as np
import pytest

import meshes
import schemes
from schemes.catalog.doo_sabin import catmull_clark_weights, doo_sabin_weights
from schemes.catalog import get_scheme
from schemes.refinement.triangulate import triangulate



def need(module):
    """pymeshlab and scipy are only needed by the tests that compare with them, so
    the rest also runs where they are missing (the numpy 2 compatibility venvs)."""
    return pytest.importorskip(module)


def nearest(points, queries):
    """(distance, index) of the nearest of ``points`` to each query (small sets)."""
    points, queries = np.asarray(points, float), np.asarray(queries, float)
    distance, index = np.empty(len(queries)), np.empty(len(queries), dtype=np.int64)
    for start in range(0, len(queries), 256):
        d = np.linalg.norm(queries[start:start + 256, None, :] - points[None], axis=2)
        index[start:start + 256] = d.argmin(axis=1)
        distance[start:start + 256] = d.min(axis=1)
    return distance, index

DUAL = ["doo_sabin", "mid_edge"]
CLOSED = ["cube", "torus", "mixed_closed"]
OPEN = ["open_grid", "mixed_open"]
# levels over which each scheme refines a crease or boundary curve by one Chaikin step
CHAIKIN_STEP = {"doo_sabin": 1, "mid_edge": 2}


def euler(mesh):
    return mesh.n_vertices - mesh.n_edges + mesh.n_faces


def with_creases(mesh, edge_creases=None, vertex_creases=None):
    out = mesh.copy()
    if edge_creases is not None:
        out.edge_creases = np.broadcast_to(np.asarray(edge_creases, float),
                                           (mesh.n_edges,)).copy()
    if vertex_creases is not None:
        out.vertex_creases = np.asarray(vertex_creases, float).copy()
    return out


def predicted(mesh, scheme, levels, boundary):
    """The scheme's own prediction, the way the Refiner asks for it (check_input
    first), for the boundary mode of the call."""
    rules = get_scheme(scheme)
    options = rules.check_options({})
    topology = schemes.Topology.of_mesh(mesh)
    rules.check_input(mesh, topology, options)
    return rules.predict_faces(topology, levels, options, boundary=boundary)


def boundary_loops(mesh):
    """The boundary polygons of a mesh, each as an (k, 3) array in face order."""
    topology = schemes.Topology.of_mesh(mesh)
    edges = np.flatnonzero(topology.boundary_edges)
    corner = topology.edge_corners[edges, 0]
    start = mesh.corner_verts[corner]
    end = mesh.corner_verts[topology.next_corners()[corner]]
    following = dict(zip(start.tolist(), end.tolist()))
    loops, seen = [], set()
    for first in start.tolist():
        if first in seen:
            continue
        loop, v = [first], following[first]
        seen.add(first)
        while v != first:
            loop.append(v)
            seen.add(v)
            v = following[v]
        loops.append(mesh.positions[loop])
    return loops


def crease_loops(mesh, threshold=0.999):
    """Closed polylines of the edges with crease >= threshold (each vertex on two)."""
    pairs = mesh.edges[mesh.edge_creases >= threshold]
    neighbours = {}
    for a, b in pairs.tolist():
        neighbours.setdefault(a, []).append(b)
        neighbours.setdefault(b, []).append(a)
    assert all(len(n) == 2 for n in neighbours.values())
    loops, seen = [], set()
    for first in neighbours:
        if first in seen:
            continue
        loop, prev, v = [first], first, neighbours[first][0]
        seen.add(first)
        while v != first:
            loop.append(v)
            seen.add(v)
            prev, v = v, [w for w in neighbours[v] if w != prev][0]
        loops.append(mesh.positions[loop])
    return loops


def chaikin(polygon, keep=None):
    """One Chaikin step of a closed polygon, ¾/¼ on each edge (§8.2); ``keep`` marks
    vertices that stay (pinned corners), emitted before their outgoing edge."""
    keep = np.zeros(len(polygon), bool) if keep is None else keep
    q = np.roll(polygon, -1, axis=0)
    points, kept = [], []
    for i in range(len(polygon)):
        if keep[i]:
            points.append(polygon[i])
            kept.append(True)
        points += [0.75 * polygon[i] + 0.25 * q[i], 0.25 * polygon[i] + 0.75 * q[i]]
        kept += [False, False]
    return np.array(points), np.array(kept)


def linear_insertion(polygon):
    q = np.roll(polygon, -1, axis=0)
    return np.stack([polygon, 0.5 * (polygon + q)], axis=1).reshape(-1, polygon.shape[1])


def same_cycle(a, b, tolerance=1e-12):
    """Two closed polygons are equal up to the starting vertex and direction."""
    if len(a) != len(b):
        return False
    for candidate in (b, b[::-1]):
        start = int(np.argmin(np.linalg.norm(candidate - a[0], axis=1)))
        rolled = np.roll(candidate, -start, axis=0)
        if np.abs(rolled - a).max() <= tolerance:
            return True
    return False


def flat_grid(nx, ny, z=None, seed=0):
    """Grid control points x = i, y = j and (optionally random) z."""
    grid = meshes.open_grid(nx, ny, bump=0.0)
    positions = grid.positions.copy()
    if z is not None:
        positions[:, 2] = np.random.default_rng(seed).standard_normal(len(positions)) * z
    return schemes.PolyMesh.from_faces(positions, grid.faces())


# ------------------------------------------------------------ registration, options
def test_schemes_are_registered_with_their_options():
    assert "doo_sabin" in schemes.SCHEMES and "mid_edge" in schemes.SCHEMES
    with pytest.raises(schemes.OptionError, match="weights"):
        schemes.subdivide(meshes.cube(), "doo_sabin", 1, weights="loop")
    with pytest.raises(schemes.OptionError, match="option"):
        schemes.subdivide(meshes.cube(), "mid_edge", 1, weights="doo_sabin")


# --------------------------------------------------------------------- invariants
@pytest.mark.parametrize("creased", [False, True], ids=["smooth", "creased"])
@pytest.mark.parametrize("name", CLOSED)
@pytest.mark.parametrize("scheme", DUAL)
def test_closed_stays_closed_keeps_euler_and_predicted_faces(scheme, name, creased):
    mesh = meshes.ALL[name]()
    if creased:
        mesh = meshes.with_random_creases(mesh, seed=4)
    for levels in (1, 2, 3):
        result = schemes.subdivide(mesh, scheme, levels)
        topology = schemes.Topology.of_mesh(result)          # full manifold checks
        assert not topology.boundary_edges.any()
        assert euler(result) == euler(mesh)
        assert np.isfinite(result.positions).all()
        for boundary in ("edge_only", "edge_and_corner"):   # no corners: both exact
            assert predicted(mesh, scheme, levels, boundary) == result.n_faces


@pytest.mark.parametrize("creased", [False, True], ids=["smooth", "creased"])
@pytest.mark.parametrize("name", OPEN + ["suzanne"])
@pytest.mark.parametrize("scheme", DUAL)
def test_open_meshes_keep_euler_and_predicted_faces(scheme, name, creased):
    mesh = meshes.ALL[name]()
    if creased:
        mesh = meshes.with_random_creases(mesh, seed=5)
    for boundary in ("edge_only", "edge_and_corner"):
        for levels in (1, 2, 3) if name != "suzanne" else (1, 2):
            result = schemes.subdivide(mesh, scheme, levels, boundary=boundary)
            schemes.Topology.of_mesh(result)
            assert euler(result) == euler(mesh)
            assert predicted(mesh, scheme, levels, boundary) == result.n_faces
            # what the Refiner checks: it is not told the boundary mode, so it
            # counts corners as pinned, exact for edge_and_corner, an upper
            # bound for edge_only
            default = predicted(mesh, scheme, levels, "edge_and_corner")
            assert default >= result.n_faces
            if name != "suzanne" and boundary == "edge_and_corner":
                with pytest.raises(schemes.BudgetError):
                    schemes.Refiner(mesh, scheme, levels, boundary=boundary,
                                    max_faces=default - 1)
                schemes.Refiner(mesh, scheme, levels, boundary=boundary,
                                max_faces=default)


def cube_with_edge_vertex():
    """A cube whose edge (0, 1) has a vertex in its middle: two pentagons, and an
    interior vertex of two edges and two faces (as a knife cut leaves)."""
    cube = meshes.cube()
    positions = np.vstack([cube.positions, [0.5 * (cube.positions[0] + cube.positions[1])]])
    faces = []
    for face in cube.faces():
        out = []
        for k, v in enumerate(face):
            out.append(v)
            w = face[(k + 1) % len(face)]
            if {v, w} == {0, 1}:
                out.append(8)
        faces.append(out)
    return schemes.PolyMesh.from_faces(positions, faces)


def pillow():
    """Two quads glued along their boundary: four vertices of two faces each."""
    positions = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.5]]
    return schemes.PolyMesh.from_faces(positions, [[0, 1, 2, 3], [3, 2, 1, 0]])


@pytest.mark.parametrize("crease", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("scheme", DUAL)
def test_vertices_of_two_faces(scheme, crease):
    """Their two-point V-face is left out (its two sides are one edge): the result is
    still a closed manifold with the predicted faces and continues on re-subdivision.
    Creased, Blender's rule pins such a vertex (sharpness.blender_base_sharpness)."""
    for mesh in (cube_with_edge_vertex(), pillow()):
        mesh = with_creases(mesh, np.where(np.isin(mesh.edges, [8]).any(axis=1)
                                           | (mesh.n_vertices == 4), crease, 0.0))
        for levels in (1, 2, 3):
            result = schemes.subdivide(mesh, scheme, levels)
            topology = schemes.Topology.of_mesh(result)
            assert not topology.boundary_edges.any() and euler(result) == euler(mesh)
            assert predicted(mesh, scheme, levels, "edge_only") == result.n_faces
        twice = schemes.subdivide(schemes.subdivide(mesh, scheme, 1), scheme, 2)
        assert np.allclose(twice.positions, schemes.subdivide(mesh, scheme, 3).positions)
    smooth = schemes.subdivide(pillow(), scheme, 1)
    assert smooth.n_faces == {"doo_sabin": 6, "mid_edge": 2}[scheme]


@pytest.mark.parametrize("scheme", DUAL)
def test_budget_refuses_before_refining(scheme):
    """From counts alone (Mid-Edge about doubles the faces per step, Doo-Sabin
    quadruples them): no level is refined."""
    with pytest.raises(schemes.BudgetError, match="faces"):
        schemes.subdivide(meshes.torus_grid(100, 100), scheme, 30)
    with pytest.raises(schemes.BudgetError, match="faces"):
        schemes.subdivide(meshes.torus_grid(10, 10), scheme, 4, max_faces=100)


@pytest.mark.parametrize("scheme", DUAL)
def test_one_level_twice_equals_two_levels(scheme):
    for name in ("cube", "mixed_open", "open_grid"):
        mesh = meshes.with_random_creases(meshes.ALL[name](), seed=6)
        for boundary in ("edge_only", "edge_and_corner"):
            for first, second in ((1, 1), (1, 2), (2, 1)):
                once = schemes.subdivide(
                    schemes.subdivide(mesh, scheme, first, boundary=boundary),
                    scheme, second, boundary=boundary)
                deep = schemes.subdivide(mesh, scheme, first + second, boundary=boundary)
                assert once.faces() == deep.faces()
                assert np.allclose(once.positions, deep.positions, atol=1e-12)
                assert np.allclose(once.edge_creases, deep.edge_creases, atol=1e-12)
                assert np.allclose(once.vertex_creases, deep.vertex_creases, atol=1e-12)


@pytest.mark.parametrize("scheme", DUAL)
def test_affine_invariance_and_flat_stays_flat(scheme):
    mesh = meshes.with_random_creases(meshes.mixed_open(), seed=2)
    rng = np.random.default_rng(1)
    a, b = rng.standard_normal((3, 3)), rng.standard_normal(3)
    moved = mesh.copy()
    moved.positions = mesh.positions @ a.T + b
    for boundary in ("edge_only", "edge_and_corner"):
        plain = schemes.subdivide(mesh, scheme, 3, boundary=boundary).positions
        assert np.allclose(schemes.subdivide(moved, scheme, 3, boundary=boundary).positions,
                           plain @ a.T + b, atol=1e-10)
    flat = flat_grid(5, 4)
    assert np.abs(schemes.subdivide(flat, scheme, 3).positions[:, 2]).max() == 0.0


@pytest.mark.parametrize("scheme", DUAL)
def test_stencil_rows_are_affine_and_convex(scheme):
    """Every child point is a convex combination of parent points (§9.4) for the
    default options; rows sum to 1."""
    mesh = meshes.with_random_creases(meshes.mixed_open(), seed=8)
    table = schemes.Refiner(mesh, scheme, 2).stencil().coalesced()
    assert np.allclose(table.row_sums(), 1.0)
    assert table.weights.min() >= -1e-15


@pytest.mark.parametrize("scheme", DUAL)
def test_levels_are_freed_without_the_cycle_collector(scheme):
    """No reference cycles: a Refiner's levels go with it (a cycle through a Split
    kept ~100 MB per call on a 100k-quad mesh until a full GC pass)."""
    import gc
    import weakref
    gc.collect()
    gc.disable()
    try:
        refiner = schemes.Refiner(meshes.with_random_creases(meshes.mixed_open(), 1),
                                  scheme, 2)
        refiner.result()
        refiner.evaluate_corners(np.zeros((refiner.mesh.n_corners, 2)))
        probes = [weakref.ref(refiner.level.topology), weakref.ref(refiner.level.splits[0])]
        del refiner
        assert all(probe() is None for probe in probes)
    finally:
        gc.enable()


@pytest.mark.parametrize("scheme", DUAL)
def test_loose_vertices_are_kept(scheme):
    mesh = meshes.cube()
    positions = np.vstack([mesh.positions, [[5.0, 5.0, 5.0]]])
    loose = schemes.PolyMesh.from_faces(positions, mesh.faces())
    result = schemes.subdivide(loose, scheme, 2)
    assert np.any(np.all(result.positions == [5.0, 5.0, 5.0], axis=1))


# ----------------------------------------------------- Doo-Sabin: the B-spline
def grid_order(points, levels, count):
    """Child points of a tensor grid to (i, j) indices, from their x and y."""
    index = []
    for axis in (0, 1):
        values = np.round(points[:, axis] * 4 ** (levels + 1)).astype(np.int64)
        unique = np.unique(values)
        assert len(unique) == count[axis]
        index.append(np.searchsorted(unique, values))
    return index


def biquadratic(control, alpha, h, u, v):
    """The uniform biquadratic B-spline of ``control`` (m, n) padded by one copy
    of its boundary rows and columns, knots alpha + k h (scipy)."""
    interpolate = need("scipy.interpolate")
    padded = np.pad(control, 1, mode="edge")
    knots = [alpha + h * np.arange(n + 3) for n in padded.shape]
    bu = interpolate.BSpline.design_matrix(u, knots[0], 2).toarray()
    bv = interpolate.BSpline.design_matrix(v, knots[1], 2).toarray()
    return np.einsum("pi,ij,pj->p", bu, padded, bv)


@pytest.mark.parametrize("levels", [1, 2, 3])
def test_doo_sabin_grid_is_the_biquadratic_bspline(levels):
    """With pinned corners the whole grid, boundary included, is knot insertion of
    the biquadratic B-spline of the grid padded by its boundary rows: every level
    defines the same surface as the original control grid (scipy)."""
    nx, ny = 5, 4
    grid = flat_grid(nx, ny, z=1.0)
    m = (nx + 1, ny + 1)
    result = schemes.subdivide(grid, "doo_sabin", levels, boundary="edge_and_corner")
    assert (result.face_sizes == 4).all()
    count = (m[0] * 2 ** levels, m[1] * 2 ** levels)
    i, j = grid_order(result.positions, levels, count)
    child = np.full(count, np.nan)
    child[i, j] = result.positions[:, 2]
    assert np.isfinite(child).all()
    control = grid.positions[:, 2].reshape(m)
    rng = np.random.default_rng(3)
    u = rng.uniform(2, m[0] + 2, 200)
    v = rng.uniform(2, m[1] + 2, 200)
    h = 2.0 ** -levels
    alpha = 2.0 - 2.0 * h                  # knots of level k: 2 - 2^(1-k) + j 2^-k
    assert np.allclose(biquadratic(child, alpha, h, u, v),
                       biquadratic(control, 0.0, 1.0, u, v), atol=1e-12)


def test_doo_sabin_limit_on_the_grid_is_the_bspline():
    """limit=True puts interior points at the peak of their basis function, boundary
    points on the boundary curve at theirs and pinned corners at the corners (scipy)."""
    nx, ny, levels = 4, 3, 2
    grid = flat_grid(nx, ny, z=1.0)
    m = (nx + 1, ny + 1)
    refiner = schemes.Refiner(grid, "doo_sabin", levels, boundary="edge_and_corner",
                              limit=True)
    at_level = refiner.evaluate(grid.positions, limit=False)
    limit = refiner.evaluate(grid.positions)
    count = (m[0] * 2 ** levels, m[1] * 2 ** levels)
    index = grid_order(at_level, levels, count)
    h = 2.0 ** -levels
    alpha = 2.0 - 2.0 * h
    # real point i is padded point i + 1, whose basis peaks at alpha + (i + 2.5) h;
    # the boundary rows are the boundary curves, at the ends of the domain [2, m + 2]
    u, v = (np.select([i == 0, i == n - 1], [2.0, size + 2.0], alpha + (i + 2.5) * h)
            for i, n, size in zip(index, count, m))
    expected = biquadratic(grid.positions[:, 2].reshape(m), 0.0, 1.0, u, v)
    assert np.allclose(limit[:, 2], expected, atol=1e-12)


def test_doo_sabin_limit_on_a_closed_quad_grid():
    """Torus: a level-1 point goes to the periodic biquadratic B-spline at the peak
    of its basis function.  In 1-D, the Chaikin point q = ¾ p_i + ¼ p_(i+1) has
    neighbours ¼ p_(i-1) + ¾ p_i and ¼ p_i + ¾ p_(i+1) and limit (q_- + 6 q + q_+)/8
    = (1, 22, 9)/32 on p_(i-1), p_i, p_(i+1); the surface is its tensor product."""
    nu, nv = 8, 6
    torus = meshes.torus_grid(nu, nv)
    refiner = schemes.Refiner(torus, "doo_sabin", 1, limit=True)
    limit = refiner.limit_step.compose(refiner.steps[0].to_stencil()).to_dense()
    one_d = {-1: 1 / 32, 0: 22 / 32, 1: 9 / 32}
    for i, j in ((2, 3), (0, 0), (7, 5)):
        expected = np.zeros(torus.n_vertices)
        for di, wi in one_d.items():
            for dj, wj in one_d.items():
                expected[((i + di) % nu) * nv + (j + dj) % nv] += wi * wj
        # child point 4f is corner 0 of face f = (i, j), at vertex (i, j)
        assert np.allclose(limit[4 * (i * nv + j)], expected, atol=1e-14)


# ------------------------------------------------- boundaries and creases: Chaikin
@pytest.mark.parametrize("name", OPEN)
@pytest.mark.parametrize("scheme", DUAL)
def test_boundary_polygon_refines_as_chaikin(scheme, name):
    """edge_only: the boundary polygon after k Chaikin steps' worth of levels is k
    Chaikin steps of the original; Mid-Edge's odd levels are its linear subdivision."""
    mesh = meshes.ALL[name]()
    (original,) = boundary_loops(mesh)
    for levels in range(1, 4 * CHAIKIN_STEP[scheme] // 2 + 2):
        (polygon,) = boundary_loops(schemes.subdivide(mesh, scheme, levels))
        expected = original
        for _ in range(levels // CHAIKIN_STEP[scheme]):
            expected = chaikin(expected)[0]
        if levels % CHAIKIN_STEP[scheme]:
            expected = linear_insertion(expected)
        assert same_cycle(polygon, expected), levels


@pytest.mark.parametrize("scheme", DUAL)
def test_corners_are_kept_with_edge_and_corner(scheme):
    """edge_and_corner: Chaikin with the corners (one face, two edges) kept."""
    mesh = meshes.open_grid(4, 3)
    (original,) = boundary_loops(mesh)
    corner_points = mesh.positions[schemes.Topology.of_mesh(mesh).vertex_face_count == 1]
    corners = (np.abs(original[:, None, :] - corner_points[None]).max(axis=2) == 0).any(1)
    assert corners.sum() == 4
    expected, keep = original, corners
    for levels in range(1, 3 * CHAIKIN_STEP[scheme] + 1):
        (polygon,) = boundary_loops(schemes.subdivide(mesh, scheme, levels,
                                                      boundary="edge_and_corner"))
        if levels % CHAIKIN_STEP[scheme] == 0:
            expected, keep = chaikin(expected, keep)
            assert same_cycle(polygon, expected), levels
        for corner in original[corners]:
            assert np.any(np.all(polygon == corner, axis=1))


def ring_crease_torus(crease, nu=12, nv=8):
    """A torus with one loop of edges around the tube at crease ``crease``."""
    torus = meshes.torus_grid(nu, nv)
    ring = {(j, (j + 1) % nv): crease for j in range(nv)}
    return schemes.PolyMesh.from_faces(torus.positions, torus.faces(), edge_creases=ring), \
        torus.positions[:nv]


@pytest.mark.parametrize("scheme", DUAL)
def test_full_crease_sides_meet_on_the_chaikin_curve(scheme):
    """Crease 1.0: no boundary appears, and the crease polyline of the result (edges
    carrying crease 1.0, each with a face on either side) is Chaikin's refinement
    of the original crease polyline."""
    mesh, polyline = ring_crease_torus(1.0)
    for levels in range(1, 2 * CHAIKIN_STEP[scheme] + 1):
        result = schemes.subdivide(mesh, scheme, levels)
        topology = schemes.Topology.of_mesh(result)
        assert not topology.boundary_edges.any()
        assert (topology.edge_face_count[result.edge_creases >= 0.999] == 2).all()
        (curve,) = crease_loops(result)
        expected = polyline
        for _ in range(levels // CHAIKIN_STEP[scheme]):
            expected = chaikin(expected)[0]
        if levels % CHAIKIN_STEP[scheme]:
            expected = linear_insertion(expected)
        assert same_cycle(curve, expected), levels


@pytest.mark.parametrize("scheme", DUAL)
def test_fully_creased_cube_stays_the_cube(scheme):
    cube = with_creases(meshes.cube(), 1.0)
    result = schemes.subdivide(cube, scheme, 3 * CHAIKIN_STEP[scheme])
    assert np.isclose(np.abs(result.positions).max(axis=1), 1.0, atol=1e-12).all()
    assert np.allclose(result.positions.min(0), -1) and np.allclose(result.positions.max(0), 1)
    assert not schemes.Topology.of_mesh(result).boundary_edges.any()


@pytest.mark.parametrize("scheme", DUAL)
def test_crease_zero_is_the_smooth_scheme(scheme):
    for name in ("cube", "mixed_open"):
        mesh = meshes.ALL[name]()
        zero = with_creases(mesh, 0.0, np.zeros(mesh.n_vertices))
        smooth = schemes.subdivide(mesh, scheme, 3)
        creased = schemes.subdivide(zero, scheme, 3)
        ignored = schemes.subdivide(meshes.with_random_creases(mesh, 1), scheme, 3,
                                    use_creases=False)
        for other in (creased, ignored):
            assert other.faces() == smooth.faces()
            assert np.array_equal(other.positions, smooth.positions)


def roof(crease, nx=6, ny=6):
    """A grid folded along its middle line x = 0 (z = 1 - |x|/3), crease on the ridge."""
    grid = meshes.open_grid(nx, ny, bump=0.0)
    p = grid.positions.copy()
    p[:, 0] -= nx / 2
    p[:, 2] = 1.0 - np.abs(p[:, 0]) / 3.0
    ridge = {tuple(e): crease for e in grid.edges.tolist()
             if abs(p[e[0], 0]) < 1e-9 and abs(p[e[1], 0]) < 1e-9}
    return schemes.PolyMesh.from_faces(p, grid.faces(), edge_creases=ridge)


@pytest.mark.parametrize("scheme", DUAL)
def test_fractional_creases_move_monotonically_to_the_crease(scheme):
    """The ridge height rises monotonically with the crease, from the smooth surface's
    (crease 0) to the ridge itself (crease 1, where the ridge line is kept)."""
    levels = 5 * CHAIKIN_STEP[scheme]
    creases = np.unique(np.concatenate([np.linspace(0, 1, 21), [1e-3],
                                        np.sqrt(np.arange(1, 6) / 10) + 1e-6]))
    heights = []
    for crease in creases:
        p = schemes.subdivide(roof(crease), scheme, levels).positions
        heights.append(p[np.abs(p[:, 1] - 3) < 1.0, 2].max())
    heights = np.array(heights)
    smooth = schemes.subdivide(roof(0.0), scheme, levels)
    assert heights[0] == smooth.positions[np.abs(smooth.positions[:, 1] - 3) < 1, 2].max()
    assert heights[0] < 0.95
    assert heights[-1] == pytest.approx(1.0, abs=1e-12)
    assert (np.diff(heights) >= -1e-12).all()
    assert heights[-1] - heights[0] > 0.05


@pytest.mark.parametrize("scheme", DUAL)
def test_blending_is_affine_within_a_sharpness_interval(scheme):
    """Crease sharpness s = 10 c^2 in (0, 1) (and in (1, 2)): same connectivity, and
    the points are affine in s, so they move on straight lines from one end to the
    other (OpenSubdiv's fractional blend, §1.6)."""
    levels = 2 * CHAIKIN_STEP[scheme] + 1
    for low, high in ((0.1, 0.9), (1.1, 1.9)):
        ss = np.array([low, (low + high) / 2, high])
        results = [schemes.subdivide(with_creases(meshes.cube(), np.sqrt(s / 10)), scheme,
                                     levels) for s in ss]
        assert results[0].faces() == results[1].faces() == results[2].faces()
        middle = 0.5 * (results[0].positions + results[2].positions)
        assert np.allclose(results[1].positions, middle, atol=1e-12)
        assert not np.allclose(results[0].positions, results[2].positions)


@pytest.mark.parametrize("scheme", DUAL)
def test_vertex_creases_pin(scheme):
    """A vertex with crease 1.0 stays where it is, on every level and in the limit;
    with crease 0 it moves."""
    for name in ("cube", "torus", "mixed_closed"):
        mesh = meshes.ALL[name]()
        vertex = 3
        creases = np.zeros(mesh.n_vertices)
        creases[vertex] = 1.0
        pinned = with_creases(mesh, vertex_creases=creases)
        for levels in (1, 2, 3):
            result = schemes.subdivide(pinned, scheme, levels)
            assert np.any(np.all(result.positions == mesh.positions[vertex], axis=1))
        limit = schemes.subdivide(pinned, scheme, 2, limit=True)
        assert np.any(np.all(limit.positions == mesh.positions[vertex], axis=1))
        smooth = schemes.subdivide(mesh, scheme, 2)
        assert not np.any(np.all(smooth.positions == mesh.positions[vertex], axis=1))


@pytest.mark.parametrize("scheme", DUAL)
def test_limit_refuses_decaying_creases(scheme):
    mesh = with_creases(meshes.cube(), 0.5)            # sharpness 2.5
    with pytest.raises(schemes.OptionError, match="limit"):
        schemes.subdivide(mesh, scheme, 1, limit=True)
    schemes.subdivide(mesh, scheme, 3 * CHAIKIN_STEP[scheme], limit=True)   # decayed


# ------------------------------------------------------- pymeshlab's Doo-Sabin
def pymeshlab_doo_sabin(mesh, iterations=1, polygons=True):
    pymeshlab = need("pymeshlab")
    ms = pymeshlab.MeshSet()
    if polygons:
        faces = [np.array(f, np.uint32) for f in mesh.faces()]
        ms.add_mesh(pymeshlab.Mesh(mesh.positions, faces))
    else:
        ms.add_mesh(pymeshlab.Mesh(mesh.positions, np.array(mesh.faces())))
    ms.meshing_surface_subdivision_doo_sabin(iterations=iterations)
    out = ms.current_mesh()
    return out.vertex_matrix(), out.polygonal_face_list()


def size_histogram(sizes):
    return np.bincount(np.asarray(sizes), minlength=12)


@pytest.mark.parametrize("name", ["cube", "torus", "mixed_closed"])
def test_doo_sabin_has_pymeshlab_connectivity(name):
    mesh = meshes.ALL[name]()
    ours = schemes.subdivide(mesh, "doo_sabin", 1)
    positions, faces = pymeshlab_doo_sabin(mesh)
    assert len(faces) == ours.n_faces and len(positions) == ours.n_vertices
    assert np.array_equal(size_histogram([len(f) for f in faces]),
                          size_histogram(ours.face_sizes))


@pytest.mark.parametrize("name", ["cube", "torus", "mixed_closed"])
def test_doo_sabin_matches_pymeshlab_on_triangles(name):
    """On triangles pymeshlab's (v + centroid)/2 is Doo-Sabin's (2/3, 1/6, 1/6): the
    same points (to its float32 precision) and the same faces."""
    mesh = triangulate(meshes.ALL[name]())
    ours = schemes.subdivide(mesh, "doo_sabin", 1)
    positions, faces = pymeshlab_doo_sabin(mesh, polygons=False)
    distance, index = nearest(positions, ours.positions)
    assert len(np.unique(index)) == len(positions) == ours.n_vertices
    assert distance.max() < 1e-6 * np.abs(mesh.positions).max()
    assert {frozenset(index[list(f)].tolist()) for f in ours.faces()} == \
        {frozenset(np.asarray(f).tolist()) for f in faces}


def test_pymeshlab_is_not_doo_sabin_on_quads_and_runs_one_level():
    """Why pymeshlab is only a connectivity reference on quads: its points are
    (v + centroid)/2 = (5, 1, 1, 1)/8, Doo-Sabin's (9, 3, 1, 3)/16; and it makes one
    level for iterations=3."""
    torus = meshes.torus_grid(8, 6)
    positions, faces = pymeshlab_doo_sabin(torus, iterations=3)
    assert len(faces) == schemes.subdivide(torus, "doo_sabin", 1).n_faces
    cv = np.array(torus.faces())
    centroids = torus.positions[cv].mean(axis=1)
    halfway = 0.5 * (torus.positions[cv] + centroids[:, None, :]).reshape(-1, 3)
    assert nearest(positions, halfway)[0].max() < 1e-6
    ours = schemes.subdivide(torus, "doo_sabin", 1).positions
    assert nearest(positions, ours)[0].max() > 1e-3


# ------------------------------------------------------------ weights option
def single_face_stencil(n, weights):
    angles = 2 * np.pi * np.arange(n) / n
    polygon = schemes.PolyMesh.from_faces(np.stack([np.cos(angles), np.sin(angles),
                                                    np.zeros(n)], 1), [list(range(n))])
    return schemes.Refiner(polygon, "doo_sabin", 1, weights=weights).steps[0] \
        .to_stencil().to_dense()


@pytest.mark.parametrize("n", [3, 4, 5, 6, 8])
def test_corner_point_weights(n):
    """Corner points of an n-gon: Doo & Sabin's weights, or Catmull & Clark's
    ¼(v + both edge midpoints + centroid); equal on quads (9, 3, 1, 3)/16 (§4.1)."""
    for weights, rule in (("doo_sabin", doo_sabin_weights),
                          ("catmull_clark", catmull_clark_weights)):
        table = single_face_stencil(n, weights)
        for corner in range(n):
            assert np.allclose(table[corner], np.roll(rule(n), corner), atol=1e-15)
    cc = np.eye(n)[0] / 4 + (np.eye(n)[0] + np.eye(n)[1]) / 8 + \
        (np.eye(n)[0] + np.eye(n)[-1]) / 8 + np.full(n, 1 / (4 * n))
    assert np.allclose(catmull_clark_weights(n), cc)
    ds = doo_sabin_weights(n)
    assert ds.min() > 0 and np.isclose(ds.sum(), 1.0)
    # the face mask's eigenvalues are 1, ½, ½, ¼, ... (§4.1, §9.3)
    circulant = np.array([np.roll(ds, k) for k in range(n)])
    eigen = np.sort(np.abs(np.linalg.eigvals(circulant)))[::-1]
    assert np.allclose(eigen[:3], [1.0, 0.5, 0.5]) and np.allclose(eigen[3:], 0.25)
    if n == 4:
        assert np.allclose(ds, np.array([9, 3, 1, 3]) / 16)
        assert np.allclose(catmull_clark_weights(4), ds)


def test_weights_option_changes_only_non_quads():
    quads = meshes.torus_grid(6, 5)           # (9, 3, 1, 3)/16 both, up to rounding
    assert np.allclose(schemes.subdivide(quads, "doo_sabin", 2).positions,
                       schemes.subdivide(quads, "doo_sabin", 2,
                                         weights="catmull_clark").positions,
                       rtol=0, atol=1e-14)
    mixed = meshes.mixed_closed()
    assert not np.allclose(schemes.subdivide(mixed, "doo_sabin", 2).positions,
                           schemes.subdivide(mixed, "doo_sabin", 2,
                                             weights="catmull_clark").positions)


# --------------------------------------------------------------- Mid-Edge
def test_mid_edge_turns_and_shrinks_a_regular_grid():
    """Away from the boundary every child edge is at 45 degrees, 1/sqrt(2) long."""
    grid = flat_grid(8, 8)
    result = schemes.subdivide(grid, "mid_edge", 1)
    p = result.positions
    inner = np.all((p[:, :2] > 1.5) & (p[:, :2] < 6.5), axis=1)
    edges = result.edges[inner[result.edges].all(axis=1)]
    d = p[edges[:, 1]] - p[edges[:, 0]]
    assert len(edges) > 50
    assert np.allclose(np.linalg.norm(d, axis=1), 1 / np.sqrt(2))
    assert np.allclose(np.abs(d[:, 0]), np.abs(d[:, 1]))


def test_two_mid_edge_steps_are_the_four_direction_box_spline():
    """Each level-2 point of a closed quad grid is (¼, ½, ¼) over the three vertices
    of one quad at one corner, ½ on the corner: the Zwart-Powell refinement, once
    for every (quad, corner)."""
    torus = meshes.torus_grid(8, 6)
    table = schemes.Refiner(torus, "mid_edge", 2).stencil().coalesced()
    rows = [set() for _ in range(table.n_rows)]
    weights = {}
    for r, c, w in zip(table.rows.tolist(), table.cols.tolist(), table.weights.tolist()):
        rows[r].add(c)
        weights[(r, c)] = w
    triples = set()
    faces = torus.faces()
    for r, cols in enumerate(rows):
        middle = [c for c in cols if np.isclose(weights[(r, c)], 0.5)]
        assert len(cols) == 3 and len(middle) == 1
        assert sorted(weights[(r, c)] for c in cols) == pytest.approx([0.25, 0.25, 0.5])
        triples.add((frozenset(cols), middle[0]))
    expected = {(frozenset([f[(k - 1) % 4], f[k], f[(k + 1) % 4]]), f[k])
                for f in faces for k in range(4)}
    assert triples == expected and table.n_rows == 4 * len(faces)


def leg_midpoints(polygon):
    return 0.5 * (polygon + np.roll(polygon, -1, axis=0))


@pytest.mark.parametrize("scheme", DUAL)
def test_limit_boundary_points_are_on_the_quadratic_bspline(scheme):
    """Every limit point of a boundary vertex is a leg midpoint of a Chaikin polygon
    of the original boundary, which lies on its quadratic B-spline (§8.2): for
    Doo-Sabin a leg of Chaikin^(L+1), for Mid-Edge of Chaikin^j, j = L//2 or + 1."""
    mesh = meshes.mixed_open()
    (polygon,) = boundary_loops(mesh)
    refined = [polygon]
    for _ in range(6):
        refined.append(chaikin(refined[-1])[0])
    for levels in (1, 2, 3):
        (boundary,) = boundary_loops(schemes.subdivide(mesh, scheme, levels, limit=True))
        if scheme == "doo_sabin":
            candidates = leg_midpoints(refined[levels + 1])
        else:
            candidates = np.vstack([leg_midpoints(refined[levels // 2]),
                                    leg_midpoints(refined[levels // 2 + 1])])
        assert nearest(candidates, boundary)[0].max() < 1e-12


def face_centroids(mesh):
    sizes = mesh.face_sizes
    face = np.repeat(np.arange(mesh.n_faces), sizes)
    total = np.zeros((mesh.n_faces, 3))
    np.add.at(total, face, mesh.positions[mesh.corner_verts])
    return total / sizes[:, None]


@pytest.mark.parametrize("scheme", DUAL)
def test_limit_of_a_smooth_vertex_is_a_face_centroid_of_every_deeper_level(scheme):
    """Why the limit is exact: a face's F-face keeps its centroid and the nested
    F-faces shrink onto it, so every face centroid is a limit point.  A smooth
    vertex's limit is the centroid of its next V-face, so it is the centroid of a
    face on every deeper level; a boundary vertex's is on the boundary curve (see
    test_limit_boundary_points_are_on_the_quadratic_bspline)."""
    mesh = meshes.with_random_creases(meshes.mixed_closed(), seed=9)
    mesh.edge_creases = np.where(mesh.edge_creases > 0.5, 1.0, 0.0)
    mesh.vertex_creases = np.where(mesh.vertex_creases > 0.5, 1.0, 0.0)
    levels = 2
    refiner = schemes.Refiner(mesh, scheme, levels, limit=True)
    at_level, limit = refiner.evaluate(mesh.positions, limit=False), \
        refiner.evaluate(mesh.positions)
    features = refiner.scheme.features(refiner.level, "edge_only")
    smooth = ~features.pinned & (features.count <= 1)
    assert smooth.sum() > 20 and not np.allclose(limit[smooth], at_level[smooth])
    for deeper in (1, 2, 3):
        centroids = face_centroids(schemes.subdivide(mesh, scheme, levels + deeper))
        assert nearest(centroids, limit[smooth])[0].max() < 1e-12
    pinned = features.pinned
    assert np.array_equal(limit[pinned], at_level[pinned])


def test_mid_edge_result_carries_its_step():
    mesh = meshes.open_grid(3, 3)
    one = schemes.subdivide(mesh, "mid_edge", 1)
    assert one.metadata["mid_edge_step"] == 1 and one.metadata["scheme"] == "mid_edge"
    assert schemes.subdivide(one, "mid_edge", 2).metadata["mid_edge_step"] == 3


# ------------------------------------------------------- UVs and attributes
@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("scheme", DUAL)
def test_uvs_follow_a_flat_grid(scheme, boundary):
    """UV = (x, y) on a flat grid stays (x, y) at every child corner."""
    grid = flat_grid(4, 3)
    uv = grid.positions[grid.corner_verts, :2]
    mesh = schemes.PolyMesh(grid.positions, grid.face_offsets, grid.corner_verts,
                            uv_maps={"UVMap": uv})
    result = schemes.subdivide(mesh, scheme, 2, boundary=boundary)
    assert np.allclose(result.uv_maps["UVMap"], result.positions[result.corner_verts, :2])


@pytest.mark.parametrize("scheme", DUAL)
def test_attributes_are_carried(scheme):
    mesh = meshes.mixed_open()
    mesh.face_attributes["material_index"] = np.arange(mesh.n_faces, dtype=np.int32)
    mesh.point_attributes["group"] = np.arange(mesh.n_vertices, dtype=np.int32)
    result = schemes.subdivide(mesh, scheme, 2)
    assert len(result.face_attributes["material_index"]) == result.n_faces
    assert set(result.face_attributes["material_index"].tolist()) == set(range(mesh.n_faces))
    assert len(result.point_attributes["group"]) == result.n_vertices
