"""Refiner: refine topology once, evaluate data with cached stencils.

``Refiner(mesh, scheme, levels)`` checks the input, refuses requests over the
face budget before allocating, refines the topology level by level and keeps
one ``LevelStencil`` per level (plus a limit stencil, made on first use).
``evaluate()`` maps new cage positions through those tables without touching
the topology again,
which is what animation and live editing need; ``result()`` is the refined
PolyMesh with creases and attributes carried (``carry.py``).  Like
OpenSubdiv's ``Far::TopologyRefiner`` with its ``StencilTable``.

``prepare`` makes the mesh a scheme refines (as it is, triangulated, or
quadrangulated by one linear quad split) and says where its faces and points
come from; every operation that refines calls it.
"""

from dataclasses import dataclass

import numpy as np

from ..catalog import get_scheme
from ..catalog.base import QUADRANGULATE, TRIANGULATE
from ..core.checks import check_finite_result, huge_exponent, real_array
from ..core.errors import BudgetError, OptionError
from ..core.mesh import INDEX, REAL, PolyMesh, take_or_zero
from ..core.stencil import compose_levels
from ..core.threads import in_order
from ..core.topology import Topology
from ..refinement.fvar import FVarRefinement, uv_groups
from ..refinement.triangulate import triangulate
from ..rules import sharpness as sh
from ..rules.options import (DEFAULT_UV_SMOOTH, check_bool, check_boundary, check_levels,
                             check_mesh, check_uv_smooth, count_text, face_budget)
from .carry import carry_corners, carry_points


@dataclass
class Prepared:
    """The mesh a scheme refines, made from the input by ``prepare``.

    ``step`` is the LevelStencil from the input's points to its points (None
    when the points are the input's), ``face_origin`` the input face of each
    of its faces."""
    mesh: PolyMesh
    step: object
    face_origin: np.ndarray


def prepare(mesh, scheme, options):
    """``Prepared`` for ``scheme`` (an object from the catalog) and its checked
    options: what ``scheme.preparation`` asks for."""
    how = scheme.preparation(mesh, options)
    faces = np.arange(mesh.n_faces, dtype=INDEX)
    if how == QUADRANGULATE:      # splits.quad_split: child face c from parent corner c
        return Prepared(*quadrangulate(mesh), np.repeat(faces, mesh.face_sizes))
    prepared = triangulate(mesh) if how == TRIANGULATE else mesh
    if prepared.n_faces == mesh.n_faces:
        return Prepared(prepared, None, faces)
    # triangulate keeps each face's n - 2 triangles together, in order
    return Prepared(prepared, None, np.repeat(faces, mesh.face_sizes - 2))


def quadrangulate(mesh):
    """(quad mesh, LevelStencil from ``mesh``'s points): Simple subdivision's one
    linear quad split, creases carried without decay (it is not a smoothing level)."""
    refiner = Refiner(mesh, "simple", 1, use_creases=False, max_faces=max(mesh.n_corners, 1))
    quads = refiner.result()
    quads.edge_creases = take_or_zero(mesh.edge_creases, refiner.level.origin("edge"))
    quads.vertex_creases = np.concatenate(
        [mesh.vertex_creases, np.zeros(quads.n_vertices - mesh.n_vertices)])
    quads.metadata = dict(mesh.metadata)
    return quads, refiner.steps[0]


class _CageEvaluation:
    """The cage's positions carried through each step as soon as it is built,
    on a worker thread, while the refiner builds the next level: the same
    operations, in the same order, as ``Refiner.evaluate``."""

    def __init__(self, positions):
        self.executor = in_order()
        self.columns = np.ascontiguousarray(positions.T)
        self.future = None

    def push(self, step):
        if self.executor is None:
            self._apply(step, None)
        else:
            self.future = self.executor.submit(self._apply, step, self.future)

    def _apply(self, step, before):
        if before is not None:
            before.result()
        with np.errstate(over="ignore", invalid="ignore"):     # checked by result()
            self.columns = step.apply_columns(self.columns)

    def positions(self):
        if self.future is not None:
            self.future.result()
        return self.columns.T


