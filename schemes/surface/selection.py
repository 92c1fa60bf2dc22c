"""Subdivide a selection of faces and put it back, crack-free (the NumPy core
of Mesh > Face > Subdivide Selected Faces, operators/edit_subdivide.py).

``subdivide_selected(pm, selected, scheme, levels)`` subdivides the selected
faces as their own open submesh (the *region*, its seam vertices pinned) and
puts them back in place of them; every other face keeps its corners,
positions and attributes, and gets the seam's new points as extra corners.

Layout of the result: the kept old vertices in their old order, then the
region's new vertices; the unselected faces in their old order, then the
region's faces.  Kept old edges keep their order, the new edges follow.

Design notes: docs/selection.md.
"""

import numpy as np

from ..core.checks import short
from ..core.errors import GeometryError, OptionError, TopologyError
from ..core.mesh import INDEX, PolyMesh, edge_keys, next_corner
from ..core.stencil import LevelStencil, Stencil
from ..core.topology import Topology
from ..refiner.refiner import Refiner
from ..rules.options import check_bool, check_mesh
from .region import cut

__all__ = ["subdivide_selected", "region_submesh", "selection_mask"]


def region_submesh(pm, selected, *, use_creases=True):
    """The selected faces of ``pm`` as their own PolyMesh, with pins.

    Returns ``(sub, region_verts, region_edges, pinned)``: ``sub``'s vertex i
    is ``pm``'s vertex ``region_verts[i]`` and its edge j is ``pm``'s edge
    ``region_edges[j]``; ``pinned`` (bool, per ``sub`` vertex) marks the
    vertices an unselected face or a loose edge also uses, which have vertex
    crease 1 in ``sub``.  The user's creases are copied when ``use_creases``,
    else they are zero (the pins stay).  Attributes and UV maps are sliced.
    """
    selected = selection_mask(selected, pm.n_faces)
    off, cv, ce = pm.face_offsets, pm.corner_verts, pm.corner_edges
    sizes = np.diff(off)
    corner_face = np.repeat(np.arange(pm.n_faces, dtype=INDEX), sizes)
    in_region = selected[corner_face]
    nv = pm.n_vertices

    region_v = np.zeros(nv, dtype=bool)
    region_v[cv[in_region]] = True
    shared = np.zeros(nv, dtype=bool)
    shared[cv[~in_region]] = True
    loose = _loose_edge_mask(pm)
    shared[pm.edges[loose].reshape(-1)] = True

    region_verts = np.flatnonzero(region_v).astype(INDEX)
    sub_index = np.full(nv, -1, dtype=INDEX)
    sub_index[region_verts] = np.arange(len(region_verts), dtype=INDEX)
    region_edges = np.unique(ce[in_region]).astype(INDEX)
    edge_index = np.full(pm.n_edges, -1, dtype=INDEX)
    edge_index[region_edges] = np.arange(len(region_edges), dtype=INDEX)

    sub_cv = sub_index[cv[in_region]]
    sub_off = np.concatenate([[0], np.cumsum(sizes[selected])]).astype(INDEX)
    sub_edges = sub_index[pm.edges[region_edges]]
    sub_ce = edge_index[ce[in_region]]
    pinned = shared[region_verts]
    # A vertex where selected faces meet in two or more fans (faces touching
    # only at a corner) becomes one submesh vertex per fan, each pinned.
    fan_of = _corner_fans(len(region_verts), sub_off, sub_cv, sub_edges, sub_ce)
    if fan_of is not None:
        pairs, first, sub_cv = np.unique(np.stack([sub_cv, fan_of], 1), axis=0,
                                         return_index=True, return_inverse=True)
        sub_cv = sub_cv.reshape(-1).astype(INDEX)
        if len(pairs) != len(region_verts):
            split = np.bincount(pairs[:, 0], minlength=len(region_verts)) > 1
            pinned = (pinned | split)[pairs[:, 0]]
            region_verts = region_verts[pairs[:, 0]]
            corner = np.full(len(region_edges), -1, dtype=INDEX)
            corner[sub_ce] = np.arange(len(sub_ce), dtype=INDEX)
            sub_edges = np.stack([sub_cv[corner], sub_cv[next_corner(sub_off)[corner]]], 1)
    if use_creases:
        edge_creases = pm.edge_creases[region_edges]
        vertex_creases = pm.vertex_creases[region_verts].copy()
    else:
        edge_creases = np.zeros(len(region_edges))
        vertex_creases = np.zeros(len(region_verts))
    vertex_creases[pinned] = 1.0

    sub = PolyMesh(pm.positions[region_verts], sub_off, sub_cv,
                   edges=sub_edges, corner_edges=sub_ce,
                   edge_creases=edge_creases, vertex_creases=vertex_creases,
                   uv_maps={k: v[in_region] for k, v in pm.uv_maps.items()},
                   point_attributes={k: v[region_verts]
                                     for k, v in pm.point_attributes.items()},
                   corner_attributes={k: v[in_region]
                                      for k, v in pm.corner_attributes.items()},
                   face_attributes={k: v[selected] for k, v in pm.face_attributes.items()},
                   edge_attributes={k: v[region_edges]
                                    for k, v in pm.edge_attributes.items()})
    return sub, region_verts, region_edges, pinned


