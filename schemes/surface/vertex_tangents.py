"""Exact limit normals at vertices that never get a patch.

``sector_normals`` gives the tangent plane of boundary and crease vertices
that are not regular, corners and darts, per sector between sharp edges, from
the eigen-analysis of the local subdivision matrix read off the scheme's own
``refine``: the subdominant left eigenvectors l_1, l_2 span it.  NaN where
there is none (interior valence 2, cone points, sectors whose subdominant
eigen-space fixes no unique plane).

Sources: Doo & Sabin 1978; Halstead, Kass & DeRose 1993, §3; Zorin's thesis,
ch. 3.  Design notes: docs/limit-evaluation.md.
"""

import numpy as np

from ..refinement.local_limit import sub_level
from ..rules import sharpness as sh
from .eigen import NULL_SPACE_SIZE, eigen_span

EIGEN_TOL = 1e-9     # the dominant eigenvalue must be 1 to this
CLUSTER_TOL = 1e-6   # eigenvalues closer than this are one (a split Jordan block)


def sector_normals(level, scheme, boundary, options, positions, vertices, faces):
    """(n, 3) unit limit normals, up to sign, at ``vertices[i]`` of ``level`` as
    seen from ``faces[i]`` (a face around it); NaN where there is no tangent
    plane or S does not fix it.

    ``positions`` are the level's vertex positions."""
    vertices, faces = np.asarray(vertices), np.asarray(faces)
    normals = np.full((len(vertices), 3), np.nan)
    if len(vertices) == 0:
        return normals
    unique = np.unique(vertices)
    sub, kept = sub_level(level, unique)
    child, step, _ = scheme.refine(sub, boundary, options)
    rows = _stencil_rows(step.to_stencil())
    edge_s, vertex_s = scheme.level_sharpness(sub, boundary)
    sharp = edge_s >= sh.INFINITE
    face_in_sub = _face_map(level, unique)
    for local, vertex in enumerate(unique):
        ring = _Ring(sub, child, local)
        if not ring.has_tangent_plane(sharp, vertex_s):
            continue
        pick = np.flatnonzero(vertices == vertex)
        sector_of = ring.sectors(sharp)
        matrices = {}
        for i in pick:
            face = face_in_sub[faces[i]]
            sector = sector_of[face]
            if sector not in matrices:
                matrices[sector] = ring.matrix(rows, sector_of, sector)
            matrix, columns = matrices[sector]
            if matrix is not None:
                normals[i] = _eigen_normal(matrix, positions[kept[columns]])
    return normals


class _Ring:
    """The faces around tracked vertex ``v`` of ``sub`` and of its refinement."""

    def __init__(self, sub, child, v):
        self.sub, self.child, self.v = sub, child, v
        topology = sub.topology
        self.faces = topology.faces_around(v)

    def has_tangent_plane(self, sharp, vertex_s):
        topology = self.sub.topology
        at_v = (topology.edges == self.v).any(axis=1)
        sharp_count = int(sharp[at_v].sum())
        valence = int(at_v.sum())
        interior = len(self.faces) == valence
        if interior and valence == 2:
            return False                  # the two faces meet back to back
        if vertex_s[self.v] >= sh.INFINITE and sharp_count < 2:
            return False                  # a cone point
        return True

    def sectors(self, sharp):
        """{sub face: sector id}: faces around v joined across its non-sharp edges."""
        topology = self.sub.topology
        sector = {int(f): int(f) for f in self.faces}

        def root(f):
            while sector[f] != f:
                f = sector[f]
            return f
        corners = np.flatnonzero(np.isin(topology.corner_faces, self.faces))
        edge_faces = {}
        for c in corners:
            e = topology.corner_edges[c]
            if self.v in topology.edges[e] and not sharp[e]:
                edge_faces.setdefault(int(e), []).append(int(topology.corner_faces[c]))
        for pair in edge_faces.values():
            if len(pair) == 2:
                sector[root(pair[0])] = root(pair[1])
        return {f: root(f) for f in sector}

    def matrix(self, rows, sector_of, sector):
        """(S, parent vertices): the sector's 1-ring subdivision matrix, rows
        and columns in the order of the parent ring vertices returned."""
        sub, v = self.sub.topology, self.v
        faces = np.array([f for f in self.faces if sector_of[int(f)] == sector])
        parent = sub.face_vertices(faces)
        parent = np.concatenate([[v], parent[parent != v]])
        index = {int(p): i for i, p in enumerate(parent)}
        s = np.zeros((len(parent), len(parent)))
        for c in self._child_ring(faces):
            target = index[self._parent_of(int(c))]
            cols, weights = rows(int(c))
            for col, weight in zip(cols, weights):
                if int(col) not in index:
                    return None, parent      # not invariant: no sector matrix
                s[target, index[int(col)]] += weight
        return s, parent

    def _child_ring(self, faces):
        """Child vertices of the child faces at v that lie in the parent ``faces``."""
        child = self.child.topology
        origin = self.child.splits[-1].face_origin()
        around = child.faces_around(self.v)
        around = around[np.isin(origin[around], faces)]
        return child.face_vertices(around)

    def _parent_of(self, c):
        sub = self.sub.topology
        n_vertices, n_edges = sub.n_vertices, sub.n_edges
        if c < n_vertices:
            return c                                  # the vertex point of v
        if c < n_vertices + n_edges:
            a, b = sub.edges[c - n_vertices]          # edge point of (v, w) -> w
            return int(b if a == self.v else a)
        f = c - n_vertices - n_edges                  # face point of a quad -> opposite
        corners = sub.corner_verts[sub.face_offsets[f]:sub.face_offsets[f + 1]]
        k = int(np.flatnonzero(corners == self.v)[0])
        return int(corners[(k + 2) % 4])


