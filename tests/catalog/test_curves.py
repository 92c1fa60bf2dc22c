"""Curve subdivision (schemes/catalog/curves.py): kernels, end rules, limits, errors.

References: the limits of Chaikin and of the cubic kernel are SciPy's uniform
B-splines (quadratic and cubic) of the control polygon, periodic for closed
curves; for open curves, of the polygon with the end treatment's ghosts
(doubled end points for Chaikin, reflected ghosts 2 p_0 - p_1 for the cubic
kernel), see the module docstring of schemes/catalog/curves.py.
"""

import re

import numpy as np
import pytest
import schemes
from schemes.catalog.curves import (curve_point_count, curve_stencil, curve_stencils, edge_chains,
                            get_point_budget, read_kernel, scheme_kernel,
                            set_point_budget)

ODD = {"linear": True, "chaikin": False, "cubic_bspline": True, "four_point": True}


def wavy(n, d=3, seed=0):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    base = np.stack([np.cos(t), np.sin(t), 0.3 * np.sin(3 * t)], axis=1)[:, :min(d, 3)]
    extra = rng.normal(size=(n, max(d - 3, 0)))
    return np.concatenate([base + 0.1 * rng.normal(size=base.shape), extra], axis=1)


def parameters(n, levels, closed, odd):
    """Parameter (in base point indices) of each output point; NaN at the kept
    end points of even kernels (they are p_0 and p_{n-1})."""
    count = curve_point_count(n, levels, closed=closed, kernel=[1, 2, 1] if odd else [1, 1])
    m = np.arange(count, dtype=float)
    if odd:
        return m / 2 ** levels
    shift = 0.5 * (1 - 2.0 ** -levels)
    if closed:
        return m / 2 ** levels + shift
    s = m / 2 ** levels + shift - 1 + 2.0 ** -levels   # D_k index m + 1, minus the doubled p_0
    if levels:
        s[[0, -1]] = np.nan
    return s


def uniform_bspline(control, degree):
    # SciPy is not in the bpy compatibility venvs: only these tests skip there
    BSpline = pytest.importorskip("scipy.interpolate").BSpline
    control = np.asarray(control, float)
    return BSpline(np.arange(len(control) + degree + 1, dtype=float), control, degree)


def periodic_bspline(control, degree):
    """t -> the periodic uniform B-spline whose point at t = i + (degree+1)/2 is
    the Greville point of control point i."""
    n = len(control)
    spline = uniform_bspline(np.concatenate([control, control[:degree]]), degree)
    return lambda t: spline(degree + np.mod(np.asarray(t) - degree, n))


# ------------------------------------------------------------------ kernels
def test_reading_the_lecture_kernel():
    (v_shift, v_off, v_w), (e_shift, e_off, e_w) = read_kernel([1, 4, 6, 4, 1])
    assert (v_shift, e_shift) == (0.0, 0.5)
    assert dict(zip(v_off.tolist(), v_w.tolist())) == {-1: 1 / 8, 0: 6 / 8, 1: 1 / 8}
    assert dict(zip(e_off.tolist(), e_w.tolist())) == {0: 4 / 8, 1: 4 / 8}
    (a_shift, a_off, a_w), (b_shift, b_off, b_w) = read_kernel([1, 3, 3, 1])
    assert (a_shift, b_shift) == (0.25, 0.75)
    assert dict(zip(a_off.tolist(), a_w.tolist())) == {0: 3 / 4, 1: 1 / 4}
    assert dict(zip(b_off.tolist(), b_w.tolist())) == {0: 1 / 4, 1: 3 / 4}


@pytest.mark.parametrize("kernel", [[1, 4, 6, 4, 1], [1, 3, 3, 1], [1, 2, 1],
                                    [-1, 0, 9, 16, 9, 0, -1], [1, 5, 10, 10, 5, 1]])