def _check_topology(pm, selected):
    """What subdivide() refuses anywhere in ``pm`` (the result keeps all of it:
    a bow-tie the selection would split, a Moebius seam), wire edges allowed;
    named 'the selected faces: ...' when the selected faces alone have it."""
    try:
        Topology.of_mesh(pm, loose_edges=True)
    except TopologyError as err:
        try:
            Topology.of_mesh(cut(pm, selected, attributes=False)[0])
        except TopologyError as inner:
            raise TopologyError(f"the selected faces: {inner}") from None
        raise err from None


def selection_mask(selected, n_faces):
    """(F,) bool: the selection, one True or False per face (0 and 1 pass too)."""
    try:
        array = np.asarray(selected)
    except (TypeError, ValueError):
        array = np.zeros(0)
    if array.dtype != bool:
        ok = array.dtype.kind in "iuf" and np.isin(array, (0, 1)).all()
        if not ok:
            raise GeometryError(f"the selection must be True or False per face, got "
                                f"{short(selected)}")
        array = array.astype(bool)
    if array.shape != (n_faces,):
        raise GeometryError(f"the selection has {array.shape} entries for "
                            f"{n_faces} faces")
    return array


def _corner_fans(n_vertices, offsets, corner_verts, edges, corner_edges):
    """(C,) a fan label per corner (corners around one vertex that are joined
    across edges share it), or None where an edge has more than two faces (the
    refiner then reports that).  Pointer jumping as ``Topology._check_vertex_fans``."""
    top = Topology(n_vertices, offsets, corner_verts, edges, corner_edges,
                           check=False)
    if top.n_corners == 0 or top.edge_face_count.max() > 2:
        return None
    corners = np.arange(top.n_corners, dtype=INDEX)
    prv = top.prev_corners()
    pair = top.edge_corners[corner_edges[prv]]
    across = np.where(pair[:, 0] == prv, pair[:, 1], pair[:, 0])
    rotate = np.where((across >= 0) & (corner_verts[np.maximum(across, 0)] == corner_verts),
                      across, corners)
    label, jump = corners.copy(), rotate.copy()
    steps = int(np.ceil(np.log2(max(int(top.vertex_face_count.max()), 2)))) + 1
    for _ in range(steps):
        label = np.minimum(label, label[jump])
        jump = jump[jump]
    in_chain = rotate[jump] == jump
    return np.where(in_chain, jump, label)


