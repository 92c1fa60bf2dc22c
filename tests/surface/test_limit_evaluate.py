"""Exact limit evaluation at arbitrary parameters (schemes/surface/evaluate.py, stam.py).

References are independent of the evaluator: scipy's B-splines on a regular
torus, ``subdivide(..., limit=True)`` (the project's exact limit) at corners and
at dyadic parameters, finite differences, ``Refiner.limit_normals`` (Loop's
tangent masks) and the neighbouring patch across each edge.
"""

import time

import numpy as np
import pytest

import meshes
import schemes
from schemes.surface import stam
from schemes.core.errors import OptionError

SCHEMES = ["catmull_clark", "loop"]
MESHES = ["cube", "suzanne", "mixed_closed", "torus"]      # valences 3, 4, 5, 6, 8


def unpatched(refiner):
    """Vertices that may lack exact tangents: on a boundary or sharp feature,
    or interior of valence 2 (see LimitEvaluator.evaluate)."""
    topology = refiner.topology
    return (schemes.surface.evaluate.feature_vertices(refiner)
            | (topology.vertex_edge_count == 2) | (refiner.level.vertex_s > 0)
            | np.isin(np.arange(topology.n_vertices),
                      topology.edges[refiner.level.edge_s > 0].ravel()))


def evaluator(name, scheme):
    return schemes.LimitEvaluator(meshes.ALL[name](), scheme)


def corner_params(size):
    return (np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float) if size == 4
            else np.array([[0, 0], [1, 0], [0, 1]], float))


def samples_across_edges(ev):
    """(a, b, corners, topology): LimitSamples at the same random points of every
    interior patch edge (the edge of corner c, for c in ``corners``), one from
    each of its two patches."""
    pm = ev.patch_mesh
    topology = schemes.Topology.of_mesh(pm)
    size = pm.face_sizes[0]
    twin = topology.corner_twins()
    corners = np.flatnonzero(twin >= 0)
    other = twin[corners]
    local, other_local = corners % size, other % size
    params = corner_params(size)
    t = np.random.default_rng(2).random(len(corners))[:, None]
    mine = params[local] + t * (params[(local + 1) % size] - params[local])
    theirs = params[(other_local + 1) % size] + t * (params[other_local]
                                                     - params[(other_local + 1) % size])
    a = ev.evaluate(topology.corner_faces[corners], mine[:, 0], mine[:, 1])
    b = ev.evaluate(topology.corner_faces[other], theirs[:, 0], theirs[:, 1])
    return a, b, corners, topology


def random_params(rng, size, n):
    uv = rng.uniform(0.02, 0.98, (n, 2))
    if size == 3:
        flip = uv.sum(1) > 1
        uv[flip] = 1 - uv[flip]
        uv *= 0.95
    return uv