def test_per_rule_normalisation_is_the_lectures_factor_when_the_parities_agree(kernel):
    h = np.asarray(kernel, float)
    lecture = 2 * h / h.sum()
    for shift, offsets, weights in read_kernel(kernel):
        assert weights.sum() == pytest.approx(1.0, abs=1e-15)
        # every weight is the lecture's 2 h / sum(h) of one tap
        assert set(np.round(weights, 14)) <= set(np.round(lecture, 14))


def test_rules_with_different_sums_are_normalised_separately():
    (_, _, vertex), (_, _, edge) = read_kernel([1, 2, 3, 2, 1])
    assert vertex.tolist() == pytest.approx([0.2, 0.6, 0.2])
    assert edge.tolist() == pytest.approx([0.5, 0.5])
    points = np.full((6, 2), 3.5)
    assert np.allclose(schemes.subdivide_curve(points, kernel=[1, 2, 3, 2, 1], levels=3), 3.5)


@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("name, kernel", [
    ("cubic_bspline", [1, 4, 6, 4, 1]), ("chaikin", [1, 3, 3, 1]), ("linear", [1, 2, 1]),
    ("four_point", [-1, 0, 9, 16, 9, 0, -1]), ("cubic_bspline", [0.5, 2, 3, 2, 0.5])])
def test_named_schemes_are_their_kernels_exactly(name, kernel, closed):
    points = wavy(9)
    by_name = schemes.subdivide_curve(points, name, 3, closed=closed)
    by_kernel = schemes.subdivide_curve(points, kernel=kernel, levels=3, closed=closed)
    assert np.array_equal(by_name, by_kernel)


def test_four_point_tension_enters_the_kernel():
    assert scheme_kernel("four_point", 0.1).tolist() == [-0.1, 0, 0.6, 1, 0.6, 0, -0.1]
    points = wavy(8)
    zero = schemes.subdivide_curve(points, "four_point", 2, closed=True, tension=0.0)
    assert np.allclose(zero, schemes.subdivide_curve(points, "linear", 2, closed=True))


def reference_refinement(points, kernel, closed):
    """One level, point by point, straight from the documented rules."""
    h, n = np.asarray(kernel, float), len(points)

    def point(j):
        if closed:
            return points[j % n]
        if j < 0:
            return 2 * point(0) - point(-j)
        if j > n - 1:
            return 2 * point(n - 1) - point(2 * (n - 1) - j)
        return points[j]

    def new_point(i, shift):
        total, weight = 0.0, 0.0
        for j, tap in enumerate(h):
            a = (2 * shift + (len(h) - 1) / 2 - j) / 2
            if a == int(a):
                total = total + tap * point(i + int(a))
                weight += tap
        return total / weight

    shifts = (0.0, 0.5) if len(h) % 2 else (0.25, 0.75)
    if closed:
        return np.array([new_point(i, shift) for i in range(n) for shift in shifts])
    if len(h) % 2:
        out = [new_point(i, shift) for i in range(n) for shift in shifts][:-1]
        out[0], out[-1] = points[0], points[-1]
    else:
        out = [points[0]] + [new_point(i, s) for i in range(n - 1) for s in shifts] + [points[-1]]
    return np.array(out)


@pytest.mark.parametrize("length", range(2, 12))
@pytest.mark.parametrize("closed", [False, True])
def test_matches_a_point_by_point_reference(length, closed):
    rng = np.random.default_rng(length)
    kernel = rng.uniform(0.1, 1, length)
    if length >= 4:
        kernel[rng.integers(length)] = -0.05                # a negative tap too
    for n in range(3 if closed else 2, 10):
        points = rng.normal(size=(n, 2))
        got = schemes.subdivide_curve(points, kernel=kernel, closed=closed)
        assert np.allclose(got, reference_refinement(points, kernel, closed), atol=1e-13), n
        twice = schemes.subdivide_curve(points, kernel=kernel, levels=2, closed=closed)
        assert np.allclose(twice, reference_refinement(got, kernel, closed), atol=1e-12), n


