"""Curve subdivision: binary refinement of polylines from a kernel.

    >>> import schemes
    >>> smooth = schemes.subdivide_curve(points, "cubic_bspline", levels=3)
    >>> same = schemes.subdivide_curve(points, kernel=[1, 4, 6, 4, 1], levels=3)

``points`` is an (N, d) array, d >= 1: 2-D or 3-D positions, possibly with
extra columns (radius, tilt, ...) that are refined with the same weights.
Closed curves give N * 2**k points after k levels; open curves keep their end
points.  ``curve_stencil`` gives the refinement as a ``Stencil``;
``edge_chains`` splits a wire mesh's edges into chains.

Sources: the lecture's "reading the kernel"; subdivision-rules.md §8.2
(B-spline curves), §8.3 (4-point rule, Dyn, Levin & Gregory 1987).
Design notes: docs/curves.md.
"""

import numpy as np

from ..core.checks import check_finite_result, short, whole_number
from ..core.errors import BudgetError, GeometryError, OptionError, TopologyError
from ..core.mesh import INDEX, REAL
from ..core.stencil import Stencil, compose_levels
from ..rules.options import check_bool, check_budget, check_levels, count_text

__all__ = ["subdivide_curve", "curve_stencil", "curve_stencils", "curve_point_count",
           "read_kernel", "scheme_kernel", "edge_chains", "CURVE_SCHEMES",
           "get_point_budget", "set_point_budget"]

CURVE_SCHEMES = ("linear", "chaikin", "cubic_bspline", "four_point")
DEFAULT_TENSION = 1.0 / 16.0

_FIXED_KERNELS = {
    "linear": (1.0, 2.0, 1.0),
    "chaikin": (1.0, 3.0, 3.0, 1.0),
    "cubic_bspline": (1.0, 4.0, 6.0, 4.0, 1.0),
}

_point_budget = [10_000_000]


def get_point_budget():
    """The largest number of points (per curve) a request may produce."""
    return _point_budget[0]


def set_point_budget(max_points):
    """Change the default point budget (10 million points to start with)."""
    _point_budget[0] = check_budget(max_points, "the point budget")


# ------------------------------------------------------------------ kernels
def scheme_kernel(scheme, tension=DEFAULT_TENSION):
    """The kernel of a named scheme, as a float64 array (not normalised)."""
    if not isinstance(scheme, str) or scheme not in CURVE_SCHEMES:
        raise OptionError(f"unknown curve scheme {scheme!r}; the curve schemes are "
                          f"{', '.join(CURVE_SCHEMES)} (or give kernel=[...])")
    if scheme == "four_point":
        w = _tension(tension)
        return np.array([-w, 0.0, 0.5 + w, 1.0, 0.5 + w, 0.0, -w], dtype=REAL)
    return np.array(_FIXED_KERNELS[scheme], dtype=REAL)


def _tension(tension):
    if isinstance(tension, (bool, np.bool_, str, bytes)) or np.ndim(tension) != 0:
        raise OptionError(f"the tension must be a number, got {short(tension)}")
    try:
        w = float(tension)
    except (TypeError, ValueError, OverflowError):
        raise OptionError(f"the tension must be a number, got {short(tension)}") from None
    if not np.isfinite(w):
        raise OptionError(f"the tension must be finite, got {short(tension)}")
    return w


def _as_kernel(kernel):
    if isinstance(kernel, (str, bytes)):
        raise OptionError(f"the kernel must be a list of numbers, got {short(kernel)}")
    try:
        h = np.asarray(kernel, dtype=REAL)
    except (TypeError, ValueError, OverflowError):
        raise OptionError(f"the kernel must be a list of numbers, got {short(kernel)}") from None
    if h.ndim != 1:
        raise OptionError(f"the kernel must be a flat list of numbers, got shape {h.shape}")
    if len(h) < 2:
        raise OptionError(f"the kernel needs at least 2 taps, got {len(h)}")
    bad = np.flatnonzero(~np.isfinite(h))
    if len(bad):
        raise OptionError(f"kernel tap {bad[0]} is not finite ({h[bad[0]]})")
    if not _scaled(h).sum() > 0:
        raise OptionError(f"the kernel's sum must be positive, got {h.sum():g}")
    return h


def _scaled(h):
    """``h`` times a power of two (exact) that brings its largest tap into [0.5, 1):
    its sums cannot overflow ([1e308] * 4) and each rule's normalised weights
    are those of ``h`` itself."""
    largest = float(np.abs(h).max()) if len(h) else 0.0
    return np.ldexp(h, -np.frexp(largest)[1]) if largest > 0 else h


