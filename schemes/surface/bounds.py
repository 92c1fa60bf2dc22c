"""Where a scheme's limit surface can lie: the control box, expanded by L - 1.

``lebesgue_constant(scheme)`` is L = sup_t Σ_i |N_i(t)| of the scheme's basis
functions, computed from its own masks on a fixed set of configurations
(exactly 1 for schemes with non-negative weights); ``expansion`` is L - 1;
``control_bounds(points, L)`` is the box centre ± L * half-extent of the
points, ``limit_bounds(mesh, scheme)`` that box for the cage, and
``mesh_lebesgue_constant(mesh, scheme)`` adds the mesh itself as a
configuration.

Sources: ../shared/reference/lecture-subdivision-surfaces.txt ("Bounding
boxes and convex hulls for subdivision surfaces"), subdivision-rules.md §9.4.
Design notes: docs/bounds.md.
"""

import time

import numpy as np

from ..catalog import get_scheme
from ..catalog.base import Interpolating, OneToFourScheme, QuadSplitScheme
from ..catalog.curves import curve_stencil
from ..core.checks import first_non_finite, real_array
from ..core.errors import GeometryError, OptionError
from ..core.mesh import INDEX, REAL, ranges
from ..core.stencil import LevelStencil, Stencil
from ..core.threads import map_columns
from ..refinement.local_limit import sub_level
from ..refinement.splits import face_point_stencil
from ..refiner.refiner import Refiner
from ..rules.options import check_mesh, check_number
from .bounds_configurations import configurations, union

__all__ = ["lebesgue_constant", "expansion", "control_bounds", "limit_bounds",
           "lebesgue_samples", "nonnegative", "mesh_lebesgue_constant", "configurations", "curve_lebesgue_constant"]

TOLERANCE = 1e-4        # stop when the sampled max grows by less, twice
MIN_LEVELS = 4
MAX_LEVELS = 14
CHECK_LEVELS = 3        # levels over which the non-negativity of every step is checked
RING_MARGIN = 3         # rings kept around the sampled region (exact: tests)
PRUNE_FACTOR = 2.0      # see _keep
MARGIN_FACTOR = 4.0
SLOWEST_RATIO = 0.9     # the largest ratio of successive increments the margin assumes
ABSOLUTE_MARGIN = 1e-4
NEGATIVE = -1e-12       # weights below this are negative (round-off above)
# Rows sampled in one run (scheme, options, boundary mode) at most.  Near the
# end of a tension range the sums keep growing and pruning keeps almost every
# face, so the rows triple per level (butterfly at tension 0.1 never finished);
# past this the sampling stops before the level that would pass it, and the
# margin covers the rest.  Measured: the default options sample at most 220k
# rows (butterfly), butterfly at tension 1/16 398k, so they never reach it.
MAX_SAMPLED_ROWS = 420_000
# Rough schemes (docs/bounds.md): when the deviations δ_k of the first
# ROUGH_CHECK_LEVELS levels shrink by a ratio above ROUGH_RATIO (Hölder
# exponent below 0.42; the pruning's PRUNE_FACTOR assumes at least 0.63),
# sampling cannot settle L; the bound is then the sampled maximum plus the
# deviations' geometric tail, from ROUGH_LEVELS unpruned levels.
ROUGH_RATIO = 0.75
ROUGH_CHECK_LEVELS = 2
ROUGH_LEVELS = 3

_cache = {}
_mesh_cache = {}
_REFINER_KEYS = ("boundary", "limit", "use_creases", "max_faces", "uv_smooth", "levels",
                 "limit_normals")


# ------------------------------------------------------------------ public API
def lebesgue_constant(scheme, **options):
    """L = sup_t Σ_i |N_i(t)| of ``scheme`` with its ``options`` (>= 1; exactly 1
    for non-negative schemes), from the scheme's own masks (docs/bounds.md).

    Refiner keywords (``boundary``, ``limit``, ...) are accepted and ignored:
    L is taken over both boundary modes and with creases.  Cached per
    (scheme, options)."""
    key = _key(scheme, options)
    if key not in _cache:
        _cache[key] = lebesgue_samples(scheme, **dict(key[1]))["L"]
    return _cache[key]


