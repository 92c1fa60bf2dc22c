"""Mid-Edge subdivision (Peters & Reif 1997) on any polygon mesh.

``MidEdgeScheme`` (split ``mid_edge_split``, regions from
``refinement/dual.py``): the new points are the edge midpoints, joined into an
F-face per face and a V-face per vertex.  Steps alternate between inserting
and averaging on boundaries and creases, so two steps are one Chaikin step;
the count is carried in ``metadata["mid_edge_step"]`` (and, on odd levels,
``metadata["mid_edge_crease_stars"]``), so subdividing a result again
continues it.  ``limit()`` raises ``OptionError`` while semi-sharp features
are still decaying.

Sources: ../shared/reference/subdivision-rules.md §8.1 (J. Peters, U. Reif,
"The simplest subdivision scheme for smoothing polyhedra", ACM TOG 16(4),
1997), §8.2 (Chaikin, Lane-Riesenfeld), §9.
Design notes: docs/dual-schemes.md.
"""

from dataclasses import dataclass

import numpy as np

from ..core.checks import short
from ..core.errors import OptionError
from ..core.mesh import INDEX
from ..core.stencil import LevelStencil, Stencil
from ..refinement import dual
from ..refinement.level import Level
from ..refinement.local_limit import KnownLimit
from ..refinement.splits import Split
from ..rules import sharpness as sh
from ..rules.options import get_face_budget
from .base import Scheme

STEP_KEY = "mid_edge_step"
STARS_KEY = "mid_edge_crease_stars"   # on odd levels: the crease stars' point indices
STASH = "_mid_edge_base"          # check_input -> predict_faces


class MidEdgeScheme(Scheme):
    """Peters & Reif's mid-edge scheme (docs/dual-schemes.md)."""
    name = "mid_edge"

    def base_level(self, mesh, topology, use_creases, options):
        step = starting_step(mesh, self.name)
        stars = crease_stars_of(mesh, topology, step)
        edge_s, vertex_s = base_sharpness(mesh, topology, use_creases, stars)
        metadata = {"scheme": self.name, STEP_KEY: step}
        if stars is not None:
            metadata[STARS_KEY] = np.flatnonzero(stars)
        return Level(topology, edge_s, vertex_s, metadata=metadata)

    def check_input(self, mesh, topology, options):
        """Any polygon mesh is accepted; the base sharpness and step are kept for
        ``predict_faces``, whose arguments carry neither."""
        step = starting_step(mesh, self.name)
        stars = crease_stars_of(mesh, topology, step)
        options[STASH] = (*base_sharpness(mesh, topology, True, stars), step)

    def predict_faces(self, topology, levels, options, base=None,
                      boundary="edge_and_corner", budget=None):
        """Exact for ``base`` = (edge sharpness, vertex sharpness, step) (default:
        the input's, kept by ``check_input``) and ``boundary``, or a lower bound
        over ``budget``; see ``DooSabinScheme.predict_faces`` for what the
        default assumes."""
        stashed = options.pop(STASH, None)
        if levels == 0:
            return topology.n_faces
        budget = get_face_budget() if budget is None else budget
        base = base if base is not None else stashed
        if base is None:
            base = (np.zeros(topology.n_edges), np.zeros(topology.n_vertices), 0)
        level = Level(topology, base[0], base[1], metadata={STEP_KEY: base[2]})
        for done in range(levels):
            lower = max(smooth_lower_bound(level.topology, levels - done, budget),
                        growth_lower_bound(level.topology, levels - done, budget))
            if lower > budget or done == levels - 1:
                break
            level = self.refine_topology(level, boundary)[0]
        if lower > budget:
            return lower
        features = self.features(level, boundary)
        return count_faces(level.topology, features, inserting(level))

    def features(self, level, boundary):
        edge_s, vertex_s = sh.effective_sharpness(level.topology, level.edge_s,
                                                  level.vertex_s, boundary)
        return dual.classify(level.topology, edge_s, vertex_s)

    def refine_topology(self, level, boundary):
        features = self.features(level, boundary)
        insert = inserting(level)
        split, layout = mid_edge_split(level.topology, features, insert)
        decay = np.asarray if insert else sh.decrement    # one Chaikin step per two steps
        edge_s = split.inherit_edge_values(decay(level.edge_s))
        vertex_s = split.inherit_point_values(decay(level.vertex_s))
        stars = layout.crease_star_points() if insert else None
        vertex_s = dual.with_two_edge_bonus(split.topology, edge_s, vertex_s, skip=stars)
        child = level.child(split.topology, edge_s, vertex_s, split)
        child.metadata[STEP_KEY] = level.metadata[STEP_KEY] + 1
        child.metadata.pop(STARS_KEY, None)
        if insert:
            child.metadata[STARS_KEY] = np.flatnonzero(stars)
        return child, split, layout, features

    def refine(self, level, boundary, options):
        child, split, layout, features = self.refine_topology(level, boundary)
        main = Stencil.concatenate(point_parts(level.topology, features, layout),
                                   layout.n_points, level.topology.n_vertices)
        return child, LevelStencil(main), split.corner_stencil

    def limit_operator(self, level, boundary, options):
        stars = np.zeros(level.topology.n_vertices, dtype=bool)
        stars[level.metadata.get(STARS_KEY, np.zeros(0, INDEX))] = True
        return KnownLimit(limit_stencil(level.topology, self.features(level, boundary),
                                        inserting(level), stars))


