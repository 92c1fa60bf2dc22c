"""Adaptive refinement and continuous level of detail on the limit surface, crack-free.

``adaptive_subdivide(mesh, scheme, max_level=6, flatness=..., camera=...)``
chooses a level per *patch face* (``LimitEvaluator.patch_mesh``: quads for
Catmull-Clark, triangles for Loop) and tessellates each patch as a regular
grid of 2^level segments per side, every vertex evaluated on the limit surface
by the ``LimitEvaluator`` (``surface/evaluate.py``).  ``flatness`` is in object
units, ``camera`` a dict (``surface/camera.py``); with both the smaller level
wins, with neither ``max_level`` is used everywhere.  Levels are counted from
the input mesh; patches sharing an edge differ by at most one level, and
transition faces are n-gons, so there are no cracks and no T-junctions.
``AdaptiveTessellator`` keeps the grids of its last call for camera moves.

Source: the lecture's "continuous level of detail"
(../shared/reference/lecture-subdivision-surfaces.txt).
Design notes: docs/adaptive.md.
"""

import types

import numpy as np

from ..core.checks import check_finite_result, index_array, short
from ..core.errors import BudgetError, OptionError
from ..core.mesh import INDEX, REAL, PolyMesh, take_or_zero
from ..refiner.refiner import Refiner
from ..rules.options import (check_bool, check_mesh, check_number, check_uv_smooth,
                             count_text, face_budget)
from .camera import camera_pixel_size, check_camera
from .evaluate import SCHEMES, LimitEvaluator
from .patch_grids import PatchGrids
from .patch_templates import (at_level, carried, corner_weight, interpolated, side_param,
                              starts, template)

