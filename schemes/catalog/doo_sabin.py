"""Doo-Sabin subdivision on any polygon mesh, with Chaikin boundaries and creases.

``DooSabinScheme`` (split ``doo_sabin_split``, regions from
``refinement/dual.py``): a point per face corner, ``weights="doo_sabin"``
(default) or ``"catmull_clark"``; F-faces, E-faces and vertex regions; feature
edges split at ¾/¼ (Nasri).  ``limit()`` raises ``OptionError`` while
semi-sharp features are still decaying.

Sources: ../shared/reference/subdivision-rules.md §4 (D. Doo, M. Sabin, CAD
10(6), 1978; E. Catmull, J. Clark, CAD 10(6), 1978, for the alternative
weights; A. H. Nasri, ACM TOG 6(1), 1987, for boundaries), §8.2 (Chaikin), §9.
Design notes: docs/dual-schemes.md.
"""

from dataclasses import dataclass

import numpy as np

from ..core.mesh import INDEX
from ..core.stencil import LevelStencil, Stencil
from ..refinement import dual
from ..refinement.level import Level
from ..refinement.local_limit import KnownLimit
from ..refinement.splits import Split
from ..rules import sharpness as sh
from ..rules.options import check_choice, get_face_budget
from .base import Scheme

WEIGHTS = ("doo_sabin", "catmull_clark")
STASH = "_doo_sabin_base"      # check_input -> predict_faces (see DooSabinScheme.predict_faces)


def doo_sabin_weights(m):
    """Doo & Sabin 1978 (§4.1): w_0 = 1/4 + 5/(4m), w_i = (3 + 2 cos(2πi/m))/(4m)."""
    w = (3.0 + 2.0 * np.cos(2.0 * np.pi * np.arange(m) / m)) / (4.0 * m)
    w[0] = 0.25 + 5.0 / (4.0 * m)
    return w


def catmull_clark_weights(m):
    """Catmull & Clark 1978's alternative (§4.1): ¼(v + two edge midpoints + centroid)."""
    w = np.full(m, 1.0 / (4.0 * m))
    w[0] += 0.5
    w[1] += 0.125
    w[-1] += 0.125
    return w


WEIGHT_RULES = {"doo_sabin": doo_sabin_weights, "catmull_clark": catmull_clark_weights}