# ------------------------------------------------------------------ counts and ends
@pytest.mark.parametrize("scheme", schemes.CURVE_SCHEMES)
@pytest.mark.parametrize("closed", [False, True])
@pytest.mark.parametrize("levels", [0, 1, 2, 5])
def test_point_counts_as_predicted(scheme, closed, levels):
    n = 7
    out = schemes.subdivide_curve(wavy(n), scheme, levels, closed=closed)
    if closed or not ODD[scheme]:
        expected = n * 2 ** levels
    else:
        expected = (n - 1) * 2 ** levels + 1
    assert out.shape == (expected, 3)
    assert out.dtype == np.float64
    assert curve_point_count(n, levels, closed=closed, scheme=scheme) == expected


@pytest.mark.parametrize("scheme", schemes.CURVE_SCHEMES)
@pytest.mark.parametrize("n", [2, 3, 6])
def test_open_curves_keep_their_end_points(scheme, n):
    points = wavy(n, d=4, seed=n)
    for levels in range(5):
        out = schemes.subdivide_curve(points, scheme, levels)
        assert np.array_equal(out[0], points[0])
        assert np.array_equal(out[-1], points[-1])


@pytest.mark.parametrize("scheme", schemes.CURVE_SCHEMES)
def test_closed_curves_stay_closed(scheme):
    """Periodic: rotating the input rotates the output by 2**k per point."""
    points, levels = wavy(10), 3
    out = schemes.subdivide_curve(points, scheme, levels, closed=True)
    shifted = schemes.subdivide_curve(np.roll(points, 3, axis=0), scheme, levels, closed=True)
    assert len(out) == 10 * 2 ** levels
    assert np.allclose(shifted, np.roll(out, 3 * 2 ** levels, axis=0), atol=1e-14)


@pytest.mark.parametrize("closed", [False, True])
def test_linear_keeps_old_points_and_inserts_midpoints(closed):
    points = wavy(6)
    out = schemes.subdivide_curve(points, "linear", 1, closed=closed)
    assert np.array_equal(out[0::2], points)
    following = np.roll(points, -1, axis=0) if closed else points[1:]
    assert np.allclose(out[1::2], (points[:len(following)] + following) / 2, atol=0)


def test_four_point_keeps_old_points():
    points = wavy(7)
    for closed in (False, True):
        out = schemes.subdivide_curve(points, "four_point", 3, closed=closed)
        assert np.array_equal(out[::8], points)


def test_documented_end_rules():
    p = wavy(5)
    chaikin = schemes.subdivide_curve(p, "chaikin", 1)
    assert np.allclose(chaikin[1:3], [0.75 * p[0] + 0.25 * p[1], 0.25 * p[0] + 0.75 * p[1]])
    cubic = schemes.subdivide_curve(p, "cubic_bspline", 1)
    assert np.allclose(cubic[1], (p[0] + p[1]) / 2)
    assert np.allclose(cubic[2], (p[0] + 6 * p[1] + p[2]) / 8)
    four = schemes.subdivide_curve(p, "four_point", 1)
    ghost = 2 * p[0] - p[1]
    assert np.allclose(four[1], (-ghost + 9 * p[0] + 9 * p[1] - p[2]) / 16)
    ghost = 2 * p[-1] - p[-2]
    assert np.allclose(four[-2], (-p[-3] + 9 * p[-2] + 9 * p[-1] - ghost) / 16)