def subdivide_selected(pm, selected, scheme, levels=1, *, boundary="edge_only",
                       limit=False, use_creases=True, progress=None):
    """Subdivide the faces ``selected`` (bool per face) of ``pm`` in place.

    Returns ``(result, new_faces)``: the whole new PolyMesh and a bool mask of
    its faces that come from the region (see docs/selection.md for the
    layout; at ``levels=0``, a copy of ``pm`` and the selection).  ``pm`` may
    hold loose edges (edges no corner uses); they are kept.  Raises the
    ``schemes`` errors (``SubdivisionError``) on input ``subdivide`` refuses
    anywhere in ``pm``, over the face budget, or when the seam cannot be closed.
    ``progress(fraction)`` is called between the stages.
    """
    def report(fraction):
        if progress is not None:
            progress(fraction)

    check_mesh(pm, "subdivide_selected").validate()
    if progress is not None and not callable(progress):
        raise OptionError(f"progress must be a function of the fraction done, got "
                          f"{short(progress)}")
    use_creases = check_bool(use_creases, "use_creases")
    selected = selection_mask(selected, pm.n_faces)
    if not selected.any():
        raise GeometryError("no face is selected")
    _check_topology(pm, selected)
    sub, region_verts, region_edges, pinned = region_submesh(
        pm, selected, use_creases=use_creases)
    report(0.05)
    try:
        refiner = Refiner(sub, scheme, levels, boundary=boundary, limit=limit,
                          use_creases=True)
    except TopologyError as err:
        raise TopologyError(f"the selected faces: {err}") from None
    report(0.5)
    if refiner.levels == 0:            # nothing to subdivide: the mesh as it is
        report(1.0)
        return pm.copy(), selected.copy()
    res = refiner.result()
    report(0.7)
    anchors, chains = _seam_chains(refiner, sub, pinned)
    report(0.8)
    out = _assemble(pm, selected, sub, region_verts, region_edges, pinned, res,
                    anchors, chains)
    report(1.0)
    return out


def _loose_edge_mask(pm):
    used = np.zeros(pm.n_edges, dtype=bool)
    used[pm.corner_edges] = True
    return ~used


# ------------------------------------------------------- anchors and chains
def _stencil_rows(refiner, rows):
    """The composed child-from-cage stencil, only for child points ``rows``;
    row i of the result is child point rows[i].

    Walks the steps from the last one back, each time taking only the rows
    that the points so far read, so the cost follows the border, not the mesh."""
    rows = np.asarray(rows, dtype=INDEX)
    n = len(rows)
    total = Stencil(np.arange(n, dtype=INDEX), rows, np.ones(n), n,
                    refiner.topology.n_vertices if refiner.levels else refiner.cage.n_vertices)
    for step in reversed(refiner.all_steps()):
        total = total.coalesced()
        needed = np.unique(total.cols)
        back = _rows_of(step, needed)
        local = np.searchsorted(needed, total.cols)
        total = Stencil(total.rows, local, total.weights, n, len(needed)).compose(back)
    return total.coalesced(1e-12)


def _rows_of(step, wanted):
    """Rows ``wanted`` of one step (Stencil or LevelStencil) as a child-from-parent
    Stencil with len(wanted) rows."""
    if not isinstance(step, LevelStencil):
        return step.take_rows(wanted)
    n_parent = step.n_parent
    main = step.main.take_rows(wanted)
    r, c, w = main.rows, main.cols, main.weights
    direct = c < n_parent
    parts = [(r[direct], c[direct], w[direct])]
    if step.aux is not None and not direct.all():
        aux_rows = np.unique(c[~direct] - n_parent)
        via = Stencil(r[~direct], np.searchsorted(aux_rows, c[~direct] - n_parent),
                      w[~direct], len(wanted), len(aux_rows))
        expanded = via.compose(step.aux.take_rows(aux_rows))
        parts.append((expanded.rows, expanded.cols, expanded.weights))
    return Stencil.concatenate(parts, len(wanted), n_parent)


class _Chains:
    """New points on the region's seam edges: chain k runs along the parent
    edge ``edge[k]`` (an index into the submesh's edges) from cage vertex
    ``start[k]`` to ``end[k]``; its child points are ``points[offsets[k]:
    offsets[k + 1]]`` with the parameters ``t`` (0 at start, 1 at end)."""

    def __init__(self, edge, start, end, offsets, points, t):
        self.edge, self.start, self.end = edge, start, end
        self.offsets, self.points, self.t = offsets, points, t


