"""Face-varying (UV) refinement with Blender's UV smoothing modes.

Each UV map's corners are grouped into values (``uv_groups``), which become the
points of an FVar mesh with the mesh's faces (``FVarMesh``): seams and mesh
boundaries are its infinitely sharp boundary, and each ``uv_smooth`` mode pins
some values (``mode_sharpness``), as Blender's modes map to OpenSubdiv's
``FVarLinearInterpolation``.  The scheme's own masks then refine it with the
same split, so its child corners are the result's corners one to one
(``FVarRefinement``).  Schemes whose split can straddle a seam (√3, dual)
carry UVs linearly instead.

Sources: ../shared/reference/blender-notes.md §3, subdivision-rules.md §10;
OpenSubdiv ``far/primvarRefiner.h``, ``vtr/fvarLevel.cpp``.
Design notes: docs/uv-smoothing.md.
"""

import numpy as np

from ..core.mesh import INDEX, REAL
from ..core.stencil import Stencil
from ..core.topology import Topology
from ..rules import sharpness as sh
from ..rules.options import UV_SMOOTH_MODES
from .level import Level

UV_CONNECT_LIMIT = 1e-4                       # Blender's STD_UV_CONNECT_LIMIT
_PLUS1, _PLUS2 = UV_SMOOTH_MODES[2:4]      # the junction modes


# ------------------------------------------------------------------ grouping
def uv_groups(topology, uv, limit=UV_CONNECT_LIMIT):
    """(C,) for each corner, the lead corner of its FVar value group.

    Blender's ``BKE_mesh_uv_vert_map_create(..., use_winding=true)``
    (mesh_mapping.cc), called by ``subdiv_converter_mesh.cc precalc_uv_layer``:
    per vertex, the remaining corner of highest index leads a group, and every
    remaining corner whose float32 UV lies within ``limit`` of the lead's on
    both axes, in a face of the same UV winding, joins it (not transitively).
    One round per group a vertex has (a loop over value counts, not corners).
    """
    cv = topology.corner_verts
    n = len(cv)
    uv32 = np.asarray(uv, dtype=np.float32).reshape(n, 2)
    prv = topology.prev_corners()
    # cross_poly_v2 (math_geom.cc), the trapezium rule; > 0 is Blender's winding flag
    terms = (uv32[:, 0] - uv32[prv, 0]) * (uv32[:, 1] + uv32[prv, 1])
    cross = np.add.reduceat(terms, topology.face_offsets[:-1]) if n else terms
    winding = (cross > 0)[topology.corner_faces]
    group = np.full(n, -1, dtype=INDEX)
    remaining = np.lexsort((-np.arange(n), cv)).astype(INDEX)   # by vertex, then newest first
    limit32 = np.float32(limit)
    while len(remaining):
        v = cv[remaining]
        first = np.ones(len(v), bool)
        first[1:] = v[1:] != v[:-1]
        lead = remaining[first][np.cumsum(first) - 1]
        same = (np.abs(uv32[remaining] - uv32[lead]) < limit32).all(axis=1)
        same &= winding[remaining] == winding[lead]
        same |= first           # a lead is in its own group (even a NaN one): each round ends some
        group[remaining[same]] = lead[same]
        remaining = remaining[~same]
    return group


