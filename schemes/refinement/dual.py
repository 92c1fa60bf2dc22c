"""Dual splits (Doo-Sabin, Mid-Edge): features, vertex regions and the child mesh.

A dual scheme makes new points inside the old faces (Doo-Sabin: one per
corner) or on the old edges (Mid-Edge: one per edge) and connects them into one
F-face per old face and one face, or a few, around each old vertex (its vertex
region); Doo-Sabin adds an E-face per old edge.  Feature edges (effective
sharpness > 0) get split points both sides share, and cut each vertex region
into arcs, closed by chords or through a star point (``classify``,
``ring_order``, ``region_modes``, ``region_faces``, ``assemble``,
``corner_stencil``).

Sources: ../shared/reference/subdivision-rules.md §4 (Doo-Sabin, Nasri's
boundaries), §8.1 (Mid-Edge), §8.2 (Chaikin).
Design notes: docs/dual-schemes.md.
"""

from dataclasses import dataclass

import numpy as np

from ..core.errors import OptionError
from ..core.mesh import INDEX, ranges
from ..core.stencil import LevelStencil, Stencil
from ..core.topology import Topology
from ..rules import sharpness as sh

WHOLE, ARCS, STAR_ARCS, STAR_FAN = 0, 1, 2, 3          # vertex region modes
SELF, ALONG_OUT, ALONG_IN, AT_VERTEX = 0, 1, 2, 3      # where a child corner reads UVs


# ------------------------------------------------------------------ features
@dataclass
class Features:
    """Feature edges and pinned vertices of one level (docs/dual-schemes.md)."""
    edge: np.ndarray          # (E,) bool: effective sharpness > 0, boundary included
    edge_t: np.ndarray        # (E,) crease share min(s, 1): 1 sharp, 0 smooth
    edge_infinite: np.ndarray  # (E,) bool: stays sharp forever (boundary, crease 1.0)
    count: np.ndarray         # (N,) feature edges at each vertex
    pinned: np.ndarray        # (N,) bool
    pin_t: np.ndarray         # (N,) how far a pinned point is pinned, 0..1
    pin_infinite: np.ndarray  # (N,) bool: pinned forever
    boundary: np.ndarray      # (N,) bool: on a boundary edge


def classify(topology, edge_s, vertex_s):
    """Features from effective sharpness (boundary edges already infinite).

    A pinned vertex's share is its vertex sharpness, or for three or more
    feature edges the third largest of their sharpness (it is a corner as
    long as three creases meet there), clamped to 1.
    """
    n = topology.n_vertices
    feature = edge_s > 0
    ends = topology.edges[feature]
    count = np.bincount(ends.reshape(-1), minlength=n)
    third = third_largest(ends, edge_s[feature], n)
    loose = topology.vertex_face_count == 0
    pinned = (vertex_s > 0) | (count >= 3) | loose
    pin = np.maximum(vertex_s, third)
    boundary = np.bincount(topology.edges[topology.boundary_edges].reshape(-1),
                           minlength=n) > 0
    return Features(feature, np.clip(edge_s, 0.0, 1.0), edge_s >= sh.INFINITE, count,
                    pinned, np.where(loose, 1.0, np.minimum(pin, 1.0)),
                    loose | (pin >= sh.INFINITE), boundary)


def settled_limit_vertices(topology, features, scheme_name, hint):
    """(pinned, crease) vertex masks for a dual scheme's closed-form limit.

    Raises OptionError where semi-sharp features still decay: a pinned vertex
    whose pin is not infinite, or a crease vertex without two infinite creases."""
    edges = topology.edges
    infinite_ends = np.bincount(edges[features.edge & features.edge_infinite].reshape(-1),
                                minlength=topology.n_vertices)
    pinned = features.pinned
    crease = ~pinned & (features.count == 2)
    unsettled = (pinned & ~features.pin_infinite) | (crease & (infinite_ends < 2))
    if unsettled.any():
        v = int(np.flatnonzero(unsettled)[0])
        raise OptionError(f"{scheme_name} has no closed-form limit at vertex {v} and "
                          f"{int(unsettled.sum()) - 1} others, where semi-sharp creases "
                          f"are still decaying; {hint}")
    return pinned, crease