class DooSabinScheme(Scheme):
    """Doo-Sabin on any polygon mesh (docs/dual-schemes.md)."""
    name = "doo_sabin"
    options = {"weights": "doo_sabin"}

    def check_options(self, options):
        options = super().check_options(options)
        check_choice(options["weights"], "weights", WEIGHTS)
        return options

    def check_input(self, mesh, topology, options):
        """Any polygon mesh is accepted; the base sharpness is kept for
        ``predict_faces``, whose arguments carry no creases."""
        options[STASH] = sh.blender_base_sharpness(topology, mesh.edge_creases,
                                                   mesh.vertex_creases, True)

    def predict_faces(self, topology, levels, options, base=None,
                      boundary="edge_and_corner", budget=None):
        """The exact face count for ``base`` sharpness (default: the input's creases,
        kept by ``check_input``) and ``boundary``, or a lower bound over ``budget``
        (default: the face budget).

        The Refiner passes neither ``use_creases`` nor the boundary mode, and the
        count depends on both (creases split E-faces and rings; corners pinned by
        ``edge_and_corner`` add a face per level from the second on), so by
        default it counts with creases and corners pinned: exact for the
        default ``use_creases=True`` with ``edge_and_corner`` or no corners, an
        upper bound otherwise.  Before each level it checks a lower bound from
        counts alone (without creases); when that exceeds the budget it is
        returned without refining further.  Otherwise the topology (no
        stencils) of levels 1 .. L-1 is refined and level L's faces counted from it.
        """
        stashed = options.pop(STASH, None)
        if levels == 0:
            return topology.n_faces
        budget = get_face_budget() if budget is None else budget
        base = base if base is not None else stashed
        edge_s, vertex_s = base if base is not None else (np.zeros(topology.n_edges),
                                                          np.zeros(topology.n_vertices))
        level = Level(topology, edge_s, vertex_s)
        for done in range(levels):
            lower = smooth_lower_bound(level.topology, levels - done, budget)
            if lower > budget or done == levels - 1:
                break
            level = self.refine_topology(level, boundary)[0]
        if lower > budget:
            return lower
        return count_faces(level.topology, self.features(level, boundary))

    def features(self, level, boundary):
        edge_s, vertex_s = sh.effective_sharpness(level.topology, level.edge_s,
                                                  level.vertex_s, boundary)
        return dual.classify(level.topology, edge_s, vertex_s)

    def refine_topology(self, level, boundary, rule=doo_sabin_weights):
        """The child Level of one step (topology and carried sharpness)."""
        features = self.features(level, boundary)
        split, layout, child = doo_sabin_split(level.topology, features, rule)
        edge_s = split.inherit_edge_values(sh.decrement(level.edge_s))
        vertex_s = split.inherit_point_values(sh.decrement(level.vertex_s))
        vertex_s = dual.with_two_edge_bonus(split.topology, edge_s, vertex_s)
        return level.child(split.topology, edge_s, vertex_s, split), split, layout, features

    def refine(self, level, boundary, options):
        rule = WEIGHT_RULES[options["weights"]]
        child, split, layout, features = self.refine_topology(level, boundary, rule)
        main = Stencil.concatenate(point_parts(level.topology, features, layout, rule),
                                   layout.n_points, level.topology.n_vertices)
        return child, LevelStencil(main), split.corner_stencil

    def limit_operator(self, level, boundary, options):
        return KnownLimit(limit_stencil(level.topology, self.features(level, boundary),
                                        WEIGHT_RULES[options["weights"]]))


# --------------------------------------------------------------------- split
@dataclass
class DooSabinLayout:
    """Child points: [corner points (C) | two split points per feature edge | stars]."""
    feature_edges: np.ndarray
    end0: np.ndarray          # (E,) the vertex of each edge's first corner
    end1: np.ndarray          # (E,) the other end
    p_start: int
    stars: np.ndarray         # parent vertices with a star, in star order
    star_start: int
    n_points: int

    def p_point(self, rank, edges, vertices):
        """The split point of feature edge ``edges`` (rank ``rank``) at ``vertices``."""
        return self.p_start + 2 * rank + (vertices != self.end0[edges])


