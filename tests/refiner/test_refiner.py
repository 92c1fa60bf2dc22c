"""schemes/refiner/refiner.py and predict.py: refine once, evaluate many.

Checked against things the refiner does not compute itself: a fresh
``subdivide`` of a moved cage (the cached stencils must give the same points),
the composed stencil and a per-column loop (the same linear map), affine
invariance (every mask's weights sum to 1, subdivision-rules.md §9.4), the
face counts of the real results and the counting rules of each split
(m-gon -> m quads, triangle -> 4 or 3 triangles, n-gon -> n - 2 triangles),
and the geometry of ``prepare``'s faces against their origin faces.
"""

import re

import numpy as np
import pytest

import meshes
import schemes
from schemes.catalog import get_scheme, scheme_names
from schemes.refinement.triangulate import triangulate
from schemes.refiner.predict import predict_faces
from schemes.refiner.refiner import Refiner, prepare, quadrangulate

ALL_SCHEMES = scheme_names()
DUAL = ("doo_sabin", "mid_edge")
PRIMAL = tuple(s for s in ALL_SCHEMES if s not in DUAL)
TRIANGLE = ("loop", "butterfly", "sqrt3", "sqrt3_interpolating")
MESHES = ("cube", "mixed_closed", "mixed_open", "open_grid")


def creased(name, seed=0, settled=False):
    """A test mesh with random creases; ``settled``: only creases 0 and 1 (the dual
    schemes have no closed-form limit while semi-sharp creases still decay)."""
    mesh = meshes.with_random_creases(meshes.ALL[name](), seed=seed)
    if settled:
        mesh.edge_creases = np.where(mesh.edge_creases > 0.5, 1.0, 0.0)
        mesh.vertex_creases = np.where(mesh.vertex_creases > 0.5, 1.0, 0.0)
    return mesh


def moved_copy(mesh, positions):
    out = mesh.copy()
    out.positions = np.asarray(positions, float)
    return out


def cage_for(scheme, name="mixed_closed", seed=0, settled=False):
    """A creased cage for ``scheme`` whose preparation does not depend on positions:
    triangle schemes get triangles (their quads would be split along the shorter
    diagonal, which moves with the cage)."""
    mesh = creased(name, seed, settled)
    return triangulate(mesh) if scheme in TRIANGLE else mesh


# ---------------------------------------------------------------- evaluate
@pytest.mark.parametrize("scheme", ALL_SCHEMES)
@pytest.mark.parametrize("limit", [False, True], ids=["levels", "limit"])
def test_evaluate_gives_the_positions_of_subdivide(scheme, limit):
    for name, levels in (("mixed_closed", 1), ("mixed_closed", 2), ("open_grid", 2)):
        mesh = creased(name, seed=1, settled=limit)
        refiner = Refiner(mesh, scheme, levels, limit=limit)
        expected = schemes.subdivide(mesh, scheme, levels, limit=limit).positions
        assert np.allclose(refiner.evaluate(mesh.positions), expected,
                           rtol=0, atol=1e-12), (name, levels)


@pytest.mark.parametrize("scheme", ALL_SCHEMES)
@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
def test_moved_cage_through_cached_stencils_equals_a_fresh_subdivision(scheme, boundary):
    for name, limit in (("mixed_closed", False), ("mixed_open", True)):
        mesh = cage_for(scheme, name, seed=2, settled=limit)
        refiner = Refiner(mesh, scheme, 2, boundary=boundary, limit=limit)
        rng = np.random.default_rng(3)
        for _ in range(2):                      # the same refiner, twice
            moved = mesh.positions + rng.normal(0, 0.2, mesh.positions.shape)
            fresh = schemes.subdivide(moved_copy(mesh, moved), scheme, 2,
                                      boundary=boundary, limit=limit)
            assert np.allclose(refiner.evaluate(moved), fresh.positions,
                               rtol=0, atol=1e-11), name
        # the refiner's own result is unchanged by those evaluations
        assert np.allclose(refiner.result().positions,
                           schemes.subdivide(mesh, scheme, 2, boundary=boundary,
                                             limit=limit).positions, atol=1e-12)