def _eigen_normal(matrix, points):
    """Unit normal (up to sign) of the limit tangent plane from the sector's
    matrix S; NaN when S does not fix one plane.

    S's generalised eigenspaces (``_spectral_groups``) split the ring positions
    P into parts that shrink like j^p |λ|^j under j refinements; each part's
    3-D directions are the row space of (A - λ)^p c (A: S on the eigenspace,
    c: P's coordinates there; p > 0 only in a Jordan block, where eig alone is
    ill-conditioned).  The tangent plane is spanned by the first two
    independent directions in order of slowest decay."""
    nan = np.full(3, np.nan)
    groups = spectral_groups(matrix)
    if groups is None or abs(groups[0].value - 1.0) > EIGEN_TOL or len(groups[0].basis.T) != 1:
        return nan
    chosen = []
    for group in groups[1:]:
        for power in range(group.size - 1, -1, -1):
            shrunk = group.nilpotent_power(power) @ group.coords(points)    # (m, 3)
            new = _new_directions(shrunk, chosen, np.abs(points - points[0]).max())
            if len(chosen) + len(new) > 2:
                return nan    # more directions than a plane decay at one rate
            chosen += new
            if len(chosen) == 2:
                normal = np.cross(*chosen)
                return normal / np.linalg.norm(normal)
            if group.value.imag != 0:
                break
    return nan


def _new_directions(shrunk, chosen, scale):
    """Directions in the row space of ``shrunk`` independent of ``chosen``."""
    if np.abs(shrunk).max(initial=0.0) <= 1e-12 * scale:
        return []
    rows = shrunk / np.abs(shrunk).max()
    _, sigma, vt = np.linalg.svd(rows)
    basis = [vt[k] for k in range(len(sigma)) if sigma[k] > 1e-9 * sigma[0]]
    new = []
    for t in basis:
        if len(_independent(chosen + new + [t])) == len(chosen) + len(new) + 1:
            new.append(t)
    return new


class _Group:
    """One generalised eigenspace of S: eigenvalue, real basis (n, m) and S on it."""

    def __init__(self, value, basis, restricted, dual):
        self.value, self.basis, self.restricted, self.dual = value, basis, restricted, dual
        self.size = basis.shape[1]

    def coords(self, points):
        return self.dual @ points

    def nilpotent_power(self, power):
        """(A - λ)^power on the eigenspace (a real λ; the identity for complex λ)."""
        if self.value.imag != 0:
            return np.eye(self.size)
        step = self.restricted - self.value.real * np.eye(self.size)
        return np.linalg.matrix_power(step, power)


_GROUPS = {}           # sector matrix (bytes) -> _spectral_groups: the same for every
_GROUPS_SIZE = 256     # vertex with the same configuration (positions do not enter S)


