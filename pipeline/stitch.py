# SPDX-License-Identifier: GPL-3.0-or-later
"""Seam stitching for formats that split vertices: which vertices to merge so
that faces split at UV seams and sharp edges are joined again."""

import numpy as np

__all__ = ["stitch_map"]


def stitch_map(positions, corner_verts, face_offsets):
    """(k, 2) pairs (vertex, the vertex it merges into) that glue faces along
    edges whose two end points have identical positions.

    Two half-edges a->b and b'->a' (the opposite direction, as consistently
    oriented neighbours have) with pos(a) == pos(a') and pos(b) == pos(b')
    are glued when that pair of positions bounds exactly these two
    half-edges; their end vertices are then merged. Vertices that merely
    coincide (two shells touching at a point, as in Suzanne) are left
    apart, so a stitch never makes a bow-tie vertex. Vectorised: labels
    propagate to the smallest index of each group (a few passes)."""
    nv, nc = len(positions), len(corner_verts)
    if nv == 0 or nc == 0:
        return np.empty((0, 2), np.int64)
    _, pid = np.unique(np.ascontiguousarray(positions), axis=0, return_inverse=True)
    pid = pid.reshape(-1).astype(np.int64)
    nxt = np.arange(nc) + 1
    last = face_offsets[1:] - 1
    nxt[last] = face_offsets[:-1]
    a, b = corner_verts, corner_verts[nxt]
    pa, pb = pid[a], pid[b]
    n = np.int64(pid.max() + 1)
    fwd = pa * n + pb
    rev = pb * n + pa
    keys, counts = np.unique(fwd, return_counts=True)
    single = keys[counts == 1]
    ok = np.isin(fwd, single) & np.isin(rev, single) & (pa != pb)
    h = np.flatnonzero(ok)
    order = np.argsort(fwd[h], kind="stable")
    g = h[order][np.searchsorted(fwd[h][order], rev[h])]
    u = np.concatenate([a[h], b[h]])
    v = np.concatenate([b[g], a[g]])
    keep = u != v
    u, v = u[keep], v[keep]
    if not len(u):
        return np.empty((0, 2), np.int64)
    label = np.arange(nv, dtype=np.int64)
    while True:
        low = np.minimum(label[u], label[v])
        before = label.copy()
        np.minimum.at(label, u, low)
        np.minimum.at(label, v, low)
        label = label[label]
        if np.array_equal(label, before):
            break
    moved = np.flatnonzero(label != np.arange(nv))
    return np.stack([moved, label[moved]], axis=1)
