"""Exact limit evaluation at arbitrary parameters.

``limit_evaluate(mesh, scheme, face_ids, u, v)`` and ``LimitEvaluator`` give
limit positions, first derivatives and unit normals (du x dv) of the
Catmull-Clark and Loop limit surfaces (``SCHEMES``), exactly (to round-off), as
a ``LimitSample`` of (n, 3) float64 arrays; they agree with
``subdivide(..., limit=True)`` at every dyadic parameter.  ``face_ids`` index
``patch_mesh``'s faces (``base_face`` maps them to input faces, ``in_scope``
marks those whose every parameter evaluates).  Quads: (u, v) in [0, 1]²,
(0, 0) = corner 0, u towards corner 1, v towards corner 3 (OpenSubdiv's /
Ptex's convention); triangles: barycentric, the point (1-u-v)·c0 + u·c1 + v·c2.  Where there is no tangent plane the row is NaN
(``strict`` refuses it).

Sources: J. Stam, SIGGRAPH 1998 (Catmull-Clark; Loop course notes); the
lecture's "Direct evaluation of the limit surface"; subdivision-rules.md §9.1,
§9.3.  Design notes: docs/limit-evaluation.md.
"""

from dataclasses import dataclass

import numpy as np

from ..core.checks import (check_finite_result, huge_exponent, index_array, real_array,
                           short)
from ..core.errors import GeometryError, OptionError
from ..core.mesh import INDEX
from ..refinement.local_limit import sub_level
from ..refiner.refiner import Refiner
from ..rules import sharpness as sh
from ..rules.options import check_bool, check_levels, check_mesh
from .stam import RULES, child_frames, eigenstructure, stam_weights
from .vertex_tangents import sector_normals

REGULAR, EXTRAORDINARY, REFINE, BOUNDARY = 0, 1, 2, 3
SETTLED = 11       # sharpness <= 10 has decayed to 0 or infinity after 10 steps
SNAP_DEPTH = 48    # still pending here: within 2^-48 of a vertex without a patch
OFFSET_DEPTH = 24  # du / dv there: the derivatives at 2^-24 (local units) into the face,
#   projected onto the exact tangent plane (directions, not derivatives)
PROBE_DEPTH = SETTLED + 10   # the normal there is oriented by one 0.3·2^-21 into the face
MAX_DEPTH = SNAP_DEPTH + OFFSET_DEPTH + 8
SCHEMES = tuple(RULES)        # the schemes with exact limit evaluation


@dataclass
class LimitSample:
    """Limit positions, first derivatives d/du and d/dv, and unit normals
    (du x dv normalised), each (n, 3) float64."""
    positions: np.ndarray
    du: np.ndarray
    dv: np.ndarray
    normals: np.ndarray


class _State:
    """One level the evaluator works on: topology, positions and face classes."""

    def __init__(self, level, positions, rules, scheme, boundary):
        self.level, self.positions = level, positions
        self._scheme, self._boundary = scheme, boundary
        topology = level.topology
        edge_s, vertex_s = scheme.level_sharpness(level, boundary)
        n = topology.n_vertices
        valence = topology.vertex_edge_count
        sharp_count = sh.count_sharp_edges(topology.edges, edge_s, n)
        smooth = ((vertex_s == 0) & (sharp_count == 0)
                  & (topology.vertex_face_count == valence) & (valence >= 3))
        sizes = topology.face_sizes
        good_size = sizes == rules.size
        corners = topology.face_offsets[:-1, None] + np.arange(rules.size)
        corners = np.where(good_size[:, None], corners, topology.face_offsets[:-1, None])
        cv = topology.corner_verts[corners]
        ok = good_size & smooth[cv].all(axis=1)
        self.corners_smooth = ok
        odd = valence[cv] != rules.regular
        count = odd.sum(axis=1)
        kind = np.where(~ok | (count > 1), REFINE,
                        np.where(count == 0, REGULAR, EXTRAORDINARY)).astype(np.int8)
        # boundary / infinitely sharp crease / corner patches with ghost points
        self.sharp_e = edge_s >= sh.INFINITE
        semi_e = (edge_s > 0) & ~self.sharp_e
        clean = ~(np.bincount(topology.edges[semi_e].reshape(-1), minlength=n) > 0)
        clean &= (vertex_s == 0) | (vertex_s >= sh.INFINITE)
        rule = sh.vertex_rules(vertex_s, sharp_count)
        regular_smooth = smooth & (valence == rules.regular)
        ghost, self.boundary_corner = rules.boundary_patches(
            topology, self.sharp_e, rule, clean, regular_smooth)
        self.kind = np.where((kind == REFINE) & ghost, BOUNDARY, kind).astype(np.int8)
        self.ev_corner = np.argmax(odd, axis=1)
        self.valence = valence[cv[np.arange(len(cv)), self.ev_corner]]
        self._limit = None

    def control(self, faces, corner, n, rules):
        """(len(faces), K, 3) control points of the patches seen from their corner."""
        topology = self.level.topology
        start = topology.face_offsets[faces] + corner
        return self.positions[rules.gather(topology, start, n)]

    def limit_positions(self, options):
        """Exact limit positions of this level's vertices (``subdivide(..., limit=True)``'s
        masks, with local refinement where they are inexact: refinement/local_limit.py)."""
        if self._limit is None:
            stencil = self._scheme.limit(self.level, self._boundary, options)
            self._limit = stencil.apply(self.positions)
        return self._limit


