"""Where each scheme's limit surface can lie (schemes/surface/bounds.py)."""

import numpy as np
import pytest

import schemes
from schemes.surface import bounds
from schemes.catalog import get_scheme
from schemes.refiner.refiner import Refiner
from tests import meshes

NONNEGATIVE = ("simple", "catmull_clark", "loop", "sqrt3", "doo_sabin", "mid_edge")
INTERPOLATING = ("butterfly", "sqrt3_interpolating", "kobbelt")
EPS = 1e-9


def creased_cube():
    return meshes.cube(edge_creases={(0, 1): 1.0, (1, 3): 0.5, (3, 2): 0.3},
                       vertex_creases={7: 1.0})


def noisy(seed, n=5):
    """A noisy closed mesh: a torus grid with random displacements, some triangles."""
    rng = np.random.default_rng(seed)
    mesh = meshes.torus_grid(8, 6)
    mesh.positions = mesh.positions + 0.3 * rng.standard_normal(mesh.positions.shape)
    return mesh


def zigzag_grid(nx=6, ny=6):
    """A flat grid whose heights alternate ±1: the signs that maximise Σ|N_i| near
    the middle for interpolating schemes (the -1/16 weights meet opposite signs)."""
    mesh = meshes.open_grid(nx, ny, bump=0.0)
    i, j = np.divmod(np.arange(mesh.n_vertices), ny + 1)
    mesh.positions[:, 2] = np.where((i + j) % 2 == 0, 1.0, -1.0)
    return mesh


MESHES = {"cube": meshes.cube, "suzanne": meshes.suzanne, "open_grid": meshes.open_grid,
          "creased_cube": creased_cube, "noisy0": lambda: noisy(0), "noisy1": lambda: noisy(1),
          "mixed_open": meshes.mixed_open, "zigzag": zigzag_grid}


def inside(points, lo, hi, tol=EPS):
    scale = max(1.0, float(np.abs(hi - lo).max()))
    return bool((points >= lo - tol * scale).all() and (points <= hi + tol * scale).all())


def supports_limit(scheme):
    return scheme in ("catmull_clark", "loop", "sqrt3", "doo_sabin", "mid_edge", "simple",
                      "butterfly", "sqrt3_interpolating", "kobbelt")


# ------------------------------------------------------------------ the API
def test_every_scheme_has_L_at_least_one_and_it_is_cached():
    for scheme in schemes.SCHEMES:
        L = schemes.lebesgue_constant(scheme)
        assert L >= 1.0
        assert schemes.expansion(scheme) == pytest.approx(L - 1.0)
    key = bounds._key("butterfly", {})
    assert key in bounds._cache
    assert bounds._key("butterfly", {"tension": 0}) == key      # normalised options


@pytest.mark.parametrize("scheme", NONNEGATIVE)
def test_nonnegative_schemes_give_exactly_one(scheme):
    assert schemes.lebesgue_constant(scheme) == 1.0
    assert schemes.expansion(scheme) == 0.0
    ok, smallest = bounds.nonnegative(scheme)
    assert ok and smallest >= 0.0


def test_options_of_nonnegative_schemes_keep_their_masks_nonnegative():
    assert schemes.lebesgue_constant("loop", beta="warren") == 1.0
    assert schemes.lebesgue_constant("doo_sabin", weights="catmull_clark") == 1.0


@pytest.mark.parametrize("scheme", INTERPOLATING)
def test_interpolating_schemes_expand(scheme):
    L = schemes.lebesgue_constant(scheme)
    assert 1.3 < L < 2.5
    # at least the ℓ1 norm of one mask: the sampled value includes level 1
    samples = bounds.lebesgue_samples(scheme)
    assert not samples["nonnegative"] and samples["min_weight"] < 0
    assert samples["sampled"] < L <= samples["sampled"] + 1e-3


@pytest.mark.slow
def test_tension_changes_L_and_is_cached_per_option():
    a = schemes.lebesgue_constant("butterfly")
    b = schemes.lebesgue_constant("butterfly", tension=1.0 / 16.0)
    assert b > a + 0.3          # the ten-point mask alone has norm 2 at w = 1/16
    assert bounds._key("butterfly", {"tension": 1.0 / 16.0}) in bounds._cache
    k1 = schemes.lebesgue_constant("kobbelt")
    k2 = schemes.lebesgue_constant("kobbelt", tension=0.1)
    assert k2 > k1 + 0.3


def test_refiner_keywords_are_ignored():
    assert schemes.lebesgue_constant("butterfly", boundary="edge_and_corner", limit=True) \
        == schemes.lebesgue_constant("butterfly")


