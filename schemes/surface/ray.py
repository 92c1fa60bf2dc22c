"""Ray / subdivision-surface intersection by recursive splitting (the lecture's
"Ray/surface intersection").

``intersect_ray(mesh, scheme, origin, direction)`` gives the first hit as a
``RayHit`` or None; ``RayIntersector`` keeps its parts for many rays
(``intersect_many``).  Each part (``surface/region.py``'s control mesh of a
piece of surface) is bounded by ``control_bounds`` with the scheme's Lebesgue
constant L (``surface/bounds.py``), dropped when the ray misses the box,
refined until its control points lie within ``tolerance / (1 + L)`` of a
plane, then intersected as planar polygons: the hit is within ``tolerance``
(default 1e-4 x the bounding-box diagonal) of the limit surface along the
flat piece's normal.

Source: ../shared/reference/lecture-subdivision-surfaces.txt.
Design notes: docs/rays-and-regions.md.
"""

from dataclasses import dataclass

import numpy as np

from ..catalog import get_scheme
from ..core.checks import check_finite_result, finite_rows, huge_exponent, whole_number
from ..core.errors import BudgetError, OptionError
from ..core.mesh import INDEX, REAL
from ..core.topology import Topology
from ..refiner.refiner import Refiner, prepare
from ..rules.options import check_boundary, check_budget, check_mesh, check_number
from .bounds import lebesgue_constant
from .ray_regions import Adjacency, Regions, cut_regions, grow, join_meshes, member, ranges
from .region import support_rings


# Width of the batch taken per step, in units of the nearest box's depth along
# the ray: wider batches make fewer, larger steps but refine parts a nearer
# hit would have pruned (measured with bench/bench_ray.py: 2..4 is best).
WINDOW = 4.0
# Faces one cast may refine per ray unless ``max_faces`` says otherwise: parts
# keep their support rings (about 600 bytes per refined face), so this is about
# 3 GB.  Measured: 20k-50k faces per ray with Butterfly's default tension,
# 2.5M for one ray at tension 0.1 with the old (unsound, smaller) L; with its
# sound rough bound (L = 13.4) the parts double per level and never finish.
FACES_PER_RAY = 5_000_000


@dataclass
class RayHit:
    t: float                 # distance from the origin along the unit direction
    point: np.ndarray        # (3,)
    normal: np.ndarray       # (3,) unit normal of the flat piece hit (face winding)
    face: int                # the input mesh's face the hit lies over
    depth: int               # refinements of the part hit (0 = a base face)