# ------------------------------------------------------------------ limits
def test_chaikin_closed_converges_to_the_periodic_quadratic_bspline():
    control = wavy(8)
    curve = periodic_bspline(control, 2)
    second = np.abs(np.roll(control, -1, 0) - 2 * control + np.roll(control, 1, 0)).max()
    errors = []
    for k in range(1, 10):
        q = schemes.subdivide_curve(control, "chaikin", k, closed=True)
        t = parameters(8, k, True, False) + 1.5
        # exact at every level: edge midpoints of a quadratic B-spline's polygon are on it
        midpoints = (q + np.roll(q, -1, axis=0)) / 2
        assert np.abs(midpoints - curve(t + 2.0 ** -(k + 1))).max() < 1e-12
        errors.append(np.linalg.norm(q - curve(t), axis=1).max())
        assert errors[-1] <= second / 8 * 4.0 ** -k * np.sqrt(3) + 1e-15
    rates = np.array(errors[2:-1]) / np.array(errors[3:])
    assert np.all((rates > 3.5) & (rates < 4.5)), rates
    assert errors[-1] < 1e-5


def test_chaikin_open_converges_to_the_quadratic_bspline_with_doubled_ends():
    control = wavy(7)
    doubled = np.concatenate([control[:1], control, control[-1:]])
    curve = uniform_bspline(doubled, 2)
    errors = []
    for k in range(1, 10):
        q = schemes.subdivide_curve(control, "chaikin", k)
        t = parameters(7, k, False, False) + 1 + 1.5      # in the doubled polygon's indices
        polygon = np.concatenate([q[:1], q, q[-1:]])      # = plain Chaikin of `doubled`
        t_polygon = np.arange(len(polygon)) / 2 ** k + 2 - 2.0 ** -(k + 1)
        assert np.allclose(t_polygon[2:-2], t[1:-1], rtol=0, atol=1e-14)
        midpoints = (polygon[1:] + polygon[:-1]) / 2
        assert np.abs(midpoints - curve(t_polygon[:-1] + 2.0 ** -(k + 1))).max() < 1e-12
        errors.append(np.linalg.norm(q[1:-1] - curve(t[1:-1]), axis=1).max())
    rates = np.array(errors[2:-1]) / np.array(errors[3:])
    assert np.all((rates > 3.5) & (rates < 4.5)), rates
    assert errors[-1] < 1e-5
    assert np.allclose(curve([2, len(doubled)]), control[[0, -1]])   # the limit keeps the ends


def test_cubic_closed_converges_to_the_periodic_cubic_bspline():
    control = wavy(9)
    curve = periodic_bspline(control, 3)
    second = np.abs(np.roll(control, -1, 0) - 2 * control + np.roll(control, 1, 0)).max()
    errors = []
    for k in range(0, 10):
        q = schemes.subdivide_curve(control, "cubic_bspline", k, closed=True)
        t = parameters(9, k, True, True) + 2
        # exact at every level: the limit mask (1, 4, 1)/6 gives the curve point
        limit = (np.roll(q, 1, 0) + 4 * q + np.roll(q, -1, 0)) / 6
        assert np.abs(limit - curve(t)).max() < 1e-12
        errors.append(np.linalg.norm(q - curve(t), axis=1).max())
        assert errors[-1] <= second / 6 * 4.0 ** -k * np.sqrt(3) + 1e-15
    rates = np.array(errors[2:-1]) / np.array(errors[3:])
    assert np.all((rates > 3.5) & (rates < 4.5)), rates


def test_cubic_open_converges_to_the_cubic_bspline_with_reflected_ghosts():
    control = wavy(6)
    ghosts = np.concatenate([2 * control[:1] - control[1:2], control,
                             2 * control[-1:] - control[-2:-1]])
    curve = uniform_bspline(ghosts, 3)
    errors = []
    for k in range(0, 10):
        q = schemes.subdivide_curve(control, "cubic_bspline", k)
        t = parameters(6, k, False, True) + 1 + 2
        polygon = np.concatenate([2 * q[:1] - q[1:2], q, 2 * q[-1:] - q[-2:-1]])
        limit = (polygon[:-2] + 4 * polygon[1:-1] + polygon[2:]) / 6
        assert np.abs(limit - curve(t)).max() < 1e-12
        errors.append(np.linalg.norm(q - curve(t), axis=1).max())
    rates = np.array(errors[2:-1]) / np.array(errors[3:])
    assert np.all((rates > 3.5) & (rates < 4.5)), rates
    assert np.allclose(curve([3, len(ghosts)]), control[[0, -1]], atol=1e-14)


