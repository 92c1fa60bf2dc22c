"""How point and corner data ride along a refinement (``Refiner.result``).

``carry_points`` and ``carry_corners``: for Catmull-Clark and Simple
(``is_linear``) every attribute but positions and UV maps is interpolated
linearly inside each base face, as Blender's modifier does (floats bilinear,
ints rounded half away from zero, bools any-true, NaN vertex-group weights
"not a member"); other schemes send floats through their own stencils and
copy other data from the origin element.  Creases carry the decayed sharpness
(``rules/sharpness.py``).

Source: Blender 4.2 and 5.0.1, measured (tests/refiner/test_carried_data_blender.py).
Design notes: docs/carried-data.md.
"""

import numpy as np

from ..core.mesh import INDEX, REAL
from ..core.stencil import LevelStencil, Stencil, compose_levels
from ..core.topology import Topology
from ..refinement.splits import face_point_stencil

BLENDER_SCHEMES = ("catmull_clark", "simple")


def is_linear(refiner):
    """True when point data is carried the way Blender's modifier carries it."""
    return refiner.scheme.name in BLENDER_SCHEMES and refiner.prepare_step is None


def round_half_away(x):
    """Round to the nearest integer, ties away from zero (C's ``round``).

    A tie computed as 1.4999999999999998 (nine sixths summed in float64)
    still counts as a tie, as Blender's float32 sums make it one."""
    return np.copysign(np.floor(np.abs(x) + (0.5 + 1e-9)), x)


# ------------------------------------------------------------------- points
def carry_points(refiner, on_cage, on_mesh):
    values = np.asarray(on_cage)
    if not is_linear(refiner):
        if np.issubdtype(values.dtype, np.floating):
            if np.isnan(values).any():
                return with_absent(values, refiner.evaluate,
                                    lambda: _copy_rows(refiner.all_steps(), values.shape[0]))
            return refiner.evaluate(values).astype(values.dtype)
        return np.asarray(on_mesh)[refiner.level.origin("point")]
    steps = _linear_point_steps(refiner)
    n_base = values.shape[0]
    apply = lambda v: _apply_steps(steps, v)   # noqa: E731
    if np.issubdtype(values.dtype, np.floating):
        if np.isnan(values).any():
            # quad split: the base vertices keep their indices and are copied
            return with_absent(values, apply, lambda: (np.arange(n_base, dtype=INDEX),) * 2)
        return apply(values).astype(values.dtype)
    if values.dtype == np.bool_:
        return apply(values.astype(REAL)) > 0
    if np.issubdtype(values.dtype, np.integer):
        only_ngon = _points_only_in_ngon_children(refiner)
        return _round_ints(values, steps, only_ngon)
    return np.asarray(on_mesh)[refiner.level.origin("point")]


def _linear_point_steps(refiner):
    """One bilinear LevelStencil per level (cached on the refiner)."""
    steps = getattr(refiner, "_linear_point_steps", None)
    if steps is None:
        parents = [Topology.of_mesh(refiner.mesh, check=False)]
        parents += [split.topology for split in refiner.level.splits[:-1]]
        steps = refiner._linear_point_steps = [_bilinear_step(p) for p in parents]
    return steps


def _bilinear_step(parent):
    """Catmull-Clark's split with Simple's masks: [copies | midpoints | centroids]."""
    n, n_edges, n_faces = parent.n_vertices, parent.n_edges, parent.n_faces
    aux = Stencil(*face_point_stencil(parent), n_faces, n)
    vertices = np.arange(n, dtype=INDEX)
    edges = np.arange(n_edges, dtype=INDEX)
    faces = np.arange(n_faces, dtype=INDEX)
    half = np.full(n_edges, 0.5)
    main = Stencil.concatenate([
        (vertices, vertices, np.ones(n), 0, n),
        (edges, parent.edges[:, 0], half, n, n_edges),
        (edges, parent.edges[:, 1], half, n, n_edges),
        (faces, n + faces, np.ones(n_faces), n + n_edges, n_faces),
    ], n + n_edges + n_faces, n + n_faces)
    return LevelStencil(main, aux)


def _points_only_in_ngon_children(refiner):
    """(N',) True for points that no child of a base quad touches."""
    level = refiner.level
    topology = level.topology
    base_sizes = np.diff(refiner.mesh.face_offsets)
    quad_child = base_sizes[level.origin("face")] == 4
    in_quad = np.zeros(topology.n_vertices, dtype=np.bool_)
    in_quad[topology.corner_verts[np.repeat(quad_child, topology.face_sizes)]] = True
    return ~in_quad


# ------------------------------------------------------------------ corners
def carry_corners(refiner, values):
    values = np.asarray(values)
    linear = is_linear(refiner)
    if np.issubdtype(values.dtype, np.floating):
        if np.isnan(values).any():
            steps = _corner_steps(refiner)
            return with_absent(values, lambda v: _apply_steps(steps, v),
                                lambda: _copy_rows(steps, values.shape[0]))
        return refiner.evaluate_corners(values).astype(values.dtype)
    if not linear:
        return values[refiner.level.origin("corner")]
    steps = _corner_steps(refiner)
    if values.dtype == np.bool_:
        return _apply_steps(steps, values.astype(REAL)) > 0
    if np.issubdtype(values.dtype, np.integer):
        base_sizes = np.diff(refiner.mesh.face_offsets)
        ngon_child = base_sizes[refiner.level.origin("face")] != 4
        only_ngon = np.repeat(ngon_child, refiner.level.topology.face_sizes)
        return _round_ints(values, steps, only_ngon)
    return values[refiner.level.origin("corner")]


def _corner_steps(refiner):
    steps = refiner.corner_steps
    for index, step in enumerate(steps):
        if callable(step):           # built on first use, as Refiner.evaluate_corners does
            steps[index] = step()
    return steps


# ------------------------------------------------------------------ helpers
def _apply_steps(steps, values):
    values = np.asarray(values, dtype=REAL)
    for step in steps:
        values = step.apply(values)
    return values


def _round_ints(values, steps, only_ngon):
    """Blender's int interpolation: linear, rounded half away from zero; at level
    2+ the children of non-quad faces start from the rounded level-1 values."""
    direct = round_half_away(_apply_steps(steps, values))
    if len(steps) > 1 and only_ngon.any():
        first = round_half_away(steps[0].apply(np.asarray(values, dtype=REAL)))
        staged = round_half_away(_apply_steps(steps[1:], first))
        direct[only_ngon] = staged[only_ngon]
    info = np.iinfo(values.dtype)
    return np.clip(direct, info.min, info.max).astype(values.dtype)


def with_absent(values, apply, copies):
    """Carry float data whose NaN entries mean "no value" (vertex groups).

    ``copies()`` gives (child rows, parent rows) of the children that are exact
    copies of one parent element."""
    present = ~np.isnan(values)
    out = apply(np.where(present, values, 0.0))
    keep = out != 0
    rows, parents = copies()
    keep[rows] |= present[parents]
    return np.where(keep, out, np.nan).astype(values.dtype)


def _copy_rows(steps, n_base):
    """Rows of the composed stencil that copy exactly one parent entry."""
    if not steps:                        # no level (a Refiner of 0 levels): every row
        rows = np.arange(n_base, dtype=INDEX)
        return rows, rows
    stencil = compose_levels(steps).coalesced()
    rows, cols, weights = stencil.rows, stencil.cols, stencil.weights
    count = np.bincount(rows, minlength=stencil.n_rows)
    single = (count[rows] == 1) & (weights == 1.0)
    return rows[single], cols[single]