class RayIntersector:
    """Ray casts against the limit surface of ``mesh`` under ``scheme``.

    Parts split for one ray are kept for the next, so many rays share the work
    (``intersect_ray`` builds a fresh one per call); ``intersect_many`` casts
    a batch of rays together."""

    def __init__(self, mesh, scheme, *, tolerance=None, max_depth=12,
                 boundary="edge_only", max_faces=None, **options):
        check_mesh(mesh, "RayIntersector").validate()
        # faces one intersect_many call may refine (default FACES_PER_RAY per ray)
        self.max_faces = None if max_faces is None else check_budget(max_faces)
        self.scheme = get_scheme(scheme)
        self.options = self.scheme.check_options(options)
        self.boundary = check_boundary(boundary)
        self.max_depth = whole_number(max_depth, "max_depth")
        if self.max_depth < 0:
            raise OptionError(f"max_depth must be 0 or more, got {max_depth}")
        prepared = prepare(mesh, self.scheme, self.options)
        self.source = source = prepared.mesh
        # the checks subdivide() makes: a non-manifold part would never be cut
        topology = Topology.of_mesh(source)
        self.scheme.check_input(source, topology, dict(self.options))
        self.face_origin = prepared.face_origin
        self.rings = support_rings(self.scheme.name)
        self.L = float(lebesgue_constant(self.scheme.name, **options))
        self.tolerance = _tolerance(mesh.positions, tolerance)
        # past 2**400 the planes' squares overflow: work on a copy scaled by 2**-e (exact)
        self._e = huge_exponent(source.positions, 400)
        if self._e:
            source = self.source = source.copy()
            source.positions = np.ldexp(source.positions, -self._e)
        self.flatness = np.ldexp(self.tolerance, -self._e) / (1.0 + self.L)
        self._source_adjacency = Adjacency(source, topology)
        self.base_lo, self.base_hi = self._base_boxes()
        self._root = np.full(source.n_faces, -1, dtype=INDEX)
        self._parts = _Parts()
        self.parts_visited = 0

    # ------------------------------------------------------------ bounds
    def _base_boxes(self):
        """Per base face the L-expanded box of its support's points: per-face
        min grown ring by ring through the vertices (as ``grow_rings``), one
        coordinate of the points and of their negatives (the max) at a time."""
        adjacency, positions = self._source_adjacency, self.source.positions
        low = np.empty((6, self.source.n_faces))
        for k, column in enumerate(np.concatenate([positions, -positions], axis=1).T):
            low[k] = adjacency.face_min(column)
            for _ in range(self.rings):
                low[k] = adjacency.face_min(adjacency.vertex_min(low[k]))
        return _expanded(low[:3].T, -low[3:].T, self.L)

    # ------------------------------------------------------------- parts
    def _roots(self, faces):
        """Part ids of some base faces, made (all at once) where missing."""
        new = np.unique(faces[self._root[faces] < 0])
        if len(new):
            sets = np.arange(len(new), dtype=INDEX)
            ids = self._add_parts(self._source_adjacency, sets, new, 0,
                                  self.face_origin[new])
            self._root[new] = ids
        return self._root[faces]

    def _add_parts(self, adjacency, sets, faces, depth, base_face):
        """Store the parts whose cores are the faces ``faces`` (grouped by
        ``sets``, sorted) of ``adjacency.mesh`` with their rings, and bound
        and test each (they are cut out only when refined).  Returns ids."""
        mesh, nf = adjacency.mesh, adjacency.mesh.n_faces
        chosen = np.unique(sets * nf + faces)
        kept = grow(adjacency, chosen, self.rings)
        start = np.searchsorted(kept // nf, np.arange(len(base_face) + 1))
        regions = Regions(mesh, kept % nf, start, member(chosen, kept))
        return self._parts.add(regions, depth, base_face, self.L, self.flatness,
                               depth >= self.max_depth)

    def _refine(self, ids):
        """Children of the parts ``ids`` (one depth, sorted), all refined together."""
        parts = self._parts
        mesh, core, owner = parts.gather(ids)
        remaining = self._budget - self._refined
        try:
            refiner = Refiner(mesh, self.scheme.name, 1, boundary=self.boundary,
                              max_faces=max(remaining, 1), **self.options)
        except BudgetError:
            raise BudgetError(
                f"the ray cast would refine more than {self._budget:,} faces (at depth "
                f"{int(parts.depth[ids[0]]) + 1} of {self.max_depth}: the limit's bound "
                f"L = {self.L:.3g} keeps many parts' boxes in the ray's path); pass a "
                f"larger max_faces, a larger tolerance or a smaller max_depth") from None
        child = refiner.result()
        self._refined += child.n_faces
        origin = refiner.level.origin("face")
        # sub-part k: the children of the k-th core face (region.split_region's core)
        rank = np.cumsum(core) - 1
        chosen = np.flatnonzero((origin >= 0) & core[np.maximum(origin, 0)])
        sets = rank[origin[chosen]]
        order = np.argsort(sets, kind="stable")
        sets, chosen = sets[order], chosen[order]
        core_faces = np.flatnonzero(core)
        parent = ids[owner[core_faces]]
        adjacency = Adjacency(child, refiner.level.topology)
        new = self._add_parts(adjacency, sets, chosen, int(parts.depth[ids[0]]) + 1,
                              parts.face[parent])
        parts.set_children(ids, owner[core_faces], new)

    # -------------------------------------------------------------- casting
    def intersect(self, origin, direction):
        """The nearest RayHit of the ray origin + t * direction (t > 0), or None."""
        return self.intersect_many(finite_rows(origin, "the ray's origin", single=True),
                                   finite_rows(direction, "the ray's direction", single=True))[0]

    def intersect_many(self, origins, directions):
        """RayHit or None per ray (origins, directions: (n, 3)), all cast together."""
        origins = np.ldexp(finite_rows(origins, "origins"), -self._e)
        directions = _unit_directions(finite_rows(directions, "directions"))
        if len(origins) != len(directions):
            raise OptionError(f"{len(origins)} origins but {len(directions)} directions")
        if len(origins) == 0 or self.source.n_faces == 0:
            return [None] * len(origins)
        self._budget = self.max_faces or FACES_PER_RAY * len(origins)
        self._refined = 0
        inverse = 1.0 / np.where(np.abs(directions) < 1e-300, 1e-300, directions)
        rays = _Rays(origins, directions, inverse)
        ray, face = _root_pairs(self.base_lo, self.base_hi, rays)
        front = self._cull(rays, ray, self._roots(face))
        while len(front[0]):
            ray, part, entry, exit_ = front
            # nearest first, in batches: per ray the pairs entered within
            # WINDOW x (nearest exit - nearest entry) of the nearest entry; the
            # others wait (a hit may prune them)
            first, leave = np.full((2, len(origins)), np.inf)
            np.minimum.at(first, ray, entry)
            np.minimum.at(leave, ray, exit_)
            near = first[ray]
            now = entry <= near + WINDOW * (leave[ray] - near)
            self.parts_visited += int(now.sum())
            flat = now & self._parts.flat[part]
            self._planar_hits(rays, ray[flat], part[flat])
            split = now & ~flat
            wait = ~now & (entry <= rays.best_t[ray])
            children = self._cull(rays, *self._expand(ray[split], part[split]))
            front = [np.concatenate([c, w[wait]]) for c, w in zip(children, front)]
        return [self._hit(rays, r) for r in range(len(origins))]

    def _cull(self, rays, ray, part):
        """(ray, part, entry, exit) of the pairs whose box the ray enters
        before its best hit so far."""
        entry, exit_ = _slab(self._parts.lo[part], self._parts.hi[part],
                             rays.origins[ray], rays.inverse[ray])
        live = entry < rays.best_t[ray]
        return ray[live], part[live], entry[live], exit_[live]

    def _expand(self, ray, part):
        """(ray, child) pairs of the pairs whose part is not flat, refining the
        parts not refined yet (grouped by depth: each depth refines alike)."""
        parts = self._parts
        todo = np.unique(part[parts.child_count[part] < 0])
        for depth in np.unique(parts.depth[todo]):
            self._refine(todo[parts.depth[todo] == depth])
        counts = parts.child_count[part]
        index, owner = ranges(parts.child_start[part], counts)
        return ray[owner], parts.children[index]

    def _planar_hits(self, rays, ray, part):
        """Update the rays' best hits with the flat parts' core faces as fan
        triangles (Moller-Trumbore)."""
        parts = self._parts
        index, owner = ranges(parts.tri_start[part], parts.tri_count[part])
        ray, part = ray[owner], part[owner]
        tris = parts.tris
        a, e1, e2 = tris.a[index], tris.e1[index], tris.e2[index]
        origin, direction = rays.origins[ray], rays.directions[ray]
        q = np.cross(direction, e2)
        det = _dot(e1, q)
        ok = np.abs(det) > 1e-14 * (_dot(e1, e1) + _dot(e2, e2))
        inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
        s = origin - a
        u = _dot(s, q) * inv
        r = np.cross(s, e1)
        v = _dot(r, direction) * inv
        t = _dot(e2, r) * inv
        eps = 1e-9
        inside = np.flatnonzero(ok & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps)
                                & (t > 0))
        if not len(inside):
            return
        order = inside[np.lexsort((t[inside], ray[inside]))]
        first = order[np.r_[True, ray[order][1:] != ray[order][:-1]]]
        better = first[t[first] < rays.best_t[ray[first]]]
        r = ray[better]
        normal = np.cross(e1[better], e2[better])
        rays.best_t[r] = t[better]
        rays.normal[r] = normal / np.linalg.norm(normal, axis=1, keepdims=True)
        rays.part[r] = part[better]

    def _hit(self, rays, r):
        if not np.isfinite(rays.best_t[r]):
            return None
        t, part = float(rays.best_t[r]), int(rays.part[r])
        point = np.ldexp(rays.origins[r] + t * rays.directions[r], self._e)
        if not np.isfinite(point).all():
            check_finite_result(point, np.ldexp(self.source.positions, self._e))
        return RayHit(float(np.ldexp(t, self._e)), point, rays.normal[r].copy(),
                      int(self._parts.face[part]), int(self._parts.depth[part]))