def third_largest(ends, values, n):
    """(N,) the third largest value among the given edges at each vertex (0 if fewer)."""
    out = np.zeros(n)
    if len(values) == 0:
        return out
    vertex = ends.reshape(-1)
    value = np.repeat(values, 2)
    order = np.lexsort((-value, vertex))          # only feature edges: a short sort
    vertex, value = vertex[order], value[order]
    count = np.bincount(vertex, minlength=n)
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    has = count >= 3
    out[has] = value[start[has] + 2]
    return out


# --------------------------------------------------------------- ring order
def ring_order(topology):
    """(order, starts, rank): the corners grouped by vertex, each vertex's in ring
    order, and each corner's place in its ring.

    ``order[starts[v]:starts[v + 1]]`` is c_0, rot(c_0), rot(rot(c_0)), ... from
    ``vertex_first_corners`` (on a boundary c_0 follows the leading boundary
    edge).  The rank of each corner in its ring comes from pointer jumping
    along the inverse rotation, log2(valence) rounds over all corners, and
    places it directly: no sort and no padding to the largest valence.
    """
    n_corners = topology.n_corners
    corners = np.arange(n_corners, dtype=INDEX)
    twin = topology.corner_twins()
    back = np.where(twin >= 0, topology.next_corners()[np.maximum(twin, 0)], -1)
    first = topology.vertex_first_corners()
    root = np.zeros(n_corners, dtype=bool)
    root[first[first >= 0]] = True
    parent = np.where(root, corners, back)
    rank = (~root).astype(INDEX)
    while not root[parent].all():
        rank = rank + rank[parent]
        parent = parent[parent]
    starts = np.zeros(topology.n_vertices + 1, dtype=INDEX)
    np.cumsum(topology.vertex_face_count, out=starts[1:])
    order = np.empty(n_corners, dtype=INDEX)
    order[starts[topology.corner_verts] + rank] = corners
    return order, starts, rank


# ------------------------------------------------------------- vertex loops
@dataclass
class Loops:
    """The ring of new points around each region vertex (one with faces).

    Per region r: ``start``/``size`` of its items, ``open`` (boundary vertex:
    the ring starts and ends at a boundary split point), ``mode`` and ``star``
    (child point or -1).  Per item: its child ``point``, whether it is a split
    point and of which parent edge, ``loop_edge`` (the child edge to the next
    item, -1 after the last item of an open ring), and the parent corner to
    read UVs from when the item is followed (``next_*``) or preceded
    (``prev_*``) by the rest of its face.
    """
    vertex: np.ndarray
    start: np.ndarray
    size: np.ndarray
    open: np.ndarray
    mode: np.ndarray
    star: np.ndarray
    point: np.ndarray
    split: np.ndarray
    split_edge: np.ndarray
    loop_edge: np.ndarray
    next_anchor: np.ndarray
    next_kind: np.ndarray
    prev_anchor: np.ndarray
    prev_kind: np.ndarray


def region_modes(features, vertices, stars):
    """Doo-Sabin's WHOLE / ARCS / STAR_ARCS / STAR_FAN for each region vertex (module
    docstring); ``stars`` (N,) is the child star point of each vertex, -1 for none."""
    count = features.count[vertices]
    star = stars[vertices] >= 0
    pinned_arcs = star & (count >= 2) & features.pinned[vertices]
    return np.select([pinned_arcs, star, count >= 2], [STAR_ARCS, STAR_FAN, ARCS], WHOLE)


@dataclass
class RegionFaces:
    """The faces of the vertex regions and the edges they add."""
    sizes: np.ndarray          # (F_r,)
    points: np.ndarray         # (C_r,) child point of each corner
    edges: np.ndarray          # (C_r,) child edge leaving each corner
    anchor: np.ndarray         # (C_r,) parent corner each child corner reads UVs from
    kind: np.ndarray           # (C_r,) SELF / ALONG_OUT / ALONG_IN / AT_VERTEX
    new_edges: np.ndarray      # (E_r, 2) endpoints of the edges made here
    new_sources: np.ndarray    # (E_r, 2) parent edges whose sharpness they carry (-1 none)
    new_origin: np.ndarray     # (E_r,) parent edge a new edge lies on, -1
    aliases: np.ndarray        # (k, 2) (dropped edge, kept edge): sides of a left-out face
    reused: np.ndarray         # (k,) loop edges that became the chord of a left-out face
    reused_sources: np.ndarray  # (k, 2)