class FVarMesh:
    """The FVar mesh of one level: its topology (points = FVar values) and
    where each value and FVar edge sits on the vertex mesh."""

    def __init__(self, topology, vertex_of_value, edge_of_edge):
        self.topology = topology
        self.vertex_of_value = vertex_of_value
        self.edge_of_edge = edge_of_edge

    @classmethod
    def from_groups(cls, mesh_topology, group):
        """Values = the fans of each group around its vertex (docs/uv-smoothing.md).

        Also returns (lead corner of each value's group, nonmanifold (V,)): a
        group with more than one fan is OpenSubdiv's "disjoint" span."""
        t = mesh_topology
        n = t.n_corners
        corners = np.arange(n, dtype=INDEX)
        prv, nxt = t.prev_corners(), t.next_corners()
        rotate = t.rotate_corners()
        r = np.maximum(rotate, 0)
        joined = (rotate >= 0) & (group[r] == group) & (group[nxt[r]] == group[prv])
        link = np.where(joined, r, corners)
        # chains end at a fixed point of ``link``; cycles take their smallest corner
        label, jump = corners.copy(), link.copy()
        fan = int(t.vertex_face_count.max()) if n else 1
        for _ in range(int(np.ceil(np.log2(max(fan, 2)))) + 1):
            label = np.minimum(label, label[jump])
            jump = jump[jump]
        sector = np.where(link[jump] == jump, jump, label)
        leads, value = np.unique(sector, return_inverse=True)
        value = value.reshape(-1).astype(INDEX)
        value_group = group[leads]
        _, group_index, fans = np.unique(value_group, return_inverse=True,
                                         return_counts=True)
        nonmanifold = fans[group_index.reshape(-1)] > 1
        return cls.from_corner_values(t, value, len(leads)), value_group, nonmanifold

    @classmethod
    def from_corner_values(cls, mesh_topology, value, n_values):
        """FVar edges: edge e keeps index e for its first corner; its second
        corner shares it when the values agree at both ends, else gets a new one."""
        t = mesh_topology
        nxt = t.next_corners()
        c0, c1 = t.edge_corners[:, 0], t.edge_corners[:, 1]
        has = c1 >= 0
        b = np.maximum(c1, 0)
        split = has & ~((value[c0] == value[nxt[b]]) & (value[nxt[c0]] == value[b]))
        extra = np.flatnonzero(split)
        corner_edges = np.empty(t.n_corners, dtype=INDEX)
        corner_edges[c0] = np.arange(t.n_edges, dtype=INDEX)
        corner_edges[c1[has]] = np.arange(t.n_edges, dtype=INDEX)[has]
        corner_edges[c1[extra]] = t.n_edges + np.arange(len(extra), dtype=INDEX)
        edges = np.concatenate([np.stack([value[c0], value[nxt[c0]]], axis=1),
                                np.stack([value[c1[extra]], value[nxt[c1[extra]]]], axis=1)])
        topology = Topology(n_values, t.face_offsets, value, edges.astype(INDEX),
                            corner_edges, check=False)
        edge_of_edge = np.concatenate([np.arange(t.n_edges, dtype=INDEX), extra])
        vertex_of_value = np.empty(n_values, dtype=INDEX)
        vertex_of_value[value] = t.corner_verts
        return cls(topology, vertex_of_value, edge_of_edge)

    def child(self, fvar_topology, mesh_topology):
        """The FVar mesh one level down: corners align with the mesh's."""
        vertex_of_value = np.empty(fvar_topology.n_vertices, dtype=INDEX)
        vertex_of_value[fvar_topology.corner_verts] = mesh_topology.corner_verts
        edge_of_edge = np.empty(fvar_topology.n_edges, dtype=INDEX)
        edge_of_edge[fvar_topology.corner_edges] = mesh_topology.corner_edges
        return FVarMesh(fvar_topology, vertex_of_value, edge_of_edge)

    def boundary_values(self):
        """(V,) bool: values on an FVar boundary edge (a seam or a mesh boundary)."""
        t = self.topology
        on = np.zeros(t.n_vertices, bool)
        on[t.edges[t.boundary_edges].reshape(-1)] = True
        return on

    def sharpness(self, mesh_edge_s, mesh_vertex_s, extra_vertex_s):
        """FVar effective sharpness from the mesh's (boundary rules included):
        FVar boundary edges are infinitely sharp; the mode adds vertex sharpness."""
        t = self.topology
        edge_s = np.where(t.boundary_edges, sh.INFINITE, mesh_edge_s[self.edge_of_edge])
        vertex_s = np.maximum(mesh_vertex_s[self.vertex_of_value], extra_vertex_s)
        return edge_s, vertex_s


