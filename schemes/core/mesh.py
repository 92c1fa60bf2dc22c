"""PolyMesh: the array form of a polygon mesh that every scheme reads and writes.

Layout (the same as Blender's ``Mesh``):

- ``positions``     (N, 3) float64, one row a vertex;
- ``face_offsets``  (F + 1,) int64, face f owns corners ``face_offsets[f]:face_offsets[f+1]``;
- ``corner_verts``  (C,) int64, the vertex of each face corner, counter-clockwise;
- ``edges``         (E, 2) int64, each edge once;
- ``corner_edges``  (C,) int64, the edge from corner c to the next corner of its face;
- ``edge_creases``  (E,) and ``vertex_creases`` (N,) float64 on Blender's 0..1 scale.

Attributes travel by name: ``uv_maps`` and ``corner_attributes`` per corner,
``point_attributes`` per vertex, ``face_attributes`` per face and
``edge_attributes`` per edge.  ``metadata`` carries scheme state that a later
subdivision needs (for example the step parity of sqrt(3) subdivision).
"""

import numpy as np

from .checks import (INT64_MAX, INT64_MIN, first_non_finite, index_array, real_array,
                     index_text, short)
from .errors import GeometryError, TopologyError

INDEX = np.int64
REAL = np.float64


def edge_keys(pairs, n_vertices):
    """One int64 key per unordered vertex pair: min * N + max."""
    pairs = np.asarray(pairs, dtype=INDEX).reshape(-1, 2)
    low = np.minimum(pairs[:, 0], pairs[:, 1])
    high = np.maximum(pairs[:, 0], pairs[:, 1])
    return low * INDEX(max(n_vertices, 1)) + high