def intersect_ray(mesh, scheme, origin, direction, *, tolerance=None, max_depth=12,
                  max_faces=None, **options):
    """The first hit of the ray ``origin + t * direction`` (t > 0) with the limit
    surface of ``mesh`` under ``scheme``: a RayHit (t is the distance along the
    unit direction) or None.  ``tolerance`` (default 1e-4 x the bounding-box
    diagonal) bounds the hit point's distance from the limit surface along the
    flat piece's normal (docs/rays-and-regions.md).  ``max_faces`` caps the faces
    the cast may refine (default FACES_PER_RAY; past it a BudgetError).
    ``options`` are the scheme's options and ``boundary``.  For many rays keep
    one ``RayIntersector``."""
    origin = finite_rows(origin, "the ray's origin", single=True)       # before the work
    direction = finite_rows(direction, "the ray's direction", single=True)
    return RayIntersector(mesh, scheme, tolerance=tolerance, max_depth=max_depth,
                          max_faces=max_faces, **options).intersect(origin[0], direction[0])


# ------------------------------------------------------------------ rays
def _tolerance(positions, tolerance):
    """The hit tolerance: ``tolerance``, or 1e-4 x the bounding-box diagonal."""
    if tolerance is None:          # (halves first: the difference cannot overflow)
        span = positions.max(axis=0) / 2 - positions.min(axis=0) / 2 if len(positions) else 0
        return 2e-4 * (float(np.linalg.norm(span)) or 0.5)
    return check_number(tolerance, "tolerance", positive=True)