MAX_LEVEL = 10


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
        if not isinstance(scheme, str) or scheme not in SCHEMES:
            raise OptionError(f"adaptive subdivision supports {', '.join(SCHEMES)}, "
                              f"not {short(scheme)}")
        check_mesh(mesh, "adaptive_subdivide")
        if "uv_smooth" in options:          # checked, then linear inside the patches
            check_uv_smooth(options["uv_smooth"])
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
        w = np.stack([corner_weight(self.k, c, uv[self.k:]) for c in range(self.k)], axis=1)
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
        balance = check_bool(balance, "balance")
        levels = []
        if flatness is not None:
            flatness = check_number(flatness, "flatness", minimum=0.0)
            error = self.flatness_error()
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = error / flatness if flatness > 0 else np.where(error > 0, np.inf, 0)
            levels.append(low + _log_level(ratio, 4.0))
        if camera is not None:
            tolerance = check_number(pixel_tolerance, "pixel_tolerance", positive=True)
            camera = check_camera(camera)
            if offscreen_scale is not None:
                camera = check_camera({**camera, "offscreen_scale": offscreen_scale})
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
        limit_normals = check_bool(limit_normals, "limit_normals")
        levels = self._checked_levels(levels, max_faces)
        if self.n_patches == 0:      # no faces (loose vertices are dropped): empty
            return self._empty(limit_normals)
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
        check_finite_result(positions, self.mesh.positions)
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

    def _empty(self, limit_normals):
        """The tessellation of a mesh without faces: no faces, no vertices."""
        out = PolyMesh(np.zeros((0, 3)), np.zeros(1, INDEX), np.zeros(0, INDEX),
                       metadata={"scheme": self.scheme, "adaptive_levels": (0, 0),
                                 "uv_smooth": "none"}, validate=False)
        none = np.zeros(0, INDEX)
        out.face_attributes = {name: np.asarray(values)[none]
                               for name, values in self.mesh.face_attributes.items()}
        out.face_attributes["adaptive_level"] = np.zeros(0, np.int32)
        out.uv_maps = {name: np.zeros((0, 2)) for name in self.patch.uv_maps}
        out.point_attributes = {name: np.asarray(values)[none]
                                for name, values in self.patch.point_attributes.items()}
        if limit_normals:
            out.point_attributes["limit_normal"] = np.zeros((0, 3))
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
        out.uv_maps = {name: interpolated(uv, corners, corner_uv, k)
                       for name, uv in self._patch_uv_maps().items()}
        out.corner_attributes = {name: carried(values, corners, corner_uv, k)
                                 for name, values in pm.corner_attributes.items()}
        out.point_attributes = {name: carried(values, self.cv[owner], vertex_uv, k)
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
        uv[:] = at_level(self.k, local[owner], lambda tp, rows: tp["uv"][point[rows]])
        return uv

    def _checked_levels(self, levels, max_faces):
        levels = index_array(levels, "levels")
        if levels.shape != (self.n_patches,):
            raise OptionError(f"expected {self.n_patches} levels, got {levels.shape}")
        if len(levels) and (levels.min() < self.patch_level or levels.max() > MAX_LEVEL):
            raise OptionError(f"levels must lie in {self.patch_level}..{MAX_LEVEL}")
        budget = face_budget(max_faces)
        predicted = self.predict_faces(levels)
        if predicted > budget:
            raise BudgetError(f"adaptive {self.scheme} would make {count_text(predicted)} "
                              f"faces, over the budget of {count_text(budget)}; lower "
                              f"max_level or raise the pixel tolerance / flatness")
        return levels

    def _layout(self, local):
        """Vertex numbering: patch vertices, then each edge's inner points (at the
        finer side's level ``m_edge``), then each face's interior points."""
        k, pm = self.k, self.patch
        m_edge = np.zeros(pm.n_edges, INDEX)
        np.maximum.at(m_edge, self.ce.ravel(), np.repeat(local, k))
        edge_count = (1 << m_edge) - 1
        edge_off = pm.n_vertices + starts(edge_count)
        n_side = (1 << local) - 1
        face_count = n_side * n_side if k == 4 else n_side * (n_side - 1) // 2
        first_face = pm.n_vertices + int(edge_count.sum())
        face_off = first_face + starts(face_count)
        # output edges: each patch edge's segments, then each patch's inner grid edges
        in_face = np.bincount(self.ce.ravel(), minlength=pm.n_edges) > 0
        seg_count = np.where(in_face, 1 << m_edge, 0)
        n_segments = int(seg_count.sum())
        inner_count = at_level(k, local,
                                lambda tp, rows: np.full(len(rows), len(tp["inner_edges"])))
        return types.SimpleNamespace(m_edge=m_edge, edge_count=edge_count, edge_off=edge_off,
                                     face_off=face_off,
                                     n_total=first_face + int(face_count.sum()),
                                     seg_count=seg_count, seg_off=starts(seg_count),
                                     n_segments=n_segments,
                                     face_edge_off=n_segments + starts(inner_count),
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
            tp = template(k, int(lv))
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
            uv[extra] = side_param(self.k, side.ravel()[rep][extra], t)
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
        point[vertex] = at_level(k, local[at // k],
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
        point[rows] = at_level(k, local[f], lambda tp, pick: tp["side_point"][sd[pick], tf[pick]])
        for lv in np.unique(local):
            tp = template(k, int(lv))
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
            uv = template(self.k, lv)["uv"]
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
    patch (docs/adaptive.md).
    """
    tess = AdaptiveTessellator(mesh, scheme, evaluator=evaluator, **options)
    levels = tess.patch_levels(max_level=max_level, flatness=flatness, camera=camera,
                               pixel_tolerance=pixel_tolerance, balance=balance,
                               offscreen_scale=offscreen_scale)
    return tess.tessellate(levels, max_faces=max_faces, limit_normals=limit_normals)


# ================================================================== helpers
def _log_level(ratio, base):
    """ceil(log_base(ratio)), 0 where ratio <= 1, large where infinite."""
    ratio = np.asarray(ratio, REAL)
    with np.errstate(divide="ignore", invalid="ignore"):
        level = np.ceil(np.log(np.maximum(ratio, 1.0)) / np.log(base) - 1e-9)
    level = np.where(np.isfinite(level), level, MAX_LEVEL)
    return np.clip(level, 0, MAX_LEVEL).astype(INDEX)


def _check_level(level):
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)):
        raise OptionError(f"max_level must be a whole number, got {short(level)}")
    if not 0 <= level <= MAX_LEVEL:
        raise OptionError(f"max_level must be in 0..{MAX_LEVEL}, got {level}")
    return int(level)


__all__ = ["adaptive_subdivide", "AdaptiveTessellator", "SCHEMES"]