def test_control_bounds_is_centre_plus_L_half_extent():
    points = np.array([[0.0, 0.0, 0.0], [2.0, 4.0, -2.0], [1.0, 1.0, 1.0]])
    lo, hi = schemes.control_bounds(points, 1.0)
    assert np.allclose(lo, [0, 0, -2]) and np.allclose(hi, [2, 4, 1])
    lo, hi = schemes.control_bounds(points, 1.5)
    # centre (1, 2, -0.5), half (1, 2, 1.5): expanded by 0.5 half-extent each side
    assert np.allclose(lo, [-0.5, -1.0, -2.75]) and np.allclose(hi, [2.5, 5.0, 1.75])
    with pytest.raises(schemes.OptionError):
        schemes.control_bounds(points, 0.5)


def test_limit_bounds_of_nonnegative_scheme_is_the_control_box():
    mesh = meshes.suzanne()
    lo, hi = schemes.limit_bounds(mesh, "catmull_clark")
    assert np.array_equal(lo, mesh.positions.min(0)) and np.array_equal(hi, mesh.positions.max(0))


# ------------------------------------------------------- deep subdivision stays
@pytest.mark.parametrize("scheme", schemes.SCHEMES)
@pytest.mark.parametrize("name", list(MESHES))
def test_deep_subdivision_stays_inside(scheme, name):
    mesh = MESHES[name]()
    lo, hi = schemes.limit_bounds(mesh, scheme)
    levels = 3 if name == "suzanne" else 5
    for boundary in ("edge_only", "edge_and_corner"):
        out = schemes.subdivide(mesh, scheme, levels, boundary=boundary)
        assert inside(out.positions, lo, hi), (scheme, name, boundary)
        if supports_limit(scheme):
            try:
                limit = schemes.subdivide(mesh, scheme, levels, boundary=boundary, limit=True)
            except schemes.OptionError:     # dual schemes with semi-sharp creases decaying
                continue
            assert inside(limit.positions, lo, hi), (scheme, name, boundary, "limit")


@pytest.mark.parametrize("scheme", INTERPOLATING)
def test_interpolating_schemes_leave_the_plain_box_but_not_the_expanded_one(scheme):
    left = False
    for name in ("zigzag", "noisy0", "cube", "open_grid"):
        mesh = MESHES[name]()
        out = schemes.subdivide(mesh, scheme, 4).positions
        plain = schemes.control_bounds(mesh.positions, 1.0)
        left |= not inside(out, *plain)
        assert inside(out, *schemes.limit_bounds(mesh, scheme))
    assert left      # the expansion is needed


@pytest.mark.parametrize("scheme", INTERPOLATING)
def test_adversarial_signs_reach_the_sampled_value_and_stay_inside(scheme):
    """Control values = the signs of the row that attains the largest Σ|w| on a
    zig-zag grid: that point then sits at Σ|w| (of L) and the rest stay inside."""
    mesh = zigzag_grid()
    refiner = Refiner(mesh, scheme, 4)
    stencil = refiner.stencil().coalesced()
    sums = np.bincount(stencil.rows, np.abs(stencil.weights), minlength=stencil.n_rows)
    r = int(np.argmax(sums))
    signs = np.zeros(mesh.n_vertices)
    pick = stencil.rows == r
    signs[stencil.cols[pick]] = np.sign(stencil.weights[pick])
    signs[signs == 0] = 1.0
    positions = np.stack([signs, -signs, np.zeros_like(signs)], axis=1)
    values = refiner.evaluate(positions)
    assert values[r, 0] == pytest.approx(sums[r])
    L = schemes.lebesgue_constant(scheme)
    assert 1.0 < sums[r] <= L
    lo, hi = schemes.control_bounds(positions[:, :2], L)
    assert inside(values[:, :2], lo, hi)
    assert np.abs(values[:, 0]).max() > 1.0     # outside the plain box [-1, 1]


# ------------------------------------------------------ the method is sound
@pytest.mark.parametrize("scheme", INTERPOLATING)
def test_trimmed_rows_equal_full_refinement(scheme):
    """The trimmed sub-levels keep every sampled row exactly as in the whole mesh."""
    quads = scheme == "kobbelt"
    picks = {"valence 5", "boundary 2 sectors", "dart valence 8 crease 0.3",
             "corner valence 3 crease 0.3", "boundary 1 sectors"}
    for name, mesh, region, modes in bounds.configurations(quads):
        if name not in picks:
            continue
        for mode in modes:
            levels = 3
            out = []
            bounds._run(get_scheme(scheme), {}, mode, mesh, region, levels=levels,
                        prune=False, rows_out=out)
            level, rows, sampled = out[-1]
            full = Refiner(mesh, scheme, levels, boundary=mode)
            whole = full.evaluate(mesh.positions)
            mine = rows.apply(mesh.positions)[sampled]
            # match the sampled vertices to the whole mesh's by position
            d = np.linalg.norm(mine[:, None, :] - whole[None, :, :], axis=2)
            match = d.argmin(1)
            assert d.min(1).max() < 1e-12, (scheme, name, mode)
            dense = full.stencil().to_dense()[match]
            assert np.allclose(rows.to_dense()[sampled], dense, atol=1e-14), (scheme, name)