@pytest.mark.parametrize("scheme", ALL_SCHEMES)
def test_composed_stencil_applies_like_evaluate(scheme):
    mesh = creased("mixed_open", seed=4, settled=True)
    for limit in (False, True):
        refiner = Refiner(mesh, scheme, 2, limit=limit)
        stencil = refiner.stencil()
        assert (stencil.n_rows, stencil.n_cols) == (refiner.topology.n_vertices,
                                                    mesh.n_vertices)
        data = np.random.default_rng(5).normal(size=(mesh.n_vertices, 3))
        assert np.allclose(stencil.apply(data), refiner.evaluate(data), atol=1e-11)
        assert np.allclose(stencil.row_sums(), 1.0, atol=1e-12), "every mask is affine"


@pytest.mark.parametrize("scheme", ALL_SCHEMES)
def test_evaluate_is_column_by_column_for_any_shape(scheme):
    mesh = creased("mixed_closed", seed=6, settled=True)
    refiner = Refiner(mesh, scheme, 2, limit=True)
    data = np.random.default_rng(7).normal(size=(mesh.n_vertices, 5))
    out = refiner.evaluate(data)
    columns = np.stack([refiner.evaluate(data[:, k]) for k in range(5)], axis=1)
    assert out.shape == (refiner.topology.n_vertices, 5)
    assert np.allclose(out, columns, rtol=0, atol=1e-12)
    cube = data[:, :3].reshape(-1, 1, 3) * np.array([1.0, -2.0])[:, None]   # (N, 2, 3)
    shaped = refiner.evaluate(cube)
    assert shaped.shape == (len(out), 2, 3)
    assert np.allclose(shaped[:, 0], out[:, :3]) and np.allclose(shaped[:, 1], -2 * out[:, :3])


@pytest.mark.parametrize("scheme", ALL_SCHEMES)
def test_evaluate_commutes_with_affine_maps(scheme):
    mesh = creased("mixed_open", seed=8, settled=True)
    refiner = Refiner(mesh, scheme, 2, limit=True)
    rng = np.random.default_rng(9)
    matrix, shift = rng.normal(size=(3, 3)), rng.normal(size=3)
    base = refiner.evaluate(mesh.positions)
    assert np.allclose(refiner.evaluate(mesh.positions @ matrix + shift),
                       base @ matrix + shift, atol=1e-10)
    assert np.allclose(refiner.evaluate(np.ones(mesh.n_vertices)), 1.0, atol=1e-12)


def test_evaluate_refuses_the_wrong_number_of_values():
    mesh = meshes.cube()
    refiner = Refiner(mesh, "catmull_clark", 1)
    with pytest.raises(schemes.OptionError, match="expected 8 values, got 7"):
        refiner.evaluate(mesh.positions[:7])


def test_limit_false_stops_at_the_last_level():
    mesh = creased("cube", seed=10)
    refiner = Refiner(mesh, "catmull_clark", 2, limit=True)
    plain = schemes.subdivide(mesh, "catmull_clark", 2).positions
    assert np.allclose(refiner.evaluate(mesh.positions, limit=False), plain, atol=1e-12)
    assert not np.allclose(refiner.evaluate(mesh.positions), plain, atol=1e-3)


# ---------------------------------------------------------- face prediction
def triangles_of(mesh):
    return int((mesh.face_sizes - 2).sum())


def counted_faces(scheme, mesh, levels):
    """Face counts from the splits' counting rules (not from the code)."""
    if levels == 0:
        return mesh.n_faces
    sizes = mesh.face_sizes
    if scheme in ("simple", "catmull_clark"):          # m-gon -> m quads, then 4 each
        return int(sizes.sum()) * 4 ** (levels - 1)
    if scheme == "kobbelt":                            # quadrangulated first if needed
        quads = mesh.n_faces if (sizes == 4).all() else int(sizes.sum())
        return quads * 4 ** levels
    if scheme in ("loop", "butterfly"):                # n-gon -> n - 2, then 1 -> 4
        return triangles_of(mesh) * 4 ** levels
    if scheme in ("sqrt3", "sqrt3_interpolating"):     # 1 -> 3 per step
        return triangles_of(mesh) * 3 ** levels
    raise KeyError(scheme)


@pytest.mark.parametrize("scheme", PRIMAL)
def test_predict_faces_is_exact_for_the_primal_schemes(scheme):
    for name in MESHES:
        mesh = creased(name, seed=11)
        for levels in (0, 1, 2, 3):
            predicted = predict_faces(mesh, scheme, levels)
            assert predicted == counted_faces(scheme, mesh, levels), (name, levels)
            if levels < 3:
                real = schemes.subdivide(mesh, scheme, levels).n_faces
                assert predicted == real, (name, levels)