def starting_step(mesh, name):
    """The steps already made (0 unless the mesh is a result of this scheme)."""
    step = mesh.metadata.get(STEP_KEY, 0) if mesh.metadata.get("scheme") == name else 0
    if isinstance(step, bool) or not isinstance(step, (int, np.integer)) or step < 0:
        raise OptionError(f"metadata[{STEP_KEY!r}] must be a whole number >= 0, got {short(step)}")
    return int(step)


def crease_stars_of(mesh, topology, step):
    """(N,) bool: the crease stars of a result of this scheme on an odd level (from
    its metadata), or None; a list that does not fit the mesh (edited since) is
    ignored."""
    if step % 2 == 0 or STARS_KEY not in mesh.metadata:
        return None
    index = np.asarray(mesh.metadata[STARS_KEY])
    if index.ndim != 1 or not np.issubdtype(index.dtype, np.integer) or (
            len(index) and (index.min() < 0 or index.max() >= topology.n_vertices)):
        return None
    stars = np.zeros(topology.n_vertices, dtype=bool)
    stars[index] = True
    return stars


def base_sharpness(mesh, topology, use_creases, stars):
    """Blender's base sharpness (``sharpness.blender_base_sharpness``), except at the
    crease stars of the last inserting step: they have two edges, both creased,
    and the two-edge bonus would pin them (the result's vertex creases cannot say
    that a crease star is not pinned, so the result lists them in its metadata)."""
    edge_s, vertex_s = sh.blender_base_sharpness(topology, mesh.edge_creases,
                                                 mesh.vertex_creases, use_creases)
    if stars is not None and use_creases:
        plain = sh.crease_to_sharpness(mesh.vertex_creases)
        vertex_s = np.where(stars, plain, vertex_s)
    return edge_s, vertex_s


def inserting(level):
    """Whether the next step inserts stars on creases (the 1st, 3rd, ... step)."""
    return level.metadata.get(STEP_KEY, 0) % 2 == 0


# --------------------------------------------------------------------- split
@dataclass
class MidEdgeLayout:
    """Child points: [edge midpoints (E) | stars]."""
    n_edges: int
    stars: np.ndarray          # parent vertices with a star
    crease: np.ndarray         # (len(stars),) bool: a crease star (not pinned)
    n_points: int
    inserting: bool            # the 1st, 3rd, ... step

    def crease_star_points(self):
        mask = np.zeros(self.n_points, dtype=bool)
        mask[self.n_edges + np.flatnonzero(self.crease)] = True
        return mask