def mesh_lebesgue_constant(mesh, scheme, *, boundary="edge_only", **options):
    """max(``lebesgue_constant``, L sampled on ``mesh`` itself as a configuration):
    for a mesh whose local configurations the fixed set may not contain
    (irregular vertices next to each other, unusual creases).  Costs a sampling
    run on the whole mesh (cached per topology, creases, boundary and options)."""
    check_mesh(mesh, "mesh_lebesgue_constant")
    key = (_key(scheme, options), boundary, mesh.n_vertices, mesh.face_offsets.tobytes(),
           mesh.corner_verts.tobytes(), mesh.edge_creases.tobytes(),
           mesh.vertex_creases.tobytes())
    if key not in _mesh_cache:
        L = lebesgue_constant(scheme, **options)
        checked = dict(key[0][1])
        if L > 1.0:
            L = max(L, _sampled_bound(get_scheme(scheme), checked, boundary, mesh, None)[0])
        _mesh_cache[key] = L
    return _mesh_cache[key]


def expansion(scheme, **options):
    """L - 1: how far, in half-extents, the limit can leave the control box (0.0
    for schemes with non-negative weights)."""
    return lebesgue_constant(scheme, **options) - 1.0


def control_bounds(points, L):
    """(lo, hi): the axis-aligned box centre ± L * half-extent of ``points`` (n, 3)
    (the points' box expanded by (L - 1) * half-extent on each side)."""
    points = real_array(points, "points", GeometryError)
    if points.ndim != 2 or len(points) == 0:
        raise OptionError(f"control_bounds needs (n, d) points with n > 0, got shape "
                          f"{points.shape}")
    if first_non_finite(points) is not None:
        raise GeometryError(f"point {first_non_finite(points)} is not finite")
    L = check_number(L, "L", minimum=1.0)
    lo, hi = points.min(axis=0), points.max(axis=0)
    # halves first (exact): neither the sum nor the difference overflows
    centre, half = lo / 2 + hi / 2, hi / 2 - lo / 2
    with np.errstate(over="ignore"):                     # reported just below
        lower, upper = centre - L * half, centre + L * half
    if not (np.isfinite(lower).all() and np.isfinite(upper).all()):
        raise GeometryError(f"the bounds overflow float64 (coordinates up to "
                            f"{float(np.abs(points).max()):.3g}, L = {L:.4g}); scale the "
                            f"points down")
    return lower, upper


def limit_bounds(mesh, scheme, **options):
    """(lo, hi) holding ``scheme``'s limit surface of ``mesh`` (and, for every
    scheme here, every vertex of every level): ``control_bounds`` of the cage
    with the scheme's ``lebesgue_constant``."""
    check_mesh(mesh, "limit_bounds").validate()
    if mesh.n_vertices == 0:
        raise GeometryError("limit_bounds() needs a mesh with vertices")
    return control_bounds(mesh.positions, lebesgue_constant(scheme, **options))


def _key(scheme, options):
    options = {k: v for k, v in options.items() if k not in _REFINER_KEYS}
    checked = get_scheme(scheme).check_options(dict(options))
    return scheme, tuple(sorted((k, v) for k, v in checked.items()
                                if not k.startswith("_")))


# ------------------------------------------------------------------- sampling
def _abs_row_sums(stencil):
    return np.bincount(stencil.rows, np.abs(stencil.weights), minlength=stencil.n_rows)


