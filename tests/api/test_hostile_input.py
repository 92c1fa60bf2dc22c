"""Issue 17, case by case: hostile input returns a valid result or raises a
SubdivisionError naming the argument and the value, quickly, and never hangs.

Each test runs ``within`` a time limit far above what the case takes (well
under a second unless the test says otherwise), so a machine shared with
other jobs does not fail it while a hang still does.  The generated cases are
in test_fuzz.py.
"""

import re

import numpy as np
import pytest

import meshes
import schemes
from hostile import BROKEN_TOPOLOGY, cube_with_uv, ngon, within
from schemes.catalog import get_scheme
from schemes.surface import bounds, bounds_configurations, eigen

LIMIT = 10.0          # seconds; every case here takes well under 1 s alone
CUBE = meshes.cube()
POINTS = meshes.cube().positions


def refuses(error, message, call, limit=LIMIT):
    """``call()`` raises ``error`` matching ``message`` within ``limit`` seconds."""
    with within(limit):
        with pytest.raises(error, match=message):
            call()


# ------------------------------------------------------------------ hangs
@pytest.mark.parametrize("scheme", ["catmull_clark", "loop", "butterfly", "kobbelt"])
def test_a_nan_uv_is_refused_not_an_endless_grouping(scheme):
    refuses(schemes.GeometryError, r"uv map 'UVMap' has a non-finite value at corner 3",
            lambda: schemes.subdivide(cube_with_uv(nan_corner=3), scheme, 1))


def test_uv_grouping_ends_even_on_nan():
    """fvar.uv_groups itself (the loop that never shrank): a NaN value is its own group."""
    from schemes.refinement.fvar import uv_groups
    uv = cube_with_uv().uv_maps["UVMap"].copy()
    uv[3] = np.nan
    with within(LIMIT):
        group = uv_groups(schemes.Topology.of_mesh(CUBE), uv)
    assert group[3] == 3 and (group >= 0).all()


@pytest.mark.parametrize("name", ["non-manifold edge", "bow-tie"])
def test_intersect_ray_refuses_what_subdivide_refuses(name):
    make, message = BROKEN_TOPOLOGY[name]
    refuses(schemes.TopologyError, message,
            lambda: schemes.intersect_ray(make(), "catmull_clark", [0.2, 0.1, 5], [0, 0, -1]))


@pytest.mark.parametrize("name", list(BROKEN_TOPOLOGY))
def test_split_region_refuses_what_subdivide_refuses(name):
    make, message = BROKEN_TOPOLOGY[name]
    with pytest.raises(schemes.TopologyError, match=message):
        schemes.subdivide(make(), "loop", 1)
    refuses(schemes.TopologyError, message, lambda: schemes.split_region(make(), "loop", [0]))


@pytest.mark.parametrize("scheme", ["doo_sabin", "loop", "sqrt3", "sqrt3_interpolating",
                                    "mid_edge", "catmull_clark"])
@pytest.mark.parametrize("levels", [10 ** 9, 10 ** 20])
def test_huge_levels_are_refused_at_once(scheme, levels):
    refuses(schemes.OptionError, "levels must be at most 64",
            lambda: schemes.subdivide(CUBE, scheme, levels), limit=2.0)


@pytest.mark.parametrize("scheme", schemes.SCHEMES)
def test_levels_up_to_the_cap_get_a_short_budget_error(scheme):
    for levels in (40, 64):
        with within(LIMIT):
            with pytest.raises(schemes.BudgetError) as error:
                schemes.subdivide(CUBE, scheme, levels)
        assert len(str(error.value)) < 160, str(error.value)


def test_dual_schemes_predict_open_meshes_quickly():
    """Mid-Edge's old lower bound collapsed on open meshes, so the prediction
    refined the topology until it passed the budget (minutes)."""
    quad = schemes.PolyMesh.from_faces(np.eye(4, 3), [[0, 1, 2, 3]])
    for scheme in ("mid_edge", "doo_sabin"):
        for levels in (30, 64):
            refuses(schemes.BudgetError, "over the budget",
                    lambda: schemes.subdivide(quad, scheme, levels))