def test_regular_catmull_clark_is_scipy_bicubic_bspline():
    interpolate = pytest.importorskip("scipy.interpolate")
    nu, nv = 12, 8
    mesh = meshes.torus_grid(nu, nv)
    ev = schemes.LimitEvaluator(mesh, "catmull_clark")
    rng = np.random.default_rng(1)
    faces = rng.integers(0, nu * nv, 500)
    u, v = rng.random(500), rng.random(500)
    got = ev.evaluate(faces, u, v).positions
    basis = interpolate.BSpline.basis_element(np.arange(5.0), extrapolate=False)
    i, j = faces // nv, faces % nv                         # face (i, j) starts at vertex (i, j)
    expected = np.zeros((500, 3))
    for a in range(4):
        for b in range(4):
            vert = ((i - 1 + a) % nu) * nv + (j - 1 + b) % nv
            weight = basis(u + 3 - a) * basis(v + 3 - b)
            expected += weight[:, None] * mesh.positions[vert]
    assert np.abs(got - expected).max() < 1e-12


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", MESHES)
def test_corners_equal_exact_limit(name, scheme):
    mesh = meshes.ALL[name]()
    ev = schemes.LimitEvaluator(mesh, scheme)
    pm = ev.patch_mesh
    size = pm.face_sizes[0]
    faces = np.flatnonzero(ev.in_scope)
    assert len(faces) > 0.9 * pm.n_faces
    f, c = np.repeat(faces, size), np.tile(np.arange(size), len(faces))
    p = corner_params(size)[c]
    got = ev.evaluate(f, p[:, 0], p[:, 1]).positions
    limit = schemes.subdivide(mesh, scheme, max(ev.patch_level, 1), limit=True).positions
    assert np.abs(got - limit[pm.corner_verts[pm.face_offsets[f] + c]]).max() < 1e-9


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", MESHES)
def test_dyadic_parameters_equal_deep_subdivision(name, scheme):
    """At (i/2^k, j/2^k) the surface passes through the limit positions of the
    level-k vertices: every dyadic point is one of them (nearest vertex), and
    ``vertex_limit`` (which names the vertex) reproduces subdivide(limit=True)."""
    spatial = pytest.importorskip("scipy.spatial")
    mesh = meshes.ALL[name]()
    ev = schemes.LimitEvaluator(mesh, scheme)
    size = ev.patch_mesh.face_sizes[0]
    for k in (1, 2, 3):
        level = ev.patch_level + k
        reference = schemes.subdivide(mesh, scheme, level, limit=True).positions
        sample = ev.vertex_limit(level, strict=False)
        ok = ~np.isnan(sample.positions[:, 0])
        assert ok.mean() > 0.9
        assert np.abs(sample.positions[ok] - reference[ok]).max() < 1e-9
        grid = meshes.dyadic_grid(k, size)
        faces = np.flatnonzero(ev.in_scope)
        f = np.repeat(faces, len(grid))
        p = np.tile(grid, (len(faces), 1))
        points = ev.evaluate(f, p[:, 0], p[:, 1]).positions
        distance, _ = spatial.cKDTree(reference).query(points)
        assert distance.max() < 1e-6


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", ["cube", "mixed_closed", "suzanne"])
def test_derivatives_match_finite_differences(name, scheme):
    """Central differences of positions, also close to extraordinary vertices."""
    ev = evaluator(name, scheme)
    rng = np.random.default_rng(5)
    size = ev.patch_mesh.face_sizes[0]
    faces = rng.choice(np.flatnonzero(ev.in_scope), 400)
    uv = random_params(rng, size, 400)
    # include points close to the extraordinary corners (Stam's deep levels)
    uv[:100] *= 2.0 ** -rng.integers(3, 13, (100, 1))
    h = 1e-3 * uv.min(1)
    s = ev.evaluate(faces, uv[:, 0], uv[:, 1])
    for axis, got in ((0, s.du), (1, s.dv)):
        step = np.zeros_like(uv)
        step[:, axis] = h
        at = [ev.evaluate(faces, *(uv + m * step).T).positions for m in (-2, -1, 1, 2)]
        fd = (at[0] - 8 * at[1] + 8 * at[2] - at[3]) / (12 * h[:, None])   # 4th order
        scale = np.linalg.norm(got, axis=1, keepdims=True)
        assert (np.abs(fd - got) / scale).max() < 1e-5
    assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
    assert np.allclose(np.einsum("nd,nd->n", s.normals, s.du), 0.0, atol=1e-9)


@pytest.mark.parametrize("name", MESHES)
def test_loop_vertex_normals_equal_tangent_mask_normals(name):
    """Away from boundaries and creases OpenSubdiv's Loop tangent masks are
    exact, and the evaluator agrees with them.  (At extraordinary boundary
    vertices the masks are approximations -- 8 degrees off on Suzanne --
    and test_vertex_tangents.py checks the evaluator there against deep
    subdivision instead.)"""
    mesh = meshes.ALL[name]()
    ev = schemes.LimitEvaluator(mesh, "loop")
    for level in (1, 2):
        got = ev.vertex_normals(level, strict=False)
        refiner = schemes.Refiner(mesh, "loop", level)
        expected = refiner.limit_normals()
        missing = np.isnan(got).any(axis=1)
        assert not (missing & ~unpatched(refiner)).any()
        interior = ~unpatched(refiner)
        assert interior.mean() > 0.9
        assert np.abs(got[interior] - expected[interior]).max() < 1e-6