# -------------------------------------------------------------- mode rules
def mode_sharpness(mode, fvar, mesh_topology, value_group, nonmanifold, edge_s, vertex_s,
                   mesh_edge_s):
    """(V,) vertex sharpness each mode adds to the base FVar values.

    ``edge_s``/``vertex_s`` are the base FVar mesh's effective sharpness before
    the mode, ``mesh_edge_s`` the vertex mesh's.  Pins are infinite and stay so at every level; the dependent
    sharpness of CORNERS_PLUS1/PLUS2 is finite and decays like any other.
    Each rule cites fvarLevel.cpp ``completeTopologyFromFaceValues``
    (OpenSubdiv 3.6) or ``gatherValueSpans``.
    """
    t = fvar.topology
    n_values = t.n_vertices
    vertex = fvar.vertex_of_value
    faces = np.bincount(t.corner_verts, minlength=n_values)      # span size
    groups_at = np.bincount(mesh_topology.corner_verts[np.unique(value_group)],
                            minlength=mesh_topology.n_vertices)[vertex]
    pin = nonmanifold.copy()                # gatherValueSpans: a disjoint span is a corner
    if mode != "smooth_all":
        pin |= faces == 1                   # "(vSpan._size == 1) && fvarCornersAreSharp"
    extra = np.zeros(n_values)
    if mode in (_PLUS1, _PLUS2):
        interior = ~t.boundary_edges
        ends = t.edges[interior & (edge_s >= sh.INFINITE)].reshape(-1)
        disjoint = nonmanifold.copy()       # gatherValueSpans: an inf-sharp edge in the span
        disjoint[ends] = True
        two = groups_at == 2
        pin |= groups_at > 2                # "_hasDependentSharpness && (vValues.size() > 2)"
        pin |= two & _any_at_vertex(disjoint, vertex)   # "vValueSpans[0/1]._disjoint"
        if mode == _PLUS2:
            pin |= two & _any_at_vertex(faces == 1, vertex)   # "sharpenBothIfOneCorner"
            interior_vertex = mesh_topology.vertex_edge_count[vertex] == \
                mesh_topology.vertex_face_count[vertex]
            on_seam = fvar.boundary_values()
            pin |= (groups_at == 1) & interior_vertex & on_seam   # "sharpenDarts"
        extra = _dependent_sharpness(t, two & ~pin & (vertex_s <= 0), edge_s, vertex,
                                     _last_semi_level(mesh_topology, mesh_edge_s)[vertex])
    extra[pin] = sh.INFINITE
    return extra


def _any_at_vertex(flags, vertex):
    """(V,) whether any value of the same mesh vertex has ``flags``."""
    hit = np.zeros(int(vertex.max()) + 1 if len(vertex) else 0, bool)
    hit[vertex[flags]] = True
    return hit[vertex]


def _last_semi_level(topology, edge_s):
    """(N,) the last level at which an edge of each vertex is still semi-sharp
    after the step (ceil(s) - 2 for 0 < s < infinity), -1 where none is."""
    semi = (edge_s > 0) & (edge_s < sh.INFINITE)
    out = np.full(topology.n_vertices, -1.0)
    np.maximum.at(out, topology.edges[semi].reshape(-1), np.repeat(np.ceil(edge_s[semi]) - 2, 2))
    return out