def test_dual_lower_bounds_stay_below_the_exact_counts():
    """The bounds the prediction refuses with never exceed the real count."""
    from schemes.catalog import doo_sabin, mid_edge
    for mesh in (meshes.open_grid(3, 2), meshes.mixed_open(), meshes.cube(), ngon(5),
                 meshes.with_random_creases(meshes.mixed_closed(), 3)):
        for levels in range(1, 5):
            top = schemes.Topology.of_mesh(mesh)
            for scheme, module in (("doo_sabin", doo_sabin), ("mid_edge", mid_edge)):
                exact = schemes.subdivide(mesh, scheme, levels).n_faces
                assert module.smooth_lower_bound(top, levels) <= exact
            exact = schemes.subdivide(mesh, "mid_edge", levels,
                                      boundary="edge_and_corner").n_faces
            assert mid_edge.growth_lower_bound(top, levels) <= exact


@pytest.mark.slow
def test_limit_bounds_at_a_rough_tension_finishes():
    """Butterfly at tension 0.1 never converged (the sampled rows tripled per
    level: > 300 s).  Its deviations shrink by only about 0.85 a level, so the
    sampling stops at level 2 and the rough bound is used (about 2 s); it stays
    above the deepest value the row-capped sampling reached (2.373 at level 6)."""
    with within(20):
        lo, hi = schemes.limit_bounds(CUBE, "butterfly", tension=0.1)
    assert hi[0] > 2.373 and np.allclose(lo, -hi)


def test_sampling_stops_at_the_row_cap(monkeypatch):
    monkeypatch.setattr(bounds, "MAX_SAMPLED_ROWS", 2_000)
    mesh = bounds_configurations.fan(6, True, False, rings=4, seed=1)
    result = bounds._run(get_scheme("butterfly"),
                         {"triangulate": True, "tension": 0.0625, "variant": "modified"},
                         "edge_only", mesh, None, levels=bounds.MAX_LEVELS)
    assert result["capped"] and result["rows"] <= 2_000 and len(result["sampled"]) >= 1


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_limit_evaluation_on_a_400_sided_face(scheme):
    """The eigen-analysis at the centre of a 400-gon (one SVD per eigenvalue):
    63 s for Catmull-Clark; now split by the ring's rotational symmetry
    (surface/eigen.py), about a second."""
    with within(20):
        normals = schemes.LimitEvaluator(ngon(400), scheme).vertex_normals(1, strict=False)
    finite = np.isfinite(normals).all(axis=1)
    assert finite.sum() > 0.9 * len(normals)
    assert np.allclose(np.abs(normals[finite, 2]), 1.0)        # a flat face


@pytest.mark.parametrize("scheme, n", [("catmull_clark", 47), ("catmull_clark", 60),
                                       ("loop", 96), ("loop", 110)])
def test_large_valence_eigenspaces_agree_with_the_null_spaces(scheme, n, monkeypatch):
    """Above NULL_SPACE_SIZE the eigenvectors come from the rotational split:
    the evaluated surface agrees with the SVD null spaces to round-off."""
    from schemes.surface import stam
    rules = stam.RULES[scheme]
    q = np.random.default_rng(n).random((200, 2)) * [1, 1]
    if rules.size == 3:
        q = q[q.sum(axis=1) <= 1]
    options = {"beta": "loop"} if scheme == "loop" else {}
    fast = stam.Eigenstructure(rules, n, options)
    assert rules.ring_size(n) > eigen.NULL_SPACE_SIZE
    monkeypatch.setattr(stam, "NULL_SPACE_SIZE", 10 ** 9)
    slow = stam.Eigenstructure(rules, n, options)
    for a, b in zip(stam.stam_weights(rules, fast, q, options),
                    stam.stam_weights(rules, slow, q, options)):
        assert np.abs(a - b).max() < 1e-10


