"""Adaptive refinement and continuous level of detail on the limit surface, crack-free.

``adaptive_subdivide(mesh, scheme, max_level=6, flatness=..., camera=...)``
chooses a level per *patch face* (``LimitEvaluator.patch_mesh``: quads for
Catmull-Clark, triangles for Loop) and tessellates each patch as a regular
grid of 2^level segments per side, every vertex evaluated ON THE LIMIT
SURFACE by the ``LimitEvaluator`` (``evaluate.py``).

Levels
  - ``flatness`` (object units): the deviation ``d``, along the patch normal,
    of the limit surface from the bilinear (quad) / linear (triangle)
    interpolation of the patch's limit corners, at a few limit samples; the tessellation error of a
    smooth patch falls as 4^-level, so level = ceil(log4(d / flatness)).
  - ``camera`` (see ``camera_pixel_size``): the patch's projected size in
    pixels, size / pixel_tolerance -> level = ceil(log2(size / tolerance)):
    continuous level of detail as a function of distance (the lecture's
    "continuous level of detail"); patches wholly outside the view are sized
    ``offscreen_scale`` times smaller.
  - both: the smaller of the two (a flat patch is not refined however large it
    looks; a curved one no further than the pixel tolerance asks); neither:
    ``max_level`` everywhere.
  Levels are counted from the input mesh (as ``subdivide``'s), clamped to
  [patch level, max_level], and balanced so that patches sharing an edge
  differ by at most one level (``balance=True``).

No cracks (the lecture's caveat: "subdividing one half but not the other can
lead to tears where the different resolutions meet")
  - vertices are identified topologically, never by welding: a patch vertex is
    one vertex, a point on patch edge e at dyadic parameter k / 2^m (from
    ``edges[e, 0]``) is one vertex, evaluated once from one side, face-interior
    points belong to their face;
  - each patch edge is tessellated at the finer of its two faces' levels; the
    coarser face's cells along that edge take the fine side's extra points as
    additional corners (transition faces are n-gons: a grid quad or triangle
    with the extra points inserted on its boundary sides), so there are no
    T-junctions. The result is a closed 2-manifold when the input is, with the
    input's Euler characteristic.

Carried data (only when the input has any)
  - every output corner lies in one patch face at a known parameter, every
    output vertex in its owner patch: UV maps and corner data are interpolated
    linearly (bilinear on quads) from the patch's corner values, per corner, so
    UV seams stay seams (Blender's UV Smooth "None": ``metadata["uv_smooth"]``);
    point data (vertex groups: NaN = not a member) likewise from the patch's
    vertex values, with carry.py's rules for NaN, ints and bools;
  - the patch values are the input's (Loop: its triangulation's) or, for a
    Catmull-Clark level-1 patch mesh, the linear level-1 values (the Refiner's
    corner stencil for UVs, carry.py for point data);
  - face data follows the base face, edge data (seams, sharp edges) the patch
    edge (inner grid edges get 0 / False).

Cost (``PatchGrids``)
  - each patch's grid is evaluated in bulk: patches of one kind and level
    share one weight matrix (grid parameters x control points: the B-spline /
    box-spline basis, ghosted boundary patches, Stam's eigenbasis per valence),
    applied to all their control points at once; patches that need local
    refinement take the evaluator's refinement step and recurse on the
    children; only points still pending after MAX_DESCENT steps (at vertices
    that never get a patch) go through ``LimitEvaluator.evaluate``;
  - a tessellator keeps the grids of its last call: a camera move evaluates
    only the patches whose level changed;
  - the output edges are numbered topologically (segments along patch edges,
    then each patch's inner grid edges), without sorting vertex pairs.
"""

from functools import lru_cache

import types

import numpy as np

from .carry import _with_absent, round_half_away
from .errors import BudgetError, OptionError
from .evaluate import (BOUNDARY, EXTRAORDINARY, REGULAR, SCHEMES,  # on the limit evaluator
                       LimitEvaluator)
from .mesh import INDEX, REAL, PolyMesh, take_or_zero
from .refine import Refiner, get_face_budget
from .stam import eigenstructure, stam_weights

MAX_LEVEL = 10
MAX_DESCENT = 4      # local refinement steps in bulk (PatchGrids), then _pending


# ================================================================ templates
@lru_cache(maxsize=64)
def _template(k, level):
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