@pytest.mark.parametrize("name", ["cube", "mixed_closed", "suzanne"])
def test_catmull_clark_normals_at_vertices_are_limits_of_nearby_normals(name):
    """At extraordinary vertices the normal is the limit of the normals at
    (t, t) as t -> 0 (the error decays like (λ2/λ1)^k)."""
    ev = evaluator(name, "catmull_clark")
    pm = ev.patch_mesh
    faces = np.flatnonzero(ev.in_scope)
    f, c = np.repeat(faces, 4), np.tile(np.arange(4), len(faces))
    p = corner_params(4)[c]
    at = ev.evaluate(f, p[:, 0], p[:, 1]).normals
    t = 2.0 ** -100
    near = ev.evaluate(f, np.abs(p[:, 0] - t), np.abs(p[:, 1] - t)).normals
    # vertices without a patch have no exact tangents yet (NaN, see evaluate)
    vertex_of = pm.corner_verts[pm.face_offsets[f] + c]
    exact = ~np.isnan(at).any(axis=1)
    topology_pm = schemes.Topology.of_mesh(pm)
    on_feature = np.zeros(pm.n_vertices, bool)
    on_feature[topology_pm.edges[topology_pm.boundary_edges].ravel()] = True
    odd = on_feature | (topology_pm.vertex_edge_count == 2)
    assert not (~exact & ~odd[vertex_of]).any()
    assert np.abs(at[exact] - near[exact]).max() < 1e-6
    # and the per-vertex normals agree whichever patch they come from
    vertex = pm.corner_verts[pm.face_offsets[f] + c]
    first = np.full(pm.n_vertices, -1)
    first[vertex] = np.arange(len(vertex))
    # interior valence-2 vertices (one on Suzanne's patch mesh) have no tangent
    # plane: the two faces' limit normals there are opposite
    topology = schemes.Topology.of_mesh(pm)
    two = (topology.vertex_edge_count == 2) & (topology.vertex_face_count == 2)
    keep = ~two[vertex] & exact
    assert np.abs(at - at[first[vertex]])[keep].max() < 1e-9
    assert ev.vertex_normals(ev.patch_level, strict=False).shape == (pm.n_vertices, 3)


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", MESHES)
def test_patches_meet_continuously_across_edges(name, scheme):
    a, b, _, _ = samples_across_edges(evaluator(name, scheme))
    assert np.abs(a.positions - b.positions).max() < 1e-12
    assert np.abs(a.normals - b.normals).max() < 1e-8


def test_eigenstructure_is_cached_per_valence():
    mesh = meshes.mixed_closed()
    schemes.limit_evaluate(mesh, "catmull_clark", [0, 1, 2], [0.1, 0.01, 0.3], [0.2, 0.0, 0.0])
    before = stam.eigen_cache_info()
    ev = schemes.LimitEvaluator(mesh, "catmull_clark")
    ev.evaluate(np.arange(ev.patch_mesh.n_faces), np.full(ev.patch_mesh.n_faces, 0.01),
                np.full(ev.patch_mesh.n_faces, 0.02))
    after = stam.eigen_cache_info()
    assert after["builds"] == before["builds"] and after["hits"] > before["hits"]


@pytest.mark.parametrize("scheme,n,expected", [("catmull_clark", 3, 0.4101), ("catmull_clark", 5, 0.5500),
                                               ("catmull_clark", 6, 0.5797), ("loop", 5, None),
                                               ("loop", 3, None), ("loop", 8, None)])