def doo_sabin_split(parent, features, rule=doo_sabin_weights):
    """Doo-Sabin's child mesh (docs/dual-schemes.md); returns (Split, layout, child mesh).
    ``rule`` gives the corner weights, which the per-corner (UV) stencil uses too.

    Child edges: [F-edge per corner c (c, next c) | a cross edge per corner d whose
    incoming edge is smooth (d, rot d), shared by an E-face and a V-face | per
    corner with a feature outgoing / incoming edge, the edge to that edge's split
    point at its vertex | a leg per feature edge | the region edges (dual.py)].
    """
    n_c, n_v, n_e = parent.n_corners, parent.n_vertices, parent.n_edges
    corners = np.arange(n_c, dtype=INDEX)
    cv, ce = parent.corner_verts, parent.corner_edges
    nxt, prv = parent.next_corners(), parent.prev_corners()
    rot = parent.corner_twins()[prv]
    in_edge = ce[prv]
    feat = features.edge
    k0 = parent.edge_corners[:, 0]
    fe = np.flatnonzero(feat).astype(INDEX)
    rank = np.full(n_e, -1, dtype=INDEX)
    rank[fe] = np.arange(len(fe), dtype=INDEX)
    stars = np.flatnonzero(features.pinned).astype(INDEX)
    layout = DooSabinLayout(fe, cv[k0], cv[nxt[k0]], n_c, stars, n_c + 2 * len(fe),
                            n_c + 2 * len(fe) + len(stars))
    star_of = np.full(n_v, -1, dtype=INDEX)
    star_of[stars] = layout.star_start + np.arange(len(stars), dtype=INDEX)

    def p_at(edges, vertices):
        return layout.p_point(rank[edges], edges, vertices)

    # ---- fixed edges (boundary edges are features, so a smooth edge has two faces)
    out_feat, in_feat = feat[ce], feat[in_edge]
    smooth_in = ~in_feat
    ids = _consecutive_ids([np.ones(n_c, bool), smooth_in, out_feat, in_feat])
    cross, out_half, in_half = ids[1], ids[2], ids[3]
    first_leg = n_c + int(smooth_in.sum()) + int(out_feat.sum()) + int(in_feat.sum())
    leg = np.full(n_e, -1, dtype=INDEX)
    leg[fe] = first_leg + np.arange(len(fe), dtype=INDEX)
    d, o, i = corners[smooth_in], corners[out_feat], corners[in_feat]
    p0 = layout.p_start + 2 * np.arange(len(fe), dtype=INDEX)
    fixed_edges = np.concatenate([
        np.stack([corners, nxt], 1), np.stack([d, rot[d]], 1),
        np.stack([o, p_at(ce[o], cv[o])], 1), np.stack([i, p_at(in_edge[i], cv[i])], 1),
        np.stack([p0, p0 + 1], 1)])
    n_fixed = first_leg + len(fe)
    fixed_sources = np.full((n_fixed, 2), -1, dtype=INDEX)
    fixed_sources[first_leg:, 0] = fe
    fixed_origin = np.full(n_fixed, -1, dtype=INDEX)
    fixed_origin[:n_c] = ce
    fixed_origin[first_leg:] = fe

    faces = _own_faces(parent, feat, fe, cross, out_half, in_half, leg, p_at)
    loops = _loops(parent, features, star_of, cross, out_half, in_half, p_at, rot, in_edge)
    regions = dual.region_faces(loops, n_fixed)
    child = dual.assemble(fixed_edges, fixed_sources, fixed_origin, faces, regions,
                          parent.corner_faces)
    topology = dual.child_topology(layout.n_points, child)

    def point_origin():
        return np.concatenate([cv, np.stack([layout.end0[fe], layout.end1[fe]], 1).reshape(-1),
                               stars])

    def corner_stencil():
        return dual.corner_stencil(parent, child, 0.25, lambda rows, anchors:
                                   corner_weight_parts(parent, anchors, rows,
                                                       np.ones(len(rows)), rule,
                                                       to_corners=True))

    # the callables close over the parent and the child mesh only, never over the
    # Split itself: a cycle would keep every level's arrays until a full GC pass
    split = Split(topology, lambda: child.face_origin, lambda: child.edge_origin,
                  point_origin, lambda: child.corner_anchor, corner_stencil,
                  lambda values: dual.edge_values_from_sources(child.edge_sources, values),
                  lambda values: np.concatenate([np.zeros(layout.star_start), values[stars]]))
    return split, layout, child


def _consecutive_ids(masks):
    """Ids numbered mask after mask from 0: arrays with -1 where a mask is False."""
    out, next_id = [], 0
    for mask in masks:
        ids = np.full(len(mask), -1, dtype=INDEX)
        ids[mask] = next_id + np.arange(int(mask.sum()), dtype=INDEX)
        next_id += int(mask.sum())
        out.append(ids)
    return out


