"""Ray / subdivision-surface intersection by recursive splitting (the lecture's
"Ray/surface intersection").

A *part* is the control mesh of a piece of the surface: some core faces of a
refined level plus the support rings that fix their limit surface
(``region.split_region``).  The limit surface over the core lies in
``control_bounds(part points, L)`` with ``L`` the scheme's Lebesgue constant
(``bounds.py``), so:

1. every base face is a part, bounded by its support's box (vectorised);
2. parts wait in a priority queue keyed by the ray's entry distance into their
   box (slab test); a part whose box the ray misses, or enters beyond the best
   hit so far, is dropped, so the nearest hit is found first and ends the search;
3. a part whose control points lie within ``tolerance / (1 + L)`` of a plane is
   flat enough: the ray is intersected with its core faces as planar polygons
   (fan triangles, vectorised);
4. otherwise the part is refined one level on its own and its children are
   regrouped by parent face into sub-parts, each again a region with its rings.

What the tolerance means: a flat part's control points lie within
``d = tolerance / (1 + L)`` of a plane, so its control polygon does and its
limit surface lies within ``L * d`` of the same plane; the returned point is
therefore within ``tolerance`` of the limit surface, measured along the flat
piece's normal (along the ray that is ``tolerance / |cos(angle to the normal)|``).
Rays that pass within about ``tolerance`` of the surface (grazing it or a
silhouette) may be reported as hit or miss either way.  Default tolerance:
1e-4 x the mesh's bounding-box diagonal.  A part still not flat at
``max_depth`` refinements is treated as flat (the answer's ``depth`` says so).
"""

import heapq
from dataclasses import dataclass

import numpy as np

from .mesh import INDEX, REAL
from .refine import BOUNDARY_MODES, Refiner, _prepared, get_scheme
from .errors import OptionError
from .region import _prepared_face_origin, cut, grow_rings, support_rings

try:
    from .bounds import control_bounds, lebesgue_constant
    BOUNDS_FALLBACK = False
except ImportError:                     # FALLBACK until schemes/bounds.py exists
    BOUNDS_FALLBACK = True
    # conservative stand-ins: 1 for schemes with positive weights, 2 for the
    # interpolating ones (their Lebesgue constants are below 2)
    _FALLBACK_L = {"butterfly": 2.0, "kobbelt": 2.0, "sqrt3_interpolating": 2.0}

    def lebesgue_constant(scheme, **options):
        return _FALLBACK_L.get(get_scheme(scheme).name, 1.0)

    def control_bounds(points, L):
        points = np.asarray(points, dtype=REAL)
        lo, hi = points.min(axis=0), points.max(axis=0)
        centre, half = (lo + hi) / 2, (hi - lo) / 2
        return centre - L * half, centre + L * half


@dataclass
class RayHit:
    t: float                 # distance from the origin along the unit direction
    point: np.ndarray        # (3,)
    normal: np.ndarray       # (3,) unit normal of the flat piece hit (face winding)
    face: int                # the input mesh's face the hit lies over
    depth: int               # refinements of the part hit (0 = a base face)


class _Part:
    """A piece of the surface: local control mesh, its core faces, its box."""
    __slots__ = ("mesh", "core", "face", "depth", "lo", "hi", "children", "flat")

    def __init__(self, mesh, core, face, depth, lo, hi):
        self.mesh, self.core, self.face, self.depth = mesh, core, face, depth
        self.lo, self.hi = lo, hi
        self.children = None
        self.flat = None


