"""The grid of one adaptive patch, and data interpolated inside patches.

``template(k, level)`` is the regular grid of a quad (k = 4) or triangle
(k = 3) patch at ``level``, 2^level segments per side, with every point and
cell side labelled by where it lies (corner, side and parameter, interior),
which is what the crack-free assembly in ``adaptive.py`` numbers vertices
and transition faces by.  ``carried`` interpolates point and corner data
linearly inside patches with the rules of ``refiner/carry.py``.
"""

from functools import lru_cache

import numpy as np

from ..core.mesh import INDEX, REAL
from ..refiner.carry import round_half_away, with_absent


@lru_cache(maxsize=64)
def template(k, level):
    """The grid of one patch at ``level`` (k = 4 quad, 3 triangle), face-local.

    Returns a dict of arrays: ``uv`` (P, 2) parameters; per point ``corner``
    (or -1), ``side`` and ``t`` (side points, t in 1..n-1 along the side from
    its corner), ``interior`` (index among interior points or -1); per cell
    side (n_cells, k): ``start`` point, ``on`` patch side (-1 inside) and
    ``t`` (the side parameter at the start, the cell side runs t -> t + 1).
    """
    n = 1 << level
    if k == 4:
        i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="xy")
        i, j = i.ravel(), j.ravel()
    else:
        ij = [(a, b) for b in range(n + 1) for a in range(n + 1 - b)]
        i, j = (np.array(x) for x in zip(*ij))
    index = -np.ones((n + 1, n + 1), INDEX)
    index[i, j] = np.arange(len(i))
    corner = np.full(len(i), -1, INDEX)
    side = np.full(len(i), -1, INDEX)
    t = np.zeros(len(i), INDEX)
    if k == 4:
        for c, (a, b) in enumerate(((0, 0), (n, 0), (n, n), (0, n))):
            corner[index[a, b]] = c
        inner = (i > 0) & (i < n)
        for s, mask, tt in ((0, (j == 0) & inner, i), (2, (j == n) & inner, n - i)):
            side[mask], t[mask] = s, tt[mask]
        inner = (j > 0) & (j < n)
        for s, mask, tt in ((1, (i == n) & inner, j), (3, (i == 0) & inner, n - j)):
            side[mask], t[mask] = s, tt[mask]
        ci, cj = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
        ci, cj = ci.ravel(), cj.ravel()
        start = np.stack([index[ci, cj], index[ci + 1, cj], index[ci + 1, cj + 1],
                          index[ci, cj + 1]], axis=1)
        on = np.stack([np.where(cj == 0, 0, -1), np.where(ci + 1 == n, 1, -1),
                       np.where(cj + 1 == n, 2, -1), np.where(ci == 0, 3, -1)], axis=1)
        ts = np.stack([ci, cj, n - ci - 1, n - cj - 1], axis=1)
    else:
        for c, (a, b) in enumerate(((0, 0), (n, 0), (0, n))):
            corner[index[a, b]] = c
        masks = (((j == 0) & (i > 0) & (i < n), i),
                 ((i + j == n) & (j > 0) & (j < n), j),
                 ((i == 0) & (j > 0) & (j < n), n - j))
        for s, (mask, tt) in enumerate(masks):
            side[mask], t[mask] = s, tt[mask]
        up = [(a, b) for b in range(n) for a in range(n - b)]
        down = [(a, b) for b in range(n - 1) for a in range(n - 1 - b)]
        ui, uj = (np.array(x, INDEX) for x in zip(*up))
        start = [np.stack([index[ui, uj], index[ui + 1, uj], index[ui, uj + 1]], axis=1)]
        on = [np.stack([np.where(uj == 0, 0, -1), np.where(ui + uj + 1 == n, 1, -1),
                        np.where(ui == 0, 2, -1)], axis=1)]
        ts = [np.stack([ui, uj, n - uj - 1], axis=1)]
        if down:
            di, dj = (np.array(x, INDEX) for x in zip(*down))
            start.append(np.stack([index[di + 1, dj], index[di + 1, dj + 1],
                                   index[di, dj + 1]], axis=1))
            on.append(np.full((len(down), 3), -1, INDEX))
            ts.append(np.zeros((len(down), 3), INDEX))
        start, on, ts = (np.concatenate(x) for x in (start, on, ts))
    free = (corner < 0) & (side < 0)
    interior = np.full(len(i), -1, INDEX)
    interior[free] = np.arange(int(free.sum()))
    # the grid edges inside the patch: one per pair of cells sharing a side
    ends = np.stack([start, np.roll(start, -1, axis=1)], axis=2)     # cell side a -> b
    key = ends.min(axis=2) * len(i) + ends.max(axis=2)
    inside = np.asarray(on) < 0
    inner_keys, side_edge = np.unique(key[inside], return_inverse=True)
    cell_edge = np.full(start.shape, -1, INDEX)
    cell_edge[inside] = side_edge
    # inverse maps: the point of each corner, of each (side, t), of each interior index
    corner_point = np.flatnonzero(corner >= 0)[np.argsort(corner[corner >= 0])]
    side_point = np.zeros((k, n + 1), INDEX)
    on_side = np.flatnonzero(side >= 0)
    side_point[side[on_side], t[on_side]] = on_side
    return {"uv": np.stack([i, j], axis=1) / n, "corner": corner, "side": side, "t": t,
            "interior": interior, "n_interior": int(free.sum()), "start": start,
            "on": np.asarray(on, INDEX), "ts": np.asarray(ts, INDEX), "n": n,
            "corner_point": corner_point, "side_point": side_point,
            "interior_point": np.flatnonzero(free), "cell_edge": cell_edge,
            "inner_edges": np.stack([inner_keys // len(i), inner_keys % len(i)], axis=1)}


def starts(counts):
    """Exclusive prefix sums: where each block of ``counts`` starts."""
    return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(INDEX)


def at_level(k, levels, values):
    """``values(template, rows)`` for the rows at each level of ``levels``, in row order."""
    out = np.zeros(0, INDEX)
    for lv in np.unique(levels):
        rows = np.flatnonzero(levels == lv)
        got = values(template(k, int(lv)), rows)
        if len(out) != len(levels):
            out = np.empty((len(levels),) + got.shape[1:], got.dtype)
        out[rows] = got
    return out


CORNER_PARAMS = {4: np.array([[0, 0], [1, 0], [1, 1], [0, 1]], REAL),
                 3: np.array([[0, 0], [1, 0], [0, 1]], REAL)}


def side_param(k, side, t):
    """(n, 2) the parameter at t in [0, 1] along patch side ``side`` (from its corner)."""
    corner = CORNER_PARAMS[k]
    return corner[side] + t[:, None] * (corner[(side + 1) % k] - corner[side])


def corner_weight(k, c, uv):
    """(n,) the bilinear (quad) / linear (triangle) weight of patch corner c at ``uv``."""
    u, v = uv[:, 0], uv[:, 1]
    if k == 3:
        return (1 - u - v) if c == 0 else (u if c == 1 else v)
    return (u if c in (1, 2) else 1 - u) * (v if c in (2, 3) else 1 - v)


def interpolated(values, sources, uv, k):
    """Linear interpolation inside patches: sum over corners c of the weight at
    ``uv`` times ``values[sources[:, c]]`` (sources: (n, k) rows of values)."""
    values = np.asarray(values, REAL)
    out = np.zeros((len(sources),) + values.shape[1:])
    for c in range(k):
        weight = corner_weight(k, c, uv).reshape((-1,) + (1,) * (values.ndim - 1))
        out += weight * values[sources[:, c]]
    return out


def carried(values, sources, uv, k):
    """Point or corner data linearly inside patches, as ``carry.py`` carries it
    for Simple / Catmull-Clark: floats linear (NaN, a vertex group's "not a
    member", as carry's ``with_absent``: a member where the weight is not 0 or
    where the point is a patch corner that is a member), ints rounded half away
    from zero, bools True where a source with weight > 0 is; anything else
    from the nearest patch corner."""
    values = np.asarray(values)
    apply = lambda v: interpolated(v, sources, uv, k)     # noqa: E731
    if np.issubdtype(values.dtype, np.floating):
        if np.isnan(values).any():
            return with_absent(values, apply, lambda: _at_corners(sources, uv, k))
        return apply(values).astype(values.dtype)
    if values.dtype == np.bool_:
        return apply(values) > 0
    if np.issubdtype(values.dtype, np.integer):
        info = np.iinfo(values.dtype)
        rounded = round_half_away(apply(values))
        return np.clip(rounded, info.min, info.max).astype(values.dtype)
    nearest = np.argmax(np.stack([corner_weight(k, c, uv) for c in range(k)], axis=1), axis=1)
    return values[sources[np.arange(len(sources)), nearest]]


def _at_corners(sources, uv, k):
    """(rows, source rows) of the points that sit exactly on a patch corner."""
    rows, parents = [], []
    for c in range(k):
        at = np.flatnonzero(corner_weight(k, c, uv) == 1.0)
        rows.append(at)
        parents.append(sources[at, c])
    return np.concatenate(rows), np.concatenate(parents)