# ------------------------------------------------------- exceptions escaping
@pytest.mark.parametrize("call", [
    lambda: schemes.subdivide(CUBE, "loop", 10000),
    lambda: schemes.subdivide_curve(POINTS, "chaikin", 20000),
    lambda: schemes.LimitEvaluator(CUBE, "catmull_clark").vertex_normals(10 ** 6),
    lambda: schemes.subdivide_selected(CUBE, np.ones(6, bool), "catmull_clark", 10000),
    lambda: schemes.predict_faces(CUBE, "doo_sabin", 3000)], ids=[
        "subdivide", "subdivide_curve", "vertex_normals", "subdivide_selected", "predict"])
def test_huge_levels_everywhere_get_a_short_message(call):
    with within(LIMIT):
        with pytest.raises(schemes.OptionError, match="levels must be at most 64") as error:
            call()
    assert len(str(error.value)) < 100


@pytest.mark.parametrize("faces, error, message", [
    ([[0, 1, 2 ** 70]], schemes.TopologyError,
     "face 0 uses vertex 1180591620717411303424, out of range for 8 vertices"),
    (np.array([[0, 1, 2 ** 63 + 5]], dtype=np.uint64), schemes.TopologyError,
     "face 0 uses vertex 9223372036854775813, out of range"),
    (5, schemes.TopologyError, "faces must be a list"),
    (["abc"], schemes.TopologyError, "face 0 is not a sequence"),
    ([[0, 1, 2.5]], schemes.TopologyError, "non-integer vertex index 2.5")])
def test_from_faces_refuses_bad_indices(faces, error, message):
    refuses(error, re.escape(message) if "(" not in message else message,
            lambda: schemes.PolyMesh.from_faces(POINTS, faces))


@pytest.mark.parametrize("creases, message", [
    ({(0, 1, 3): 1.0}, r"keys must be vertex pairs \(i, j\), got \(0, 1, 3\)"),
    ({0: 1.0}, r"keys must be vertex pairs \(i, j\), got 0"),
    ({(0.5, 1.5): 1.0}, "keys must be whole numbers, got 0.5"),
    ({(0, 1): "x"}, "values must be numbers"),
    ({(0, 2 ** 62): 1.0}, "not an edge of the mesh"),
    ("bad", "edge_creases must be")])
def test_from_faces_refuses_bad_crease_specs(creases, message):
    refuses(schemes.SubdivisionError, message,
            lambda: meshes.cube(edge_creases=creases))


@pytest.mark.parametrize("uv, message", [
    (np.zeros(24), r"must have shape \(24, 2\).*got \(24,\)"),
    (np.zeros((24, 3)), r"must have shape \(24, 2\).*got \(24, 3\)"),
    (np.zeros(23), "has 23 values, the mesh has 24 corners"),
    (5, "has no rows")])
def test_uv_maps_must_be_one_pair_per_corner(uv, message):
    refuses(schemes.GeometryError, message,
            lambda: schemes.PolyMesh.from_faces(POINTS, meshes.CUBE_FACES, uv_maps={"u": uv}))


@pytest.mark.parametrize("call, message", [
    (lambda: schemes.subdivide(CUBE, "catmull_clark", max_faces=float("nan")),
     "max_faces must be a whole number >= 1, got nan"),
    (lambda: schemes.subdivide(CUBE, "catmull_clark", max_faces=float("inf")),
     "max_faces must be a whole number >= 1, got inf"),
    (lambda: schemes.subdivide(CUBE, "catmull_clark", max_faces=0.5), "got 0.5"),
    (lambda: schemes.set_face_budget(float("nan")), "the face budget must be a whole number"),
    (lambda: schemes.subdivide_curve(POINTS, "chaikin", 1, max_points=float("nan")),
     "max_points must be a whole number >= 1, got nan")])