@pytest.mark.parametrize("scheme", DUAL)
def test_predict_faces_bounds_the_dual_schemes(scheme):
    exact_somewhere = False
    for name in MESHES:
        for mesh in (meshes.ALL[name](), creased(name, seed=12)):
            for levels in ((1, 2, 3) if name == "mixed_open" else (1, 2)):
                predicted = predict_faces(mesh, scheme, levels)
                for boundary in ("edge_only", "edge_and_corner"):
                    for use_creases in (True, False):
                        real = schemes.subdivide(mesh, scheme, levels, boundary=boundary,
                                                 use_creases=use_creases).n_faces
                        assert real <= predicted, (name, levels, boundary, use_creases)
                real = schemes.subdivide(mesh, scheme, levels,
                                         boundary="edge_and_corner").n_faces
                # exact for the default creases with corners kept (its docstring)
                assert predicted == real, (name, levels)
                exact_somewhere |= predicted == schemes.subdivide(mesh, scheme, levels).n_faces
    assert exact_somewhere


def test_predict_faces_ignores_the_options_that_do_not_change_counts():
    mesh = meshes.mixed_open()
    assert predict_faces(mesh, "catmull_clark", 2, boundary="edge_and_corner", limit=True,
                         use_creases=False, uv_smooth="none") == 4 * mesh.n_corners


# ------------------------------------------------------------------ prepare
def polygon_vector_area(points):
    return 0.5 * np.cross(points, np.roll(points, -1, axis=0)).sum(axis=0)


def flat_convex_mesh():
    """A flat (z = 0) open mesh of convex counter-clockwise faces: a regular hexagon,
    ringed by a pentagon, four trapezoids and two triangles."""
    angles = np.arange(6) * np.pi / 3
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros(6)], axis=1)
    tip = 1.9 * np.array([np.cos(np.pi / 6), np.sin(np.pi / 6), 0.0])
    positions = np.concatenate([ring, 2 * ring, [tip]])
    faces = [[0, 1, 2, 3, 4, 5], [0, 6, 12, 7, 1], [2, 8, 9], [2, 9, 3]]
    faces += [[i, 6 + i, 6 + (i + 1) % 6, (i + 1) % 6] for i in (1, 3, 4, 5)]
    flat = schemes.PolyMesh.from_faces(positions, faces)
    for face in flat.faces():
        p = flat.positions[list(face), :2]
        edge = np.roll(p, -1, axis=0) - p
        turn = edge[:, 0] * np.roll(edge, -1, axis=0)[:, 1] - \
            edge[:, 1] * np.roll(edge, -1, axis=0)[:, 0]
        assert (turn > 0).all(), "precondition: convex, counter-clockwise"
    return flat


def inside_convex(point, polygon):
    edge = np.roll(polygon, -1, axis=0) - polygon
    rel = point - polygon
    return bool((edge[:, 0] * rel[:, 1] - edge[:, 1] * rel[:, 0] > 1e-12).all())


@pytest.mark.parametrize("name", ["mixed_open", "mixed_closed", "suzanne"])
def test_prepare_triangulates_each_face_into_its_own_triangles(name):
    mesh = meshes.ALL[name]()
    prepared = prepare(mesh, get_scheme("loop"), get_scheme("loop").check_options({}))
    assert prepared.step is None, "triangulating adds no points"
    tri = prepared.mesh
    assert (tri.face_sizes == 3).all()
    origin = prepared.face_origin
    assert np.array_equal(np.bincount(origin, minlength=mesh.n_faces), mesh.face_sizes - 2)
    assert np.all(np.diff(origin) >= 0), "each face's triangles together, in order"
    faces, triangles = mesh.faces(), tri.faces()
    area = np.zeros((mesh.n_faces, 3))
    for t, f in zip(triangles, origin):
        assert set(t) <= set(faces[f])
        area[f] += polygon_vector_area(tri.positions[list(t)])
    for f, face in enumerate(faces):
        # the triangles tile the polygon with its orientation: same vector area
        assert np.allclose(area[f], polygon_vector_area(mesh.positions[list(face)]),
                           atol=1e-12)