class LimitEvaluator:
    """Exact limit evaluation on the patches of ``mesh`` (see the module docstring).

    ``scheme`` is "catmull_clark" or "loop"; options are ``subdivide``'s
    (``boundary``, ``use_creases``, ``beta``, ``triangulate``).
    """

    def __init__(self, mesh, scheme, *, boundary="edge_only", use_creases=True, **options):
        if not isinstance(scheme, str) or scheme not in RULES:
            raise OptionError(f"limit evaluation supports {tuple(RULES)}, got {short(scheme)}")
        check_mesh(mesh, "LimitEvaluator")
        if huge_exponent(mesh.positions):      # tangents' and normals' products overflow
            raise GeometryError(f"the input's coordinates are too large for limit evaluation "
                                f"(largest magnitude {np.abs(mesh.positions).max():.3g}, over "
                                f"2**500): scale the mesh down")
        self.rules = RULES[scheme]
        probe = Refiner(mesh, scheme, 0, boundary=boundary, use_creases=use_creases,
                        **options)
        self.scheme_name = scheme
        self.boundary = boundary
        self.options = probe.options
        self.use_creases = use_creases
        self.cage = mesh
        prepared = probe.mesh
        self._n_prepared = prepared.n_vertices
        self.patch_level = 0 if prepared.n_faces and \
            (prepared.face_sizes == self.rules.size).all() else 1
        refiner = probe if self.patch_level == 0 else Refiner(
            mesh, scheme, 1, boundary=boundary, use_creases=use_creases, **options)
        self._refiner = refiner
        self.scheme = refiner.scheme
        if self.patch_level == 0:
            self.patch_mesh = prepared
            self.base_face = probe.prepared.face_origin
        else:
            self.patch_mesh = refiner.result()
            self.base_face = probe.prepared.face_origin[
                refiner.level.origin("face")]
        self.cage_state = _State(refiner.level, refiner.evaluate(mesh.positions, limit=False),
                            self.rules, self.scheme, boundary)

    @property
    def in_scope(self):
        """(patch faces,) bool: patches whose every parameter evaluates -- all of
        them now (boundaries, creases and corners included)."""
        return self.patch_mesh.face_sizes == self.rules.size

    # ------------------------------------------------------------ evaluation
    def evaluate(self, face_ids, u, v, *, strict=True):
        """LimitSample at parameters (u, v) of patches ``face_ids`` (arrays of equal length).

        Points outside the scope (see the module docstring) raise OptionError, or
        with ``strict=False`` get NaN rows."""
        strict = check_bool(strict, "strict")
        face_ids, u, v = index_array(face_ids, "face_ids"), real_array(u, "u"), real_array(v, "v")
        try:
            face_ids, u, v = np.broadcast_arrays(face_ids, u, v)
        except ValueError:
            raise OptionError(f"face_ids, u and v must have the same length, got "
                              f"{face_ids.size}, {u.size} and {v.size}") from None
        face_ids, u, v = (np.ravel(a) for a in (face_ids, u, v))
        n_faces = self.patch_mesh.n_faces
        if len(face_ids) and (face_ids.min() < 0 or face_ids.max() >= n_faces):
            raise OptionError(f"face ids must be in 0..{n_faces - 1}")
        if not self.rules.in_domain(u, v, 1e-12).all():
            raise OptionError("parameters outside the patch domain "
                              + ("[0, 1]²" if self.rules.size == 4 else "u, v >= 0, u + v <= 1"))
        u, v = self.rules.clip(u, v)
        n = len(face_ids)
        out = [np.zeros((n, 3)) for _ in range(3)]
        index = np.arange(n)
        faces, p = face_ids, np.stack([u, v], axis=1)
        jac = np.broadcast_to(np.eye(2), (n, 2, 2)).copy()   # p_local = jac p + c
        at_vertex = np.zeros(n, bool)      # position already set from the limit masks
        snapped = np.zeros(n, bool)        # ... indexed by the input points
        vertex_normal = np.full((n, 3), np.nan)   # the exact normal there (vertex_tangents.py)
        probe = np.zeros((n, 2))
        state = self.cage_state
        for depth in range(MAX_DEPTH + 1):
            kind = state.kind[faces]
            for which, method in ((REGULAR, self._regular), (EXTRAORDINARY, self._extraordinary),
                                  (BOUNDARY, self._boundary)):
                pick = np.flatnonzero(kind == which)
                if len(pick):
                    x, xu, xv = method(state, faces[pick], p[pick])
                    j = jac[pick]
                    keep = ~at_vertex[pick]
                    out[0][index[pick[keep]]] = x[keep]
                    out[1][index[pick]] = j[:, 0, 0, None] * xu + j[:, 1, 0, None] * xv
                    out[2][index[pick]] = j[:, 0, 1, None] * xu + j[:, 1, 1, None] * xv
            rest = np.flatnonzero(kind == REFINE)
            if len(rest) == 0:
                break
            if depth >= SETTLED:
                # after SETTLED steps only corner 0 of a pending child face (a vertex
                # point) can lack a patch: at it, the exact limit position from the
                # masks; the derivatives/normal are those at 2^-OFFSET_DEPTH into
                # the face.  Past SNAP_DEPTH the point is within 2^-SNAP_DEPTH of it.
                stuck = rest[~at_vertex[rest] & ((depth >= SNAP_DEPTH)
                                                 | ((p[rest] == 0.0).all(axis=1)))]
                if len(stuck):
                    topology = state.level.topology
                    vertex = topology.corner_verts[topology.face_offsets[faces[stuck]]]
                    out[0][index[stuck]] = state.limit_positions(self.options)[vertex]
                    vertex_normal[index[stuck]] = sector_normals(
                        state.level, self.scheme, self.boundary, self.options,
                        state.positions, vertex, faces[stuck])
                    snapped[index[stuck]] = True
                    probe[index[stuck]] = _probe(np.stack([u, v], 1)[index[stuck]],
                                                 p[stuck], jac[stuck], depth)
                    at_vertex[stuck] = True
                    p[stuck] = np.ldexp(1.0, -OFFSET_DEPTH)
            if depth == MAX_DEPTH and not strict:
                for array in out:
                    array[index[rest]] = np.nan
                break
            if depth == MAX_DEPTH:
                raise OptionError(
                    f"{len(rest)} parameter(s) found no exact patch after {MAX_DEPTH} local "
                    f"refinements (e.g. patch {face_ids[index[rest[0]]]} at "
                    f"({u[index[rest[0]]]}, {v[index[rest[0]]]}))")
            index, faces, p, jac = index[rest], faces[rest], p[rest], jac[rest]
            at_vertex = at_vertex[rest]
            state, faces, p, jac = self.descend(state, faces, p, jac)
        positions, du, dv = out
        if not np.isfinite(positions).all() or np.isinf(du).any() or np.isinf(dv).any():
            check_finite_result(np.full(1, np.inf), self.cage.positions)   # it overflowed
        normals = _unit(np.cross(du, dv))
        if snapped.any():
            near = self.evaluate(face_ids[snapped], probe[snapped, 0], probe[snapped, 1],
                                 strict=False).normals
            sign = np.sign(np.einsum("ij,ij->i", vertex_normal[snapped], near))
            vertex_normal[snapped] *= np.where(sign == 0, np.nan, sign)[:, None]
        _at_vertices_without_patch(snapped, vertex_normal, du, dv, normals)
        return LimitSample(positions, du, dv, normals)

    def _regular(self, state, faces, p):
        rules = self.rules
        unique, inverse = np.unique(faces, return_inverse=True)
        control = state.control(unique, 0, rules.regular, rules)[inverse]
        w, wu, wv = rules.basis(p, self.options)
        return tuple(np.einsum("nk,nkd->nd", b, control) for b in (w, wu, wv))

    def _boundary(self, state, faces, p):
        """Regular patches across boundaries / infinite creases / corners: the
        regular basis on control points with ghosts (stam.py ``boundary_control``)."""
        rules = self.rules
        x, xu, xv = (np.zeros((len(faces), 3)) for _ in range(3))
        corner = state.boundary_corner[faces]
        for r in np.unique(corner):
            pick = np.flatnonzero(corner == r)
            unique, inverse = np.unique(faces[pick], return_inverse=True)
            control = rules.boundary_control(state.level.topology, state.positions, unique,
                                             r, state.sharp_e)[inverse]
            rot = rules.ROT_M[r]
            q = p[pick] @ rot.T + rules.ROT_O[r]
            w, wu, wv = rules.basis(q, self.options)
            yu, yv = (np.einsum("nk,nkd->nd", b, control) for b in (wu, wv))
            x[pick] = np.einsum("nk,nkd->nd", w, control)
            xu[pick] = rot[0, 0] * yu + rot[1, 0] * yv
            xv[pick] = rot[0, 1] * yu + rot[1, 1] * yv
        return x, xu, xv

    def _extraordinary(self, state, faces, p):
        rules = self.rules
        x, xu, xv = (np.zeros((len(faces), 3)) for _ in range(3))
        corner = state.ev_corner[faces]
        valence = state.valence[faces]
        for n in np.unique(valence):
            eig = eigenstructure(self.scheme_name, n, self.options)
            for r in np.unique(corner[valence == n]):
                pick = np.flatnonzero((valence == n) & (corner == r))
                unique, inverse = np.unique(faces[pick], return_inverse=True)
                control = state.control(unique, r, n, rules)[inverse]
                rot = rules.ROT_M[r]
                q = p[pick] @ rot.T + rules.ROT_O[r]
                y, yu, yv = (np.einsum("nk,nkd->nd", w, control)
                             for w in stam_weights(rules, eig, q, self.options))
                x[pick] = y
                xu[pick] = rot[0, 0] * yu + rot[1, 0] * yv
                xv[pick] = rot[0, 1] * yu + rot[1, 1] * yv
        return x, xu, xv

    def descend(self, state, faces, p, jac):
        """Refine the faces around the pending patches once; move each point
        into the child patch that holds it.  (``cage_state`` and this step are
        what adaptive.PatchGrids evaluates whole grids with.)"""
        rules = self.rules
        topology = state.level.topology
        vertices = topology.face_vertices(faces)
        sub, kept = sub_level(state.level, vertices)
        sub_faces = topology.faces_around(vertices)
        local = np.searchsorted(sub_faces, faces)
        child, step, _ = self.scheme.refine(sub, self.boundary, self.options)
        positions = step.apply(state.positions[kept])
        which = rules.which_child(p)
        mm, oo = rules.CHILD_M[which], rules.CHILD_O[which]
        new_faces = rules.child_face(sub.topology, local, which)
        new_p = np.einsum("nij,nj->ni", mm, p) + oo
        new_jac = np.einsum("nij,njk->nik", mm, jac)
        return (_State(child, positions, rules, self.scheme, self.boundary),
                new_faces, new_p, new_jac)

    # ------------------------------------------------------ per-vertex limits
    def vertex_limit(self, levels, *, strict=True):
        """LimitSample at every vertex of ``subdivide(mesh, scheme, levels, limit=True)``
        (same order): the exact limit position, tangents and normal there.

        ``vertex_limit(L).normals`` are the limit normals to write into Blender
        as custom normals of that result (cast to float32 there).  ``strict=False``
        gives NaN rows where the surface has no tangent plane (see the module
        docstring) instead of raising."""
        levels = check_levels(levels)
        strict = check_bool(strict, "strict")
        depth = max(levels, self.patch_level) - self.patch_level
        refiner = Refiner(self.cage, self.scheme_name, self.patch_level + depth,
                          boundary=self.boundary, use_creases=self.use_creases,
                          max_faces=None, **self._user_options())
        topology = refiner.topology
        rules = self.rules
        faces = np.arange(self.patch_mesh.n_faces, dtype=INDEX)
        a = np.broadcast_to(np.eye(2), (len(faces), 2, 2)).copy()
        b = np.zeros((len(faces), 2))
        for _ in range(depth):
            faces, a, b = child_frames(rules, faces, a, b)
        patch_of = faces // (rules.children ** depth)
        first = np.full(topology.n_vertices, -1, INDEX)
        first[topology.corner_verts[::-1]] = np.arange(topology.n_corners - 1, -1, -1)
        loose = first < 0                  # vertices of no face: they stay, with no normal
        corner = first[~loose]
        face = topology.corner_faces[corner]
        local = corner - topology.face_offsets[face]
        params = np.einsum("nij,nj->ni", a[face], rules.CORNER_PARAMS[local]) + b[face]
        params = np.round(params * 2.0 ** depth) / 2.0 ** depth     # dyadic, exactly
        sample = self.evaluate(patch_of[face], params[:, 0], params[:, 1], strict=strict)
        if loose.any():
            rows = [np.full((topology.n_vertices, 3), np.nan) for _ in range(4)]
            for full, part in zip(rows, (sample.positions, sample.du, sample.dv,
                                         sample.normals)):
                full[~loose] = part
            rows[0][loose] = refiner.evaluate(self.cage.positions)[loose]
            sample = LimitSample(*rows)
        sample = _refuse_missing_tangents(sample, strict)
        if levels < self.patch_level:      # vertex points keep their indices
            keep = self._n_prepared
            sample = LimitSample(sample.positions[:keep], sample.du[:keep], sample.dv[:keep],
                                 sample.normals[:keep])
        return sample

    def vertex_normals(self, levels, *, strict=True):
        """(N_L, 3) unit limit normals at the vertices of
        ``subdivide(mesh, scheme, levels, limit=True)`` (NaN rows outside the
        scope when ``strict=False``)."""
        return self.vertex_limit(levels, strict=strict).normals

    def _user_options(self):
        if self.scheme_name == "loop":
            return {k: self.options[k] for k in ("triangulate", "beta")}
        return {}