def test_budgets_must_be_whole_numbers(call, message):
    budget = schemes.get_face_budget()
    refuses(schemes.OptionError, message, call)
    assert schemes.get_face_budget() == budget


def test_a_whole_float_budget_is_fine():
    assert schemes.subdivide(CUBE, "catmull_clark", max_faces=1e6).n_faces == 24


@pytest.mark.parametrize("values, message", [
    (None, "the values to evaluate must be numbers, got None"),
    (5.0, "expected 8 values, got a single number 5.0"),
    ("abc", "must be numbers"),
    (np.zeros((7, 3)), "expected 8 values, got 7")])
def test_refiner_evaluate_refuses_what_is_not_one_row_per_vertex(values, message):
    refiner = schemes.Refiner(CUBE, "catmull_clark", 1)
    refuses(schemes.OptionError, message, lambda: refiner.evaluate(values))


def test_refiner_evaluate_of_no_columns_is_empty():
    refiner = schemes.Refiner(CUBE, "catmull_clark", 1)
    assert refiner.evaluate(np.zeros((8, 0))).shape == (26, 0)


@pytest.mark.parametrize("call", [
    lambda m: schemes.subdivide(m, "loop"), lambda m: schemes.Refiner(m, "loop"),
    lambda m: schemes.split_region(m, "loop", [0]),
    lambda m: schemes.subdivide_selected(m, [True], "loop"),
    lambda m: schemes.limit_bounds(m, "loop"), lambda m: schemes.predict_faces(m, "loop", 1),
    lambda m: schemes.LimitEvaluator(m, "loop"),
    lambda m: schemes.intersect_ray(m, "loop", [0, 0, 1], [0, 0, -1]),
    lambda m: schemes.adaptive_subdivide(m, "loop")],
    ids=["subdivide", "Refiner", "split_region", "subdivide_selected", "limit_bounds",
         "predict_faces", "LimitEvaluator", "intersect_ray", "adaptive_subdivide"])
@pytest.mark.parametrize("mesh", [[1, 2], None, "cube"])
def test_a_mesh_that_is_not_a_polymesh(call, mesh):
    refuses(schemes.OptionError, f"needs a PolyMesh as its mesh, got {type(mesh).__name__}",
            lambda: call(mesh))


@pytest.mark.parametrize("args, message", [
    (([np.nan], [0.5], [0.5]), "face_ids must be whole numbers, got nan"),
    (([0, 1], [0.5, 0.5, 0.5], [0.5]), "face_ids, u and v must have the same length, got 2, 3"),
    ((0.7, 0.5, 0.5), "face_ids must be whole numbers, got 0.7"),
    (([0], ["a"], [0.5]), "u must be numbers"),
    (([99], [0.5], [0.5]), r"face ids must be in 0\.\.5"),
    (([0], [np.nan], [0.5]), "outside the patch domain")])
def test_limit_evaluate_refuses_bad_parameters(args, message):
    refuses(schemes.OptionError, message,
            lambda: schemes.limit_evaluate(CUBE, "catmull_clark", *args))


@pytest.mark.parametrize("call, message", [
    (lambda: schemes.intersect_ray(CUBE, "catmull_clark", [0, 5], [0, 0, -1]),
     r"the ray's origin must be 3 numbers, got shape \(2,\)"),
    (lambda: schemes.intersect_ray(CUBE, "catmull_clark", [0, 0, 5], [0, 0, -1, 0]),
     r"the ray's direction must be 3 numbers, got shape \(4,\)"),
    (lambda: schemes.RayIntersector(CUBE, "catmull_clark").intersect_many(
        np.zeros((2, 3)), [[0, 0, 1]] * 3), "2 origins but 3 directions"),
    (lambda: schemes.intersect_ray(CUBE, "catmull_clark", [0, 0, 5], [0, 0, np.nan]),
     r"the ray's direction must be finite, got \(0.0, 0.0, nan\)"),
    (lambda: schemes.intersect_ray(CUBE, "catmull_clark", [0, 0, 5], [0, 0, 0]),
     "the ray's direction must not be zero"),
    (lambda: schemes.intersect_ray(CUBE, "catmull_clark", [0, 0, 5], [0, 0, -1],
                                   max_depth=2.5), "max_depth must be a whole number"),
    (lambda: schemes.intersect_ray(CUBE, "catmull_clark", [0, 0, 5], [0, 0, -1],
                                   tolerance="x"), "tolerance must be a finite number")])