def test_prepared_triangles_lie_inside_their_flat_origin_faces():
    mesh = flat_convex_mesh()
    prepared = prepare(mesh, get_scheme("loop"), get_scheme("loop").check_options({}))
    for t, f in zip(prepared.mesh.faces(), prepared.face_origin):
        centroid = prepared.mesh.positions[list(t), :2].mean(axis=0)
        assert inside_convex(centroid, mesh.positions[list(mesh.faces()[f]), :2])


def test_prepare_quadrangulates_into_one_quad_per_corner():
    mesh = flat_convex_mesh()
    kobbelt = get_scheme("kobbelt")
    prepared = prepare(mesh, kobbelt, kobbelt.check_options({}))
    quads = prepared.mesh
    assert (quads.face_sizes == 4).all() and quads.n_faces == mesh.n_corners
    assert np.array_equal(prepared.face_origin, np.repeat(np.arange(mesh.n_faces),
                                                          mesh.face_sizes))
    points = prepared.step.apply(mesh.positions)
    assert np.allclose(points, quads.positions)
    faces = mesh.faces()
    corner_faces = np.repeat(np.arange(mesh.n_faces), mesh.face_sizes)
    for c, (quad, f) in enumerate(zip(quads.faces(), prepared.face_origin)):
        face = faces[f]
        polygon = mesh.positions[list(face)]
        i = c - int(mesh.face_offsets[f])
        assert corner_faces[c] == f
        v, nxt, prv = polygon[i], polygon[(i + 1) % len(face)], polygon[i - 1]
        expected = [v, (v + nxt) / 2, polygon.mean(axis=0), (v + prv) / 2]
        got = points[list(quad)]
        # the same four points in the same cyclic order (the quad may start anywhere)
        assert any(np.allclose(np.roll(got, k, axis=0), expected) for k in range(4)), c
        assert inside_convex(got[:, :2].mean(axis=0), polygon[:, :2])
        assert np.allclose(polygon_vector_area(got)[2] > 0, True)


def test_prepare_keeps_quads_and_as_is_meshes():
    mesh = meshes.mixed_open()
    for scheme in ("catmull_clark", "doo_sabin", "mid_edge"):
        s = get_scheme(scheme)
        prepared = prepare(mesh, s, s.check_options({}))
        assert prepared.mesh is mesh and prepared.step is None
        assert np.array_equal(prepared.face_origin, np.arange(mesh.n_faces))
    cube = meshes.cube()
    kobbelt = get_scheme("kobbelt")
    prepared = prepare(cube, kobbelt, kobbelt.check_options({}))
    assert prepared.mesh is cube and prepared.step is None, "quads need no split"


def test_quadrangulate_carries_edge_creases_to_both_halves():
    mesh = schemes.PolyMesh.from_faces(meshes.mixed_open().positions,
                                       meshes.mixed_open().faces(),
                                       edge_creases={(0, 1): 0.7, (2, 6): 0.3},
                                       vertex_creases={5: 0.4})
    quads, step = quadrangulate(mesh)
    points = step.apply(mesh.positions)
    creased = quads.edge_crease_dict()
    expected_halves = {}
    for (a, b), c in ((0, 1), 0.7), ((2, 6), 0.3):
        mid = (mesh.positions[a] + mesh.positions[b]) / 2
        m = int(np.flatnonzero(np.all(np.isclose(points, mid), axis=1))[0])
        expected_halves[tuple(sorted((a, m)))] = c
        expected_halves[tuple(sorted((b, m)))] = c
    assert creased == pytest.approx(expected_halves)
    assert quads.vertex_creases[5] == pytest.approx(0.4)
    assert np.count_nonzero(quads.vertex_creases) == 1


# ------------------------------------------------------------------- budget
@pytest.mark.parametrize("scheme", ALL_SCHEMES)
def test_face_budget_refuses_before_refining(scheme, monkeypatch):
    mesh = meshes.mixed_closed()
    count = predict_faces(mesh, scheme, 2)
    Refiner(mesh, scheme, 2, max_faces=count)           # exactly the budget: accepted
    calls = []
    instance = get_scheme(scheme)
    monkeypatch.setattr(instance, "refine", lambda *a, **k: calls.append(a))
    monkeypatch.setattr(instance, "base_level", lambda *a, **k: calls.append(a))
    message = (f"{scheme} at 2 levels would make {count:,} faces, over the budget of "
               f"{count - 1:,}; lower the levels or raise the budget")
    with pytest.raises(schemes.BudgetError, match=f"^{re.escape(message)}$"):
        Refiner(mesh, scheme, 2, max_faces=count - 1)
    with pytest.raises(schemes.BudgetError):
        schemes.subdivide(mesh, scheme, 2, max_faces=count - 1)
    assert calls == []