def test_cubic_kernel_reproduces_the_quadratic_of_section_9_2():
    """Control points c_i = i^2 - 1/3 have the limit x^2 (away from the ends)."""
    i = np.arange(-20, 21, dtype=float)
    control = np.stack([i, i ** 2 - 1 / 3], axis=1)
    q = schemes.subdivide_curve(control, "cubic_bspline", 4)
    limit = (q[:-2] + 4 * q[1:-1] + q[2:]) / 6
    middle = np.abs(limit[:, 0]) < 10
    assert np.allclose(limit[middle, 1], limit[middle, 0] ** 2, atol=1e-10)


CUBIC = np.array([[0.3, -0.2, 0.05, 0.004], [-1.0, 0.4, -0.03, 0.002], [2.0, 0.1, 0.01, -0.003]])


def on_cubic(t):
    t = np.asarray(t, float)[:, None]
    return (CUBIC[:, 0] + CUBIC[:, 1] * t + CUBIC[:, 2] * t ** 2 + CUBIC[:, 3] * t ** 3)


@pytest.mark.parametrize("levels", [1, 2, 4])
def test_four_point_reproduces_cubics_away_from_the_ends(levels):
    n = 14
    points = on_cubic(np.arange(n))
    out = schemes.subdivide_curve(points, "four_point", levels)
    s = parameters(n, levels, False, True)
    inner = (s >= 2) & (s <= n - 3)
    assert np.abs(out[inner] - on_cubic(s[inner])).max() < 1e-12
    if levels == 1:   # the first level is exact wherever no ghost is read
        inner = (s >= 1) & (s <= n - 2)
        assert np.abs(out[inner] - on_cubic(s[inner])).max() < 1e-12
    other = schemes.subdivide_curve(points, "four_point", levels, tension=0.1)
    assert np.abs(other[inner] - on_cubic(s[inner])).max() > 1e-4


@pytest.mark.parametrize("scheme", schemes.CURVE_SCHEMES)
def test_linear_data_is_reproduced(scheme):
    n, a, b = 9, np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.7, -0.2])
    points = a + b * np.arange(n)[:, None]
    for levels in (1, 3):
        out = schemes.subdivide_curve(points, scheme, levels)
        s = parameters(n, levels, False, ODD[scheme])
        # Chaikin's kept end points bend the parameterisation (not the line)
        # within one base edge of each end
        known = (s >= 0) & (s <= n - 1) if ODD[scheme] else (s >= 1) & (s <= n - 2)
        assert np.allclose(out[known], a + b * s[known][:, None], atol=1e-13)
        along = (out - a) @ b / (b @ b)
        assert np.allclose(out, a + along[:, None] * b, atol=1e-13)    # on the line
        assert np.all(np.diff(along) > 0)                               # in order


@pytest.mark.parametrize("scheme", schemes.CURVE_SCHEMES)
@pytest.mark.parametrize("closed", [False, True])
def test_affine_invariance(scheme, closed):
    rng = np.random.default_rng(3)
    points = wavy(8)
    matrix, offset = rng.normal(size=(3, 3)), rng.normal(size=3)
    moved = schemes.subdivide_curve(points @ matrix.T + offset, scheme, 3, closed=closed)
    assert np.allclose(moved, schemes.subdivide_curve(points, scheme, 3, closed=closed)
                       @ matrix.T + offset, atol=1e-12)