class PolyMesh:
    """A polygon mesh as flat NumPy arrays (see the module docstring)."""

    def __init__(self, positions, face_offsets, corner_verts, *, edges=None,
                 corner_edges=None, edge_creases=None, vertex_creases=None,
                 uv_maps=None, point_attributes=None, corner_attributes=None,
                 face_attributes=None, edge_attributes=None, metadata=None,
                 validate=True):
        self.positions = _as_positions(positions)
        self.face_offsets = _indices(face_offsets, "face_offsets", validate)
        self.corner_verts = _indices(corner_verts, "corner_verts", validate)
        if validate:
            _check_faces(self.face_offsets, self.corner_verts, len(self.positions))
        if edges is None or corner_edges is None:
            edges, corner_edges = build_edges(self.face_offsets, self.corner_verts,
                                              len(self.positions))
        elif validate:
            edges = _indices(edges, "edges", True)
            corner_edges = _indices(corner_edges, "corner_edges", True)
            _check_edges(self.face_offsets, self.corner_verts, edges, corner_edges,
                         len(self.positions))
        self.edges = np.ascontiguousarray(edges, dtype=INDEX).reshape(-1, 2)
        self.corner_edges = np.ascontiguousarray(corner_edges, dtype=INDEX)
        self.edge_creases = _crease_array(edge_creases, len(self.edges), "edge")
        self.vertex_creases = _crease_array(vertex_creases, len(self.positions), "vertex")
        self.uv_maps = dict(uv_maps or {})
        self.point_attributes = dict(point_attributes or {})
        self.corner_attributes = dict(corner_attributes or {})
        self.face_attributes = dict(face_attributes or {})
        self.edge_attributes = dict(edge_attributes or {})
        self.metadata = dict(metadata or {})
        if validate:
            self._check_attributes()

    # ------------------------------------------------------------------ build
    @classmethod
    def trusted(cls, positions, face_offsets, corner_verts, edges, corner_edges,
                edge_creases, vertex_creases, metadata):
        """A mesh holding arrays this package's own refinement made, as they are:
        float64 (N, 3) positions, int64 topology, float64 creases in 0..1, all
        consistent by construction.  Nothing is converted, copied or checked, so
        this is never for user input (use the constructor, which validates)."""
        mesh = cls.__new__(cls)
        mesh.positions = positions
        mesh.face_offsets, mesh.corner_verts = face_offsets, corner_verts
        mesh.edges, mesh.corner_edges = edges, corner_edges
        mesh.edge_creases, mesh.vertex_creases = edge_creases, vertex_creases
        mesh.uv_maps, mesh.point_attributes, mesh.corner_attributes = {}, {}, {}
        mesh.face_attributes, mesh.edge_attributes = {}, {}
        mesh.metadata = dict(metadata)
        return mesh

    @classmethod
    def from_faces(cls, positions, faces, edge_creases=None, vertex_creases=None,
                   **attributes):
        """Build from positions (N, 3) and faces (a list of index sequences, or (F, k)).

        ``edge_creases``: ``{(i, j): c}`` or ``(edges (E, 2), values (E,))``.
        ``vertex_creases``: an (N,) array or ``{i: c}``.  Creases are 0..1.
        """
        positions = _as_positions(positions)
        face_offsets, corner_verts = _flatten_faces(faces, len(positions))
        mesh = cls(positions, face_offsets, corner_verts, **attributes)
        if edge_creases is not None:
            mesh.edge_creases = mesh._edge_values_from_pairs(edge_creases)
        if vertex_creases is not None:
            mesh.vertex_creases = _vertex_values(vertex_creases, mesh.n_vertices)
        return mesh

    def validate(self):
        """The constructor's checks again, for arrays or attributes set or edited
        after construction (every operation runs them); returns the mesh."""
        _as_positions(self.positions)
        offsets = _indices(self.face_offsets, "face_offsets", True)
        corner_verts = _indices(self.corner_verts, "corner_verts", True)
        _check_faces(offsets, corner_verts, len(self.positions))
        _check_edges(offsets, corner_verts, _indices(self.edges, "edges", True),
                     _indices(self.corner_edges, "corner_edges", True), len(self.positions))
        _crease_array(self.edge_creases, len(self.edges), "edge")
        _crease_array(self.vertex_creases, len(self.positions), "vertex")
        for kind, values in (("uv_maps", self.uv_maps), ("metadata", self.metadata)):
            if not isinstance(values, dict):
                raise GeometryError(f"{kind} must be a dict, got {short(values)}")
        self._check_attributes()
        return self

    def copy(self):
        """A deep copy: no array is shared with the original."""
        def dup(d):
            return {k: np.array(v, copy=True) for k, v in d.items()}
        return PolyMesh(self.positions.copy(), self.face_offsets.copy(),
                        self.corner_verts.copy(), edges=self.edges.copy(),
                        corner_edges=self.corner_edges.copy(),
                        edge_creases=self.edge_creases.copy(),
                        vertex_creases=self.vertex_creases.copy(),
                        uv_maps=dup(self.uv_maps),
                        point_attributes=dup(self.point_attributes),
                        corner_attributes=dup(self.corner_attributes),
                        face_attributes=dup(self.face_attributes),
                        edge_attributes=dup(self.edge_attributes),
                        metadata=dict(self.metadata), validate=False)

    # ---------------------------------------------------------------- queries
    @property
    def n_vertices(self):
        return len(self.positions)

    @property
    def n_faces(self):
        return len(self.face_offsets) - 1

    @property
    def n_corners(self):
        return len(self.corner_verts)

    @property
    def n_edges(self):
        return len(self.edges)

    @property
    def face_sizes(self):
        return np.diff(self.face_offsets)

    def faces(self):
        """The faces as a list of tuples of vertex indices."""
        cv = self.corner_verts.tolist()
        off = self.face_offsets.tolist()
        return [tuple(cv[a:b]) for a, b in zip(off[:-1], off[1:])]

    def corner_faces(self):
        """(C,) the face of each corner."""
        return np.repeat(np.arange(self.n_faces, dtype=INDEX), self.face_sizes)

    def edge_index(self, pairs):
        """Indices of the edges joining the given vertex pairs; -1 where none does."""
        keys = edge_keys(self.edges, self.n_vertices)
        order = np.argsort(keys, kind="stable")
        wanted = edge_keys(pairs, self.n_vertices)
        pos = np.searchsorted(keys, wanted, sorter=order)
        pos = np.minimum(pos, len(keys) - 1) if len(keys) else pos
        found = order[pos] if len(keys) else np.full(len(wanted), -1, INDEX)
        ok = keys[found] == wanted if len(keys) else np.zeros(len(wanted), bool)
        return np.where(ok, found, -1)

    def edge_crease_dict(self):
        """``{(i, j): c}`` for every edge with a non-zero crease, i < j."""
        nz = np.flatnonzero(self.edge_creases)
        pairs = np.sort(self.edges[nz], axis=1)
        return {(int(a), int(b)): float(c)
                for (a, b), c in zip(pairs, self.edge_creases[nz])}

    def __repr__(self):
        return (f"PolyMesh({self.n_vertices} vertices, {self.n_edges} edges, "
                f"{self.n_faces} faces)")

    # -------------------------------------------------------------- internals
    def _edge_values_from_pairs(self, spec):
        if isinstance(spec, dict):
            keys, values = list(spec.keys()), list(spec.values())
        else:
            try:
                keys, values = spec
            except (TypeError, ValueError):
                raise GeometryError(f"edge_creases must be {{(i, j): crease}} or (edges "
                                    f"(E, 2), values (E,)), got {short(spec)}") from None
        pairs = _vertex_pairs(keys)
        values = real_array(values, "edge_creases values", GeometryError).reshape(-1)
        if len(pairs) != len(values):
            raise GeometryError(f"edge_creases has {len(pairs)} edges but "
                                f"{len(values)} values")
        out = np.zeros(self.n_edges, dtype=REAL)
        if len(pairs) == 0:
            return out
        in_range = ((pairs >= 0) & (pairs < self.n_vertices)).all(axis=1)
        index = np.where(in_range, self.edge_index(np.where(in_range[:, None], pairs, 0)), -1)
        missing = np.flatnonzero(index < 0)
        if len(missing):
            a, b = pairs[missing[0]]
            raise TopologyError(f"edge_creases names ({a}, {b}), which is not an "
                                f"edge of the mesh")
        _check_crease_values(values, pairs, "edge")
        out[index] = values
        return out

    def _check_attributes(self):
        """Every attribute has one row per element; UV maps are (C, 2) and finite."""
        for kind in ("point_attributes", "corner_attributes", "face_attributes",
                     "edge_attributes"):
            if not isinstance(getattr(self, kind), dict):
                raise GeometryError(f"{kind} must be a dict, got {short(getattr(self, kind))}")
        groups = (("uv map", self.uv_maps, self.n_corners, "corners"),
                  ("corner attribute", self.corner_attributes, self.n_corners, "corners"),
                  ("point attribute", self.point_attributes, self.n_vertices, "vertices"),
                  ("face attribute", self.face_attributes, self.n_faces, "faces"),
                  ("edge attribute", self.edge_attributes, self.n_edges, "edges"))
        for kind, values, expected, elements in groups:
            for name, array in values.items():
                try:
                    shape = np.shape(array) if not isinstance(array, (str, bytes)) else ()
                except ValueError:            # a ragged list
                    shape = ()
                if len(shape) == 0 or shape[0] != expected:
                    got = f"{shape[0]} values" if len(shape) else f"no rows ({short(array)})"
                    raise GeometryError(f"{kind} {name!r} has {got}, the mesh has "
                                        f"{expected} {elements}")
        for name, uv in self.uv_maps.items():
            values = real_array(uv, f"uv map {name!r}", GeometryError)
            if values.shape != (self.n_corners, 2):
                raise GeometryError(f"uv map {name!r} must have shape ({self.n_corners}, 2) "
                                    f"(one (u, v) per corner), got {values.shape}")
            bad = first_non_finite(values)
            if bad is not None:
                raise GeometryError(f"uv map {name!r} has a non-finite value at corner {bad}: "
                                    f"{tuple(values[bad].tolist())}")