def mid_edge_split(parent, features, insert):
    """Mid-Edge's child mesh (docs/dual-schemes.md); returns (Split, layout).

    Child edges: [one per parent corner c, from the midpoint of its incoming
    edge to that of its outgoing edge, shared by c's F-face and its vertex's
    ring | the region edges (dual.py)].
    """
    n_c, n_e, n_v = parent.n_corners, parent.n_edges, parent.n_vertices
    corners = np.arange(n_c, dtype=INDEX)
    ce = parent.corner_edges
    nxt, prv = parent.next_corners(), parent.prev_corners()
    crease = ~features.pinned & (features.count == 2) & insert
    star_vertices = np.flatnonzero(features.pinned | crease).astype(INDEX)
    modes = region_modes(parent, features, crease)
    layout = MidEdgeLayout(n_e, star_vertices, crease[star_vertices],
                           n_e + len(star_vertices), bool(insert))
    star_of = np.full(n_v, -1, dtype=INDEX)
    star_of[star_vertices] = n_e + np.arange(len(star_vertices), dtype=INDEX)

    fixed_edges = np.stack([ce[prv], ce], axis=1)
    fixed_sources = np.full((n_c, 2), -1, dtype=INDEX)
    fixed_origin = np.full(n_c, -1, dtype=INDEX)
    faces = (parent.face_sizes, ce, nxt, corners, np.full(n_c, dual.ALONG_OUT, INDEX),
             np.arange(parent.n_faces, dtype=INDEX))
    loops = _loops(parent, features, star_of, modes)
    regions = dual.region_faces(loops, n_c)
    child = dual.assemble(fixed_edges, fixed_sources, fixed_origin, faces, regions,
                          parent.corner_faces)
    topology = dual.child_topology(layout.n_points, child)
    split = Split(topology, lambda: child.face_origin, lambda: child.edge_origin,
                  lambda: np.concatenate([parent.edges[:, 0], star_vertices]),
                  lambda: child.corner_anchor,
                  lambda: dual.corner_stencil(parent, child, 0.5),
                  lambda values: dual.edge_values_from_sources(child.edge_sources, values),
                  lambda values: np.concatenate([np.zeros(n_e), values[star_vertices]]))
    return split, layout


def region_modes(topology, features, crease):
    """Per region vertex (one with faces): a crease star (interior) closes its two
    arcs through the star, so the ring points get no new neighbour but the star,
    and a star of three or more feature edges closes each arc through it
    (STAR_ARCS); other stars (boundary vertices, pinned vertices of fewer than
    three) get a fan (STAR_FAN: a boundary star then has one face only at a real
    corner, which ``boundary="edge_and_corner"`` pins); two feature edges
    without a star ARCS, else WHOLE."""
    vertices = np.flatnonzero(topology.vertex_face_count > 0)
    count, pinned = features.count[vertices], features.pinned[vertices]
    crease, boundary = crease[vertices], features.boundary[vertices]
    arcs = (crease & ~boundary) | (pinned & (count >= 3))
    fan = pinned | crease
    return np.select([arcs, fan, count == 2], [dual.STAR_ARCS, dual.STAR_FAN, dual.ARCS],
                     dual.WHOLE)


def _loops(parent, features, star_of, modes):
    """Each region vertex's ring: the midpoints of its edges in ring order, the
    outgoing edge of each ring corner and, on a boundary, the trailing edge last."""
    cv, ce = parent.corner_verts, parent.corner_edges
    prv = parent.prev_corners()
    twin = parent.corner_twins()
    back = np.where(twin >= 0, parent.next_corners()[np.maximum(twin, 0)], -1)
    order, starts, rank = dual.ring_order(parent)
    oc = order
    v_of = cv[oc]
    last = np.zeros(len(oc), dtype=bool)
    ends = starts[1:][parent.vertex_face_count > 0] - 1
    last[ends] = True
    trail = features.boundary[v_of] & last
    per = 1 + trail.astype(INDEX)
    item_start = np.cumsum(per) - per
    n_items = int(per.sum())
    point = np.empty(n_items, dtype=INDEX)
    split_edge = np.empty(n_items, dtype=INDEX)
    loop_edge = np.full(n_items, -1, dtype=INDEX)
    next_anchor = np.empty(n_items, dtype=INDEX)
    next_kind = np.empty(n_items, dtype=INDEX)
    prev_anchor = np.empty(n_items, dtype=INDEX)
    prev_kind = np.empty(n_items, dtype=INDEX)

    at = item_start                                   # midpoint of each outgoing edge
    point[at], split_edge[at], loop_edge[at] = ce[oc], ce[oc], oc
    next_anchor[at], next_kind[at] = oc, dual.ALONG_OUT
    before = back[oc]
    prev_anchor[at] = np.where(before >= 0, before, oc)
    prev_kind[at] = np.where(before >= 0, dual.ALONG_IN, dual.ALONG_OUT)

    at = (item_start + 1)[trail]                      # trailing boundary edge
    c = oc[trail]
    point[at], split_edge[at] = ce[prv[c]], ce[prv[c]]
    next_anchor[at], next_kind[at] = c, dual.ALONG_IN
    prev_anchor[at], prev_kind[at] = c, dual.ALONG_IN

    vertices = np.flatnonzero(parent.vertex_face_count > 0).astype(INDEX)
    bounds = np.concatenate([item_start, [n_items]])
    loop_start = bounds[starts[vertices]]
    loop_size = bounds[starts[vertices + 1]] - loop_start
    return dual.Loops(vertices, loop_start, loop_size, features.boundary[vertices], modes,
                      star_of[vertices], point, features.edge[split_edge], split_edge,
                      loop_edge, next_anchor, next_kind, prev_anchor, prev_kind)