@pytest.mark.slow
def test_sampling_is_a_lower_bound_that_converges():
    for scheme in INTERPOLATING:
        samples = bounds.lebesgue_samples(scheme)
        for history in samples["history"].values():
            assert all(b >= a for a, b in zip(history, history[1:]))
            assert history[-1] - history[-2] < bounds.TOLERANCE


@pytest.mark.slow
def test_full_configuration_set_stays_below_L():
    """The larger set (every crease value, more valences) does not exceed the
    L of the set ``lebesgue_constant`` uses."""
    for scheme in ("sqrt3_interpolating",):
        full = bounds.lebesgue_samples(scheme, full=True)
        assert full["sampled"] <= schemes.lebesgue_constant(scheme)


def test_untrimmed_deep_sampling_stays_below_L():
    """Direct rows of Refiner(...).stencil() at 5 levels on meshes of the set."""
    for scheme, mesh in (("butterfly", meshes.cube()), ("kobbelt", meshes.cube()),
                         ("sqrt3_interpolating", meshes.mixed_closed())):
        stencil = Refiner(mesh, scheme, 5).stencil()
        sums = np.bincount(stencil.rows, np.abs(stencil.weights), minlength=stencil.n_rows)
        assert sums.max() <= schemes.lebesgue_constant(scheme)


def test_mesh_lebesgue_constant_covers_configurations_outside_the_set():
    """Suzanne's triangulated quads put irregular vertices side by side: its own
    sampling exceeds the set's L for interpolatory sqrt3 (1.61 against 1.55),
    and mesh_lebesgue_constant bounds its rows."""
    mesh = meshes.suzanne()
    scheme = "sqrt3_interpolating"
    L = bounds.mesh_lebesgue_constant(mesh, scheme)
    assert L >= schemes.lebesgue_constant(scheme)
    stencil = Refiner(mesh, scheme, 4).stencil()
    sums = np.bincount(stencil.rows, np.abs(stencil.weights), minlength=stencil.n_rows)
    assert sums.max() <= L
    assert bounds.mesh_lebesgue_constant(mesh, "loop") == 1.0


# --------------------------------------------------------- the 4-point curve
def _four_point_lebesgue(w, levels):
    """Independent of schemes.catalog.curves: the fundamental function of the 4-point rule
    on Z (a delta refined ``levels`` times), then max over x of Σ_k |φ(x - k)|."""
    n = 16
    phi = np.zeros(n)
    phi[n // 2] = 1.0
    for _ in range(levels):
        new = np.zeros(2 * len(phi) - 1)
        new[::2] = phi
        p = np.pad(phi, 1)
        new[1::2] = (0.5 + w) * (p[1:-2] + p[2:-1]) - w * (p[:-3] + p[3:])
        phi = new
    step = 2 ** levels
    centre = (n // 2) * step
    shifts = [np.roll(phi, k * step) for k in range(-4, 5)]
    window = np.abs(np.array(shifts))[:, centre:centre + step + 1].sum(0)
    return float(window.max())


def test_four_point_curve_L_by_two_methods():
    curve = bounds.curve_lebesgue_constant("four_point", levels=12)
    assert curve[0] == pytest.approx(1.25)         # the mask (-1, 9, 9, -1)/16
    assert curve[-1] == pytest.approx(_four_point_lebesgue(1 / 16, 12), abs=1e-9)
    assert curve[-1] == pytest.approx(1.25112, abs=2e-5)
    assert curve[-1] - curve[-4] < 1e-5            # converged
    other = bounds.curve_lebesgue_constant("four_point", levels=12, tension=0.1)
    assert other[-1] == pytest.approx(_four_point_lebesgue(0.1, 12), abs=1e-9)
    assert other[-1] > curve[-1]
    # butterfly along a boundary is this rule: L of butterfly is at least that
    assert schemes.lebesgue_constant("butterfly") > curve[-1]


@pytest.mark.parametrize("seed", range(5))
def test_a_run_stopped_at_the_row_cap_gets_the_slowest_tail(seed):
    """Stopped before it converged, a run's increments may still shrink as
    slowly as SLOWEST_RATIO allows: its margin is never below the converged
    estimate and is that slowest geometric tail (4 d q / (1 - q))."""
    rng = np.random.default_rng(seed)
    history = list(1.0 + np.cumsum(rng.random(5) * 0.05 * (rng.random(5) > 0.3)))
    if history[-1] == history[-2]:
        history[-1] += 0.01
    capped, free = bounds._margin(history, True), bounds._margin(history)
    assert capped >= free
    last, q = history[-1] - history[-2], bounds.SLOWEST_RATIO
    assert capped == pytest.approx(bounds.MARGIN_FACTOR * last * q / (1 - q)
                                   + bounds.ABSOLUTE_MARGIN)