# ============================================================== tessellator
class AdaptiveTessellator:
    """A limit evaluator for one cage plus what level choices need from it.

    Built once per cage (the live modifier keeps it while the camera moves):
    ``patch_levels(...)`` chooses levels, ``tessellate(levels)`` makes the mesh.
    ``evaluator`` may be any object with the ``LimitEvaluator`` interface
    (``patch_mesh``, ``base_face``, ``evaluate(face_ids, u, v)``); without a
    ``LimitEvaluator``'s cage state every point goes through ``evaluate``.
    """

    def __init__(self, mesh, scheme, *, evaluator=None, **options):
        if scheme not in SCHEMES:
            raise OptionError(f"adaptive subdivision supports {', '.join(SCHEMES)}, "
                              f"not {scheme!r}")
        if not isinstance(mesh, PolyMesh):
            raise OptionError(f"adaptive_subdivide() needs a PolyMesh, got "
                              f"{type(mesh).__name__}")
        self.mesh, self.scheme = mesh, scheme
        if evaluator is None:
            # uv_smooth "none": a level-1 patch mesh (CC n-gons) gets linear UVs
            evaluator = LimitEvaluator(mesh, scheme, **{**options, "uv_smooth": "none"})
        self.evaluator = evaluator
        self.options = options
        self.grids = PatchGrids(evaluator)
        self._grid_cache = {}          # level -> (patches, their grid positions)
        pm = evaluator.patch_mesh
        self.k = 4 if scheme == "catmull_clark" else 3
        sizes = np.diff(pm.face_offsets)
        if len(sizes) and (sizes != self.k).any():
            raise OptionError(f"the evaluator's patch mesh has faces that are not "
                              f"{'quads' if self.k == 4 else 'triangles'}")
        self.patch = pm
        self.base_face = np.asarray(evaluator.base_face, INDEX)
        # Levels are counted from the input: a Catmull-Clark patch mesh that is
        # the first subdivision level is already level 1.
        self.patch_level = int(getattr(evaluator, "patch_level",
                                       self.k == 4 and pm.n_faces != mesh.n_faces))
        self.cv = pm.corner_verts.reshape(-1, self.k)
        self.ce = pm.corner_edges.reshape(-1, self.k)
        self.first = pm.edges[self.ce, 0] == self.cv   # side runs along its edge's direction
        self._samples = None

    @property
    def n_patches(self):
        return self.patch.n_faces

    # ---------------------------------------------------------------- samples
    def samples(self):
        """(F, S, 3) limit samples per patch: the corners first, then a few
        inner parameters (quads: 3x3 grid; triangles: edge midpoints and the three
        inner points of the level-2 grid; all dyadic);
        and the (S, 2) parameters. Cached: they depend on the cage only."""
        if self._samples is None:
            if self.k == 4:
                uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [.5, 0], [1, .5], [.5, 1],
                               [0, .5], [.5, .5]], REAL)
            else:
                uv = np.array([[0, 0], [1, 0], [0, 1], [.5, 0], [.5, .5], [0, .5],
                               [.25, .25], [.5, .25], [.25, .5]], REAL)
            faces = np.arange(self.n_patches, dtype=INDEX)
            self._samples = self.grids.positions(faces, uv, "samples"), uv
        return self._samples

    def flatness_error(self):
        """(F,) max distance, along the patch's normal, of the limit samples from
        the bilinear / linear interpolation of the patch's limit corners (the
        tangential part is parameter distortion, invisible in the shape)."""
        pos, uv = self.samples()
        corners = pos[:, :self.k]
        w = np.stack([_corner_weight(self.k, c, uv[self.k:]) for c in range(self.k)], axis=1)
        if self.k == 4:
            normal = np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1])
        else:
            normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        length = np.linalg.norm(normal, axis=1, keepdims=True)
        normal = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
        deviation = pos[:, self.k:] - np.einsum("sc,fcd->fsd", w, corners)
        along = np.abs(np.einsum("fsd,fd->fs", deviation, normal))
        # degenerate corners (no normal): the whole deviation
        along = np.where(length > 0, along, np.linalg.norm(deviation, axis=2))
        return along.max(axis=1)

    def pixel_size(self, camera):
        """(F,) projected size of each patch in pixels (``camera_pixel_size``)."""
        pos, _uv = self.samples()
        return camera_pixel_size(pos, self.k, camera)

    # ----------------------------------------------------------------- levels
    def patch_levels(self, *, max_level=6, flatness=None, camera=None, pixel_tolerance=1.0,
                     balance=True, offscreen_scale=None):
        """(F,) the target level of each patch face, counted from the input mesh."""
        max_level = _check_level(max_level)
        low = self.patch_level
        if max_level < low:
            raise OptionError(f"max_level must be at least {low} here: the "
                              f"{self.scheme} patches are already level {low}")
        levels = []
        if flatness is not None:
            flatness = float(flatness)
            if not np.isfinite(flatness) or flatness < 0:
                raise OptionError(f"flatness must be 0 or more, got {flatness}")
            error = self.flatness_error()
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = error / flatness if flatness > 0 else np.where(error > 0, np.inf, 0)
            levels.append(low + _log_level(ratio, 4.0))
        if camera is not None:
            tolerance = float(pixel_tolerance)
            if not np.isfinite(tolerance) or tolerance <= 0:
                raise OptionError(f"pixel_tolerance must be positive, got {pixel_tolerance}")
            if offscreen_scale is not None:
                camera = {**camera, "offscreen_scale": offscreen_scale}
            levels.append(low + _log_level(self.pixel_size(camera) / tolerance, 2.0))
        if not levels:
            level = np.full(self.n_patches, max_level, INDEX)
        else:
            level = np.minimum.reduce(levels)
        level = np.clip(level, low, max_level).astype(INDEX)
        if balance:
            level = self.balanced(level)
        return level

    def balanced(self, level):
        """Raise levels until patches sharing an edge differ by at most one."""
        level = np.asarray(level, INDEX).copy()
        ce = self.ce
        while True:
            edge = np.zeros(self.patch.n_edges, INDEX)
            np.maximum.at(edge, ce.ravel(), np.repeat(level, self.k))
            need = edge[ce].max(axis=1) - 1
            raised = np.maximum(level, need)
            if np.array_equal(raised, level):
                return level
            level = raised

    # ------------------------------------------------------------- tessellate
    def predict_faces(self, levels):
        return int((4 ** (np.asarray(levels, INDEX) - self.patch_level)).sum())

    def tessellate(self, levels, *, max_faces=None, limit_normals=False):
        """The crack-free PolyMesh for (F,) target levels (from ``patch_levels``)."""
        levels = self._checked_levels(levels, max_faces)
        local = levels - self.patch_level                     # levels on the patches
        layout = self._layout(local)
        carry = self._carries_data()
        sizes, corner_verts, corner_edges, patch_of_face, rows, ends, corner_uv = self._faces(
            local, layout, params=carry)
        edges = np.empty((layout.n_edges, 2), INDEX)
        edges[:layout.n_segments] = self._segment_edges(layout)
        edges[rows] = ends
        owner, point = self._owners(local, layout)
        used = owner >= 0
        if not used.all():                       # loose patch vertices: dropped
            remap = np.cumsum(used) - 1
            corner_verts, edges = remap[corner_verts], remap[edges]
            owner, point = owner[used], point[used]
        positions, normals = self._vertex_samples(local, owner, point, limit_normals)
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(INDEX)
        base = self.base_face[patch_of_face]
        out = PolyMesh(positions, offsets, corner_verts, edges=edges, corner_edges=corner_edges,
                       metadata={"scheme": self.scheme,
                                 "adaptive_levels": (int(levels.min()), int(levels.max()))
                                 if len(levels) else (0, 0), "uv_smooth": "none"},
                       validate=False)
        out.face_attributes = {name: np.asarray(values)[base]
                               for name, values in self.mesh.face_attributes.items()}
        out.face_attributes["adaptive_level"] = levels[patch_of_face].astype(np.int32)
        if carry:
            self._carry_data(out, np.repeat(patch_of_face, sizes), corner_uv,
                             owner, self._vertex_params(local, owner, point), layout)
        if limit_normals:
            out.point_attributes["limit_normal"] = normals
        return out

    # ------------------------------------------------- UVs, attributes
    def _carries_data(self):
        """True when the patches have UVs, point, corner or edge data to carry."""
        pm = self.patch
        return bool(pm.uv_maps or pm.point_attributes or pm.corner_attributes
                    or pm.edge_attributes)

    def _carry_data(self, out, corner_patch, corner_uv, owner, vertex_uv, layout):
        """UVs and corner data linearly inside each patch from the patch's corner
        values (UV seams stay seams: they are per corner), point data (vertex
        groups) linearly from the patch's vertex values, edge data along the patch
        edges (inner grid edges get 0 / False)."""
        k, pm = self.k, self.patch
        corners = corner_patch[:, None] * k + np.arange(k, dtype=INDEX)   # patch corners
        out.uv_maps = {name: _interpolated(uv, corners, corner_uv, k)
                       for name, uv in self._patch_uv_maps().items()}
        out.corner_attributes = {name: _carried(values, corners, corner_uv, k)
                                 for name, values in pm.corner_attributes.items()}
        out.point_attributes = {name: _carried(values, self.cv[owner], vertex_uv, k)
                                for name, values in pm.point_attributes.items()}
        origin = np.full(layout.n_edges, -1, INDEX)
        origin[:layout.n_segments] = np.repeat(np.arange(pm.n_edges, dtype=INDEX),
                                               layout.seg_count)
        out.edge_attributes = {name: take_or_zero(values, origin)
                               for name, values in pm.edge_attributes.items()}

    def _patch_uv_maps(self):
        """The UV maps on the patch corners, linear: the patch mesh's own when it
        is the (triangulated) input or was refined with uv_smooth "none", else the
        level-1 corner stencil (Catmull-Clark's split, linear)."""
        pm = self.patch
        if self.patch_level == 0 or pm.metadata.get("uv_smooth", "none") == "none":
            return pm.uv_maps
        refiner = Refiner(self.mesh, self.scheme, self.patch_level, uv_smooth="none")
        return {name: refiner.evaluate_corners(uv) for name, uv in refiner.mesh.uv_maps.items()}

    def _vertex_params(self, local, owner, point):
        """(V, 2) each vertex's parameter in its owner patch."""
        uv = np.empty((len(owner), 2))
        uv[:] = _at_level(self.k, local[owner], lambda tp, rows: tp["uv"][point[rows]])
        return uv

    def _checked_levels(self, levels, max_faces):
        levels = np.asarray(levels, INDEX)
        if levels.shape != (self.n_patches,):
            raise OptionError(f"expected {self.n_patches} levels, got {levels.shape}")
        if len(levels) and (levels.min() < self.patch_level or levels.max() > MAX_LEVEL):
            raise OptionError(f"levels must lie in {self.patch_level}..{MAX_LEVEL}")
        budget = get_face_budget() if max_faces is None else int(max_faces)
        predicted = self.predict_faces(levels)
        if predicted > budget:
            raise BudgetError(f"adaptive {self.scheme} would make {predicted:,} faces, "
                              f"over the budget of {budget:,}; lower max_level or raise "
                              f"the pixel tolerance / flatness")
        return levels

    def _layout(self, local):
        """Vertex numbering: patch vertices, then each edge's inner points (at the
        finer side's level ``m_edge``), then each face's interior points."""
        k, pm = self.k, self.patch
        m_edge = np.zeros(pm.n_edges, INDEX)
        np.maximum.at(m_edge, self.ce.ravel(), np.repeat(local, k))
        edge_count = (1 << m_edge) - 1
        edge_off = pm.n_vertices + _starts(edge_count)
        n_side = (1 << local) - 1
        face_count = n_side * n_side if k == 4 else n_side * (n_side - 1) // 2
        first_face = pm.n_vertices + int(edge_count.sum())
        face_off = first_face + _starts(face_count)
        # output edges: each patch edge's segments, then each patch's inner grid edges
        in_face = np.bincount(self.ce.ravel(), minlength=pm.n_edges) > 0
        seg_count = np.where(in_face, 1 << m_edge, 0)
        n_segments = int(seg_count.sum())
        inner_count = _at_level(k, local,
                                lambda tp, rows: np.full(len(rows), len(tp["inner_edges"])))
        return types.SimpleNamespace(m_edge=m_edge, edge_count=edge_count, edge_off=edge_off,
                                     face_off=face_off,
                                     n_total=first_face + int(face_count.sum()),
                                     seg_count=seg_count, seg_off=_starts(seg_count),
                                     n_segments=n_segments,
                                     face_edge_off=n_segments + _starts(inner_count),
                                     n_edges=n_segments + int(inner_count.sum()))

    def _edge_point(self, layout, e, along, tf):
        """Vertex of the point at fine parameter tf (along the side) of edge e."""
        kk = np.where(along, tf, (1 << layout.m_edge[e]) - tf)
        return layout.edge_off[e] + kk - 1

    def _segment_edges(self, layout):
        """(segments, 2) the output edges along the patch edges, in order along each."""
        edges = self.patch.edges
        count = layout.seg_count
        e = np.repeat(np.arange(len(count)), count)
        s = np.arange(count.sum()) - np.repeat(layout.seg_off, count)     # segment along e

        def point(e, i):            # the i-th point of edge e (0 and 2^m: its vertices)
            inner = layout.edge_off[e] + i - 1
            return np.where(i == 0, edges[e, 0], np.where(i == count[e], edges[e, 1], inner))
        return np.stack([point(e, s), point(e, s + 1)], axis=1)

    def _faces(self, local, layout, params=False):
        """Faces (sizes, corner vertices, corner edges, patch of each face), the
        patches' inner grid edges (their rows, (n, 2) ends) and with ``params``
        each corner's parameter in its face's patch (else None): each patch's
        grid cells, a cell side on a patch edge finer than the patch taking the
        fine side's extra points as additional corners."""
        k, cv, ce, first, m_edge = self.k, self.cv, self.ce, self.first, layout.m_edge
        parts, edge_rows, edge_ends, corner_uv = [], [], [], []
        for lv in np.unique(local):
            fs = np.flatnonzero(local == lv)
            tp = _template(k, int(lv))
            # global vertex of every template point of every face at this level
            ids = np.empty((len(fs), len(tp["uv"])), INDEX)
            c = tp["corner"] >= 0
            ids[:, c] = cv[fs][:, tp["corner"][c]]
            on = tp["side"] >= 0
            side = tp["side"][on]
            e = ce[fs][:, side]
            ids[:, on] = self._edge_point(layout, e, first[fs][:, side],
                                          tp["t"][on][None, :] << (m_edge[e] - lv))
            inner = tp["interior"] >= 0
            ids[:, inner] = layout.face_off[fs][:, None] + tp["interior"][inner][None, :]
            inner_edges = layout.face_edge_off[fs][:, None] + np.arange(len(tp["inner_edges"]))
            edge_rows.append(inner_edges.ravel())
            edge_ends.append(ids[:, tp["inner_edges"]].reshape(-1, 2))
            # cells: corner vertices and edges (inner grid edges; fixed on patch sides)
            start = ids[:, tp["start"]]                          # (Fl, cells, k)
            edge = layout.face_edge_off[fs][:, None, None] + tp["cell_edge"]
            r = np.ones(start.shape, INDEX)                      # points per cell side
            cell, s = np.nonzero(tp["on"] >= 0)
            side, t = tp["on"][cell, s], tp["ts"][cell, s]
            e, along = ce[fs][:, side], first[fs][:, side]
            r[:, cell, s] = 1 << (m_edge[e] - lv)
            edge[:, cell, s] = self._segment(layout, e, along, t * r[:, cell, s])
            plain = (r == 1).all(axis=2)                         # no finer neighbour
            parts.append((np.full(int(plain.sum()), k, INDEX), start[plain].ravel(),
                          edge[plain].ravel(), fs[np.nonzero(plain)[0]]))
            cell_uv = tp["uv"][tp["start"]] if params else None  # (cells, k, 2)
            if params:
                corner_uv.append(np.broadcast_to(cell_uv, start.shape + (2,))[plain])
            rows, cells = np.nonzero(~plain)
            if len(rows):
                pick = tp["on"][cells]
                e = np.take_along_axis(ce[fs[rows]], np.maximum(pick, 0), 1)
                along = np.take_along_axis(first[fs[rows]], np.maximum(pick, 0), 1)
                *part, uv = self._transition(layout, start[rows, cells], e, along,
                                             tp["ts"][cells], r[rows, cells], edge[rows, cells],
                                             None if cell_uv is None else cell_uv[cells], pick)
                parts.append((*part, fs[rows]))
                if params:
                    corner_uv.append(uv)
        faces = [np.concatenate(x) for x in zip(*parts)] if parts else [np.zeros(0, INDEX)] * 4
        edges = [np.concatenate(x) for x in (edge_rows, edge_ends)] if edge_rows else \
            [np.zeros(0, INDEX), np.zeros((0, 2), INDEX)]
        uv = None
        if params:
            uv = np.concatenate([x.reshape(-1, 2) for x in corner_uv]) if corner_uv else \
                np.zeros((0, 2))
        return (*faces, *edges, uv)

    def _segment(self, layout, e, along, tf):
        """The output edge from fine parameter tf to tf + 1 (along the side) of edge e."""
        return layout.seg_off[e] + np.where(along, tf, (1 << layout.m_edge[e]) - 1 - tf)

    def _transition(self, layout, start, e, along, ts, r, edge, start_uv=None, side=None):
        """Sizes, corner vertices and corner edges of transition cells (n, k):
        a cell side on a patch side gets the r - 1 finer points of edge e after
        its start, and the side's r segments as edges. With ``start_uv`` (n, k, 2:
        the parameters of the cell corners) and ``side`` (n, k: the patch side of
        each cell side) also each corner's parameter (else None)."""
        count = r.ravel()
        q = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
        rep = np.repeat(np.arange(len(count)), count)
        corners, edges = start.ravel()[rep], edge.ravel()[rep]
        e, along = e.ravel()[rep], along.ravel()[rep]
        tf = (ts * r).ravel()[rep] + q               # fine parameter along the patch side
        extra = q > 0
        corners[extra] = self._edge_point(layout, e[extra], along[extra], tf[extra])
        edges[extra] = self._segment(layout, e[extra], along[extra], tf[extra])
        uv = None
        if start_uv is not None:
            uv = start_uv.reshape(-1, 2)[rep]
            t = tf[extra] / (1 << layout.m_edge[e[extra]])      # along the patch side
            uv[extra] = _side_param(self.k, side.ravel()[rep][extra], t)
        return r.sum(axis=1), corners, edges, uv

    def _owners(self, local, layout):
        """(n_total,) the patch each vertex is evaluated on (-1: a loose patch
        vertex) and its point in that patch's grid template: patch vertices
        from one incident corner, edge points from a side at the edge's level,
        interior points from their face."""
        k, ce, m_edge = self.k, self.ce, layout.m_edge
        owner = np.full(layout.n_total, -1, INDEX)
        point = np.zeros(layout.n_total, INDEX)
        vertex, at = np.unique(self.cv.ravel(), return_index=True)
        owner[vertex] = at // k
        point[vertex] = _at_level(k, local[at // k],
                                  lambda tp, rows: tp["corner_point"][at[rows] % k])
        fine = np.flatnonzero((local[:, None] == m_edge[ce]).ravel())   # sides at the edge level
        edges, at = np.unique(ce.ravel()[fine], return_index=True)
        at = fine[at]
        count = layout.edge_count[edges]
        f, sd = np.repeat(at // k, count), np.repeat(at % k, count)
        e = np.repeat(edges, count)
        kk = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count) + 1
        tf = np.where(self.first[f, sd], kk, (1 << m_edge[e]) - kk)
        rows = layout.edge_off[e] + kk - 1
        owner[rows] = f
        point[rows] = _at_level(k, local[f], lambda tp, pick: tp["side_point"][sd[pick], tf[pick]])
        for lv in np.unique(local):
            tp = _template(k, int(lv))
            fs = np.flatnonzero(local == lv)
            rows = (layout.face_off[fs][:, None] + np.arange(tp["n_interior"])).ravel()
            owner[rows] = np.repeat(fs, tp["n_interior"])
            point[rows] = np.tile(tp["interior_point"], len(fs))
        return owner, point

    def _vertex_samples(self, local, owner, point, limit_normals):
        """Positions (and with ``limit_normals`` the evaluator's normals) of the
        vertices at template points ``point`` of patches ``owner``."""
        if limit_normals:
            uv = self._vertex_params(local, owner, point)
            sample = self.evaluator.evaluate(owner, uv[:, 0], uv[:, 1])
            return np.asarray(sample.positions, REAL), np.asarray(sample.normals, REAL)
        level = local[owner]
        positions = np.empty((len(owner), 3))
        rank = np.zeros(self.n_patches, INDEX)
        owns = np.zeros(self.n_patches, bool)
        owns[owner] = True
        needed = {int(lv): np.flatnonzero(owns & (local == lv)) for lv in np.unique(local[owns])}
        for lv, block in self._patch_grids(needed).items():
            rank[needed[lv]] = np.arange(len(needed[lv]))
            rows = np.flatnonzero(level == lv)
            positions[rows] = block[rank[owner[rows]], point[rows]]
        return positions, None

    def _patch_grids(self, needed):
        """{level: (len(faces), P, 3)} limit positions of the grids of the patches
        ``needed[level]`` (sorted). Grids of the previous call are reused (a camera
        move changes the levels of a few patches only)."""
        grids = {}
        for lv, faces in needed.items():
            uv = _template(self.k, lv)["uv"]
            old_faces, old_grid = self._grid_cache.get(lv, (np.zeros(0, INDEX), None))
            have = np.isin(faces, old_faces)
            grid = np.empty((len(faces), len(uv), 3))
            if have.any():
                grid[have] = old_grid[np.searchsorted(old_faces, faces[have])]
            if not have.all():
                grid[~have] = self.grids.positions(faces[~have], uv, ("level", lv))
            grids[lv] = grid
        self._grid_cache = {lv: (needed[lv], grid) for lv, grid in grids.items()}
        return grids


def adaptive_subdivide(mesh, scheme, *, max_level=6, flatness=None, camera=None,
                       pixel_tolerance=1.0, balance=True, offscreen_scale=None,
                       max_faces=None, limit_normals=False, evaluator=None, **options):
    """Refine ``mesh`` only where needed, on the limit surface, without cracks.

    ``scheme``: "catmull_clark" or "loop". ``flatness``: distance tolerance
    (object units) of the limit surface from each output face; ``camera``: a
    dict (``camera_pixel_size``) for continuous level of detail with
    ``pixel_tolerance`` pixels per output face edge; both: the smaller level;
    neither: ``max_level`` everywhere (the vertices then equal
    ``subdivide(mesh, scheme, max_level, limit=True)``'s). ``options`` go to
    the ``LimitEvaluator`` (boundary, use_creases, scheme options).
    The result's face attribute ``adaptive_level`` is each face's level; UV
    maps, vertex groups and other attributes ride along linearly inside each
    patch (see the module docstring).
    """
    tess = AdaptiveTessellator(mesh, scheme, evaluator=evaluator, **options)
    levels = tess.patch_levels(max_level=max_level, flatness=flatness, camera=camera,
                               pixel_tolerance=pixel_tolerance, balance=balance,
                               offscreen_scale=offscreen_scale)
    return tess.tessellate(levels, max_faces=max_faces, limit_normals=limit_normals)


# ============================================================ bulk evaluation
class PatchGrids:
    """Limit positions of many patches at one shared set of parameters.

    Patches of one kind share one weight matrix (parameters x control points),
    applied to all their control points with one matrix product: the
    evaluator's own formulas (``evaluate.py``, ``stam.py``) -- the regular
    B-spline / box-spline basis, ghosted boundary patches, Stam's
    extraordinary patches. Patches that need local refinement take the
    evaluator's refinement step and recurse on their children (``_refined``),
    at most MAX_DESCENT times (``_pending``). An evaluator without a
    ``LimitEvaluator``'s cage state goes through ``evaluator.evaluate``.
    """

    def __init__(self, evaluator):
        self.evaluator = evaluator
        self.state = getattr(evaluator, "cage_state", None)
        self.rules = getattr(evaluator, "rules", None)
        self.bulk = self.state is not None and self.rules is not None
        self.descend = getattr(evaluator, "descend", None)
        self._weights = {}            # (parameter key, patch kind) -> (P, K)

    def positions(self, faces, uv, key):
        """(len(faces), P, 3) limit positions at parameters ``uv`` (P, 2), the
        same on every patch; ``key`` names ``uv`` for the weight cache."""
        faces = np.asarray(faces, INDEX)
        if not self.bulk:
            return self._evaluate(faces, uv)
        return self._on_state(self.state, faces, uv, key, (faces, uv), 0)

    def _on_state(self, state, faces, uv, key, origin, depth):
        """Positions on the patches ``faces`` of ``state`` (the cage level or a
        local refinement of it, ``depth`` steps down); ``origin``: the cage
        patches and parameters of the same points."""
        out = np.empty((len(faces), len(uv), 3))
        for kind, rows, control in self._groups(state, faces):
            if kind is not None:
                out[rows] = self._weights_for(key, uv, kind) @ control
            elif self.descend is not None and depth < MAX_DESCENT:
                out[rows] = self._refined(state, faces[rows], uv, key,
                                          (origin[0][rows], origin[1]), depth)
            else:
                out[rows] = self._pending(origin[0][rows], origin[1])
        return out

    def _pending(self, faces, uv):
        """Points still in refined patches after MAX_DESCENT steps: at a corner of
        the cage patch (a vertex that never gets a patch) the exact limit
        position from the masks (``subdivide(..., limit=True)``'s), elsewhere
        ``evaluator.evaluate``."""
        out = np.empty((len(faces), len(uv), 3))
        match = (uv[:, None, :] == self.rules.CORNER_PARAMS[None]).all(axis=2)
        at_corner = match.any(axis=1)
        if at_corner.any():
            topology = self.state.level.topology
            corner = topology.face_offsets[faces][:, None] + np.argmax(match[at_corner], axis=1)
            limit = self.state.limit_positions(self.evaluator.options)
            out[:, at_corner] = limit[topology.corner_verts[corner]]
        if not at_corner.all():
            out[:, ~at_corner] = self._evaluate(faces, uv[~at_corner])
        return out

    def _refined(self, state, faces, uv, key, origin, depth):
        """Patches that need local refinement: the evaluator's own refinement
        step around them, then each child's share of ``uv`` on the child patch."""
        rules = self.rules
        child = rules.which_child(uv)
        kids = np.unique(child)
        first_of = [int(np.flatnonzero(child == b)[0]) for b in kids]
        p = np.tile(uv[first_of], (len(faces), 1))        # one point per (patch, child)
        jac = np.broadcast_to(np.eye(2), (len(p), 2, 2)).copy()
        sub, sub_faces, _p, _jac = self.descend(state, np.repeat(faces, len(kids)), p, jac)
        sub_faces = np.asarray(sub_faces, INDEX).reshape(len(faces), len(kids))
        out = np.empty((len(faces), len(uv), 3))
        for column, b in enumerate(kids):
            cols = np.flatnonzero(child == b)
            t = uv[cols] @ rules.CHILD_M[b].T + rules.CHILD_O[b]
            out[:, cols] = self._on_state(sub, sub_faces[:, column], t, (key, int(b)),
                                          (origin[0], origin[1][cols]), depth + 1)
        return out

    def _evaluate(self, faces, uv):
        sample = self.evaluator.evaluate(np.repeat(faces, len(uv)), np.tile(uv[:, 0], len(faces)),
                                         np.tile(uv[:, 1], len(faces)))
        return np.asarray(sample.positions, REAL).reshape(len(faces), len(uv), 3)

    def _groups(self, state, faces):
        """(kind, rows of ``faces``, control points) per patch kind; kind None:
        patches that need local refinement."""
        rules = self.rules
        kind = state.kind[faces]
        rows = np.flatnonzero(kind == REGULAR)
        if len(rows):
            yield ("regular",), rows, state.control(faces[rows], 0, rules.regular, rules)
        boundary = np.flatnonzero(kind == BOUNDARY)
        corner = state.boundary_corner[faces[boundary]]
        for r in np.unique(corner):
            rows = boundary[corner == r]
            yield ("boundary", int(r)), rows, rules.boundary_control(
                state.level.topology, state.positions, faces[rows], r, state.sharp_e)
        odd = np.flatnonzero(kind == EXTRAORDINARY)
        valence = state.valence[faces[odd]]
        for n in np.unique(valence):
            rows = odd[valence == n]
            corner = state.ev_corner[faces[rows]]
            control = state.control(faces[rows], corner, n, rules)   # seen from the corner
            for r in np.unique(corner):
                yield ("stam", int(n), int(r)), rows[corner == r], control[corner == r]
        rest = np.flatnonzero(~np.isin(kind, (REGULAR, BOUNDARY, EXTRAORDINARY)))
        if len(rest):
            yield None, rest, None

    def _weights_for(self, key, uv, kind):
        if (key, kind) not in self._weights:
            rules, options = self.rules, self.evaluator.options
            if kind[0] == "regular":
                weights = rules.basis(uv, options)[0]
            elif kind[0] == "boundary":
                r = kind[1]
                weights = rules.basis(uv @ rules.ROT_M[r].T + rules.ROT_O[r], options)[0]
            else:
                weights = self._stam_weights(uv, *kind[1:])
            self._weights[key, kind] = weights
        return self._weights[key, kind]

    def _stam_weights(self, uv, n, r):
        """(P, K) weights on the 2N + 8 / N + 6 control points seen from the
        extraordinary corner r (Stam's evaluation: stam.stam_weights)."""
        rules, options = self.rules, self.evaluator.options
        eig = eigenstructure(self.evaluator.scheme_name, n, options)
        q = uv @ rules.ROT_M[r].T + rules.ROT_O[r]
        return stam_weights(rules, eig, q, options)[0]


# ==================================================================== camera
def camera_pixel_size(points, k, camera):
    """(F,) projected size in pixels of patches given their limit samples
    (F, S, 3), the first k being the corners.

    ``camera`` is a dict:
      - ``matrix``: (4, 4) from the mesh's coordinates to the camera's (Blender
        convention: the camera looks down -Z, +Y up), i.e. world-to-camera @
        object-to-world; or only ``position`` (mesh coordinates): then the
        size is the patch's extent over its distance, without a view frustum;
      - ``resolution``: (width, height) in pixels;
      - ``type``: "PERSP" (default) with ``focal_px``, or ``lens`` (mm) and
        ``sensor_width`` (mm, default 36, fitted to the larger dimension), or
        ``fov`` (radians, of the larger dimension); or "ORTHO" with
        ``ortho_scale`` (the larger dimension's extent in units);
      - ``near`` (default 1e-3) and ``offscreen_scale`` (default 0.25: a patch
        wholly outside the view is sized as if this many times smaller).

    In front of the camera the size is the largest distance between the
    projected corners; a patch crossing the near plane uses its extent over
    the near distance (conservative).
    """
    points = np.asarray(points, REAL)
    width, height = (float(x) for x in camera.get("resolution", (1920, 1080)))
    big = max(width, height)
    ortho = str(camera.get("type", "PERSP")).upper().startswith("ORTHO")
    if ortho:
        focal = big / float(camera.get("ortho_scale", 1.0))
    elif "focal_px" in camera:
        focal = float(camera["focal_px"])
    elif "fov" in camera:
        focal = 0.5 * big / np.tan(0.5 * float(camera["fov"]))
    else:
        focal = float(camera.get("lens", 50.0)) / float(camera.get("sensor_width", 36.0)) * big
    near = float(camera.get("near", 1e-3))
    offscreen = float(camera.get("offscreen_scale", 0.25))
    corners = points[:, :k]
    pairs = [(a, b) for a in range(k) for b in range(a + 1, k)]
    extent = np.max([np.linalg.norm(corners[:, a] - corners[:, b], axis=1)
                     for a, b in pairs], axis=0)
    if "matrix" not in camera:
        position = np.asarray(camera["position"], REAL)
        distance = np.linalg.norm(points - position, axis=2).min(axis=1)
        return extent * focal / (1.0 if ortho else np.maximum(distance, near))
    matrix = np.asarray(camera["matrix"], REAL)
    p = points @ matrix[:3, :3].T + matrix[:3, 3]
    depth = -p[..., 2]
    if ortho:
        x, y = p[..., 0] * focal, p[..., 1] * focal
        in_front = np.ones(len(p), bool)
    else:
        safe = np.maximum(depth, near)
        x, y = p[..., 0] * focal / safe, p[..., 1] * focal / safe
        in_front = (depth > near).all(axis=1)
    xy = np.stack([x, y], axis=2)
    projected = np.max([np.linalg.norm(xy[:, a] - xy[:, b], axis=1) for a, b in pairs],
                       axis=0)
    size = np.where(in_front, projected, extent * focal / near)
    # outside the view: every sample beyond one side of the frustum
    hx, hy = 0.5 * width, 0.5 * height
    outside = ((x < -hx).all(axis=1) | (x > hx).all(axis=1) | (y < -hy).all(axis=1)
               | (y > hy).all(axis=1) | (depth <= near).all(axis=1))
    return np.where(outside, size * offscreen, size)


# ================================================================== helpers
def _log_level(ratio, base):
    """ceil(log_base(ratio)), 0 where ratio <= 1, large where infinite."""
    ratio = np.asarray(ratio, REAL)
    with np.errstate(divide="ignore", invalid="ignore"):
        level = np.ceil(np.log(np.maximum(ratio, 1.0)) / np.log(base) - 1e-9)
    level = np.where(np.isfinite(level), level, MAX_LEVEL)
    return np.clip(level, 0, MAX_LEVEL).astype(INDEX)


def _starts(counts):
    """Exclusive prefix sums: where each block of ``counts`` starts."""
    return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(INDEX)


def _at_level(k, levels, values):
    """``values(template, rows)`` for the rows at each level of ``levels``, in row order."""
    out = np.zeros(0, INDEX)
    for lv in np.unique(levels):
        rows = np.flatnonzero(levels == lv)
        got = values(_template(k, int(lv)), rows)
        if len(out) != len(levels):
            out = np.empty((len(levels),) + got.shape[1:], got.dtype)
        out[rows] = got
    return out


CORNER_PARAMS = {4: np.array([[0, 0], [1, 0], [1, 1], [0, 1]], REAL),
                 3: np.array([[0, 0], [1, 0], [0, 1]], REAL)}


def _side_param(k, side, t):
    """(n, 2) the parameter at t in [0, 1] along patch side ``side`` (from its corner)."""
    corner = CORNER_PARAMS[k]
    return corner[side] + t[:, None] * (corner[(side + 1) % k] - corner[side])


def _corner_weight(k, c, uv):
    """(n,) the bilinear (quad) / linear (triangle) weight of patch corner c at ``uv``."""
    u, v = uv[:, 0], uv[:, 1]
    if k == 3:
        return (1 - u - v) if c == 0 else (u if c == 1 else v)
    return (u if c in (1, 2) else 1 - u) * (v if c in (2, 3) else 1 - v)


def _interpolated(values, sources, uv, k):
    """Linear interpolation inside patches: sum over corners c of the weight at
    ``uv`` times ``values[sources[:, c]]`` (sources: (n, k) rows of values)."""
    values = np.asarray(values, REAL)
    out = np.zeros((len(sources),) + values.shape[1:])
    for c in range(k):
        weight = _corner_weight(k, c, uv).reshape((-1,) + (1,) * (values.ndim - 1))
        out += weight * values[sources[:, c]]
    return out


def _carried(values, sources, uv, k):
    """Point or corner data linearly inside patches, as ``carry.py`` carries it
    for Simple / Catmull-Clark: floats linear (NaN, a vertex group's "not a
    member", as carry's ``_with_absent``: a member where the weight is not 0 or
    where the point is a patch corner that is a member), ints rounded half away
    from zero, bools True where a source with weight > 0 is; anything else
    from the nearest patch corner."""
    values = np.asarray(values)
    apply = lambda v: _interpolated(v, sources, uv, k)     # noqa: E731
    if np.issubdtype(values.dtype, np.floating):
        if np.isnan(values).any():
            return _with_absent(values, apply, lambda: _at_corners(sources, uv, k))
        return apply(values).astype(values.dtype)
    if values.dtype == np.bool_:
        return apply(values) > 0
    if np.issubdtype(values.dtype, np.integer):
        info = np.iinfo(values.dtype)
        rounded = round_half_away(apply(values))
        return np.clip(rounded, info.min, info.max).astype(values.dtype)
    nearest = np.argmax(np.stack([_corner_weight(k, c, uv) for c in range(k)], axis=1), axis=1)
    return values[sources[np.arange(len(sources)), nearest]]


def _at_corners(sources, uv, k):
    """(rows, source rows) of the points that sit exactly on a patch corner."""
    rows, parents = [], []
    for c in range(k):
        at = np.flatnonzero(_corner_weight(k, c, uv) == 1.0)
        rows.append(at)
        parents.append(sources[at, c])
    return np.concatenate(rows), np.concatenate(parents)


def _check_level(level):
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)):
        raise OptionError(f"max_level must be a whole number, got {level!r}")
    if not 0 <= level <= MAX_LEVEL:
        raise OptionError(f"max_level must be in 0..{MAX_LEVEL}, got {level}")
    return int(level)


__all__ = ["adaptive_subdivide", "AdaptiveTessellator", "camera_pixel_size", "SCHEMES"]