class Refiner:
    """Refined topology and cached stencils for one cage, scheme and level count.

    ``evaluate_cage=True`` (what ``subdivide`` and the live modifier use, which
    call ``result()`` next) carries the cage's positions through each level
    on a second thread while the next level is refined; ``result()`` then
    only waits for them (positions as the cage had at construction)."""

    def __init__(self, mesh, scheme, levels=1, *, boundary="edge_only", limit=False,
                 use_creases=True, max_faces=None, uv_smooth=DEFAULT_UV_SMOOTH,
                 evaluate_cage=False, **options):
        check_mesh(mesh, "Refiner").validate()
        self.scheme = get_scheme(scheme)
        self.levels = check_levels(levels)
        self.boundary = check_boundary(boundary)
        self.limit = check_bool(limit, "limit")
        use_creases = check_bool(use_creases, "use_creases")
        evaluate_cage = check_bool(evaluate_cage, "evaluate_cage")
        self.uv_smooth = check_uv_smooth(uv_smooth)
        self.options = self.scheme.check_options(options)
        budget = face_budget(max_faces)
        self.cage, self.base_vertices = mesh, mesh.n_vertices
        self.prepared = prepare(mesh, self.scheme, self.options)
        mesh, self.prepare_step = self.prepared.mesh, self.prepared.step
        self.mesh = mesh                     # what is refined (e.g. triangulated for Loop)
        topology = Topology.of_mesh(mesh)
        self.scheme.check_input(mesh, topology, self.options)
        predicted = self.scheme.predict_faces(topology, self.levels, self.options,
                                              budget=budget)
        if predicted > budget:
            raise BudgetError(f"{self.scheme.name} at {self.levels} levels would make "
                              f"{count_text(predicted)} faces, over the budget of "
                              f"{count_text(budget)}; lower the levels or raise the budget")
        level = self.scheme.base_level(mesh, topology, use_creases, self.options)
        cage = _CageEvaluation(self.cage.positions) if evaluate_cage else None
        if cage is not None and self.prepare_step is not None:
            cage.push(self.prepare_step)
        self.steps, self.corner_steps, self.parent_levels = [], [], []
        for _ in range(self.levels):
            self.parent_levels.append(level)
            level, step, corner_step = self.scheme.refine(level, self.boundary,
                                                          self.options)
            self.steps.append(step)
            self.corner_steps.append(corner_step)
            if cage is not None:
                cage.push(step)
        # the limit as an operator: the cage's positions go through it directly;
        # its stencil (``limit_step``) is made when re-evaluation first needs it
        self.limit_operator = (self.scheme.limit_operator(level, self.boundary, self.options)
                               if self.limit and self.levels > 0 else None)
        if cage is not None and self.limit_operator is not None:
            cage.push(self.limit_operator)
        self._cage_evaluation = cage
        self.level = level
        self._tangents = None
        self._uv_refinements = []            # FVarRefinement per UV grouping seen

    @property
    def topology(self):
        return self.level.topology

    @property
    def limit_step(self):
        """The limit stencil on the last level's vertices (None without the limit)."""
        return None if self.limit_operator is None else self.limit_operator.stencil()

    def all_steps(self):
        return ([self.prepare_step] if self.prepare_step is not None else []) + self.steps + \
            ([self.limit_step] if self.limit_operator is not None else [])

    def evaluate(self, values, *, limit=None):
        """Child values from base values (N, ...) through the cached stencils.

        ``limit=False`` stops at the last level even if the refiner pushes to the
        limit; the default follows the refiner's own ``limit``."""
        values = real_array(values, "the values to evaluate")
        if values.ndim == 0 or values.shape[0] != self.base_vertices:
            got = values.shape[0] if values.ndim else f"a single number {values}"
            raise OptionError(f"expected {self.base_vertices} values, got {got} (one row per "
                              f"cage vertex)")
        if limit is not None:
            check_bool(limit, "limit")
        shape = values.shape[1:]
        if int(np.prod(shape)) == 0:                     # (N, 0): nothing to carry
            return np.zeros((self.level.topology.n_vertices,) + shape)
        columns = np.ascontiguousarray(values.reshape(len(values), int(np.prod(shape))).T)
        if self.prepare_step is not None:
            columns = self.prepare_step.apply_columns(columns)
        for step in self.steps:
            columns = step.apply_columns(columns)
        if self.limit_operator is not None and limit is not False:
            columns = self.limit_step.apply_columns(columns)
        return columns.T.reshape((len(columns[0]),) + shape)

    def _evaluate_once(self, positions):
        """``evaluate(positions)`` for a first evaluation, as ``evaluate_cage``
        computes it: the limit through its operator, without making its
        stencil (the two agree to round-off, about 1e-15, where the limit
        walks down semi-sharp creases, darts and valence-2 vertices)."""
        at_level = self.evaluate(positions, limit=False)
        if self.limit_operator is None:
            return at_level
        return self.limit_operator.apply_columns(np.ascontiguousarray(at_level.T)).T

    def limit_normals(self, positions=None):
        """(N', 3) unit normals of the limit surface at the result's vertices, from
        the scheme's limit tangent masks (T1 x T2)."""
        if self.levels == 0 or not hasattr(self.scheme, "tangent_masks"):
            raise OptionError(f"{self.scheme.name} has no limit tangent masks")
        if self._tangents is None:
            self._tangents = self.scheme.limit_tangents(self.level, self.boundary,
                                                        self.options)
        positions = self.cage.positions if positions is None else positions
        at_level = self.evaluate(positions, limit=False)
        at_level = np.ldexp(at_level, -huge_exponent(at_level))   # (no overflow near 1e308)
        t1, t2 = (t.apply(at_level) for t in self._tangents)
        normals = np.cross(t1, t2)
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)

    def evaluate_corners(self, values):
        """Per-corner data (C, ...) carried linearly to the child corners."""
        values = np.asarray(values, dtype=REAL)
        for index, step in enumerate(self.corner_steps):
            if callable(step):           # built on first use: most meshes carry no UVs
                step = self.corner_steps[index] = step()
            values = step.apply(values)
        return values

    @property
    def uv_smooth_used(self):
        """The UV smoothing the result gets: the requested mode where the scheme
        refines face-varying data with its own masks (``face_varying``), else
        "none" (linear, ``evaluate_corners``)."""
        if self.levels == 0 or not getattr(self.scheme, "face_varying", False):
            return "none"
        return self.uv_smooth

    def evaluate_uv(self, uv):
        """A UV map (C, 2) of the refined mesh's corners -> the result's corners,
        with ``uv_smooth`` (schemes/refinement/fvar.py).  The FVar stencils are built once
        per grouping of corners into UV values and cached: re-evaluating with
        moved UVs that keep their seams only applies them."""
        if self.uv_smooth_used == "none":
            return self.evaluate_corners(uv)
        uv = np.asarray(uv, dtype=REAL)
        topology = self.parent_levels[0].topology
        group = uv_groups(topology, uv)
        for refinement in self._uv_refinements:
            if np.array_equal(refinement.group, group):
                return refinement.apply(uv)
        refinement = FVarRefinement(topology, group, self.parent_levels, self.level,
                                    self.scheme, self.boundary, self.options,
                                    self.uv_smooth, limit=self.limit)
        self._uv_refinements.append(refinement)
        return refinement.apply(uv)

    def stencil(self):
        """The composed child-from-base stencil (one sparse table)."""
        return compose_levels(self.all_steps())

    def result(self, positions=None):
        """The refined PolyMesh, with creases and attributes carried.

        ``positions`` are the cage's (default: the cage the refiner was built on)."""
        cage, mesh = self.cage, self.mesh
        given = positions is not None
        if not given and self._cage_evaluation is not None:
            positions, self._cage_evaluation = self._cage_evaluation.positions(), None
        elif not given:
            with np.errstate(over="ignore", invalid="ignore"):     # reported just below
                positions = self._evaluate_once(cage.positions)
        if not given:
            positions = np.ascontiguousarray(check_finite_result(positions, cage.positions))
        level, topology = self.level, self.level.topology
        edge_creases = sh.sharpness_to_crease(level.edge_s)
        carried = sh.carried_vertex_sharpness(level.vertex_s, topology.edges,
                                              level.edge_s, topology.n_vertices)
        vertex_creases = sh.sharpness_to_crease(carried)
        metadata = {**mesh.metadata, **level.metadata, "uv_smooth": self.uv_smooth_used}
        if given:            # the caller's positions: copied and checked as usual
            out = PolyMesh(positions, topology.face_offsets, topology.corner_verts,
                           edges=topology.edges, corner_edges=topology.corner_edges,
                           edge_creases=edge_creases, vertex_creases=vertex_creases,
                           metadata=metadata, validate=False)
        else:                # only the refiner's own arrays: not converted or re-checked
            out = PolyMesh.trusted(positions, topology.face_offsets, topology.corner_verts,
                                   topology.edges, topology.corner_edges, edge_creases,
                                   vertex_creases, metadata)
        out.uv_maps = {name: self.evaluate_uv(uv) for name, uv in mesh.uv_maps.items()}
        out.point_attributes = {name: carry_points(self, values, mesh.point_attributes[name])
                                for name, values in cage.point_attributes.items()}
        out.corner_attributes = {name: carry_corners(self, values)
                                 for name, values in mesh.corner_attributes.items()}
        out.face_attributes = {name: np.asarray(values)[level.origin("face")]
                               for name, values in mesh.face_attributes.items()}
        out.edge_attributes = {name: take_or_zero(values, level.origin("edge"))
                               for name, values in mesh.edge_attributes.items()}
        return out


__all__ = ["Refiner", "Prepared", "prepare", "quadrangulate"]