def test_intersect_ray_refuses_bad_rays(call, message):
    refuses(schemes.OptionError, message, call)


def test_rays_on_nothing_and_no_rays():
    empty = schemes.PolyMesh.from_faces(np.zeros((0, 3)), [])
    with within(LIMIT):
        assert schemes.intersect_ray(empty, "catmull_clark", [0, 0, 5], [0, 0, -1]) is None
        assert schemes.RayIntersector(CUBE, "catmull_clark").intersect_many(
            np.zeros((0, 3)), np.zeros((0, 3))) == []


def test_ray_directions_of_any_length_hit_alike():
    hits = [schemes.intersect_ray(CUBE, "catmull_clark", [0.1, 0.2, 5], [0, 0, -s])
            for s in (1.0, 1e300, 1e-300, 3.0)]
    assert all(h is not None for h in hits)
    for h in hits[1:]:
        assert h.t == hits[0].t and np.array_equal(h.point, hits[0].point)


@pytest.mark.parametrize("kwargs, message", [
    ({"camera": {}}, "camera needs a 'matrix'"),
    ({"camera": "x"}, "camera must be a dict"),
    ({"camera": {"matrix": np.eye(4), "type": "ORTHO", "ortho_scale": 0}},
     r"camera\['ortho_scale'\] must be positive, got 0"),
    ({"camera": {"position": [0, 0, 9], "resolution": (0, 10)}}, "resolution'] must be positive"),
    ({"camera": {"position": [0, 0, 9], "lens": "50"}}, r"camera\['lens'\] must be a finite"),
    ({"camera": {"position": [0, 0, 9], "zoom": 2}}, "camera has no key 'zoom'"),
    ({"camera": {"matrix": np.eye(3)}}, r"camera\['matrix'\] must be an \(n, 4\) array"),
    ({"uv_smooth": "bogus"}, "uv_smooth must be one of"),
    ({"flatness": "x"}, "flatness must be a finite number"),
    ({"camera": {"position": [0, 0, 9]}, "pixel_tolerance": 0}, "pixel_tolerance must be positive"),
    ({"balance": "yes"}, "balance must be True or False")])
def test_adaptive_subdivide_refuses_bad_options(kwargs, message):
    refuses(schemes.OptionError, message,
            lambda: schemes.adaptive_subdivide(CUBE, "catmull_clark", max_level=2, **kwargs))


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_adaptive_on_loose_vertices_is_empty(scheme):
    loose = schemes.PolyMesh.from_faces(POINTS, [])
    with within(LIMIT):
        out = schemes.adaptive_subdivide(loose, scheme, limit_normals=True)
    assert out.n_faces == 0 and out.n_vertices == 0
    assert out.point_attributes["limit_normal"].shape == (0, 3)


# ---------------------------------------------------- wrong or silent results
def test_a_kernel_of_huge_taps_is_normalised_without_overflow():
    points = np.random.default_rng(1).random((5, 3))
    with within(LIMIT):
        huge = schemes.subdivide_curve(points, kernel=[1e308] * 4)
    assert np.array_equal(huge, schemes.subdivide_curve(points, kernel=[1, 1, 1, 1]))
    tiny = schemes.subdivide_curve(points, kernel=[1e-320, 3e-320, 3e-320, 1e-320])
    assert np.allclose(tiny, schemes.subdivide_curve(points, "chaikin"), atol=1e-15)