def test_the_global_face_budget_applies_when_max_faces_is_not_given(monkeypatch):
    previous = schemes.get_face_budget()
    try:
        schemes.set_face_budget(95)
        with pytest.raises(schemes.BudgetError, match="would make 96 faces, over the "
                                                      "budget of 95"):
            Refiner(meshes.cube(), "catmull_clark", 2)
        schemes.set_face_budget(96)
        assert Refiner(meshes.cube(), "catmull_clark", 2).topology.n_faces == 96
    finally:
        schemes.set_face_budget(previous)


# ----------------------------------------------------------------- levels 0
@pytest.mark.parametrize("scheme", ALL_SCHEMES)
def test_zero_levels_return_an_independent_copy(scheme):
    mesh = creased("mixed_open", seed=13)
    mesh.uv_maps["UVMap"] = np.random.default_rng(14).random((mesh.n_corners, 2))
    out = schemes.subdivide(mesh, scheme, 0)
    assert out is not mesh and out.faces() == mesh.faces()
    for name in ("positions", "edges", "edge_creases", "vertex_creases"):
        assert np.array_equal(getattr(out, name), getattr(mesh, name))
        assert not np.shares_memory(getattr(out, name), getattr(mesh, name)), name
    assert np.array_equal(out.uv_maps["UVMap"], mesh.uv_maps["UVMap"])
    assert not np.shares_memory(out.uv_maps["UVMap"], mesh.uv_maps["UVMap"])
    out.positions[0] += 1.0
    assert not np.allclose(out.positions[0], mesh.positions[0])
    assert predict_faces(mesh, scheme, 0) == mesh.n_faces


def test_zero_levels_evaluate_to_the_input_points():
    mesh = meshes.mixed_open()
    refiner = Refiner(mesh, "catmull_clark", 0, limit=True)
    assert refiner.steps == [] and refiner.limit_step is None
    assert np.array_equal(refiner.evaluate(mesh.positions), mesh.positions)


# ------------------------------------------------- threads: the same numbers
@pytest.mark.parametrize("scheme", ["catmull_clark", "loop", "doo_sabin"])
@pytest.mark.parametrize("limit", [False, True])
def test_evaluating_the_cage_while_refining_gives_the_same_result(scheme, limit):
    """``evaluate_cage=True`` carries the positions through each level on a
    worker thread; the result is bit for bit the one ``result()`` computes
    afterwards, creases, corners and all."""
    mesh = meshes.suzanne()
    if scheme != "doo_sabin":        # (Doo-Sabin's limit refuses decaying creases)
        mesh = meshes.with_random_creases(mesh, 5)
    plain = Refiner(mesh, scheme, 2, limit=limit).result()
    eager = Refiner(mesh, scheme, 2, limit=limit, evaluate_cage=True).result()
    assert np.array_equal(plain.positions, eager.positions)
    assert np.array_equal(plain.corner_verts, eager.corner_verts)
    assert np.array_equal(plain.edge_creases, eager.edge_creases)


def test_stencil_columns_on_threads_equal_one_thread():
    """Large applications run x, y, z on a pool; each column is summed as on
    one thread, so the numbers are identical."""
    from schemes.core import threads
    mesh = meshes.torus_grid(60, 40)
    refiner = Refiner(mesh, "catmull_clark", 2, limit=True)
    before = threads.threads()
    try:
        threads.set_threads(1)
        one = refiner.evaluate(mesh.positions)
        threads.set_threads(3)
        many = refiner.evaluate(mesh.positions)
    finally:
        threads.set_threads(before)
    assert np.array_equal(one, many)


def test_evaluate_cage_must_be_a_bool():
    with pytest.raises(schemes.OptionError):
        Refiner(meshes.cube(), "catmull_clark", 1, evaluate_cage="yes")