def spectral_groups(matrix):
    """``_spectral_groups(matrix)``, cached: many vertices share a sector matrix
    (every boundary vertex of an n-gon's first level), and its eigen-analysis
    does not depend on the positions."""
    key = (matrix.shape, matrix.tobytes())
    if key not in _GROUPS:
        if len(_GROUPS) >= _GROUPS_SIZE:
            _GROUPS.pop(next(iter(_GROUPS)))
        _GROUPS[key] = _spectral_groups(matrix)
    return _GROUPS[key]


def _spectral_groups(matrix):
    """S's generalised eigenspaces, slowest decay first: eigenvalues within
    CLUSTER_TOL are one eigenvalue (a Jordan block splits by ~sqrt(eps)), a
    complex pair is one real group.  Bases from the null space of
    (S - λ)^m, or (S² - 2 Re λ S + |λ|²)^m for a pair."""
    n = len(matrix)
    if n > NULL_SPACE_SIZE:            # as stam.Eigenstructure: one eig(), not an SVD each
        values, vectors = np.linalg.eig(matrix)
        image = matrix @ vectors                     # S v, and S² v for the pairs' check
        image2 = matrix @ image if (np.abs(values.imag) > CLUSTER_TOL).any() else None
    else:
        values, vectors = np.linalg.eigvals(matrix), None
    remaining = np.argsort(-np.abs(values), kind="stable")
    bases, heads = [], []
    while len(remaining):
        lead = values[remaining[0]]
        near = np.minimum(np.abs(values[remaining] - lead),
                          np.abs(values[remaining] - np.conj(lead))) <= CLUSTER_TOL
        members, remaining = remaining[near], remaining[~near]
        value = np.mean(values[members])
        pair = abs(lead.imag) > CLUSTER_TOL
        if pair:
            value = complex(value.real, abs(np.mean(np.abs(values[members].imag))))
            if len(members) != 2:
                return None              # a defective complex pair: not handled
        else:
            value = complex(value.real, 0.0)
        basis = None
        if vectors is not None:          # semisimple (checked), else the SVD below
            if pair:
                lead_at = members[:1]
                split = lambda x: np.concatenate([x.real, x.imag], axis=1)  # noqa: E731
                block = split(vectors[:, lead_at])
                residual = (split(image2[:, lead_at]) - 2 * value.real * split(image[:, lead_at])
                            + abs(value) ** 2 * block)
            else:
                block = vectors[:, members].real
                residual = image[:, members].real - value.real * block
            basis = eigen_span(block, residual, float(np.abs(matrix).max()))
        if basis is None:
            if pair:
                factor = matrix @ matrix - 2 * value.real * matrix + abs(value) ** 2 * np.eye(n)
                power = 1
            else:
                factor, power = matrix - value.real * np.eye(n), len(members)
            _, _, vt = np.linalg.svd(np.linalg.matrix_power(factor, power))
            basis = vt[n - len(members):].T
        bases.append(basis)
        heads.append(value)
    basis = np.concatenate(bases, axis=1)
    dual = np.linalg.inv(basis)
    groups, start = [], 0
    for value, part in zip(heads, bases):
        m = part.shape[1]
        rows = dual[start:start + m]
        groups.append(_Group(value, part, rows @ matrix @ part, rows))
        start += m
    return groups


def _independent(vectors):
    """The vectors, in order, that are independent of those before them."""
    chosen = []
    for t in vectors:
        trial = np.array(chosen + [t])
        trial = trial / np.linalg.norm(trial, axis=1, keepdims=True)
        if np.linalg.matrix_rank(trial, tol=1e-9) == len(trial):
            chosen.append(t)
    return chosen


def _face_map(level, tracked):
    """(level faces,) -> index in ``sub_level(level, tracked)`` (-1 if not there):
    sub_level keeps the faces around the tracked vertices in increasing order."""
    topology = level.topology
    around = topology.faces_around(tracked)
    mapping = np.full(topology.n_faces, -1)
    mapping[around] = np.arange(len(around))
    return mapping


def _stencil_rows(stencil):
    """rows(c) -> (columns, weights) of child row c."""
    order = np.argsort(stencil.rows, kind="stable")
    r, c, w = stencil.rows[order], stencil.cols[order], stencil.weights[order]
    starts = np.searchsorted(r, np.arange(stencil.n_rows + 1))
    return lambda row: (c[starts[row]:starts[row + 1]], w[starts[row]:starts[row + 1]])