@pytest.mark.parametrize("name", ["bow-tie", "Möbius strip", "non-manifold edge"])
def test_subdivide_selected_refuses_what_subdivide_refuses(name):
    make, message = BROKEN_TOPOLOGY[name]
    mesh = make()
    refuses(schemes.TopologyError, message, lambda: schemes.subdivide_selected(
        mesh, np.ones(mesh.n_faces, bool), "catmull_clark"))


def test_subdivide_selected_keeps_loose_edges():
    grid = meshes.open_grid(2, 1)
    wire = schemes.PolyMesh(grid.positions, grid.face_offsets, grid.corner_verts,
                            edges=np.vstack([grid.edges, [[0, 4]]]),
                            corner_edges=grid.corner_edges)
    result, new = schemes.subdivide_selected(wire, [True, False], "catmull_clark")
    schemes.Topology.of_mesh(result, loose_edges=True)
    assert new.sum() == 4


@pytest.mark.parametrize("selection, message", [
    (np.full(6, 0.5), "True or False per face"), ("abc", "True or False per face"),
    (np.ones(5, bool), r"the selection has \(5,\) entries for 6 faces")])
def test_subdivide_selected_refuses_bad_selections(selection, message):
    refuses(schemes.GeometryError, message,
            lambda: schemes.subdivide_selected(CUBE, selection, "loop"))


def test_split_region_takes_subdivides_keywords():
    region = schemes.split_region(CUBE, "loop", [0], boundary="edge_and_corner", limit=True)
    refiner = region.refiner(1)
    assert refiner.boundary == "edge_and_corner" and refiner.limit
    refuses(schemes.OptionError, "boundary must be one of",
            lambda: schemes.split_region(CUBE, "loop", [0], boundary="all"))


@pytest.mark.parametrize("call, message", [
    (lambda: schemes.subdivide(CUBE, "loop", triangulate="no"),
     "triangulate must be True or False, got 'no'"),
    (lambda: schemes.subdivide(CUBE, "loop", limit="x"), "limit must be True or False"),
    (lambda: schemes.subdivide(CUBE, "loop", use_creases=1), "use_creases must be True"),
    (lambda: schemes.subdivide(CUBE, "loop", limit_normals=None), "limit_normals must be"),
    (lambda: schemes.subdivide(CUBE, "kobbelt", quadrangulate=0), "quadrangulate must be"),
    (lambda: schemes.subdivide_curve(POINTS, "chaikin", closed="yes"), "closed must be"),
    (lambda: schemes.split_region(CUBE, "loop", [0], attributes=2), "attributes must be"),
    (lambda: schemes.LimitEvaluator(CUBE, "loop").evaluate([0], [.2], [.2], strict="no"),
     "strict must be"),
    (lambda: schemes.subdivide(CUBE, "loop", beta=["loop"]), "beta must be one of"),
    (lambda: schemes.subdivide(CUBE, "butterfly", variant=np.array(["x"])), "variant must be")])
def test_on_off_and_choice_options_are_checked_alike(call, message):
    refuses(schemes.OptionError, message, call)


@pytest.mark.parametrize("call, message", [
    (lambda: meshes.cube(edge_creases={(0.5, 1.5): 1.0}), "whole numbers, got 0.5"),
    (lambda: schemes.limit_evaluate(CUBE, "catmull_clark", 0.7, 0.5, 0.5), "got 0.7"),
    (lambda: schemes.split_region(CUBE, "loop", [0], rings=2.5), "rings must be a whole"),
    (lambda: schemes.split_region(CUBE, "loop", [0.5]), "faces must be whole numbers"),
    (lambda: meshes.cube(vertex_creases={1.5: 1.0}), "whole numbers, got 1.5")])
def test_fractional_indices_are_refused_not_truncated(call, message):
    refuses(schemes.SubdivisionError, message, call)