def _seam_chains(refiner, sub, pinned):
    """Anchors (child point of each pinned cage vertex) and the seam chains."""
    if refiner.levels == 0:
        empty = np.zeros(0, dtype=INDEX)
        return (np.flatnonzero(pinned).astype(INDEX),
                _Chains(empty, empty, empty, np.zeros(1, INDEX), empty, np.zeros(0)))
    top = refiner.topology
    level = refiner.level
    nxt = top.next_corners()
    boundary = top.edge_face_count[top.corner_edges] == 1
    half = np.flatnonzero(boundary)
    h_from, h_to = top.corner_verts[half], top.corner_verts[nxt[half]]

    # Rows to look at: the child boundary and every point that kept an
    # infinite vertex sharpness (the pins' children in every scheme).
    sharp = np.flatnonzero(np.asarray(level.vertex_s) >= 10.0)
    rows = np.unique(np.concatenate([h_from, sharp])).astype(INDEX)
    stencil = _stencil_rows(refiner, rows)
    count = np.bincount(stencil.rows, minlength=len(rows))
    first = np.searchsorted(stencil.rows, np.arange(len(rows)))
    single = count == 1
    at = np.minimum(first, max(len(stencil.rows) - 1, 0))
    is_anchor = single & (np.abs(stencil.weights[at] - 1.0) < 1e-9) if len(at) else single
    anchor_rows = np.flatnonzero(is_anchor)
    anchor_child = rows[anchor_rows]
    anchor_parent = stencil.cols[at[anchor_rows]]

    n_child = top.n_vertices
    parent_of = np.full(n_child, -1, dtype=INDEX)
    parent_of[anchor_child] = anchor_parent

    # The child point of each pinned cage vertex, exactly one.
    pinned_ids = np.flatnonzero(pinned)
    hits = np.bincount(anchor_parent[pinned[anchor_parent]], minlength=sub.n_vertices)
    bad = pinned_ids[hits[pinned_ids] != 1]
    if len(bad):
        raise GeometryError(
            f"{refiner.scheme.name} did not keep {len(bad)} vertices of the selection's "
            f"border in place (vertex {int(bad[0])} of the selection has "
            f"{int(hits[bad[0]])} fixed children), so the seam cannot be closed")
    anchors = np.full(sub.n_vertices, -1, dtype=INDEX)
    keep = pinned[anchor_parent]
    anchors[anchor_parent[keep]] = anchor_child[keep]

    # Walk the child boundary from each anchor to the next anchor.
    out_count = np.bincount(h_from, minlength=n_child)
    non_anchor = parent_of[h_from] < 0
    if np.any(out_count[h_from[non_anchor]] > 1):
        v = int(h_from[non_anchor][out_count[h_from[non_anchor]] > 1][0])
        raise TopologyError(f"the subdivided selection has a non-manifold border at "
                            f"point {v}")
    following = np.full(n_child, -1, dtype=INDEX)
    following[h_from[non_anchor]] = h_to[non_anchor]
    starts = np.flatnonzero(~non_anchor)
    chain_start = h_from[starts]
    current = h_to[starts].copy()
    live = np.arange(len(starts), dtype=INDEX)
    steps_chain, steps_point = [], []
    for _ in range(n_child + 1):
        live = live[parent_of[current[live]] < 0]
        if len(live) == 0:
            break
        steps_chain.append(live)
        steps_point.append(current[live])
        current[live] = following[current[live]]
        if np.any(current[live] < 0):
            raise TopologyError("the subdivided selection's border is not a closed loop")
    else:
        raise TopologyError("the subdivided selection's border does not end")
    chain_end = current

    # Keep the chains whose ends span a region boundary edge running p -> q.
    p, q = parent_of[chain_start], parent_of[chain_end]
    sub_top = Topology.of_mesh(sub, check=False)
    s_next = next_corner(sub.face_offsets)
    s_boundary = sub_top.edge_face_count[sub.corner_edges] == 1
    s_half = np.flatnonzero(s_boundary)
    n = INDEX(max(sub.n_vertices, 1))
    half_keys = sub.corner_verts[s_half] * n + sub.corner_verts[s_next[s_half]]
    order = np.argsort(half_keys)
    wanted = p * n + q
    pos = np.minimum(np.searchsorted(half_keys, wanted, sorter=order), max(len(order) - 1, 0))
    found = (half_keys[order[pos]] == wanted) if len(order) else np.zeros(len(p), bool)
    edge = np.where(found, sub.corner_edges[s_half[order[pos]]] if len(order) else -1, -1)
    both_pinned = pinned[p] & pinned[q]
    keep = found & both_pinned

    # Gather the kept chains' points in order.
    if steps_chain:
        chain_ids = np.concatenate(steps_chain)
        points = np.concatenate(steps_point)
        order_in = np.argsort(chain_ids, kind="stable")
        chain_ids, points = chain_ids[order_in], points[order_in]
    else:
        chain_ids = points = np.zeros(0, dtype=INDEX)
    kept = np.flatnonzero(keep)
    renumber = np.full(len(starts), -1, dtype=INDEX)
    renumber[kept] = np.arange(len(kept), dtype=INDEX)
    mine = renumber[chain_ids] >= 0
    chain_ids, points = renumber[chain_ids[mine]], points[mine]
    lengths = np.bincount(chain_ids, minlength=len(kept))
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(INDEX)

    # Parameters along the edge from the stencil weights on its two ends.
    kp, kq = p[kept][chain_ids], q[kept][chain_ids]
    local = np.searchsorted(rows, points)
    wp = _entry(stencil, local, kp)
    wq = _entry(stencil, local, kq)
    total = wp + wq
    rank = np.arange(len(points)) - offsets[chain_ids]
    even = (rank + 1) / (lengths[chain_ids] + 1)
    t = np.where(np.abs(total) > 1e-12, wq / np.where(total == 0, 1, total), even)
    t = np.clip(t, 0.0, 1.0)
    return anchors, _Chains(edge[kept], p[kept], q[kept], offsets, points, t)