def _unit_directions(directions):
    """Unit rows, each first scaled by a power of two (exact) to a largest
    component in [0.5, 1): no overflow (1e300) or underflow (1e-300)."""
    largest = np.abs(directions).max(axis=1, initial=0.0)
    if (largest == 0).any():
        raise OptionError("the ray's direction must not be zero")
    scaled = np.ldexp(directions, -np.frexp(largest)[1][:, None])
    return scaled / np.linalg.norm(scaled, axis=1)[:, None]


class _Rays:
    """Unit rays and their best hits so far."""

    def __init__(self, origins, directions, inverse):
        self.origins, self.directions, self.inverse = origins, directions, inverse
        n = len(origins)
        self.best_t = np.full(n, np.inf)
        self.normal = np.zeros((n, 3))
        self.part = np.full(n, -1, dtype=INDEX)


def _root_pairs(lo, hi, rays, chunk=2_000_000):
    """(ray, base face) pairs whose support box the ray enters, in chunks of rays."""
    step = max(1, chunk // max(len(lo), 1))
    lo, hi = lo[None], hi[None]
    out_ray, out_face = [], []
    for start in range(0, len(rays.origins), step):
        o = rays.origins[start:start + step, None]
        inv = rays.inverse[start:start + step, None]
        r, f = np.nonzero(np.isfinite(_slab(lo, hi, o, inv)[0]))
        out_ray.append(r + start)
        out_face.append(f)
    return np.concatenate(out_ray).astype(INDEX), np.concatenate(out_face).astype(INDEX)


def _slab(lo, hi, origin, inverse):
    """(entry, exit) distances of rays into boxes (..., 3), broadcast; entry is
    0 if the ray starts inside, inf if it misses."""
    near, far = 0.0, np.inf
    for k in range(3):
        t1 = (lo[..., k] - origin[..., k]) * inverse[..., k]
        t2 = (hi[..., k] - origin[..., k]) * inverse[..., k]
        near = np.maximum(near, np.minimum(t1, t2))
        far = np.minimum(far, np.maximum(t1, t2))
    return np.where(far >= near, near, np.inf), far


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def _expanded(lo, hi, L):
    """centre ± L * half-extent of boxes (bounds.control_bounds, row-wise)."""
    centre, half = lo / 2 + hi / 2, hi / 2 - lo / 2       # (exact; neither overflows)
    return centre - L * half, centre + L * half


class _Columns:
    """Named arrays that grow by appending rows (capacity doubles); ``name``
    reads the rows so far (a view, writable)."""

    def __init__(self, **columns):           # name -> (dtype, row shape)
        self._data = {k: np.zeros((16,) + shape, dtype) for k, (dtype, shape) in columns.items()}
        self.n = 0

    def append(self, **rows):
        k = len(next(iter(rows.values())))
        for name, values in rows.items():
            data = self._data[name]
            if self.n + k > len(data):
                bigger = np.zeros((max(2 * len(data), self.n + k),) + data.shape[1:], data.dtype)
                bigger[:self.n] = data[:self.n]
                data = self._data[name] = bigger
            data[self.n:self.n + k] = values
        self.n += k
        return np.arange(self.n - k, self.n, dtype=INDEX)

    def __getattr__(self, name):
        try:
            return self.__dict__["_data"][name][:self.__dict__["n"]]
        except KeyError:
            raise AttributeError(name) from None


class _Parts:
    """Every part made so far, indexed by part id: part i is region
    ``rows.index[i]`` of ``regions[rows.group[i]]``; its core's fan triangles
    are rows tri_start .. tri_start + tri_count of ``tris``, its children rows
    child_start .. child_start + child_count of ``kids`` (count -1: not split)."""

    def __init__(self):
        i, v = (INDEX, ()), (REAL, (3,))
        self.rows = _Columns(group=i, index=i, depth=i, face=i, lo=v, hi=v, flat=(bool, ()),
                             child_start=i, child_count=i, tri_start=i, tri_count=i)
        self.tris = _Columns(a=v, e1=v, e2=v)
        self.kids = _Columns(part=i)
        self.regions = []

    def __getattr__(self, name):                 # the part columns
        return getattr(self.__dict__["rows"], name)

    @property
    def children(self):
        return self.kids.part

    def add(self, regions, depth, face, L, flatness, force_flat):
        """Store ``regions`` as new parts; returns their ids."""
        k = len(face)
        lo, hi, flat = _bound_and_flatness(regions, L, flatness)
        a, e1, e2, owner = _core_triangles(regions)
        tri_count = np.bincount(owner, minlength=k)
        first = self.tris.n + np.cumsum(tri_count) - tri_count
        self.tris.append(a=a, e1=e1, e2=e2)
        ids = self.rows.append(
            group=np.full(k, len(self.regions)), index=np.arange(k), depth=np.full(k, depth),
            face=face, lo=lo, hi=hi, flat=flat | force_flat, child_start=np.zeros(k),
            child_count=np.full(k, -1), tri_start=first, tri_count=tri_count)
        self.regions.append(regions)
        return ids

    def gather(self, ids):
        """(mesh, core mask, owner): the parts ``ids`` (sorted) cut out as one
        mesh of disjoint pieces; owner[f] is the position in ``ids`` of the
        part face f belongs to."""
        meshes, cores, owners = [], [], []
        group = self.group[ids]
        for g in np.unique(group):
            at = np.flatnonzero(group == g)
            regions = self.regions[g]
            entries, owner = regions.entries(self.index[ids[at]])
            meshes.append(cut_regions(regions.mesh, owner, regions.faces[entries]))
            cores.append(regions.core[entries])
            owners.append(at[owner])
        return join_meshes(meshes), np.concatenate(cores), np.concatenate(owners)

    def set_children(self, ids, owner, new):
        """new[j] is a child of ids[owner[j]] (owner sorted)."""
        counts = np.bincount(owner, minlength=len(ids))
        self.child_start[ids] = self.kids.n + np.cumsum(counts) - counts
        self.child_count[ids] = counts
        self.kids.append(part=new)


def _bound_and_flatness(regions, L, flatness):
    """Per region: its L-expanded control box (bounds.control_bounds) and
    whether its control points lie within ``flatness`` of a plane (the
    best-fit plane of its faces' corners: a vertex may count more than once,
    which moves the plane but not the test)."""
    corners, starts = regions.corners()
    p = regions.mesh.positions[regions.mesh.corner_verts[corners]]
    starts = starts[:-1]
    counts = np.diff(np.r_[starts, len(p)])
    lo, hi = _expanded(np.minimum.reduceat(p, starts, axis=0),
                       np.maximum.reduceat(p, starts, axis=0), L)
    owner = np.repeat(np.arange(len(counts)), counts)
    centred = p - (np.add.reduceat(p, starts, axis=0) / counts[:, None])[owner]
    outer = np.add.reduceat(centred[:, :, None] * centred[:, None, :], starts, axis=0)
    normal = np.linalg.eigh(outer)[1][:, :, 0]          # least spread
    distance = np.abs(_dot(centred, normal[owner]))
    return lo, hi, np.maximum.reduceat(distance, starts) <= flatness


def _core_triangles(regions):
    """(a, b - a, c - a, region) of the core faces' fan triangles."""
    mesh = regions.mesh
    rows = np.flatnonzero(regions.core)
    faces = regions.faces[rows]
    offsets, cv, p = mesh.face_offsets, mesh.corner_verts, mesh.positions
    k = offsets[faces + 1] - offsets[faces] - 2
    step, owner = ranges(np.zeros(len(faces), INDEX), k)
    first = offsets[faces][owner]
    a = p[cv[first]]
    region = np.searchsorted(regions.start, rows, side="right") - 1
    return a, p[cv[first + step + 1]] - a, p[cv[first + step + 2]] - a, region[owner]


__all__ = ["intersect_ray", "RayIntersector", "RayHit"]