def region_faces(loops, first_new_edge):
    """Build the vertex-region faces of every region (docs/dual-schemes.md)."""
    loops = _rotated_to_split(loops)
    parts = [_whole_faces(loops), _arc_faces(loops, first_new_edge)]
    parts.append(_fan_faces(loops, first_new_edge + len(parts[1][5]) // 2))
    sizes, points, edges, anchor, kind, new_edges, sources, origin, aliases, reused, \
        reused_sources = (np.concatenate(field) for field in zip(*parts))
    return RegionFaces(sizes, points, edges, anchor, kind, new_edges.reshape(-1, 2),
                       sources.reshape(-1, 2), origin, aliases.reshape(-1, 2), reused,
                       reused_sources.reshape(-1, 2))


def _item_regions(loops):
    return np.repeat(np.arange(len(loops.start), dtype=INDEX), loops.size)


def _rotated_to_split(loops):
    """Rotate closed rings that are cut into arcs so that they start at a split point
    (open rings already start at their leading boundary split point)."""
    region = _item_regions(loops)
    local = np.arange(len(region), dtype=INDEX) - loops.start[region]
    cut = ~loops.open & ((loops.mode == ARCS) | (loops.mode == STAR_ARCS))
    if not cut.any():
        return loops
    marked = np.where(loops.split, local, np.iinfo(INDEX).max)
    first = np.minimum.reduceat(marked, loops.start) if len(marked) else marked
    shift = np.where(cut, first, 0)
    place = loops.start[region] + (local - shift[region]) % loops.size[region]
    source = np.empty_like(place)
    source[place] = np.arange(len(place), dtype=INDEX)
    fields = {name: getattr(loops, name)[source] for name in
              ("point", "split", "split_edge", "loop_edge", "next_anchor", "next_kind",
               "prev_anchor", "prev_kind")}
    return Loops(loops.vertex, loops.start, loops.size, loops.open, loops.mode, loops.star,
                 **fields)


def _empty_part():
    z = np.zeros(0, dtype=INDEX)
    return [z, z, z, z, z, z, z, z, z, z, z]


def _whole_faces(loops):
    """One face per ring (smooth vertices and darts); a ring of two is left out."""
    regions = np.flatnonzero(loops.mode == WHOLE)
    if len(regions) == 0:
        return _empty_part()
    keep = regions[loops.size[regions] >= 3]
    items = _items_of(loops, keep)
    pairs = regions[loops.size[regions] == 2]
    a, b = loops.start[pairs], loops.start[pairs] + 1
    aliases = np.stack([loops.loop_edge[b], loops.loop_edge[a]], axis=1).reshape(-1)
    z = np.zeros(0, dtype=INDEX)
    return [loops.size[keep], loops.point[items], loops.loop_edge[items],
            loops.next_anchor[items], loops.next_kind[items], z, z, z, aliases, z, z]


def _items_of(loops, regions):
    """The item indices of the given regions, region after region."""
    return ranges(loops.start[regions], loops.size[regions])


def _successor(loops, items):
    region = _item_regions(loops)[items]
    nxt = items + 1
    return np.where(nxt == loops.start[region] + loops.size[region], loops.start[region], nxt)


def _arc_faces(loops, first_new_edge):
    """Arcs between consecutive split points, closed by a chord (ARCS) or through
    the star (STAR_ARCS)."""
    regions = np.flatnonzero((loops.mode == ARCS) | (loops.mode == STAR_ARCS))
    if len(regions) == 0:
        return _empty_part()
    items = _items_of(loops, regions)
    region_of = np.repeat(regions, loops.size[regions])
    local = items - loops.start[region_of]
    member = ~(loops.open[region_of] & (local == loops.size[region_of] - 1))
    starts = loops.split[items] & member
    arc = np.cumsum(starts) - 1
    n_arcs = int(starts.sum())
    length = np.bincount(arc[member], minlength=n_arcs).astype(INDEX)
    first = items[starts]
    arc_region = region_of[starts]
    end = _successor(loops, first + length - 1)
    star = loops.star[arc_region]
    has_star = loops.mode[arc_region] == STAR_ARCS
    digon = ~has_star & (length == 1)

    # new edges: spokes to every split item of a star region, chords of the others
    spoke_items = items[loops.split[items] & (loops.mode[region_of] == STAR_ARCS)]
    spoke_of = np.full(len(loops.point), -1, dtype=INDEX)
    spoke_of[spoke_items] = first_new_edge + np.arange(len(spoke_items), dtype=INDEX)
    chord, chord_edges, chord_sources, reused, reused_sources, aliases = _chords(
        loops, first, end, arc_region, digon, has_star,
        first_new_edge + len(spoke_items))

    keep = ~digon
    size = length + 1 + has_star
    k_first, k_len, k_end, k_size = first[keep], length[keep], end[keep], size[keep]
    offsets = np.concatenate([[0], np.cumsum(k_size)]).astype(INDEX)
    n_c = int(offsets[-1])
    points = np.empty(n_c, dtype=INDEX)
    edges = np.empty(n_c, dtype=INDEX)
    anchor = np.empty(n_c, dtype=INDEX)
    kind = np.empty(n_c, dtype=INDEX)
    face_of = np.repeat(np.arange(len(k_size), dtype=INDEX), k_len)
    position = offsets[face_of] + np.arange(len(face_of)) - np.repeat(
        np.cumsum(k_len) - k_len, k_len)
    member_items = np.repeat(k_first, k_len) + np.arange(len(face_of)) - np.repeat(
        np.cumsum(k_len) - k_len, k_len)
    points[position] = loops.point[member_items]
    edges[position] = loops.loop_edge[member_items]
    anchor[position] = loops.next_anchor[member_items]
    kind[position] = loops.next_kind[member_items]
    at_end = offsets[:-1] + k_len
    points[at_end] = loops.point[k_end]
    anchor[at_end] = loops.prev_anchor[k_end]
    kind[at_end] = loops.prev_kind[k_end]
    k_star = has_star[keep]
    edges[at_end] = np.where(k_star, spoke_of[k_end], chord[keep])
    star_at = at_end[k_star] + 1
    points[star_at] = star[keep][k_star]
    edges[star_at] = spoke_of[k_first[k_star]]
    anchor[star_at] = loops.next_anchor[k_first[k_star]]
    kind[star_at] = AT_VERTEX

    spoke_ends = np.stack([loops.star[_item_regions(loops)[spoke_items]],
                           loops.point[spoke_items]], axis=1)
    spoke_sources = np.stack([loops.split_edge[spoke_items],
                              np.full(len(spoke_items), -1, INDEX)], axis=1)
    new_edges = np.concatenate([spoke_ends, chord_edges]).reshape(-1)
    sources = np.concatenate([spoke_sources, chord_sources]).reshape(-1)
    origin = np.concatenate([loops.split_edge[spoke_items],
                             np.full(len(chord_edges), -1, INDEX)])
    return [k_size, points, edges, anchor, kind, new_edges, sources, origin,
            aliases, reused, reused_sources]


def _chords(loops, first, end, arc_region, digon, has_star, first_id):
    """The closing edge of each arc without a star: a new chord, shared by the two
    arcs of a crease vertex; the side of a left-out two-point arc where there is one."""
    n_arcs = len(first)
    chord = np.full(n_arcs, -1, dtype=INDEX)
    plain = ~has_star
    sources = np.stack([loops.split_edge[first], loops.split_edge[end]], axis=1)
    # open rings (boundary vertices): one arc each, its chord is a boundary edge
    lone = plain & loops.open[arc_region] & ~digon
    # closed rings: exactly two arcs A, B, in order
    pair = plain & ~loops.open[arc_region]
    a = np.flatnonzero(pair)[0::2]
    b = a + 1
    both = ~digon[a] & ~digon[b]
    one_new = np.zeros(n_arcs, dtype=bool)
    one_new[np.flatnonzero(lone)] = True
    one_new[a[both]] = True
    ids = first_id + np.cumsum(one_new) - 1
    chord[one_new] = ids[one_new]
    chord[b[both]] = chord[a[both]]
    # one arc of the pair has two points: the other closes along that arc's side
    only_b = ~digon[a] & digon[b]
    only_a = digon[a] & ~digon[b]
    chord[a[only_b]] = loops.loop_edge[first[b[only_b]]]
    chord[b[only_a]] = loops.loop_edge[first[a[only_a]]]
    reused = np.concatenate([chord[a[only_b]], chord[b[only_a]]])
    reused_sources = np.concatenate([sources[a[only_b]], sources[b[only_a]]])
    # both have two points: their two sides are one edge
    none = digon[a] & digon[b]
    aliases = np.stack([loops.loop_edge[first[b[none]]], loops.loop_edge[first[a[none]]]],
                       axis=1)
    reused = np.concatenate([reused, loops.loop_edge[first[a[none]]]])
    reused_sources = np.concatenate([reused_sources, sources[a[none]]])
    made = np.flatnonzero(one_new)
    chord_edges = np.stack([loops.point[end[made]], loops.point[first[made]]], axis=1)
    return (chord, chord_edges, sources[made], reused, reused_sources.reshape(-1),
            aliases.reshape(-1))


def _fan_faces(loops, first_new_edge):
    """A triangle (item, next item, star) per ring edge of a STAR_FAN region."""
    regions = np.flatnonzero(loops.mode == STAR_FAN)
    if len(regions) == 0:
        return _empty_part()
    items = _items_of(loops, regions)
    spoke_of = np.full(len(loops.point), -1, dtype=INDEX)
    spoke_of[items] = first_new_edge + np.arange(len(items), dtype=INDEX)
    a = items[loops.loop_edge[items] >= 0]
    b = _successor(loops, a)
    star = loops.star[_item_regions(loops)[a]]
    n = len(a)
    points = np.stack([loops.point[a], loops.point[b], star], axis=1).reshape(-1)
    edges = np.stack([loops.loop_edge[a], spoke_of[b], spoke_of[a]], axis=1).reshape(-1)
    anchor = np.stack([loops.next_anchor[a], loops.prev_anchor[b], loops.next_anchor[a]],
                      axis=1).reshape(-1)
    kind = np.stack([loops.next_kind[a], loops.prev_kind[b], np.full(n, AT_VERTEX, INDEX)],
                    axis=1).reshape(-1)
    region_star = loops.star[_item_regions(loops)[items]]
    new_edges = np.stack([region_star, loops.point[items]], axis=1).reshape(-1)
    split_edge = np.where(loops.split[items], loops.split_edge[items], -1)
    sources = np.stack([split_edge, np.full(len(items), -1, INDEX)], axis=1).reshape(-1)
    z = np.zeros(0, dtype=INDEX)
    return [np.full(n, 3, INDEX), points, edges, anchor, kind, new_edges, sources,
            split_edge, z, z, z]


def region_face_count(loops_sizes, modes, open_, count, sector_length=None):
    """Faces of the vertex regions without building them (for ``predict_faces``)."""
    whole = (modes == WHOLE) & (loops_sizes >= 3)
    arcs = np.where(open_, 1 - (loops_sizes == 2), 2)
    if sector_length is not None:
        arcs = np.where(open_, arcs, (sector_length > 1).astype(int)
                        + (loops_sizes - sector_length > 1))
    star_arcs = np.where(open_, count - 1, count)
    fans = np.where(open_, loops_sizes - 1, loops_sizes)
    return int(np.select([modes == WHOLE, modes == ARCS, modes == STAR_ARCS],
                         [whole, arcs, star_arcs], fans).sum())


# ---------------------------------------------------------------- assembly
@dataclass
class ChildMesh:
    """Faces and edges of one dual step, before the edge ids are made compact."""
    face_sizes: np.ndarray
    corner_points: np.ndarray
    corner_edges: np.ndarray
    edges: np.ndarray            # (E', 2)
    edge_sources: np.ndarray     # (E', 2) parent edges carried (min), -1 none
    edge_origin: np.ndarray      # (E',) parent edge for edge attributes, -1 new
    corner_anchor: np.ndarray    # (C',)
    corner_kind: np.ndarray      # (C',)
    face_origin: np.ndarray      # (F',)


def assemble(fixed_edges, fixed_sources, fixed_origin, faces, regions, corner_faces):
    """One child mesh from the scheme's own faces (F-faces, E-faces) and the region
    faces; sides of left-out two-point faces are merged into one edge.

    ``faces`` is (sizes, points, edges, anchor, kind, origin face) for the scheme's
    faces; the region faces follow them and come from the parent face of their
    first corner's anchor.
    """
    sizes, points, edges, anchor, kind, origin = faces
    first = np.cumsum(regions.sizes) - regions.sizes
    origin = np.concatenate([origin, corner_faces[regions.anchor[first]]])
    edges_all = np.concatenate([fixed_edges.reshape(-1, 2), regions.new_edges])
    sources = np.concatenate([fixed_sources.reshape(-1, 2), regions.new_sources])
    edge_origin = np.concatenate([fixed_origin, regions.new_origin])
    if len(regions.reused):
        sources[regions.reused] = regions.reused_sources
    corner_edges = np.concatenate([edges, regions.edges])
    if len(regions.aliases):
        alive = np.ones(len(edges_all), dtype=bool)
        alive[regions.aliases[:, 0]] = False
        remap = np.arange(len(edges_all), dtype=INDEX)
        remap[regions.aliases[:, 0]] = regions.aliases[:, 1]
        compact = np.cumsum(alive) - 1
        corner_edges = compact[remap[corner_edges]]
        edges_all, sources, edge_origin = edges_all[alive], sources[alive], edge_origin[alive]
    return ChildMesh(np.concatenate([sizes, regions.sizes]),
                     np.concatenate([points, regions.points]), corner_edges,
                     edges_all, sources, edge_origin,
                     np.concatenate([anchor, regions.anchor]),
                     np.concatenate([kind, regions.kind]), origin)


def child_topology(n_points, child):
    offsets = np.zeros(len(child.face_sizes) + 1, dtype=INDEX)
    np.cumsum(child.face_sizes, out=offsets[1:])
    return Topology(n_points, offsets, child.corner_points, child.edges, child.corner_edges,
                    check=False)


def edge_values_from_sources(sources, values):
    """Child edge values: the smaller value of the (one or two) parent edges, 0 for none."""
    a, b = sources[:, 0], sources[:, 1]
    va = np.where(a >= 0, values[np.maximum(a, 0)], np.inf)
    vb = np.where(b >= 0, values[np.maximum(b, 0)], np.inf)
    out = np.minimum(va, vb)
    return np.where(np.isfinite(out), out, 0.0)


def with_two_edge_bonus(topology, edge_s, vertex_s, skip=None):
    """Child vertex sharpness at least Blender's two-edge bonus (``sharpness.
    blender_base_sharpness``), so that subdividing the result again, which adds
    the bonus back, continues the same surface; not at ``skip`` (a scheme whose
    base level leaves the bonus out there)."""
    bonus = sh.two_edge_vertex_bonus(topology.edges, edge_s, topology.n_vertices)
    if skip is not None:
        bonus = np.where(skip, 0.0, bonus)
    return np.maximum(vertex_s, bonus) if np.any(bonus) else vertex_s


def corner_stencil(parent, child, along_weight, self_parts=None):
    """Per-corner data (UVs), linearly: each child corner reads its anchor corner
    (AT_VERTEX), a point ``along_weight`` of the way along the anchor's outgoing or
    incoming edge from it (ALONG_OUT / ALONG_IN), or ``self_parts`` (SELF)."""
    anchor, kind = child.corner_anchor, child.corner_kind
    rows = np.arange(len(anchor), dtype=INDEX)
    nxt, prv = parent.next_corners(), parent.prev_corners()
    parts = []
    at = kind == AT_VERTEX
    parts.append((rows[at], anchor[at], np.ones(int(at.sum()))))
    for which, neighbour in ((ALONG_OUT, nxt), (ALONG_IN, prv)):
        pick = kind == which
        near = np.full(int(pick.sum()), 1.0 - along_weight)
        parts += [(rows[pick], anchor[pick], near),
                  (rows[pick], neighbour[anchor[pick]], 1.0 - near)]
    pick = kind == SELF
    if pick.any():
        parts += self_parts(rows[pick], anchor[pick])
    return LevelStencil(Stencil.concatenate(parts, len(anchor), parent.n_corners))


__all__ = ["Features", "classify", "ring_order", "Loops", "region_faces", "region_modes",
           "region_face_count", "assemble", "child_topology", "edge_values_from_sources",
           "with_two_edge_bonus", "corner_stencil"]