def _entry(stencil, local_rows, cols):
    """stencil[local_rows[i], cols[i]] (0 where there is no entry)."""
    if len(local_rows) == 0:
        return np.zeros(0)
    n = INDEX(max(stencil.n_cols, 1))
    keys = stencil.rows * n + stencil.cols          # sorted: the stencil is coalesced
    wanted = local_rows * n + cols
    pos = np.minimum(np.searchsorted(keys, wanted), len(keys) - 1)
    return np.where(keys[pos] == wanted, stencil.weights[pos], 0.0)


# ---------------------------------------------------------------- assembly
def _assemble(pm, selected, sub, region_verts, region_edges, pinned, res, anchors,
              chains):
    nv = pm.n_vertices
    off, cv, ce = pm.face_offsets, pm.corner_verts, pm.corner_edges
    sizes = np.diff(off)
    corner_face = np.repeat(np.arange(pm.n_faces, dtype=INDEX), sizes)
    rest_face = ~selected

    # Vertices: the kept old ones, then the region's new points.
    keep_old = np.ones(nv, dtype=bool)
    keep_old[region_verts[~pinned]] = False
    old_new = np.full(nv, -1, dtype=INDEX)
    n_keep = int(keep_old.sum())
    old_new[keep_old] = np.arange(n_keep, dtype=INDEX)
    child_new = np.full(res.n_vertices, -1, dtype=INDEX)
    pinned_ids = np.flatnonzero(pinned)
    child_new[anchors[pinned_ids]] = old_new[region_verts[pinned_ids]]
    fresh = np.flatnonzero(child_new < 0)
    child_new[fresh] = n_keep + np.arange(len(fresh), dtype=INDEX)

    # The unselected faces, with the chains inserted into their seam edges.
    chain_of_edge = np.full(pm.n_edges, -1, dtype=INDEX)
    chain_of_edge[region_edges[chains.edge]] = np.arange(len(chains.edge), dtype=INDEX)
    start_old = region_verts[chains.start] if len(chains.start) else chains.start
    lengths = np.diff(chains.offsets)
    nxt = next_corner(off)
    rc = np.flatnonzero(rest_face[corner_face])
    k_of = chain_of_edge[ce[rc]]
    has = k_of >= 0
    k_safe = np.maximum(k_of, 0)
    ins = np.where(has, lengths[k_safe] if len(lengths) else 0, 0)
    forward = has & (cv[rc] == (start_old[k_safe] if len(start_old) else -1))
    rep = 1 + ins
    src = np.repeat(rc, rep)
    j = np.arange(int(rep.sum()), dtype=INDEX) - np.repeat(np.cumsum(rep) - rep, rep)
    inserted = j > 0
    k_i = np.repeat(k_safe, rep)[inserted]
    length_i = np.repeat(ins, rep)[inserted]
    forward_i = np.repeat(forward, rep)[inserted]
    idx = np.where(forward_i, j[inserted] - 1, length_i - j[inserted])
    g = chains.offsets[k_i] + idx if len(k_i) else np.zeros(0, INDEX)
    rest_cv = old_new[cv[src]]
    rest_cv[inserted] = child_new[chains.points[g]]
    t_i = np.where(forward_i, chains.t[g], 1.0 - chains.t[g]) if len(g) else np.zeros(0)
    src_i, next_i = src[inserted], nxt[src[inserted]]

    def rest_corner_values(values):
        values = np.asarray(values)
        out = values[src].copy()
        if len(src_i):
            if np.issubdtype(values.dtype, np.floating):
                w = t_i.reshape((-1,) + (1,) * (values.ndim - 1))
                out[inserted] = ((1.0 - w) * values[src_i] + w * values[next_i]
                                 ).astype(values.dtype)
            else:
                out[inserted] = np.where(
                    (t_i < 0.5).reshape((-1,) + (1,) * (values.ndim - 1)),
                    values[src_i], values[next_i])
        return out

    rest_ids = np.flatnonzero(rest_face)
    rest_sizes = sizes[rest_ids] + np.bincount(corner_face[rc], weights=ins,
                                               minlength=pm.n_faces)[rest_ids].astype(INDEX)

    # The whole face list: unselected faces, then the region's faces.
    face_sizes = np.concatenate([rest_sizes, res.face_sizes]).astype(INDEX)
    offsets = np.concatenate([[0], np.cumsum(face_sizes)]).astype(INDEX)
    corner_verts = np.concatenate([rest_cv, child_new[res.corner_verts]])
    new_faces = np.concatenate([np.zeros(len(rest_ids), bool), np.ones(res.n_faces, bool)])
    n_total = n_keep + len(fresh)

    # Edges: kept old edges in their order (used ones and loose ones), then new.
    keys = edge_keys(np.stack([corner_verts, corner_verts[next_corner(offsets)]], 1),
                     n_total)
    used_keys = np.unique(keys)
    old_edges = old_new[pm.edges]
    valid = (old_edges >= 0).all(axis=1)
    old_keys = edge_keys(np.where(valid[:, None], old_edges, 0), n_total)
    keep_edge = valid & (np.isin(old_keys, used_keys) | _loose_edge_mask(pm))
    res_edges = child_new[res.edges]
    res_keys = edge_keys(res_edges, n_total)
    keep_res = ~np.isin(res_keys, old_keys[keep_edge])
    edges = np.concatenate([old_edges[keep_edge], res_edges[keep_res]])
    all_keys = np.concatenate([old_keys[keep_edge], res_keys[keep_res]])
    order = np.argsort(all_keys, kind="stable")
    pos = np.minimum(np.searchsorted(all_keys, keys, sorter=order), max(len(order) - 1, 0))
    corner_edges = order[pos] if len(order) else np.zeros(0, INDEX)
    if len(keys) and not np.array_equal(all_keys[corner_edges], keys):
        raise TopologyError("the subdivided selection does not join the other faces "
                            "(an edge of the result is missing)")

    def on_points(old, new):
        return np.concatenate([np.asarray(old)[keep_old], np.asarray(new)[fresh]])

    def on_edges(old, new):
        return np.concatenate([np.asarray(old)[keep_edge], np.asarray(new)[keep_res]])

    positions = on_points(pm.positions, res.positions)
    out = PolyMesh(
        positions, offsets, corner_verts, edges=edges, corner_edges=corner_edges,
        edge_creases=on_edges(pm.edge_creases, res.edge_creases),
        vertex_creases=on_points(pm.vertex_creases, res.vertex_creases),
        uv_maps={k: np.concatenate([rest_corner_values(v), res.uv_maps[k]])
                 for k, v in pm.uv_maps.items()},
        point_attributes={k: on_points(v, res.point_attributes[k])
                          for k, v in pm.point_attributes.items()},
        corner_attributes={k: np.concatenate([rest_corner_values(v),
                                              res.corner_attributes[k]])
                           for k, v in pm.corner_attributes.items()},
        face_attributes={k: np.concatenate([np.asarray(v)[rest_ids],
                                            res.face_attributes[k]])
                         for k, v in pm.face_attributes.items()},
        edge_attributes={k: on_edges(v, res.edge_attributes[k])
                         for k, v in pm.edge_attributes.items()})
    return out, new_faces