def read_kernel(kernel):
    """The two rules of a kernel: ``((shift, offsets, weights), (shift, ...))``.

    Rule r makes, for each old index i, the new point at parameter
    i + shift as sum(weights * p[i + offsets]).  Shifts are (0, 1/2) for an
    odd number of taps (vertex rule, edge rule) and (1/4, 3/4) for an even
    number (two points per edge).  Each rule's weights sum to 1; zero taps
    are dropped.  Raises OptionError for a kernel that cannot be read.
    """
    given = _as_kernel(kernel)
    h = _scaled(given)
    length = len(h)
    shifts = (0.0, 0.5) if length % 2 else (0.25, 0.75)
    taps = np.arange(length)
    rules = []
    for shift in shifts:
        # weight of p[i + a] in the point at i + shift is h[2 (shift - a) + (L - 1) / 2]
        twice_centre = int(round(2 * shift + (length - 1) / 2))
        mine = taps[(twice_centre - taps) % 2 == 0]
        weights = h[mine]
        total = weights.sum()
        if length % 2:
            name = "vertex rule" if shift == 0.0 else "edge rule"
        else:
            name = f"rule for the point at {'1/4' if shift == 0.25 else '3/4'} of each edge"
        if not total > 0:
            raise OptionError(
                f"kernel {given.tolist()}: the taps of its {name} "
                f"(taps {mine.tolist()}) sum to {given[mine].sum():g}; each rule needs a "
                f"positive sum")
        keep = weights != 0
        offsets = ((twice_centre - mine[keep]) // 2).astype(INDEX)
        rules.append((shift, offsets, weights[keep] / total))
    return tuple(rules)


# ------------------------------------------------------------------ counts
def _count(n, levels, closed, odd):
    if closed or not odd:
        return n * 2 ** levels
    return (n - 1) * 2 ** levels + 1


def _minimum_points(closed):
    return 3 if closed else 2


def _resolve(scheme, kernel, tension):
    if (scheme is None) == (kernel is None):
        given = "both" if scheme is not None else "neither"
        raise OptionError(f"give exactly one of scheme (one of {', '.join(CURVE_SCHEMES)}) "
                          f"or kernel=[...]; got {given}")
    return scheme_kernel(scheme, tension) if kernel is None else _as_kernel(kernel)


def curve_point_count(n_points, levels=1, *, closed=False, scheme=None, kernel=None):
    """How many points ``subdivide_curve`` returns for a curve of n_points."""
    h = _resolve(scheme, kernel, DEFAULT_TENSION)
    n_points = whole_number(n_points, "n_points")
    return _count(n_points, check_levels(levels), check_bool(closed, "closed"), len(h) % 2 == 1)


# ------------------------------------------------------------------ stencils
def _reflect_into_range(rows, cols, weights, n):
    """Replace ghost indices by their point reflections through the end points."""
    last = n - 1
    done = ([], [], [])
    while len(cols):
        low, high = cols < 0, cols > last
        inside = ~(low | high)
        for out, values in zip(done, (rows[inside], cols[inside], weights[inside])):
            out.append(values)
        rows, cols, weights, low = rows[~inside], cols[~inside], weights[~inside], low[~inside]
        # p_ghost = 2 p_end - p_mirrored
        done[0].append(rows)
        done[1].append(np.where(low, 0, last).astype(INDEX))
        done[2].append(2 * weights)
        cols, weights = np.where(low, -cols, 2 * last - cols).astype(INDEX), -weights
    return tuple(np.concatenate(column) for column in done)


def _rule_entries(i, row_start, offsets, weights):
    """(rows, cols, weights) of one rule at the old indices i (cols unwrapped)."""
    rows = np.repeat(row_start + 2 * i, len(offsets))
    cols = (i[:, None] + offsets[None, :]).ravel()
    return rows, cols, np.tile(weights, len(i))


def _level_stencil(n, closed, rules):
    """One level: Stencil from n parent points to the child points.

    Open curves: the rows away from the ends read no ghost and go straight
    into the stencil; only the few rows near the ends are reflected."""
    odd = rules[0][0] == 0.0
    parts = []
    if closed:
        i = np.arange(n, dtype=INDEX)
        for r, (_, offsets, weights) in enumerate(rules):
            rows, cols, w = _rule_entries(i, r, offsets, weights)
            parts.append((rows, cols % n, w))
        return Stencil.concatenate(parts, 2 * n, n)
    first = 0 if odd else 1              # even kernels: row 0 is p_0
    n_rows = 2 * n - 1 if odd else 2 * n
    near_ends = []
    for r, (_, offsets, weights) in enumerate(rules):
        count = n if (odd and r == 0) else n - 1
        # i in [lo, hi) reads only real points and is not an end row
        lo = max(1, -int(offsets.min()))
        hi = max(lo, min(count - 1, n - int(offsets.max())))
        parts.append(_rule_entries(np.arange(lo, hi, dtype=INDEX), first + r, offsets, weights))
        ends = np.concatenate([np.arange(0, min(lo, count)), np.arange(max(hi, lo), count)])
        near_ends.append(_rule_entries(ends.astype(INDEX), first + r, offsets, weights))
    rows, cols, weights = (np.concatenate(column) for column in zip(*near_ends))
    rows, cols, weights = _reflect_into_range(rows, cols, weights, n)
    kept = (rows != 0) & (rows != n_rows - 1)
    parts.append((rows[kept], cols[kept], weights[kept]))
    parts.append((np.array([0, n_rows - 1], INDEX), np.array([0, n - 1], INDEX),
                  np.ones(2, REAL)))
    return Stencil.concatenate(parts, n_rows, n)


def _prepare(n, scheme, levels, closed, kernel, tension, max_points):
    h = _resolve(scheme, kernel, tension)
    levels = check_levels(levels)
    closed = check_bool(closed, "closed")
    rules = read_kernel(h)
    minimum = _minimum_points(closed)
    if n < minimum:
        kind = "a closed" if closed else "an open"
        raise GeometryError(f"{kind} curve needs at least {minimum} points, got {n}")
    budget = get_point_budget() if max_points is None else check_budget(max_points,
                                                                        "max_points")
    predicted = _count(n, levels, closed, len(h) % 2 == 1)
    if predicted > budget:
        name = scheme if scheme is not None else f"kernel {h.tolist()}"
        raise BudgetError(f"{name} at {levels} levels would make {count_text(predicted)} "
                          f"points from {n:,}, over the point budget of "
                          f"{count_text(budget)}; lower the levels or raise the budget")
    return rules, levels


def curve_stencils(n_points, scheme=None, levels=1, *, closed=False, kernel=None,
                   tension=DEFAULT_TENSION, max_points=None):
    """One ``Stencil`` per level for a curve of n_points (validated as in
    ``subdivide_curve``)."""
    n_points = whole_number(n_points, "n_points")
    rules, levels = _prepare(n_points, scheme, levels, closed, kernel, tension, max_points)
    steps, n = [], n_points
    for _ in range(levels):
        steps.append(_level_stencil(n, closed, rules))
        n = steps[-1].n_rows
    return steps


def curve_stencil(n_points, scheme=None, levels=1, *, closed=False, kernel=None,
                  tension=DEFAULT_TENSION, max_points=None):
    """The child-from-base ``Stencil`` of ``levels`` steps (identity at 0 levels).

    ``curve_stencil(len(p), ...).apply(p)`` equals ``subdivide_curve(p, ...)``
    up to rounding; the stencil can be kept and applied to moved points.
    """
    steps = curve_stencils(n_points, scheme, levels, closed=closed, kernel=kernel,
                           tension=tension, max_points=max_points)
    return compose_levels(steps) if steps else Stencil.identity(whole_number(n_points,
                                                                                 "n_points"))


# ------------------------------------------------------------------ entry point
def _as_points(points):
    if isinstance(points, (str, bytes)) or points is None:
        raise GeometryError("curve points must be an (N, d) array of numbers")
    try:
        array = np.array(points, dtype=REAL)
    except (TypeError, ValueError, OverflowError):
        raise GeometryError("curve points must be an (N, d) array of numbers") from None
    if array.ndim != 2 or array.shape[1] < 1:
        raise GeometryError(f"curve points must be an (N, d) array with d >= 1, got shape "
                            f"{array.shape} (use points[:, None] for one value per point)")
    bad = np.flatnonzero(~np.isfinite(array).all(axis=1))
    if len(bad):
        raise GeometryError(f"curve point {bad[0]} is not finite: {array[bad[0]].tolist()}")
    return array


def subdivide_curve(points, scheme=None, levels=1, *, closed=False, kernel=None,
                    tension=DEFAULT_TENSION, max_points=None):
    """Refine a polyline ``levels`` times; returns an (M, d) float64 array.

    Give exactly one of ``scheme`` (one of ``CURVE_SCHEMES``) and ``kernel``
    (a list of taps, normalised rule by rule, see docs/curves.md).
    ``tension`` is the 4-point scheme's w (1/16 reproduces cubics); the other
    schemes ignore it.  Open curves (``closed=False``) keep their end points;
    closed curves are periodic.  M is N * 2**levels for closed curves and
    even kernels, (N - 1) * 2**levels + 1 for open curves and odd kernels.
    ``max_points`` overrides the point budget (``set_point_budget``), which
    is checked before anything is allocated.

    Raises ``GeometryError`` (non-finite points, too few points, bad shape),
    ``OptionError`` (unknown scheme, bad kernel or levels) or ``BudgetError``.
    """
    array = _as_points(points)
    rules, levels = _prepare(len(array), scheme, levels, closed, kernel, tension, max_points)
    n, points = len(array), array
    with np.errstate(over="ignore", invalid="ignore"):       # reported just below
        for _ in range(levels):
            step = _level_stencil(n, closed, rules)
            array = step.apply(array)
            n = step.n_rows
    return check_finite_result(array, points)


# ------------------------------------------------------------------ edge chains
def edge_chains(edges, n_vertices):
    """Split a graph of edges whose vertices have at most 2 edges into chains.

    Returns ``(chains, loose)``: ``chains`` is a list of ``(vertices, closed)``
    with ``vertices`` an int64 array in walking order (an open chain starts at
    its lower-numbered end, a closed one at its lowest vertex and goes on to
    its lower-numbered neighbour), open chains first, each
    group ordered by its first vertex; ``loose`` are the vertices with no
    edge.  Repeated edges count once.  Raises TopologyError for a vertex with
    3 or more edges or an edge from a vertex to itself, naming it.  O(N):
    the bookkeeping is NumPy, the walk one Python step per vertex.
    """
    n = int(n_vertices)
    edges = np.asarray(edges, dtype=INDEX).reshape(-1, 2)
    if len(edges) and (edges.min() < 0 or edges.max() >= n):
        bad = int(np.flatnonzero((edges < 0).any(1) | (edges >= n).any(1))[0])
        raise TopologyError(f"edge {bad} {tuple(edges[bad].tolist())} refers to a vertex "
                            f"outside 0..{n - 1}")
    self_loops = np.flatnonzero(edges[:, 0] == edges[:, 1])
    if len(self_loops):
        e = int(self_loops[0])
        raise TopologyError(f"edge {e} joins vertex {edges[e, 0]} to itself")
    low, high = edges.min(axis=1), edges.max(axis=1)
    keys = np.unique(low * INDEX(max(n, 1)) + high)
    edges = np.stack([keys // max(n, 1), keys % max(n, 1)], axis=1)
    degree = np.bincount(edges.ravel(), minlength=n)
    branching = np.flatnonzero(degree > 2)
    if len(branching):
        v = int(branching[0])
        raise TopologyError(f"vertex {v} has {degree[v]} edges; a chain of edges needs "
                            f"vertices with at most 2 (no branches)")
    ends = np.concatenate([edges[:, 0], edges[:, 1]])
    others = np.concatenate([edges[:, 1], edges[:, 0]])
    order = np.argsort(ends, kind="stable")
    ends, others = ends[order], others[order]
    first = np.searchsorted(ends, ends)          # first slot of each vertex's run
    slot = np.arange(len(ends)) - first
    neighbours = np.full((n, 2), -1, dtype=INDEX)
    neighbours[ends, slot] = others
    nbr0, nbr1 = neighbours[:, 0].tolist(), neighbours[:, 1].tolist()
    visited = np.zeros(n, dtype=bool)
    chains = []
    for start in np.flatnonzero(degree == 1).tolist() + np.flatnonzero(degree == 2).tolist():
        if visited[start]:
            continue
        walk, previous, current = [start], -1, start
        while True:
            step = nbr0[current] if nbr0[current] != previous else nbr1[current]
            if step == -1 or step == start:
                break
            walk.append(step)
            previous, current = current, step
        walk = np.array(walk, dtype=INDEX)
        visited[walk] = True
        chains.append((walk, bool(degree[start] == 2)))
    return chains, np.flatnonzero(degree == 0).astype(INDEX)