def _probe(params, local, jac, depth):
    """A parameter 0.3·2^-PROBE_DEPTH from the vertex (local (0, 0)) the
    points ``params`` got stuck at, along the diagonal of the face holding
    them: the faces at a vertex are corner children of each other, so the
    diagonal stays inside them up to the level the vertex was made."""
    inverse = np.linalg.inv(jac)                      # local -> patch parameters
    vertex = params - np.einsum("nij,nj->ni", inverse, local)
    step = np.einsum("nij,j->ni", inverse, np.full(2, 0.3 * 2.0 ** (depth - PROBE_DEPTH)))
    return vertex + step


def _unit(vectors):
    length = np.linalg.norm(vectors, axis=1, keepdims=True)
    unit = np.divide(vectors, length, out=np.zeros_like(vectors), where=length > 0)
    unit[np.isnan(length[:, 0])] = np.nan
    return unit


def _at_vertices_without_patch(rows, exact, du, dv, normals):
    """At a vertex that never gets a patch the parametric derivatives need not
    exist (they vanish or diverge when the subdominant eigenvalue is not 1/2).
    There the normal is the exact one of vertex_tangents.py, and du / dv are
    the derivatives 2^-OFFSET_DEPTH into the face projected onto its tangent
    plane: directions in it, not derivatives.  NaN where vertex_tangents.py
    finds no tangent plane."""
    n = exact[rows]
    normals[rows] = n
    for d in (du, dv):
        d[rows] -= np.einsum("ij,ij->i", d[rows], n)[:, None] * n
    missing = np.flatnonzero(rows)[np.isnan(n).any(axis=1)]
    for array in (du, dv, normals):
        array[missing] = np.nan