def _own_faces(parent, feat, fe, cross, out_half, in_half, leg, p_at):
    """F-faces, E-faces of smooth edges, then the halves of the feature edges."""
    n_c = parent.n_corners
    corners = np.arange(n_c, dtype=INDEX)
    cv, nxt = parent.corner_verts, parent.next_corners()
    selfk = np.zeros(n_c, dtype=INDEX) + dual.SELF
    es = np.flatnonzero(~feat)
    c0, c1 = parent.edge_corners[es, 0], parent.edge_corners[es, 1]
    e_points = np.stack([nxt[c0], c0, nxt[c1], c1], 1).reshape(-1)
    e_edges = np.stack([c0, cross[nxt[c1]], c1, cross[nxt[c0]]], 1).reshape(-1)
    sides = [(parent.edge_corners[fe, 0], fe)]
    second = parent.edge_corners[fe, 1] >= 0
    sides.append((parent.edge_corners[fe[second], 1], fe[second]))
    h_points, h_edges, h_anchor, h_kind, h_origin = [], [], [], [], []
    for k, e in sides:
        h_points.append(np.stack([nxt[k], k, p_at(e, cv[k]), p_at(e, cv[nxt[k]])], 1))
        h_edges.append(np.stack([k, out_half[k], leg[e], in_half[nxt[k]]], 1))
        h_anchor.append(np.stack([nxt[k], k, k, nxt[k]], 1))
        h_kind.append(np.broadcast_to(np.array([dual.SELF, dual.SELF, dual.ALONG_OUT,
                                                dual.ALONG_IN], INDEX), (len(k), 4)))
        h_origin.append(parent.corner_faces[k])
    n_halves = sum(len(k) for k, _ in sides)
    sizes = np.concatenate([parent.face_sizes, np.full(len(es) + n_halves, 4, INDEX)])
    points = np.concatenate([corners, e_points] + [p.reshape(-1) for p in h_points])
    edges = np.concatenate([corners, e_edges] + [e.reshape(-1) for e in h_edges])
    anchor = np.concatenate([corners, e_points] + [a.reshape(-1) for a in h_anchor])
    kind = np.concatenate([selfk, np.zeros(len(e_points), INDEX) + dual.SELF]
                          + [k.reshape(-1) for k in h_kind])
    origin = np.concatenate([np.arange(parent.n_faces, dtype=INDEX),
                             parent.corner_faces[c0]] + h_origin)
    return sizes, points, edges, anchor, kind, origin


def _loops(parent, features, star_of, cross, out_half, in_half, p_at, rot, in_edge):
    """Each region vertex's ring: corner points in ring order with the split point of
    each feature edge between the two corners it separates; a boundary ring starts
    at the split point of its leading boundary edge (dual.Loops)."""
    cv, ce = parent.corner_verts, parent.corner_edges
    order, starts, rank = dual.ring_order(parent)
    oc = order
    v_of = cv[oc]
    lead = features.boundary[v_of] & (rank[oc] == 0)
    has_p = features.edge[in_edge[oc]]
    per = lead.astype(INDEX) + 1 + has_p
    item_start = np.cumsum(per) - per
    n_items = int(per.sum())
    point = np.empty(n_items, dtype=INDEX)
    split = np.zeros(n_items, dtype=bool)
    split_edge = np.full(n_items, -1, dtype=INDEX)
    loop_edge = np.empty(n_items, dtype=INDEX)
    next_anchor = np.empty(n_items, dtype=INDEX)
    next_kind = np.empty(n_items, dtype=INDEX)
    prev_anchor = np.full(n_items, -1, dtype=INDEX)
    prev_kind = np.full(n_items, dual.SELF, dtype=INDEX)

    at = item_start[lead]                                # leading boundary split point
    c = oc[lead]
    point[at], split[at], split_edge[at] = p_at(ce[c], cv[c]), True, ce[c]
    loop_edge[at], next_anchor[at], next_kind[at] = out_half[c], c, dual.ALONG_OUT
    prev_anchor[at], prev_kind[at] = c, dual.ALONG_OUT

    at = item_start + lead                               # the corner points
    point[at], loop_edge[at] = oc, np.where(has_p, in_half[oc], cross[oc])
    next_anchor[at], next_kind[at] = oc, dual.SELF
    prev_anchor[at], prev_kind[at] = oc, dual.SELF

    at = (item_start + lead + 1)[has_p]                  # split point after a corner
    c = oc[has_p]
    after = rot[c]
    e = in_edge[c]
    point[at], split[at], split_edge[at] = p_at(e, cv[c]), True, e
    loop_edge[at] = np.where(after >= 0, out_half[np.maximum(after, 0)], -1)
    prev_anchor[at], prev_kind[at] = c, dual.ALONG_IN
    next_anchor[at] = np.where(after >= 0, after, c)
    next_kind[at] = np.where(after >= 0, dual.ALONG_OUT, dual.ALONG_IN)

    vertices = np.flatnonzero(parent.vertex_face_count > 0).astype(INDEX)
    ends = np.concatenate([item_start, [n_items]])
    loop_start = ends[starts[vertices]]
    loop_size = ends[starts[vertices + 1]] - loop_start
    modes = dual.region_modes(features, vertices, star_of)
    return dual.Loops(vertices, loop_start, loop_size, features.boundary[vertices], modes,
                      star_of[vertices], point, split, split_edge, loop_edge, next_anchor,
                      next_kind, prev_anchor, prev_kind)