class RayIntersector:
    """Ray casts against the limit surface of ``mesh`` under ``scheme``.

    Parts split for one ray are kept for the next, so many rays share the work
    (``intersect_ray`` builds a fresh one per call)."""

    def __init__(self, mesh, scheme, *, tolerance=None, max_depth=12,
                 boundary="edge_only", **options):
        self.scheme = get_scheme(scheme)
        self.options = self.scheme.check_options(options)
        if boundary not in BOUNDARY_MODES:
            raise OptionError(f"boundary must be one of {BOUNDARY_MODES}, got {boundary!r}")
        self.boundary = boundary
        self.max_depth = int(max_depth)
        source, step = _prepared(self.scheme.prepare(mesh, self.options))
        self.source = source
        self.face_origin = (np.arange(mesh.n_faces, dtype=INDEX) if source is mesh
                            else _prepared_face_origin(mesh, source, step))
        self.rings = support_rings(self.scheme.name)
        self.L = float(lebesgue_constant(self.scheme.name, **options))
        lo, hi = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
        diagonal = float(np.linalg.norm(hi - lo)) or 1.0
        self.tolerance = 1e-4 * diagonal if tolerance is None else float(tolerance)
        if not self.tolerance > 0:
            raise OptionError(f"tolerance must be positive, got {tolerance}")
        self.flatness = self.tolerance / (1.0 + self.L)
        self.base_lo, self.base_hi = self._base_boxes()
        self._roots = {}
        self.parts_visited = 0

    # ------------------------------------------------------------ bounds
    def _base_boxes(self):
        """Per base face the L-expanded box of its support's points (vectorised
        ring growth of per-vertex min/max)."""
        mesh = self.source
        cv, starts = mesh.corner_verts, mesh.face_offsets[:-1]
        cf = mesh.corner_faces()
        flo = np.minimum.reduceat(mesh.positions[cv], starts, axis=0)
        fhi = np.maximum.reduceat(mesh.positions[cv], starts, axis=0)
        for _ in range(self.rings):
            vlo = np.full_like(mesh.positions, np.inf)
            vhi = np.full_like(mesh.positions, -np.inf)
            np.minimum.at(vlo, cv, flo[cf])
            np.maximum.at(vhi, cv, fhi[cf])
            flo = np.minimum.reduceat(vlo[cv], starts, axis=0)
            fhi = np.maximum.reduceat(vhi[cv], starts, axis=0)
        centre, half = (flo + fhi) / 2, (fhi - flo) / 2
        return centre - self.L * half, centre + self.L * half

    # ------------------------------------------------------------- parts
    def _root(self, f):
        part = self._roots.get(f)
        if part is None:
            chosen = np.zeros(self.source.n_faces, dtype=bool)
            chosen[f] = True
            part = self._make_part(self.source, chosen, int(self.face_origin[f]), 0)
            self._roots[f] = part
        return part

    def _make_part(self, mesh, chosen, face, depth):
        keep = grow_rings(mesh, chosen, self.rings)
        local, _, kept = cut(mesh, keep, attributes=False)
        core = np.flatnonzero(chosen[kept])
        lo, hi = control_bounds(local.positions, self.L)
        return _Part(local, core, face, depth, np.asarray(lo), np.asarray(hi))

    def _children(self, part):
        if part.children is None:
            refiner = Refiner(part.mesh, self.scheme.name, 1, boundary=self.boundary,
                              max_faces=None, **self.options)
            child = refiner.result()
            origin = refiner.level.origin("face")
            part.children = []
            for c in part.core.tolist():
                chosen = origin == c
                part.children.append(self._make_part(child, chosen, part.face,
                                                     part.depth + 1))
            part.mesh = None if part.flat is False else part.mesh
        return part.children

    def _is_flat(self, part):
        if part.flat is None:
            points = part.mesh.positions
            centred = points - points.mean(axis=0)
            normal = np.linalg.svd(centred, full_matrices=False)[2][-1]
            part.flat = bool(np.abs(centred @ normal).max() <= self.flatness)
        return part.flat or part.depth >= self.max_depth

    # -------------------------------------------------------------- casting
    def intersect(self, origin, direction):
        """The nearest RayHit of the ray origin + t * direction (t > 0), or None."""
        origin = np.asarray(origin, dtype=REAL).reshape(3)
        direction = np.asarray(direction, dtype=REAL).reshape(3)
        length = float(np.linalg.norm(direction))
        if not length > 0:
            raise OptionError("the ray's direction must not be zero")
        direction = direction / length
        safe = np.where(np.abs(direction) < 1e-300, 1e-300, direction)
        inverse = 1.0 / safe
        entry = _slab(self.base_lo, self.base_hi, origin, inverse)
        heap, count = [], 0
        for f in np.flatnonzero(np.isfinite(entry)).tolist():
            heap.append((float(entry[f]), count, f, None))
            count += 1
        heapq.heapify(heap)
        best = None
        best_t = np.inf
        while heap:
            t_entry, _, f, part = heapq.heappop(heap)
            if t_entry > best_t:
                break
            if part is None:
                part = self._root(f)
            self.parts_visited += 1
            if self._is_flat(part):
                hit = _planar_hit(part, origin, direction)
                if hit is not None and hit[0] < best_t:
                    best_t = hit[0]
                    best = RayHit(hit[0], origin + hit[0] * direction, hit[1], part.face,
                                  part.depth)
                continue
            for sub in self._children(part):
                t_sub = float(_slab(sub.lo[None], sub.hi[None], origin, inverse)[0])
                if t_sub < best_t:
                    heapq.heappush(heap, (t_sub, count, f, sub))
                    count += 1
        return best