# ------------------------------------------------------------------- masks
def point_parts(topology, features, layout):
    """Midpoints ½ (a + b) (Peters & Reif 1997, §8.1), then the stars."""
    n_e = topology.n_edges
    rows = np.arange(n_e, dtype=INDEX)
    half = np.full(n_e, 0.5)
    parts = [(rows, topology.edges[:, 0], half), (rows, topology.edges[:, 1], half)]
    stars = layout.stars
    star_rows = n_e + np.arange(len(stars), dtype=INDEX)
    mean_t = _mean_feature_share(topology, features)
    # a pinned star blends on the inserting step of a Chaikin pair only; on the
    # averaging step it stays where it is (sharpness decays once per pair)
    pin_t = features.pin_t[stars] if layout.inserting else np.ones(len(stars))
    t = np.where(layout.crease, mean_t[stars], pin_t)
    parts.append((star_rows, stars, t))
    blend = t < 1.0
    if blend.any():
        parts += _smooth_star_parts(topology, stars[blend], star_rows[blend], 1.0 - t[blend])
    return parts


def _mean_feature_share(topology, features):
    """(N,) the mean crease share min(s, 1) of each vertex's feature edges."""
    fe = np.flatnonzero(features.edge)
    total = np.bincount(topology.edges[fe].reshape(-1), np.repeat(features.edge_t[fe], 2),
                        minlength=topology.n_vertices)
    return np.divide(total, features.count, out=np.ones(topology.n_vertices),
                     where=features.count > 0)


def _smooth_star_parts(topology, vertices, rows, share):
    """share × the centroid of the star's ring of midpoints, ½ v + ½ mean(neighbours):
    where the smooth step's V-face has its centre, a point of the smooth limit
    [choice]."""
    n = topology.n_vertices
    row_of = np.full(n, -1, dtype=INDEX)
    row_of[vertices] = rows
    weight = np.zeros(n)
    weight[vertices] = share
    valence = topology.vertex_edge_count.astype(float)
    parts = [(rows, vertices, 0.5 * share)]
    for end, other in ((0, 1), (1, 0)):
        v, w = topology.edges[:, end], topology.edges[:, other]
        pick = weight[v] > 0
        parts.append((row_of[v[pick]], w[pick], 0.5 * weight[v[pick]] / valence[v[pick]]))
    return parts