# ------------------------------------------------------------------- masks
def corner_weight_parts(topology, corners, rows, scale, rule, to_corners=False):
    """Stencil parts: rows[k] += scale[k] * (Doo-Sabin point of ``corners[k]``), the
    face's vertices (or, ``to_corners``, its corners) weighted by ``rule`` from it."""
    parts = []
    offsets, sizes = topology.face_offsets, topology.face_sizes
    face = topology.corner_faces[corners]
    size_of = sizes[face]
    uniform = topology.uniform_face_size
    for m in ([uniform] if uniform else np.unique(size_of)):
        m = int(m)
        pick = slice(None) if uniform else np.flatnonzero(size_of == m)
        c, r, s = corners[pick], rows[pick], scale[pick]
        start = offsets[face[pick]]
        local = c - start
        w = rule(m)
        for i in range(m):
            other = start + (local + i) % m
            parts.append((r, other if to_corners else topology.corner_verts[other], s * w[i]))
    return parts


def point_parts(topology, features, layout, rule):
    """Every child point: corner points, split points, stars (docs/dual-schemes.md)."""
    n_c = topology.n_corners
    corners = np.arange(n_c, dtype=INDEX)
    parts = corner_weight_parts(topology, corners, corners, np.ones(n_c), rule)
    fe = layout.feature_edges
    r = np.arange(len(fe), dtype=INDEX)
    for end, rows in ((layout.end0[fe], layout.p_start + 2 * r),
                      (layout.end1[fe], layout.p_start + 2 * r + 1)):
        parts += split_point_parts(topology, features, fe, end, rows, np.ones(len(fe)), rule)
    parts += star_parts(topology, features, layout.stars,
                        layout.star_start + np.arange(len(layout.stars), dtype=INDEX), rule)
    return parts


def split_point_parts(topology, features, edges, at, rows, scale, rule):
    """Split point of feature edge (a, b) at a: t (¾ a + ¼ b) (Chaikin, §8.2; Nasri's
    boundary points, §4.3) + (1 - t) × the midpoint of the two corner points at a
    across the edge (where the smooth step's E-face has its side)."""
    cv, nxt = topology.corner_verts, topology.next_corners()
    k0, k1 = topology.edge_corners[edges, 0], topology.edge_corners[edges, 1]
    other = topology.edges[edges, 0] + topology.edges[edges, 1] - at
    t = features.edge_t[edges]
    parts = [(rows, at, scale * 0.75 * t), (rows, other, scale * 0.25 * t)]
    blend = np.flatnonzero(t < 1.0)
    if len(blend):
        b0, b1 = k0[blend], k1[blend]
        at_first = cv[b0] == at[blend]
        near0 = np.where(at_first, b0, nxt[b0])          # corner of face 0 at a
        near1 = np.where(at_first, nxt[b1], b1)          # corner of face 1 at a
        half = 0.5 * scale[blend] * (1.0 - t[blend])
        for near in (near0, near1):
            parts += corner_weight_parts(topology, near, rows[blend], half, rule)
    return parts