def test_messages_say_vertices_and_the_real_index():
    refuses(schemes.GeometryError, "the mesh has 8 vertices$",
            lambda: schemes.PolyMesh(POINTS, [0, 4], [0, 1, 3, 2], vertex_creases=np.zeros(3)))
    refuses(schemes.TopologyError, "vertex 9223372036854775813,", lambda: schemes.PolyMesh.
            from_faces(POINTS, np.array([[0, 1, 2 ** 63 + 5]], dtype=np.uint64)))


@pytest.mark.parametrize("scheme", schemes.SCHEMES)
def test_an_overflowing_result_names_the_input(scheme):
    """±1.7e308 is finite, but the masks' sums may not be: the error says that
    the input is too large, not which result vertex overflowed."""
    big = schemes.PolyMesh.from_faces(meshes.cube().positions * 1.7e308, meshes.CUBE_FACES)
    with within(LIMIT):
        try:
            result = schemes.subdivide(big, scheme, 2)
        except schemes.GeometryError as error:
            assert "input's coordinates are too large" in str(error)
            assert "1.7e+308" in str(error)
        else:
            assert np.isfinite(result.positions).all()


def test_bounds_of_huge_coordinates_refuse_instead_of_inf():
    big = schemes.PolyMesh.from_faces(meshes.cube().positions * 1.7e308, meshes.CUBE_FACES)
    lo, hi = schemes.limit_bounds(big, "loop")            # L = 1: the box itself
    assert np.isfinite(lo).all() and np.isfinite(hi).all()
    with within(60):
        with pytest.raises(schemes.GeometryError, match="the bounds overflow float64"):
            schemes.limit_bounds(big, "butterfly")


def test_an_overflowing_curve_names_the_input():
    """Found by the nightly fuzz run: open curves reflect ghost points
    (2 p_end - p), which overflow near 1.7e308 (the result had an inf)."""
    points = np.array([[4.4e307, 5.1e307, 1.38e308], [1.6e307, 1.0e308, 1.24e308]])
    refuses(schemes.GeometryError, "input's coordinates are too large",
            lambda: schemes.subdivide_curve(points, kernel=[0, 0, 0, 0, 1, 1]))


# ------------------------------------------- integers past str()'s 4,300 digits
HUGE = 10 ** 5000


@pytest.mark.parametrize("call, error, message", [
    (lambda: schemes.subdivide(CUBE, "loop", HUGE), schemes.OptionError,
     r"levels must be at most 64, got ~1\.00e\+5000"),
    (lambda: schemes.PolyMesh.from_faces(CUBE.positions, [[0, 1, HUGE]]),
     schemes.TopologyError, r"face 0 uses vertex ~1\.00e\+5000, out of range"),
    (lambda: schemes.PolyMesh.from_faces(CUBE.positions, [[0, 1, 2]],
                                         edge_creases={(0, HUGE): 1.0}),
     schemes.GeometryError, r"edge_creases keys has ~1\.00e\+5000, too large"),
    (lambda: schemes.split_region(CUBE, "loop", [HUGE]), schemes.OptionError,
     r"faces has ~1\.00e\+5000"),
    (lambda: schemes.limit_evaluate(CUBE, "catmull_clark", [HUGE], [0.5], [0.5]),
     schemes.OptionError, r"face_ids has ~1\.00e\+5000")],
    ids=["levels", "face index", "crease key", "region faces", "face_ids"])
def test_integers_too_long_to_print_are_named_short(call, error, message):
    refuses(error, message, call, limit=2.0)


def test_more_rings_than_the_mesh_has_end_at_once():
    with within(2.0):
        region = schemes.split_region(CUBE, "loop", [0], rings=HUGE)
    assert region.mesh.n_faces == schemes.split_region(CUBE, "loop", [0], rings=3).mesh.n_faces


def test_the_refiners_own_keyword_is_no_option_of_subdivide():
    refuses(schemes.OptionError, "loop has no option 'evaluate_cage'",
            lambda: schemes.subdivide(CUBE, "loop", 1, evaluate_cage=False))