def _dependent_sharpness(t, candidate, edge_s, vertex, vertex_semi_until):
    """fvarLevel.cpp "hasDependentValuesToSharpen": at a vertex with two values,
    one of whose spans holds semi-sharp edges and the other none, the other is
    sharpened with it and takes its fractional weight when it smooths
    (primvarRefiner.h: "use the fractional weight from that other sibling").

    Expressed as vertex sharpness L + w on the value without semi-sharp edges:
    it is a corner until level L, where its partner's last semi-sharp edges
    (those with ceil(s) - 1 = L) end, and blends with their mean sharpness
    w = mean(s - L) there, as ``sharpness.fractional_weights`` would.  When
    another edge of the vertex (a semi-sharp seam) is still semi-sharp after
    level L, fvarRefinement.cpp ``reclassifySemisharpValues`` only clears the
    dependency at L and the value stays a corner there, then turns crease
    with weight 0: vertex sharpness L + 1 (a blend of weight 1 at L).
    """
    n = t.n_vertices
    semi = ~t.boundary_edges & (edge_s > 0) & (edge_s < sh.INFINITE)
    ends, s = t.edges[semi].reshape(-1), np.repeat(edge_s[semi], 2)
    top = np.zeros(n)
    np.maximum.at(top, ends, s)
    last = np.ceil(top) - 1.0                                     # L of each value
    final = np.ceil(s) - 1.0 == last[ends]
    total = np.bincount(ends[final], s[final] - last[ends[final]], minlength=n)
    count = np.bincount(ends[final], minlength=n)
    weight = np.minimum(np.divide(total, count, out=np.zeros(n), where=count > 0), 1.0)
    weight = np.where(vertex_semi_until >= last, 1.0, weight)
    equivalent = np.where(count > 0, last + weight, 0.0)
    # pairs: the two values of a vertex, both candidates
    both = candidate & (np.bincount(vertex[candidate], minlength=int(vertex.max()) + 1
                                    if len(vertex) else 0)[vertex] == 2)
    chosen = np.flatnonzero(both)
    pair = chosen[np.argsort(vertex[chosen], kind="stable")].reshape(-1, 2)
    out = np.zeros(n)
    for mine, other in ((0, 1), (1, 0)):
        dep = (top[pair[:, mine]] == 0) & (top[pair[:, other]] > 0)
        out[pair[dep, mine]] = equivalent[pair[dep, other]]
    return out


# -------------------------------------------------------------- refinement
class FVarRefinement:
    """Cached stencils carrying one UV map's grouping through every level.

    ``levels`` are the vertex levels the refiner passed through (parents, base
    first) and ``final`` the last one; ``scheme.refine_level(topology, edge_s,
    vertex_s, options)`` is the scheme's step on any topology.
    """

    def __init__(self, mesh_topology, group, levels, final, scheme, boundary, options,
                 mode, limit=False):
        self.group = group
        fvar, value_group, nonmanifold = FVarMesh.from_groups(mesh_topology, group)
        self.n_corners = mesh_topology.n_corners
        self.select = Stencil(np.arange(len(value_group), dtype=INDEX), value_group,
                              np.ones(len(value_group)), len(value_group), self.n_corners)
        self.steps = []
        extra = None
        for k, level in enumerate(levels):
            mesh_edge_s, mesh_vertex_s = scheme.level_sharpness(level, boundary)
            if extra is None:
                base_e, base_v = fvar.sharpness(mesh_edge_s, mesh_vertex_s, 0.0)
                extra = mode_sharpness(mode, fvar, mesh_topology, value_group,
                                       nonmanifold, base_e, base_v, mesh_edge_s)
            edge_s, vertex_s = fvar.sharpness(mesh_edge_s, mesh_vertex_s, extra)
            if mode == "preserve_boundaries":   # FVAR_LINEAR_BOUNDARIES: every level
                vertex_s[fvar.boundary_values()] = sh.INFINITE
            split, step = scheme.refine_level(fvar.topology, edge_s, vertex_s, options)
            self.steps.append(step)
            extra = split.inherit_point_values(sh.decrement(extra))
            child_mesh = levels[k + 1].topology if k + 1 < len(levels) else final.topology
            fvar = fvar.child(split.topology, child_mesh)
        self.corner_values = fvar.topology.corner_verts
        self.limit_step = None
        if limit and levels:
            mesh_edge_s, mesh_vertex_s = scheme.level_sharpness(final, boundary)
            edge_s, vertex_s = fvar.sharpness(mesh_edge_s, mesh_vertex_s, extra)
            if mode == "preserve_boundaries":
                vertex_s[fvar.boundary_values()] = sh.INFINITE
            fvar_level = Level(fvar.topology, edge_s, vertex_s, metadata=final.metadata)
            self.limit_step = scheme.limit(fvar_level, "edge_only", options)

    def apply(self, corner_values):
        """(C, k) per-corner data on the base mesh -> (C', k) on the result."""
        values = self.select.apply(np.asarray(corner_values, dtype=REAL))
        for step in self.steps:
            values = step.apply(values)
        if self.limit_step is not None:
            values = self.limit_step.apply(values)
        return values[self.corner_values]


__all__ = ["UV_CONNECT_LIMIT", "uv_groups", "FVarMesh", "FVarRefinement", "mode_sharpness"]