def test_subdominant_eigenvalues(scheme, n, expected):
    """subdivision-rules.md §9.3: CC's tabulated values, Loop's 3/8 + cos(2π/n)/4."""
    value = stam.eigenstructure(scheme, n).lambda1
    if expected is None:
        expected = 0.375 + 0.25 * np.cos(2 * np.pi / n)
    assert abs(value - expected) < 1e-4


def creased_cube():
    mesh = meshes.cube()
    mesh.edge_creases = np.ones(mesh.n_edges)
    return mesh


SHARP = {"suzanne": meshes.suzanne, "open_grid": meshes.open_grid, "creased_cube": creased_cube,
         "creased_suzanne": lambda: meshes.with_random_creases(meshes.suzanne(), 0),
         "creased_grid": lambda: meshes.with_random_creases(meshes.open_grid(), 1)}


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", list(SHARP))
def test_boundaries_creases_and_corners_are_exact(name, scheme, boundary):
    """Corners and dyadic parameters of every patch (boundary, infinite and
    semi-sharp creases, corners included) equal subdivide(..., limit=True)."""
    spatial = pytest.importorskip("scipy.spatial")
    mesh = SHARP[name]()
    ev = schemes.LimitEvaluator(mesh, scheme, boundary=boundary)
    pm = ev.patch_mesh
    size = pm.face_sizes[0]
    assert ev.in_scope.all()
    f, c = np.repeat(np.arange(pm.n_faces), size), np.tile(np.arange(size), pm.n_faces)
    p = corner_params(size)[c]
    got = ev.evaluate(f, p[:, 0], p[:, 1]).positions
    limit = schemes.subdivide(mesh, scheme, max(ev.patch_level, 1), boundary=boundary,
                              limit=True).positions
    assert np.abs(got - limit[pm.corner_verts[pm.face_offsets[f] + c]]).max() < 1e-9
    for k in (1, 2):
        reference = schemes.subdivide(mesh, scheme, ev.patch_level + k, boundary=boundary,
                                      limit=True).positions
        sample = ev.vertex_limit(ev.patch_level + k, strict=False)
        assert np.abs(sample.positions - reference).max() < 1e-9
        assert not np.isnan(sample.positions).any()
        grid = meshes.dyadic_grid(k, size)
        f = np.repeat(np.arange(pm.n_faces), len(grid))
        q = np.tile(grid, (pm.n_faces, 1))
        points = ev.evaluate(f, q[:, 0], q[:, 1]).positions
        distance, _ = spatial.cKDTree(reference).query(points)
        assert distance.max() < 1e-9