def test_extra_columns_are_refined_like_positions():
    points = wavy(7, d=5)
    out = schemes.subdivide_curve(points, "cubic_bspline", 2)
    for column in range(5):
        single = schemes.subdivide_curve(points[:, column:column + 1], "cubic_bspline", 2)
        assert np.array_equal(out[:, column], single[:, 0])
    assert schemes.subdivide_curve(points[:, :2], "chaikin", 1).shape == (14, 2)


def test_input_is_not_modified_and_lists_work():
    points = wavy(5)
    before = points.copy()
    schemes.subdivide_curve(points, "four_point", 2, closed=True)
    assert np.array_equal(points, before)
    out = schemes.subdivide_curve(points.tolist(), "linear", 0)
    assert np.array_equal(out, points) and out is not points


# ------------------------------------------------------------------ stencils
@pytest.mark.parametrize("scheme", schemes.CURVE_SCHEMES)
@pytest.mark.parametrize("closed", [False, True])
def test_the_stencil_reevaluates_moved_points(scheme, closed):
    points = wavy(7)
    stencil = curve_stencil(7, scheme, 3, closed=closed)
    assert np.allclose(stencil.row_sums(), 1, atol=1e-14)
    assert np.allclose(stencil.apply(points),
                       schemes.subdivide_curve(points, scheme, 3, closed=closed), atol=1e-13)
    moved = points + np.random.default_rng(1).normal(size=points.shape)
    assert np.allclose(stencil.apply(moved),
                       schemes.subdivide_curve(moved, scheme, 3, closed=closed), atol=1e-13)
    assert len(curve_stencils(7, scheme, 3, closed=closed)) == 3
    assert np.array_equal(curve_stencil(7, scheme, 0).to_dense(), np.eye(7))


def test_vectorised_on_a_large_curve():
    points = wavy(200_000)
    out = schemes.subdivide_curve(points, "four_point", 2, closed=True)
    assert out.shape == (800_000, 3)


# ------------------------------------------------------------------ errors
def test_non_finite_points_are_named():
    points = wavy(6)
    points[4, 1] = np.nan
    with pytest.raises(schemes.GeometryError, match="curve point 4 is not finite"):
        schemes.subdivide_curve(points, "chaikin")
    points[4, 1], points[2, 0] = 0, np.inf
    with pytest.raises(schemes.GeometryError, match="curve point 2"):
        schemes.subdivide_curve(points, "chaikin")


@pytest.mark.parametrize("closed, n", [(False, 1), (False, 0), (True, 2)])
def test_too_few_points(closed, n):
    with pytest.raises(schemes.GeometryError, match=f"at least {3 if closed else 2} points, "
                                                    f"got {n}"):
        schemes.subdivide_curve(np.zeros((n, 3)), "linear", closed=closed)


@pytest.mark.parametrize("points", [np.zeros(5), np.zeros((4, 0)), [["a", "b"]],
                                    np.zeros((3, 2, 2))])
def test_bad_point_shapes(points):
    with pytest.raises(schemes.GeometryError):
        schemes.subdivide_curve(points, "linear")


def test_unknown_scheme_lists_the_curve_schemes():
    with pytest.raises(schemes.OptionError,
                       match="unknown curve scheme 'loop'.*linear, chaikin, cubic_bspline, "
                             "four_point"):
        schemes.subdivide_curve(wavy(4), "loop")


def test_exactly_one_of_scheme_and_kernel():
    with pytest.raises(schemes.OptionError, match="exactly one.*got neither"):
        schemes.subdivide_curve(wavy(4))
    with pytest.raises(schemes.OptionError, match="exactly one.*got both"):
        schemes.subdivide_curve(wavy(4), "chaikin", kernel=[1, 3, 3, 1])


@pytest.mark.parametrize("levels, message", [(-1, "0 or more, got -1"), (1.5, "whole number"),
                                             (True, "whole number"), ("2", "whole number")])
def test_bad_levels(levels, message):
    with pytest.raises(schemes.OptionError, match=message):
        schemes.subdivide_curve(wavy(4), "chaikin", levels)