def _compose(a, b, width, chunk_cells=250_000):
    """Rows of a @ b, with b's rows sorted and b's columns < ``width`` (small):
    coalesced by a dense bincount per chunk of rows instead of a sort (chunks
    small enough for the cache, on the thread pool).

    Each configuration's cage columns are numbered locally (0..width-1): rows of
    one configuration never read another's points, and only each row's sum of
    |w| is used, so the numbering need not be global."""
    starts = np.searchsorted(b.rows, np.arange(b.n_rows + 1))
    counts = starts[1:] - starts[:-1]
    order = np.argsort(a.rows, kind="stable")
    ar, ac, aw = a.rows[order], a.cols[order], a.weights[order]
    step = max(1, chunk_cells // max(width, 1))
    first_rows = np.arange(0, a.n_rows, step)
    entry_bounds = np.searchsorted(ar, np.append(first_rows, a.n_rows))

    def chunk(k):
        r0, lo, hi = first_rows[k], entry_bounds[k], entry_bounds[k + 1]
        rows, cols, weights = ar[lo:hi], ac[lo:hi], aw[lo:hi]
        per_entry = counts[cols]
        expanded_rows = np.repeat(rows - r0, per_entry)
        picks = ranges(starts[cols], per_entry)
        dense = np.bincount(expanded_rows * width + b.cols[picks],
                            np.repeat(weights, per_entry) * b.weights[picks],
                            minlength=min(step, a.n_rows - r0) * width)
        nonzero = np.flatnonzero(dense)
        return nonzero // width + r0, nonzero % width, dense[nonzero]

    parts = map_columns(chunk, len(first_rows), len(ar) // max(len(first_rows), 1))
    if not parts:
        return Stencil(np.zeros(0, INDEX), np.zeros(0, INDEX), np.zeros(0, REAL), a.n_rows,
                       width)
    rows, cols, weights = (np.concatenate(column) for column in zip(*parts))
    return Stencil(rows.astype(INDEX), cols.astype(INDEX), weights.astype(REAL), a.n_rows,
                   width)


def _rows_from(first, first_rows, second, second_rows, wanted):
    """The rows ``wanted`` (vertex ids) of two row-sorted stencils whose rows are
    the vertices ``first_rows`` and ``second_rows`` (disjoint), renumbered in the
    order of ``wanted`` and still row-sorted: each row's entries as they were,
    so the same to the bit as composing ``wanted`` at once."""
    ids = np.concatenate([first_rows, second_rows])
    order = np.argsort(ids, kind="stable")
    source = order[np.searchsorted(ids, wanted, sorter=order)]     # row in [first; second]
    rows = np.concatenate([first.rows, second.rows + first.n_rows])
    starts = np.searchsorted(rows, np.arange(first.n_rows + second.n_rows + 1))
    counts = (starts[1:] - starts[:-1])[source]
    picks = ranges(starts[source], counts)
    cols = np.concatenate([first.cols, second.cols])[picks]
    weights = np.concatenate([first.weights, second.weights])[picks]
    return Stencil(np.repeat(np.arange(len(wanted), dtype=INDEX), counts), cols, weights,
                   len(wanted), first.n_cols)


def _rows_of(step, table, rows):
    """``step.to_stencil().take_rows(rows)`` (``table`` when it is already made),
    coalescing only those rows: each row's entries are summed in the same order,
    so the result is the same to the bit."""
    if table is not None:
        return table.take_rows(rows)
    return LevelStencil(step.main.take_rows(rows), step.aux).to_stencil()


def _trim(level, region_faces, rings):
    """(sub level, kept vertices, region faces in the sub level): the faces within
    ``rings`` rings of the region's vertices."""
    topology = level.topology
    vertices = topology.face_vertices(region_faces)
    for _ in range(rings - 1):
        vertices = topology.face_vertices(topology.faces_around(vertices))
    faces = topology.faces_around(vertices)
    sub, kept = sub_level(level, vertices)
    return sub, kept, np.flatnonzero(np.isin(faces, region_faces))


def _is_identity(stencil):
    s = stencil.coalesced()
    return (s.n_rows == s.n_cols and len(s.rows) == s.n_rows
            and np.array_equal(s.rows, s.cols) and np.allclose(s.weights, 1.0))


def _run(scheme, options, boundary, mesh, region, *, levels, trim=True, prune=True,
         rows_out=None, groups=None, deviation_levels=ROUGH_CHECK_LEVELS):
    """Refine ``mesh`` up to ``levels`` times, sampling Σ|w| of the composed rows at
    the vertices of the faces descending from ``region`` (base faces of the
    prepared mesh), trimming to them plus RING_MARGIN rings after each step.

    ``groups``: the first cage vertex of each disjoint configuration (columns
    are numbered within it, see ``_compose``).

    Stops early (``capped``) when the rows sampled so far would pass
    MAX_SAMPLED_ROWS, and (``rough``, pruned runs only) when the deviations of
    the first ``deviation_levels`` levels shrink by a ratio above ROUGH_RATIO.

    Returns dict(sampled=[running max per level], limit_identity=bool, capped=bool,
    rough=bool, rows=rows sampled, deviations=[δ per level, its first
    ``deviation_levels`` levels, for schemes whose split nests])."""
    refiner = Refiner(mesh, scheme.name, 0, boundary=boundary, **options)
    level, options = refiner.level, refiner.options
    to_base, width = _cage_rows(refiner, mesh, groups)
    region = np.arange(level.topology.n_faces, dtype=INDEX) if region is None \
        else np.asarray(region, INDEX)
    best, history, identity, capped, sampled_rows = 1.0, [], True, False, 0
    deviations, rough = [], False
    for k in range(levels):
        parent = level.topology
        level, step, _ = scheme.refine(level, boundary, options)
        table = step.to_stencil() if rows_out is not None or not trim else None
        origin = level.splits[-1].face_origin()
        region = np.flatnonzero(np.isin(origin, region))
        if identity and not _is_identity(scheme.limit(level, boundary, options)):
            identity = False
        topo = level.topology
        region_vertices = topo.face_vertices(region)
        # rows: the region's vertices and their neighbours (for the Laplacian)
        near = topo.face_vertices(topo.faces_around(region_vertices)) if prune \
            else region_vertices
        if history and trim and sampled_rows + len(near) > MAX_SAMPLED_ROWS:
            capped = True
            break
        sampled_rows += len(near)
        values = np.zeros(topo.n_vertices)
        near_rows = _compose(_rows_of(step, table, near), to_base, width)
        values[near] = _abs_row_sums(near_rows)
        if rows_out is not None:
            rows_out.append((level, _compose(table, to_base, width), region_vertices))
        best = max(best, float(values[region_vertices].max()))
        history.append(best)
        if k < deviation_levels and _nests(scheme):
            deviations.append(_deviation(parent, region_vertices, near, near_rows, to_base,
                                         width))
            if prune and _is_rough(deviations):
                rough = True
                break
        if prune:
            region = region[_keep(topo, values, region, best, near)]
        if trim:
            level, kept, region = _trim(level, region, RING_MARGIN)
            # the kept rows already composed for the samples are reused, not redone
            extra = np.setdiff1d(kept, near, assume_unique=True)
            extra_rows = _compose(_rows_of(step, table, extra), to_base, width)
            to_base = _rows_from(near_rows, near, extra_rows, extra, kept)
        else:
            to_base = _compose(table, to_base, width)
        if _converged(history):
            break
    return {"sampled": history, "limit_identity": identity, "capped": capped,
            "rough": rough, "rows": sampled_rows, "deviations": deviations}


def _cage_rows(refiner, mesh, groups):
    """(rows of the prepared mesh's vertices on the cage, with each
    configuration's columns numbered locally; the largest configuration)."""
    if refiner.prepare_step is not None:
        to_base = refiner.prepare_step.to_stencil()
    else:
        to_base = Stencil.identity(mesh.n_vertices)
    groups = np.zeros(1, INDEX) if groups is None else np.asarray(groups, INDEX)
    width = int(np.diff(np.append(groups, mesh.n_vertices)).max())
    local = to_base.cols - groups[np.searchsorted(groups, to_base.cols, side="right") - 1]
    return Stencil(to_base.rows, local, to_base.weights, to_base.n_rows, width), width


# ------------------------------------------------------------ rough schemes
def _nests(scheme):
    """Whether each level's faces split the parent faces in the parameter domain
    (1-to-4 triangles, Catmull-Clark's quads) and every vertex stays: then the
    piecewise linear (bilinear) interpolants of the levels nest."""
    return isinstance(scheme, Interpolating) and isinstance(scheme, (OneToFourScheme,
                                                                     QuadSplitScheme))


def _linear_rows(parent, vertices):
    """Rows (on the parent's vertices) of the piecewise linear interpolant of the
    parent level at the child ``vertices`` that are new: the edge midpoint, or
    the face centroid (``splits.face_point_stencil``) for a quad split's face
    points (``splits`` numbering: vertex points, edge points, face points)."""
    n, n_edges = parent.n_vertices, parent.n_edges
    on_edge = vertices < n + n_edges
    edge_rows, face_rows = np.flatnonzero(on_edge), np.flatnonzero(~on_edge)
    ends = parent.edges[vertices[on_edge] - n]
    centroids = Stencil(*face_point_stencil(parent), parent.n_faces, n).take_rows(
        vertices[~on_edge] - n - n_edges)
    rows = np.concatenate([np.repeat(edge_rows, 2), face_rows[centroids.rows]])
    cols = np.concatenate([ends.reshape(-1), centroids.cols])
    weights = np.concatenate([np.full(2 * len(edge_rows), 0.5), centroids.weights])
    return Stencil(rows.astype(INDEX), cols.astype(INDEX), weights, len(vertices), n)


def _deviation(parent, region_vertices, near, near_rows, to_base, width):
    """δ = max over the region's new vertices r of Σ_i |S[r, i] - (linear
    interpolant of the parent rows at r)[i]|: how far this level's interpolant
    can move from the parent's (docs/bounds.md, "Rough schemes").  S's rows are
    the ``near_rows`` already composed (``near`` sorted, holding the region)."""
    new = region_vertices[region_vertices >= parent.n_vertices]
    if len(new) == 0:
        return 0.0
    scheme_rows = near_rows.take_rows(np.searchsorted(near, new))
    linear = _compose(_linear_rows(parent, new), to_base, width)
    difference = Stencil(np.concatenate([scheme_rows.rows, linear.rows]),
                         np.concatenate([scheme_rows.cols, linear.cols]),
                         np.concatenate([scheme_rows.weights, -linear.weights]),
                         len(new), width)
    return float(_abs_row_sums(difference.coalesced()).max())


def _ratios(deviations):
    return [b / a for a, b in zip(deviations, deviations[1:]) if a > 0]


def _is_rough(deviations):
    ratios = _ratios(deviations)
    return bool(ratios) and ratios[-1] > ROUGH_RATIO


def _rough_bound(history, deviations, ratios):
    """M_k + Σ_{j>k} δ_j with δ_j = δ_k q^(j-k): the sampled maximum plus every
    later interpolant's largest move, at the slowest of the deviation ``ratios``
    seen (None when q >= 1: the deviations do not shrink, so no bound follows)."""
    q = max(ratios)
    if q >= 1.0:
        return None
    return history[-1] + deviations[-1] * q / (1.0 - q) + ABSOLUTE_MARGIN


def _keep(topology, values, region, best, known):
    """Region faces that may still hold a value above ``best``:
    max over the face + PRUNE_FACTOR * max |Laplacian| over its vertices >= best.

    The discrete Laplacian ℓ(v) - mean(ℓ of v's neighbours) measures the
    curvature at the sampling scale h: near a quadratic peak -a x² it is a h²,
    while the peak rises at most a (h/2)² = a h²/4 above the nearest sample; for a
    C^{1,α} peak -|x|^{1+α} the ratio is below 0.8.  Steep but straight slopes
    have a small Laplacian and are dropped; kinks of Σ|N_i| point down (it is a
    maximum of smooth functions Σ σ_i N_i), so they hold no peak."""
    cv, cf = topology.corner_verts, topology.corner_faces
    edges = topology.edges
    n = topology.n_vertices
    count = np.bincount(edges.reshape(-1), minlength=n)
    total = np.bincount(edges[:, 0], values[edges[:, 1]], minlength=n) \
        + np.bincount(edges[:, 1], values[edges[:, 0]], minlength=n)
    laplacian = np.zeros(n)
    laplacian[known] = np.abs(values - total / np.maximum(count, 1))[known]
    # (only vertices of region faces are read; their neighbours are all ``known``)
    fmax = np.full(topology.n_faces, -np.inf)
    flap = np.zeros(topology.n_faces)
    np.maximum.at(fmax, cf, values[cv])
    np.maximum.at(flap, cf, laplacian[cv])
    return fmax[region] + PRUNE_FACTOR * flap[region] >= best - 1e-12


def _converged(history):
    if len(history) < max(MIN_LEVELS, 3):
        return False
    return history[-1] - history[-2] < TOLERANCE and history[-2] - history[-3] < TOLERANCE


def _margin(history, capped=False):
    """The safety margin above the sampled value (docs/bounds.md).  A run that
    stopped at the row cap had not converged: its tail takes the slowest
    ratio allowed."""
    d = np.diff([1.0] + list(history))
    last = float(d[-1])
    previous = float(d[-2]) if len(d) > 1 else last
    q = 0.5 if previous <= 0 else min(max(last / previous, 0.5), SLOWEST_RATIO)
    if capped:
        q = SLOWEST_RATIO
    return MARGIN_FACTOR * last * q / (1 - q) + ABSOLUTE_MARGIN


def _families(scheme_obj):
    """Which configuration families a scheme is sampled on: its native faces."""
    return (True,) if isinstance(scheme_obj, QuadSplitScheme) else (False,)


def nonnegative(scheme, **options):
    """(bool, smallest weight) of every step stencil and the limit stencil over
    CHECK_LEVELS levels on small configurations of both families, both modes.
    The first negative weight ends the check: the smallest weight is then that
    step's (negative)."""
    scheme_obj = get_scheme(scheme)
    smallest = 0.0
    for quads in (False, True):
        small = configurations(quads, rings=1, full=False)
        for mode in ("edge_only", "edge_and_corner"):
            mesh = union([m for _, m, _, modes in small if mode in modes])[0]
            refiner = Refiner(mesh, scheme, 0, boundary=mode, **options)
            level = refiner.level
            smallest = min(smallest, _smallest_weight(refiner.all_steps()))   # preparing
            # the steps Refiner(mesh, scheme, CHECK_LEVELS) makes, one at a time
            for _ in range(CHECK_LEVELS):
                if smallest < NEGATIVE:
                    return False, smallest
                level, step, _ = scheme_obj.refine(level, mode, refiner.options)
                smallest = min(smallest, _smallest_weight([step]))
            if smallest < NEGATIVE:
                return False, smallest
            try:
                limit = scheme_obj.limit(level, mode, refiner.options)
                smallest = min(smallest, float(limit.coalesced().weights.min()))
            except OptionError:      # semi-sharp features still decaying (dual schemes)
                pass
    return smallest >= NEGATIVE, smallest


def _smallest_weight(steps):
    tables = [step.to_stencil() if hasattr(step, "to_stencil") else step.coalesced()
              for step in steps]
    return min([float(table.weights.min()) for table in tables], default=0.0)


def lebesgue_samples(scheme, *, full=False, **options):
    """The whole computation, uncached: dict with ``L`` (with margin), ``sampled``
    (the largest Σ|w| seen), ``history`` (running max per level and boundary mode),
    ``nonnegative``, ``min_weight``, ``seconds``.  ``full=True`` samples the
    larger configuration set (tests)."""
    start = time.perf_counter()
    scheme_obj = get_scheme(scheme)
    options = {k: v for k, v in options.items() if k not in _REFINER_KEYS}
    positive, smallest = nonnegative(scheme, **options)
    if positive:
        return {"L": 1.0, "sampled": 1.0, "history": {}, "rough": {}, "nonnegative": True,
                "min_weight": smallest, "seconds": time.perf_counter() - start}
    groups = {}
    for quads in _families(scheme_obj):
        for name, mesh, region, modes in configurations(quads, full=full):
            for mode in modes:
                groups.setdefault(mode, []).append((mesh, region))
    histories, rough, L, sampled = {}, {}, 1.0, 1.0
    for mode, items in groups.items():
        mesh, vertex_offsets, face_offsets = union([m for m, _ in items])
        region = np.concatenate([r + f for (_, r), f in zip(items, face_offsets)])
        bound, result = _sampled_bound(scheme_obj, options, mode, mesh, region, vertex_offsets)
        if not result["limit_identity"]:
            raise NotImplementedError(f"{scheme} has negative weights and a limit "
                                      f"stencil that is not the identity")
        histories[mode] = result["sampled"]
        rough[mode] = result["rough"]
        sampled = max(sampled, result["sampled"][-1])
        L = max(L, bound)
    return {"L": L, "sampled": sampled, "history": histories, "rough": rough,
            "nonnegative": False, "min_weight": smallest,
            "seconds": time.perf_counter() - start}


def _sampled_bound(scheme, options, mode, mesh, region, groups=None):
    """(L of one sampling run with its margin, the run): the sampled maximum plus
    the margin, or, for a rough scheme, the bound of ROUGH_LEVELS unpruned levels."""
    result = _run(scheme, options, mode, mesh, region, levels=MAX_LEVELS, groups=groups)
    if not result["rough"]:
        return result["sampled"][-1] + _margin(result["sampled"], result["capped"]), result
    # the pruned run's ratio counts too: the unpruned one may stop at the row cap
    # after one level (a large mesh in mesh_lebesgue_constant)
    ratios = _ratios(result["deviations"])
    result = _run(scheme, options, mode, mesh, region, levels=ROUGH_LEVELS, prune=False,
                  groups=groups, deviation_levels=ROUGH_LEVELS)
    result["rough"] = True
    bound = _rough_bound(result["sampled"], result["deviations"],
                         ratios + _ratios(result["deviations"]))
    if bound is None:
        shown = ", ".join(f"{k}={v}" for k, v in options.items() if not k.startswith("_"))
        raise OptionError(f"{scheme.name}'s limit does not converge with {shown}: its "
                          f"deviations from the linear interpolant do not shrink from "
                          f"level to level, so no bound of the limit surface exists; "
                          f"use a smaller tension")
    return bound, result


def curve_lebesgue_constant(scheme="four_point", levels=10, **kernel_options):
    """Sampled L of a closed curve scheme (``curves.curve_stencil`` rows), for checks:
    (list of L_k for k = 1..levels)."""
    out = []
    for k in range(1, levels + 1):
        stencil = curve_stencil(12, scheme, k, closed=True, **kernel_options)
        out.append(float(_abs_row_sums(stencil).max()))
    return out