def star_parts(topology, features, vertices, rows, rule):
    """A pinned vertex's point: t v + (1 - t) c, c the centroid of its ring of corner
    points, where the smooth step's V-face has its centre [choice]."""
    t = features.pin_t[vertices]
    parts = [(rows, vertices, t)]
    blend = t < 1.0
    if not blend.any():
        return parts
    n = topology.n_vertices
    row_of = np.full(n, -1, dtype=INDEX)
    row_of[vertices[blend]] = rows[blend]
    share = np.zeros(n)
    share[vertices[blend]] = 1.0 - t[blend]
    cv = topology.corner_verts
    pick = np.flatnonzero(share[cv] > 0).astype(INDEX)
    faces = topology.vertex_face_count.astype(float)
    parts += corner_weight_parts(topology, pick, row_of[cv[pick]],
                                 share[cv[pick]] / faces[cv[pick]], rule)
    return parts


# ------------------------------------------------------------------- limit
def limit_stencil(topology, features, rule):
    """Limit positions (docs/dual-schemes.md): V-face centroid, Chaikin leg midpoint or
    the pinned point itself; raises OptionError where semi-sharp features decay."""
    n = topology.n_vertices
    cv, edges = topology.corner_verts, topology.edges
    pinned, crease = dual.settled_limit_vertices(
        topology, features, "doo_sabin",
        "use more levels (creases of sharpness s are gone after ceil(s) levels), "
        "creases of 0 or 1.0, or limit=False")
    rows = np.arange(n, dtype=INDEX)
    parts = [(rows[pinned], rows[pinned], np.ones(int(pinned.sum()))),
             (rows[crease], rows[crease], np.full(int(crease.sum()), 0.75))]
    fe = np.flatnonzero(features.edge)
    for end, other in ((0, 1), (1, 0)):
        v = edges[fe, end]
        pick = crease[v]
        parts.append((v[pick], edges[fe[pick], other], np.full(int(pick.sum()), 0.125)))
    smooth = ~pinned & (features.count <= 1)
    ring = (topology.vertex_face_count + features.count).astype(float)
    at = np.flatnonzero(smooth[cv]).astype(INDEX)
    parts += corner_weight_parts(topology, at, cv[at], 1.0 / ring[cv[at]], rule)
    for end in (0, 1):
        v = edges[fe, end]
        pick = smooth[v]
        parts += split_point_parts(topology, features, fe[pick], v[pick], v[pick],
                                   1.0 / ring[v[pick]], rule)
    return Stencil.concatenate(parts, n, n)


# ------------------------------------------------------------------ counts
def count_faces(topology, features):
    """Faces of one step from ``topology`` without building it (predict_faces)."""
    vertices = np.flatnonzero(topology.vertex_face_count > 0)
    stars = np.where(features.pinned, 0, -1)
    modes = dual.region_modes(features, vertices, stars)
    sizes = topology.vertex_face_count[vertices] + features.count[vertices]
    halves = int(topology.edge_face_count[features.edge].sum())
    return (topology.n_faces + int((~features.edge).sum()) + halves
            + dual.region_face_count(sizes, modes, features.boundary[vertices],
                                     features.count[vertices]))


def smooth_lower_bound(topology, levels, budget=None):
    """Faces after ``levels`` steps with every crease ignored (a lower bound): the
    smooth counts (V, E, F, C) -> (C, C + 2E, F + E + V - d, 2C + 4E - 2d), d the
    interior vertices of two faces (their V-face is left out; none after a step).
    Stops early once over ``budget`` (faces never decrease from one step to the next)."""
    interior = ~np.isin(np.arange(topology.n_vertices),
                        topology.edges[topology.boundary_edges].reshape(-1))
    d = int(((topology.vertex_face_count == 2) & interior).sum())
    v = int((topology.vertex_face_count > 0).sum())
    e, f, c = topology.n_edges, topology.n_faces, topology.n_corners
    for _ in range(levels):
        v, e, f, c, d = c, c + 2 * e, f + e + v - d, 2 * c + 4 * e - 2 * d, 0
        if budget is not None and f > budget:
            break
    return f
