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
"""

from functools import lru_cache

import types

import numpy as np

from .errors import BudgetError, OptionError
from .mesh import INDEX, REAL, PolyMesh
from .refine import Refiner

SCHEMES = ("catmull_clark", "loop")
MAX_LEVEL = 10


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
    return {"uv": np.stack([i, j], axis=1) / n, "corner": corner, "side": side, "t": t,
            "interior": interior, "n_interior": int(free.sum()), "start": start,
            "on": np.asarray(on, INDEX), "ts": np.asarray(ts, INDEX), "n": n}


def _corner_uv(k):
    return (np.array([[0, 0], [1, 0], [1, 1], [0, 1]], REAL) if k == 4
            else np.array([[0, 0], [1, 0], [0, 1]], REAL))


def _side_uv(k, side, t):
    """(u, v) of side parameter t in [0, 1] on each side (from its first corner)."""
    t = np.asarray(t, REAL)
    if k == 4:
        u = np.choose(side, [t, np.ones_like(t), 1 - t, np.zeros_like(t)])
        v = np.choose(side, [np.zeros_like(t), t, np.ones_like(t), 1 - t])
    else:
        u = np.choose(side, [t, 1 - t, np.zeros_like(t)])
        v = np.choose(side, [np.zeros_like(t), t, 1 - t])
    return u, v


# ============================================================== tessellator
class AdaptiveTessellator:
    """A limit evaluator for one cage plus what level choices need from it.

    Built once per cage (the live modifier keeps it while the camera moves):
    ``patch_levels(...)`` chooses levels, ``tessellate(levels)`` makes the mesh.
    ``evaluator`` may be any object with the ``LimitEvaluator`` interface
    (``patch_mesh``, ``base_face``, ``evaluate(face_ids, u, v)``).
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
            try:
                from .evaluate import LimitEvaluator
            except ImportError as err:       # pragma: no cover - evaluate.py is part of the core
                raise OptionError("adaptive subdivision needs schemes.evaluate") from err
            evaluator = LimitEvaluator(mesh, scheme, **options)
        self.evaluator = evaluator
        self.options = options
        self._fallback = None
        in_scope = getattr(evaluator, "in_scope", None)
        pm = evaluator.patch_mesh
        self.in_scope = (np.ones(pm.n_faces, bool) if in_scope is None
                         else np.asarray(in_scope, bool))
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

    def evaluate(self, faces, u, v, depth):
        """Limit samples: the exact evaluator on its patches (``in_scope``), the
        dyadic grid of a uniform ``Refiner`` at ``depth`` on the others."""
        faces, u, v = np.asarray(faces, INDEX), np.asarray(u, REAL), np.asarray(v, REAL)
        inside = self.in_scope[faces]
        if inside.all():
            return self.evaluator.evaluate(faces, u, v)
        if self._fallback is None or self._fallback.depth < depth:
            self._fallback = DyadicLimit(self.patch, self.scheme, max(depth, 2), **self.options)
        out = types.SimpleNamespace(positions=np.empty((len(faces), 3)),
                                    normals=np.zeros((len(faces), 3)))
        for mask, source in ((inside, self.evaluator), (~inside, self._fallback)):
            if mask.any():
                got = source.evaluate(faces[mask], u[mask], v[mask])
                out.positions[mask] = got.positions
                out.normals[mask] = got.normals
        return out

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
            f = self.n_patches
            faces = np.repeat(np.arange(f, dtype=INDEX), len(uv))
            u, v = np.tile(uv[:, 0], f), np.tile(uv[:, 1], f)
            pos = self.evaluate(faces, u, v, depth=2).positions
            self._samples = pos.reshape(f, len(uv), 3), uv
        return self._samples

    def flatness_error(self):
        """(F,) max distance, along the patch's normal, of the limit samples from
        the bilinear / linear interpolation of the patch's limit corners (the
        tangential part is parameter distortion, invisible in the shape)."""
        pos, uv = self.samples()
        corners = pos[:, :self.k]
        u, v = uv[self.k:, 0], uv[self.k:, 1]
        if self.k == 4:
            w = np.stack([(1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v], axis=1)
            normal = np.cross(corners[:, 2] - corners[:, 0], corners[:, 3] - corners[:, 1])
        else:
            w = np.stack([1 - u - v, u, v], axis=1)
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
        from .refine import get_face_budget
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
        k, pm, cv, ce, first = self.k, self.patch, self.cv, self.ce, self.first
        local = levels - self.patch_level                     # levels on the patches
        n_p = pm.n_vertices
        m_edge = np.zeros(pm.n_edges, INDEX)                  # edge level: the finer side
        np.maximum.at(m_edge, ce.ravel(), np.repeat(local, k))
        edge_count = (1 << m_edge) - 1
        edge_off = n_p + np.concatenate([[0], np.cumsum(edge_count)[:-1]]).astype(INDEX)
        n_side = (1 << local) - 1
        face_count = n_side * n_side if k == 4 else n_side * (n_side - 1) // 2
        face_off = int(edge_off[-1] + edge_count[-1]) if pm.n_edges else n_p
        face_off = face_off + np.concatenate([[0], np.cumsum(face_count)[:-1]]).astype(INDEX)
        n_total = int(face_off[-1] + face_count[-1]) if len(face_count) else n_p

        def edge_point(e, along, tf):
            """Vertex of the point at fine parameter tf (along the side) of edge e."""
            m = m_edge[e]
            kk = np.where(along, tf, (1 << m) - tf)
            return edge_off[e] + kk - 1

        sizes, corners, origin = [], [], []
        for lv in np.unique(local):
            fs = np.flatnonzero(local == lv)
            tp = _template(k, int(lv))
            # global vertex of every template point of every face at this level
            ids = np.empty((len(fs), len(tp["uv"])), INDEX)
            c = tp["corner"] >= 0
            ids[:, c] = cv[fs][:, tp["corner"][c]]
            s = tp["side"] >= 0
            side = tp["side"][s]
            e = ce[fs][:, side]
            r = 1 << (m_edge[e] - lv)
            ids[:, s] = edge_point(e, first[fs][:, side], tp["t"][s][None, :] * r)
            inner = tp["interior"] >= 0
            ids[:, inner] = face_off[fs][:, None] + tp["interior"][inner][None, :]
            # cell sides, expanded with the finer edge's extra points
            n_cells = len(tp["start"])
            start = ids[:, tp["start"]]                          # (Fl, cells, k)
            on = np.broadcast_to(tp["on"], start.shape)
            on_side = on >= 0
            side_index = np.maximum(on, 0)
            e = np.take_along_axis(np.broadcast_to(ce[fs][:, None, :], start.shape),
                                   side_index, 2)
            along = np.take_along_axis(np.broadcast_to(first[fs][:, None, :], start.shape),
                                       side_index, 2)
            r = np.where(on_side, 1 << (m_edge[e] - lv), 1)
            count = r.ravel()
            flat_start = start.ravel()
            q = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
            out = np.repeat(flat_start, count)
            extra = q > 0
            if extra.any():
                ts = np.broadcast_to(tp["ts"], start.shape).ravel()
                tf = np.repeat(ts * count, count)[extra] + q[extra]
                out[extra] = edge_point(np.repeat(e.ravel(), count)[extra],
                                        np.repeat(along.ravel(), count)[extra], tf)
            corners.append(out)
            sizes.append(r.sum(axis=2).ravel())
            origin.append(np.repeat(fs, n_cells))
        sizes = np.concatenate(sizes) if sizes else np.zeros(0, INDEX)
        corner_verts = np.concatenate(corners) if corners else np.zeros(0, INDEX)
        patch_of_face = np.concatenate(origin) if origin else np.zeros(0, INDEX)

        # parameters of every vertex: patch vertices from one incident corner,
        # edge points from one incident side, interior points from their face
        face_id = np.empty(n_total, INDEX)
        uv = np.empty((n_total, 2), REAL)
        used = np.zeros(n_total, bool)
        flat_cv = cv.ravel()
        vertex, at = np.unique(flat_cv, return_index=True)
        face_id[vertex], uv[vertex] = at // k, _corner_uv(k)[at % k]
        used[vertex] = True
        edges_with, at = np.unique(ce.ravel(), return_index=True)
        count = edge_count[edges_with]
        e = np.repeat(edges_with, count)
        kk = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count) + 1
        f, sd = np.repeat(at // k, count), np.repeat(at % k, count)
        tf = np.where(first[f, sd], kk, (1 << m_edge[e]) - kk)
        u, v = _side_uv(k, sd, tf / (1 << m_edge[e]))
        rows = edge_off[e] + kk - 1
        face_id[rows], uv[rows, 0], uv[rows, 1], used[rows] = f, u, v, True
        for lv in np.unique(local):
            tp = _template(k, int(lv))
            fs = np.flatnonzero(local == lv)
            inner = tp["interior"] >= 0
            rows = (face_off[fs][:, None] + tp["interior"][inner][None, :]).ravel()
            face_id[rows] = np.repeat(fs, int(inner.sum()))
            uv[rows] = np.tile(tp["uv"][inner], (len(fs), 1))
            used[rows] = True
        if not used.all():                       # loose patch vertices: dropped
            remap = np.cumsum(used) - 1
            corner_verts = remap[corner_verts]
            face_id, uv = face_id[used], uv[used]
        depth = int(local.max()) if len(local) else 0
        sample = self.evaluate(face_id, uv[:, 0], uv[:, 1], depth=depth)
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(INDEX)
        base = self.base_face[patch_of_face]
        out = PolyMesh(np.asarray(sample.positions, REAL), offsets, corner_verts,
                       metadata={"scheme": self.scheme,
                                 "adaptive_levels": (int(levels.min()), int(levels.max()))
                                 if len(levels) else (0, 0)},
                       validate=False)
        out.face_attributes = {name: np.asarray(values)[base]
                               for name, values in self.mesh.face_attributes.items()}
        out.face_attributes["adaptive_level"] = levels[patch_of_face].astype(np.int32)
        if limit_normals:
            out.point_attributes["limit_normal"] = np.asarray(sample.normals, REAL)
        return out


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
    The result's face attribute ``adaptive_level`` is each face's level.
    """
    tess = AdaptiveTessellator(mesh, scheme, evaluator=evaluator, **options)
    levels = tess.patch_levels(max_level=max_level, flatness=flatness, camera=camera,
                               pixel_tolerance=pixel_tolerance, balance=balance,
                               offscreen_scale=offscreen_scale)
    return tess.tessellate(levels, max_faces=max_faces, limit_normals=limit_normals)


# ================================================================ fallback
class DyadicLimit:
    """Limit points at the dyadic parameters k / 2^depth of every patch of
    ``patch_mesh``: a ``Refiner(patch_mesh, scheme, depth, limit=True)`` whose
    grid per patch is tracked through the levels by topology (vertex points
    keep their index, then edge points, then face points: splits.py). The
    fallback for patches the exact evaluator does not cover (boundaries,
    sharp creases, darts, valence 2); it costs a uniform refinement."""

    def __init__(self, patch_mesh, scheme, depth, **options):
        self.k = 4 if scheme == "catmull_clark" else 3
        self.patch_mesh = patch_mesh
        self.depth = depth
        refiner = Refiner(self.patch_mesh, scheme, depth, limit=True, **options)
        self.points = refiner.evaluate(self.patch_mesh.positions)
        cv = self.patch_mesh.corner_verts.reshape(-1, self.k)
        grid = -np.ones((len(cv), 2, 2), INDEX)
        grid[:, 0, 0], grid[:, 1, 0] = cv[:, 0], cv[:, 1]
        if self.k == 4:
            grid[:, 1, 1], grid[:, 0, 1] = cv[:, 2], cv[:, 3]
        else:
            grid[:, 0, 1] = cv[:, 2]
        levels = refiner.parent_levels
        for level in levels:
            grid = self._refine(grid, level.topology)
        self.grid = grid

    def _refine(self, grid, topo):
        f, m = grid.shape[0], grid.shape[1] - 1
        n, e = topo.n_vertices, topo.n_edges
        mesh = types.SimpleNamespace(edges=topo.edges, n_vertices=n)
        lookup = lambda a, b: PolyMesh.edge_index(mesh, np.stack([a, b], -1).reshape(-1, 2)).reshape(a.shape)  # noqa: E731
        out = -np.ones((f, 2 * m + 1, 2 * m + 1), INDEX)
        out[:, ::2, ::2] = grid
        a, b, c = grid[:, :-1, :], grid[:, 1:, :], grid[:, :, 1:]
        ok = (a >= 0) & (b >= 0)
        out[:, 1::2, ::2] = np.where(ok, n + lookup(np.maximum(a, 0), np.maximum(b, 0)), -1)
        a2 = grid[:, :, :-1]
        ok = (a2 >= 0) & (c >= 0)
        out[:, ::2, 1::2] = np.where(ok, n + lookup(np.maximum(a2, 0), np.maximum(c, 0)), -1)
        p, q, r = grid[:, :-1, :-1], grid[:, 1:, :-1], grid[:, :-1, 1:]
        if self.k == 4:
            # the face with the directed edge p -> q (two faces can share two
            # edges at a valence-2 vertex, so edge pairs are ambiguous)
            cv = topo.corner_verts
            nxt = np.roll(np.arange(len(cv)), -1)
            ends = topo.face_offsets[1:] - 1
            nxt[ends] = topo.face_offsets[:-1]
            keys = cv * n + cv[nxt]
            order = np.argsort(keys)
            at = order[np.searchsorted(keys, (p * n + q).ravel(), sorter=order)]
            common = topo.corner_faces[at].reshape(p.shape)
            out[:, 1::2, 1::2] = n + e + common
        else:
            ok = (q >= 0) & (r >= 0)
            out[:, 1::2, 1::2] = np.where(ok, n + lookup(np.maximum(q, 0), np.maximum(r, 0)), -1)
        return out

    def evaluate(self, face_ids, u, v):
        scale = 1 << self.depth
        i, j = np.rint(np.asarray(u) * scale), np.rint(np.asarray(v) * scale)
        if not (np.allclose(i, np.asarray(u) * scale, atol=1e-9)
                and np.allclose(j, np.asarray(v) * scale, atol=1e-9)):
            raise OptionError(f"parameters not dyadic at depth {self.depth}")
        ids = self.grid[np.asarray(face_ids), i.astype(INDEX), j.astype(INDEX)]
        pos = self.points[ids]
        zeros = np.zeros_like(pos)
        return types.SimpleNamespace(positions=pos, du=zeros, dv=zeros, normals=zeros)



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


def _check_level(level):
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)):
        raise OptionError(f"max_level must be a whole number, got {level!r}")
    if not 0 <= level <= MAX_LEVEL:
        raise OptionError(f"max_level must be in 0..{MAX_LEVEL}, got {level}")
    return int(level)


__all__ = ["adaptive_subdivide", "AdaptiveTessellator", "camera_pixel_size", "SCHEMES"]