def intersect_ray(mesh, scheme, origin, direction, *, tolerance=None, max_depth=12,
                  **options):
    """The first hit of the ray ``origin + t * direction`` (t > 0) with the limit
    surface of ``mesh`` under ``scheme``: a RayHit (t is the distance along the
    unit direction) or None.  ``tolerance`` (default 1e-4 x the bounding-box
    diagonal) bounds the hit point's distance from the limit surface along the
    flat piece's normal (module docstring).  ``options`` are the scheme's
    options and ``boundary``.  For many rays keep one ``RayIntersector``."""
    return RayIntersector(mesh, scheme, tolerance=tolerance, max_depth=max_depth,
                          **options).intersect(origin, direction)


def _slab(lo, hi, origin, inverse):
    """(k,) entry distance of the ray into each box (0 if it starts inside), inf if missed."""
    t1 = (lo - origin) * inverse
    t2 = (hi - origin) * inverse
    near = np.minimum(t1, t2).max(axis=1)
    far = np.maximum(t1, t2).min(axis=1)
    near = np.maximum(near, 0.0)
    return np.where(far >= near, near, np.inf)


def _planar_hit(part, origin, direction):
    """(t, unit normal) of the nearest hit with the part's core faces as fan
    triangles (Moller-Trumbore, vectorised), or None."""
    mesh = part.mesh
    offsets, cv, p = mesh.face_offsets, mesh.corner_verts, mesh.positions
    sizes = offsets[1:] - offsets[:-1]
    core = part.core
    k = sizes[core] - 2
    first = np.repeat(offsets[core], k)
    step = np.arange(int(k.sum())) - np.repeat(np.cumsum(k) - k, k)
    a, b, c = p[cv[first]], p[cv[first + step + 1]], p[cv[first + step + 2]]
    e1, e2 = b - a, c - a
    q = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, q)
    scale = np.einsum("ij,ij->i", e1, e1) + np.einsum("ij,ij->i", e2, e2)
    ok = np.abs(det) > 1e-14 * scale
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
    s = origin - a
    u = np.einsum("ij,ij->i", s, q) * inv
    r = np.cross(s, e1)
    v = (r @ direction) * inv
    t = np.einsum("ij,ij->i", e2, r) * inv
    eps = 1e-9
    inside = ok & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps) & (t > 0)
    if not inside.any():
        return None
    i = int(np.flatnonzero(inside)[np.argmin(t[inside])])
    normal = np.cross(e1[i], e2[i])
    return float(t[i]), normal / np.linalg.norm(normal)


__all__ = ["intersect_ray", "RayIntersector", "RayHit", "BOUNDS_FALLBACK"]