def test_numpy_integer_levels_are_fine():
    assert len(schemes.subdivide_curve(wavy(4), "chaikin", np.int64(2))) == 16


@pytest.mark.parametrize("kernel, message", [
    ([1], "at least 2 taps"), ([], "at least 2 taps"), ([[1, 2], [3, 4]], "flat list"),
    ([1, np.nan, 1], "tap 1 is not finite"), ([1, -2, 1], "sum must be positive"),
    ([1, -1, 2], r"vertex rule \(taps \[1\]\) sum to -1"), ("abc", "list of numbers"),
    ([2, -3, 0, 2], r"rule for the point at 3/4 of each edge \(taps \[1, 3\]\)")])
def test_bad_kernels(kernel, message):
    with pytest.raises(schemes.OptionError, match=message):
        schemes.subdivide_curve(wavy(4), kernel=kernel)


def test_bad_tension():
    with pytest.raises(schemes.OptionError, match="tension must be finite"):
        schemes.subdivide_curve(wavy(4), "four_point", tension=float("inf"))


def test_the_point_budget_refuses_before_allocating():
    count = (1000 - 1) * 2 ** 40 + 1
    with pytest.raises(schemes.BudgetError, match=re.escape(f"{count:,} points")):
        schemes.subdivide_curve(np.zeros((1000, 3)), "linear", 40)
    with pytest.raises(schemes.BudgetError, match="over the point budget of 100"):
        schemes.subdivide_curve(wavy(10), "chaikin", 4, max_points=100)
    assert len(schemes.subdivide_curve(wavy(10), "chaikin", 4, max_points=160)) == 160
    old = get_point_budget()
    try:
        set_point_budget(50)
        with pytest.raises(schemes.BudgetError, match="budget of 50"):
            schemes.subdivide_curve(wavy(10), "chaikin", 3)
        with pytest.raises(schemes.OptionError):
            set_point_budget(0)
    finally:
        set_point_budget(old)


def test_curve_names_are_exported():
    assert schemes.CURVE_SCHEMES == ("linear", "chaikin", "cubic_bspline", "four_point")
    assert "subdivide_curve" in schemes.__all__ and "CURVE_SCHEMES" in schemes.__all__


# ------------------------------------------------------------------ edge chains
def test_edge_chains_open_closed_and_loose():
    # open 4-1-7-2, a triangle 3-5-6, loose vertex 0, a single edge 8-9
    edges = [(1, 7), (4, 1), (5, 3), (7, 2), (6, 5), (3, 6), (9, 8), (1, 4)]
    chains, loose = edge_chains(edges, 10)
    as_lists = [(c.tolist(), closed) for c, closed in chains]
    assert as_lists == [([2, 7, 1, 4], False), ([8, 9], False), ([3, 5, 6], True)]
    assert loose.tolist() == [0]


def test_edge_chains_on_a_large_ring_are_linear_time():
    n = 300_000
    perm = np.random.default_rng(0).permutation(n)
    edges = np.stack([perm, np.roll(perm, -1)], axis=1)
    chains, loose = edge_chains(edges, n)
    (ring, closed), = chains
    assert closed and len(ring) == n and len(loose) == 0
    position = np.empty(n, int)
    position[ring] = np.arange(n)
    step = (position[edges[:, 1]] - position[edges[:, 0]]) % n
    assert set(step.tolist()) <= {1, n - 1}


@pytest.mark.parametrize("edges, message", [
    ([(0, 1), (1, 2), (1, 3)], "vertex 1 has 3 edges"),
    ([(0, 1), (2, 2)], "edge 1 joins vertex 2 to itself"),
    ([(0, 1), (1, 9)], r"edge 1 \(1, 9\) refers to a vertex outside 0..3")])
def test_edge_chains_refuse_branches(edges, message):
    with pytest.raises(schemes.TopologyError, match=message):
        edge_chains(edges, 4)