# ------------------------------------------------------------------- limit
def limit_stencil(topology, features, insert, crease_stars):
    """Limit positions (docs/dual-schemes.md); OptionError where semi-sharp features decay."""
    n = topology.n_vertices
    edges = topology.edges
    pinned, crease = dual.settled_limit_vertices(
        topology, features, "mid_edge",
        "use more levels, creases of 0 or 1.0, or limit=False")
    rows = np.arange(n, dtype=INDEX)
    if insert:                                        # (u + 6 v + w) / 8
        self_w, along = 0.75, 0.125
        on_curve = crease
    else:                                             # star: ½ v + ¼ (u + w); midpoint: v
        self_w, along = 0.5, 0.25
        on_curve = crease & crease_stars
    fixed = pinned | (crease & ~on_curve)
    parts = [(rows[fixed], rows[fixed], np.ones(int(fixed.sum()))),
             (rows[on_curve], rows[on_curve], np.full(int(on_curve.sum()), self_w))]
    fe = np.flatnonzero(features.edge)
    for end, other in ((0, 1), (1, 0)):
        v = edges[fe, end]
        pick = on_curve[v]
        parts.append((v[pick], edges[fe[pick], other], np.full(int(pick.sum()), along)))
    smooth = ~pinned & (features.count <= 1)          # ½ v + ½ mean(neighbours)
    valence = topology.vertex_edge_count.astype(float)
    parts.append((rows[smooth], rows[smooth], np.full(int(smooth.sum()), 0.5)))
    for end, other in ((0, 1), (1, 0)):
        v = edges[:, end]
        pick = smooth[v]
        parts.append((v[pick], edges[pick, other], 0.5 / valence[v[pick]]))
    return Stencil.concatenate(parts, n, n)


# ------------------------------------------------------------------ counts
def count_faces(topology, features, insert):
    """Faces of one step from ``topology`` without building it (predict_faces)."""
    crease = ~features.pinned & (features.count == 2) & insert
    vertices = np.flatnonzero(topology.vertex_face_count > 0)
    modes = region_modes(topology, features, crease)
    open_ = features.boundary[vertices]
    sizes = topology.vertex_face_count[vertices] + open_
    return topology.n_faces + dual.region_face_count(
        sizes, modes, open_, features.count[vertices],
        _sector_lengths(topology, features, vertices, modes, open_))


def _sector_lengths(topology, features, vertices, modes, open_):
    """For closed rings cut into two arcs: the faces between the two feature edges,
    counter-clockwise from the first (ring positions from ``dual.ring_order``)."""
    n = topology.n_vertices
    _, _, rank = dual.ring_order(topology)
    cut = np.zeros(n, dtype=bool)
    cut[vertices[(modes == dual.ARCS) & ~open_]] = True
    cv = topology.corner_verts
    at = np.flatnonzero(features.edge[topology.corner_edges] & cut[cv])
    low = np.full(n, np.iinfo(INDEX).max, dtype=INDEX)
    high = np.full(n, -1, dtype=INDEX)
    np.minimum.at(low, cv[at], rank[at])
    np.maximum.at(high, cv[at], rank[at])
    return np.where(cut, high - low, 0)[vertices]


def smooth_lower_bound(topology, levels, budget=None):
    """Faces after ``levels`` steps from counts alone (a lower bound): every vertex of
    three or more faces gives at least one face; (F, V, V_low, E, E_b, C) ->
    (F + V - V_low, E, E_b + 3 V_low, C, 2 E_b, 2 C - 2 V_low), V_low bounding the
    vertices of at most two faces.  Stops early once over ``budget``."""
    faces = topology.vertex_face_count
    f, v = topology.n_faces, int((faces > 0).sum())
    low, e = int(((faces > 0) & (faces <= 2)).sum()), topology.n_edges
    e_b, c = int(topology.boundary_edges.sum()), topology.n_corners
    for _ in range(levels):
        f, v, low, e, e_b, c = f + v - low, e, e_b + 3 * low, c, 2 * e_b, 2 * c - 2 * low
        if budget is not None and f > budget:
            break
    return max(f, topology.n_faces)


def growth_lower_bound(topology, levels, budget=None):
    """Faces after ``levels`` steps, a lower bound that grows on open meshes too
    (where ``smooth_lower_bound``'s V_low outgrows V): with creases ignored, a
    vertex of three or more faces, or on a boundary with two or more, gives a
    region face; it has three or more edges, and each edge's midpoint has the
    F-faces on its sides and that region face, so it gives one at the next step.
    Y such vertices give Y faces and at least 3Y/2 such vertices one step on.
    Stops early once over ``budget``."""
    faces = topology.vertex_face_count
    on_boundary = np.zeros(topology.n_vertices, dtype=bool)
    on_boundary[topology.edges[topology.boundary_edges].reshape(-1)] = True
    y = int(((faces >= 3) | (on_boundary & (faces >= 2))).sum())
    f = topology.n_faces
    for _ in range(levels):
        f, y = f + y, (3 * y + 1) // 2
        if budget is not None and f > budget:
            break
    return f