# ---------------------------------------------------------------------- helpers
def build_edges(face_offsets, corner_verts, n_vertices):
    """Edges (E, 2) sorted by (min, max) and the edge of each corner (C,)."""
    if len(corner_verts) == 0:
        return np.zeros((0, 2), INDEX), np.zeros(0, INDEX)
    nxt = next_corner(face_offsets)
    keys = edge_keys(np.stack([corner_verts, corner_verts[nxt]], 1), n_vertices)
    unique_keys, corner_edges = np.unique(keys, return_inverse=True)
    n = INDEX(max(n_vertices, 1))
    edges = np.stack([unique_keys // n, unique_keys % n], axis=1)
    return edges, corner_edges.astype(INDEX).reshape(-1)


def take_or_zero(values, origin):
    """values[origin], with zero (or False) where origin is -1."""
    values = np.asarray(values)
    out = values[np.maximum(origin, 0)]
    out[origin < 0] = np.zeros((), dtype=values.dtype)
    return out


def ranges(starts, counts):
    """The indices start, ..., start + count - 1 of every (start, count), one
    range after the other (the entries of rows, faces or loops picked from
    arrays stored back to back)."""
    counts = np.asarray(counts)
    return np.repeat(starts - np.cumsum(counts) + counts, counts) + \
        np.arange(int(counts.sum()), dtype=INDEX)


def next_corner(face_offsets):
    """(C,) the next corner of the same face, cyclically."""
    n_corners = int(face_offsets[-1])
    nxt = np.arange(1, n_corners + 1, dtype=INDEX)
    nxt[face_offsets[1:] - 1] = face_offsets[:-1]
    return nxt


def prev_corner(face_offsets):
    """(C,) the previous corner of the same face, cyclically."""
    n_corners = int(face_offsets[-1])
    prv = np.arange(-1, n_corners - 1, dtype=INDEX)
    prv[face_offsets[:-1]] = face_offsets[1:] - 1
    return prv


def _indices(values, name, check):
    """An int64 array of ``values``: checked (whole numbers only) when ``check``."""
    if check:
        values = index_array(values, name, TopologyError)
    return np.ascontiguousarray(values, dtype=INDEX)


def _vertex_pairs(keys):
    """(k, 2) int64 vertex pairs from crease keys; GeometryError for anything else."""
    pairs = index_array(keys, "edge_creases keys", GeometryError)
    if pairs.size == 0:
        return pairs.reshape(0, 2)
    if pairs.ndim != 2 or pairs.shape[1] != 2:
        raise GeometryError(f"edge_creases keys must be vertex pairs (i, j), got "
                            f"{short(keys[0] if isinstance(keys, list) else keys)}")
    return pairs


def _as_positions(positions):
    if isinstance(positions, (str, bytes)) or positions is None:
        raise GeometryError(f"positions must be an (N, 3) array of numbers, got "
                            f"{short(positions)}")
    try:
        array = np.array(positions, dtype=REAL)
    except (TypeError, ValueError, OverflowError) as err:
        raise GeometryError(f"positions are not numbers: {err}") from None
    if array.size == 0:
        array = array.reshape(0, 3)
    if array.ndim != 2 or array.shape[1] != 3:
        raise GeometryError(f"positions must have shape (N, 3), got {array.shape}")
    bad = np.flatnonzero(~np.isfinite(array).all(axis=1))
    if len(bad):
        raise GeometryError(f"vertex {bad[0]} has a non-finite position "
                            f"{tuple(array[bad[0]])} ({len(bad)} such vertices)")
    return array


def _flatten_faces(faces, n_vertices):
    if isinstance(faces, np.ndarray) and faces.ndim == 2:
        if faces.dtype.kind not in "iu":
            raise TopologyError(f"face indices must be integers, got {faces.dtype}")
        count, size = faces.shape
        if faces.dtype.kind == "u" and faces.size and faces.max() > INT64_MAX:
            bad = int(np.argmax(faces.reshape(-1) > INT64_MAX))
            raise TopologyError(f"face {bad // size} uses vertex {faces.reshape(-1)[bad]}, "
                                f"out of range for {n_vertices} vertices")
        corners = faces.astype(INDEX)
        offsets = np.arange(count + 1, dtype=INDEX) * size
        return offsets, corners.reshape(-1)
    if isinstance(faces, (str, bytes, dict)) or not hasattr(faces, "__iter__"):
        raise TopologyError(f"faces must be a list of vertex index sequences or an (F, k) "
                            f"array, got {short(faces)}")
    sizes, flat = [], []
    for f, face in enumerate(faces):
        if isinstance(face, (str, bytes, dict)):
            raise TopologyError(f"face {f} is not a sequence of vertex indices")
        try:
            face = list(face)
        except TypeError:
            raise TopologyError(f"face {f} is not a sequence of vertex indices") from None
        sizes.append(len(face))
        flat.extend(face)
    for i, value in enumerate(flat):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            face = int(np.searchsorted(np.cumsum(sizes), i, side="right"))
            raise TopologyError(f"face {face} has a non-integer vertex index {short(value)}")
        if not INT64_MIN <= value <= INT64_MAX:
            face = int(np.searchsorted(np.cumsum(sizes), i, side="right"))
            raise TopologyError(f"face {face} uses vertex {index_text(value)}, out of range "
                                f"for {n_vertices} vertices")
    offsets = np.zeros(len(sizes) + 1, dtype=INDEX)
    np.cumsum(sizes, out=offsets[1:])
    return offsets, np.array(flat, dtype=INDEX)


def _check_faces(face_offsets, corner_verts, n_vertices):
    """Corner counts, index range and repeated vertices, all before any big allocation."""
    if face_offsets.ndim != 1 or len(face_offsets) == 0 or face_offsets[0] != 0:
        raise TopologyError("face_offsets must start at 0 and have F + 1 entries")
    if corner_verts.ndim != 1:
        raise TopologyError(f"corner_verts must be one index per corner (C,), got shape "
                            f"{corner_verts.shape}")
    sizes = np.diff(face_offsets)
    if len(sizes) and sizes.min() < 3:
        f = int(np.argmin(sizes))
        raise TopologyError(f"face {f} has {sizes[f]} corners; a face needs at least 3")
    if face_offsets[-1] != len(corner_verts):
        raise TopologyError(f"face_offsets end at {face_offsets[-1]} but there are "
                            f"{len(corner_verts)} corners")
    if len(corner_verts) and (corner_verts.min() < 0 or corner_verts.max() >= n_vertices):
        bad = np.flatnonzero((corner_verts < 0) | (corner_verts >= n_vertices))
        face = int(np.searchsorted(face_offsets, bad[0], side="right") - 1)
        raise TopologyError(f"face {face} uses vertex {corner_verts[bad[0]]}, "
                            f"out of range for {n_vertices} vertices")
    distinct = np.unique(sizes)
    for size in distinct:
        _check_repeated_vertices(face_offsets, corner_verts, sizes, int(size),
                                 uniform=len(distinct) == 1)


def _check_repeated_vertices(face_offsets, corner_verts, sizes, size, uniform):
    """Faces of one size: no vertex twice (pairwise for small faces, sorted for big ones)."""
    if uniform:                                      # every face has this size
        faces = np.arange(len(sizes))
        block = corner_verts.reshape(-1, size)
    else:
        faces = np.flatnonzero(sizes == size)
        block = corner_verts[face_offsets[faces][:, None] + np.arange(size)]
    if size <= 8:
        repeated = np.zeros(len(faces), bool)
        for i in range(size):
            for j in range(i + 1, size):
                repeated |= block[:, i] == block[:, j]
    else:
        ordered = np.sort(block, axis=1)
        repeated = (ordered[:, 1:] == ordered[:, :-1]).any(axis=1)
    if repeated.any():
        k = int(np.argmax(repeated))
        values, counts = np.unique(block[k], return_counts=True)
        raise TopologyError(f"face {faces[k]} uses vertex {values[counts > 1][0]} "
                            f"more than once")


def _check_edges(face_offsets, corner_verts, edges, corner_edges, n_vertices):
    """Given edges (E, 2) and corner edges (C,) must be the faces' own: corner c's
    edge joins its vertex and the next corner's."""
    if edges.ndim != 2 or edges.shape[1:] != (2,) or corner_edges.shape != corner_verts.shape:
        raise TopologyError(f"edges must be (E, 2) and corner_edges (C,) = "
                            f"{corner_verts.shape}, got {edges.shape} and {corner_edges.shape}")
    if len(corner_edges) and (corner_edges.min() < 0 or corner_edges.max() >= len(edges)):
        raise TopologyError(f"corner_edges must be in 0..{len(edges) - 1}")
    if len(edges) and (edges.min() < 0 or edges.max() >= n_vertices):
        raise TopologyError(f"edges must join vertices in 0..{n_vertices - 1}")
    a, b = corner_verts, corner_verts[next_corner(face_offsets)]
    first, second = edges[corner_edges, 0], edges[corner_edges, 1]
    wrong = ~(((first == a) & (second == b)) | ((first == b) & (second == a)))
    if wrong.any():
        c = int(np.argmax(wrong))
        raise TopologyError(f"corner {c}'s edge {corner_edges[c]} does not join vertices "
                            f"{a[c]} and {b[c]}")


def _crease_array(values, count, kind):
    if values is None:
        return np.zeros(count, dtype=REAL)
    array = real_array(values, f"{kind} creases", GeometryError).reshape(-1)
    if len(array) != count:
        elements = "vertices" if kind == "vertex" else f"{kind}s"
        raise GeometryError(f"{kind} creases have {len(array)} values, the mesh has "
                            f"{count} {elements}")
    _check_crease_values(array, None, kind)
    return array


def _vertex_values(spec, count):
    if isinstance(spec, dict):
        out = np.zeros(count, dtype=REAL)
        if spec:
            index = index_array(list(spec.keys()), "vertex_creases keys", GeometryError)
            values = real_array(list(spec.values()), "vertex_creases values", GeometryError)
            if index.ndim != 1 or values.shape != index.shape:
                raise GeometryError(f"vertex_creases must be {{vertex: crease}}, got "
                                    f"{short(spec)}")
            bad = np.flatnonzero((index < 0) | (index >= count))
            if len(bad):
                raise TopologyError(f"vertex_creases names vertex {index[bad[0]]}, "
                                    f"out of range for {count} vertices")
            _check_crease_values(values, None, "vertex", index)
            out[index] = values
        return out
    return _crease_array(spec, count, "vertex")


def _check_crease_values(values, pairs, kind, index=None):
    bad = np.flatnonzero(~np.isfinite(values) | (values < 0) | (values > 1))
    if len(bad):
        i = bad[0]
        where = (f"edge ({pairs[i][0]}, {pairs[i][1]})" if pairs is not None
                 else f"vertex {index[i] if index is not None else i}"
                 if kind == "vertex" else f"edge {i}")
        raise GeometryError(f"{where} has crease {values[i]}; creases must be in 0..1")