def test_creased_cube_limit_is_the_cube():
    ev = schemes.LimitEvaluator(creased_cube(), "catmull_clark")
    s = ev.evaluate(np.arange(6), 0.5, 0.5)
    centres = np.array([[0, 0, -1], [0, 0, 1], [0, -1, 0], [0, 1, 0], [-1, 0, 0], [1, 0, 0]])
    assert np.abs(np.sort(np.abs(s.positions), 1) - np.sort(np.abs(centres), 1)).max() < 1e-15
    assert (np.abs(s.normals).max(1) > 1 - 1e-12).all()
    rng = np.random.default_rng(3)
    s = ev.evaluate(rng.integers(0, 6, 500), rng.random(500), rng.random(500))
    assert np.abs(np.abs(s.positions).max(1) - 1).max() < 1e-15      # on the cube


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
def test_open_grid_boundary_curve_is_cubic_bspline_of_boundary_points(boundary):
    interpolate = pytest.importorskip("scipy.interpolate")
    nx, ny = 5, 4
    mesh = meshes.open_grid(nx, ny)
    ev = schemes.LimitEvaluator(mesh, "catmull_clark", boundary=boundary)
    points = mesh.positions[np.arange(nx + 1) * (ny + 1)]          # the side j = 0
    if boundary == "edge_and_corner":                              # corners interpolated
        control = np.concatenate([2 * points[:1] - points[1:2], points,
                                  2 * points[-1:] - points[-2:-1]])
    else:                                   # the whole perimeter is one closed B-spline
        ring = np.concatenate([np.arange(nx + 1) * (ny + 1),
                               nx * (ny + 1) + np.arange(1, ny + 1),
                               np.arange(nx - 1, -1, -1) * (ny + 1) + ny,
                               np.arange(ny - 1, 0, -1)])
        loop = mesh.positions[ring]
        control = np.concatenate([loop[-1:], loop[:nx + 2]])
    curve = interpolate.BSpline(np.arange(len(control) + 4.0), control, 3)
    rng = np.random.default_rng(4)
    seg, t = rng.integers(0, nx, 300), rng.random(300)
    got = ev.evaluate(seg * ny, t, np.zeros(300))                   # face (i, 0), v = 0
    assert np.abs(got.positions - curve(seg + 3 + t)).max() < 1e-12
    derivative = curve.derivative()(seg + 3 + t)
    assert np.abs(got.du - derivative).max() < 1e-11


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", ["open_grid", "creased_suzanne"])
def test_patches_meet_continuously_at_boundaries_and_creases(name, scheme):
    ev = schemes.LimitEvaluator(SHARP[name](), scheme)
    a, b, corners, topology = samples_across_edges(ev)
    assert np.abs(a.positions - b.positions).max() < 1e-12
    smooth = ev.patch_mesh.edge_creases[topology.corner_edges[corners]] == 0
    assert np.abs(a.normals[smooth] - b.normals[smooth]).max() < 1e-8


@pytest.mark.parametrize("scheme", SCHEMES)
def test_suzanne_is_all_in_scope_and_normals_are_nan_only_on_features(scheme):
    ev = evaluator("suzanne", scheme)
    assert ev.in_scope.all()
    for level in (1, 2):
        normals = ev.vertex_normals(level, strict=False)
        missing = np.isnan(normals).any(axis=1)
        assert not (missing & ~unpatched(schemes.Refiner(meshes.suzanne(), scheme, level))).any()
        assert (~missing).mean() > 0.9
        assert np.allclose(np.linalg.norm(normals[~missing], axis=1), 1.0)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_hundred_thousand_points_are_fast(scheme):
    ev = evaluator("mixed_closed", scheme)
    rng = np.random.default_rng(0)
    n = 100_000
    faces = rng.integers(0, ev.patch_mesh.n_faces, n)
    uv = random_params(rng, ev.patch_mesh.face_sizes[0], n)
    ev.evaluate(faces[:10], uv[:10, 0], uv[:10, 1])          # warm the caches
    start = time.perf_counter()
    ev.evaluate(faces, uv[:, 0], uv[:, 1])
    elapsed = time.perf_counter() - start
    print(f"{scheme}: 100k points in {elapsed:.3f} s")
    assert elapsed < 2.0


@pytest.mark.parametrize("scheme", SCHEMES)
def test_subdivide_limit_normals_are_the_evaluators(scheme):
    """subdivide(..., limit_normals=True) writes the exact normals; for Loop
    they differ from OpenSubdiv's tangent masks at Suzanne's extraordinary
    boundary vertices (the masks' approximation: degrees)."""
    mesh = meshes.suzanne()
    result = schemes.subdivide(mesh, scheme, 2, limit=True, limit_normals=True)
    normals = result.point_attributes["limit_normal"]
    exact = schemes.LimitEvaluator(mesh, scheme).vertex_normals(2, strict=False)
    finite = ~np.isnan(exact).any(axis=1)
    assert np.isfinite(normals).all()
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
    assert np.array_equal(normals[finite], exact[finite])
    if scheme == "loop":
        masks = schemes.Refiner(mesh, "loop", 2).limit_normals()
        gap = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", masks, normals), -1, 1)))
        assert gap.max() > 1.0