def feature_vertices(refiner):
    """(N,) bool: vertices on a boundary or an infinitely sharp edge, or with an
    infinitely sharp vertex crease, at the refiner's last level."""
    topology, level = refiner.topology, refiner.level
    sharp = topology.boundary_edges | (level.edge_s >= sh.INFINITE)
    feature = np.zeros(topology.n_vertices, dtype=bool)
    feature[topology.edges[sharp].ravel()] = True
    return feature | (level.vertex_s >= sh.INFINITE)


def _refuse_missing_tangents(sample, strict):
    """strict: refuse vertices where the limit surface has no exact tangent
    plane (NaN rows; vertex_tangents.py lists where)."""
    missing = np.isnan(sample.normals).any(axis=1)
    if strict and missing.any():
        raise OptionError(f"vertex {int(np.flatnonzero(missing)[0])} has no exact tangent plane "
                          f"(an interior valence-2 vertex, a cone point or a corner whose "
                          f"faces meet at an angle); use strict=False for NaN rows there")
    return sample


def limit_evaluate(mesh, scheme, face_ids, u, v, **options):
    """``LimitEvaluator(mesh, scheme, **options).evaluate(face_ids, u, v)``."""
    return LimitEvaluator(mesh, scheme, **options).evaluate(face_ids, u, v)


__all__ = ["LimitEvaluator", "LimitSample", "limit_evaluate", "MAX_DEPTH", "SCHEMES"]
