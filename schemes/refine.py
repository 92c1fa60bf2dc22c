"""Refiner and subdivide(): refine topology once, evaluate data with cached stencils.

``Refiner(mesh, scheme, levels)`` checks the input, refuses requests over the
face budget before allocating, refines the topology level by level and keeps
one ``LevelStencil`` per level (plus a limit stencil).  ``evaluate()`` maps new
cage positions through those tables without touching the topology again,
which is what animation and live editing need.  ``subdivide()`` is a
``Refiner`` used once, carrying creases and attributes onto the result.
"""

from dataclasses import dataclass, field

import numpy as np

from . import sharpness as sh
from .errors import BudgetError, OptionError
from .fvar import DEFAULT_UV_SMOOTH, FVarRefinement, check_uv_smooth, uv_groups
from .mesh import INDEX, REAL, PolyMesh, _as_positions, take_or_zero
from .stencil import compose_levels
from .topology import Topology

BOUNDARY_MODES = ("edge_only", "edge_and_corner")
_face_budget = [50_000_000]


def get_face_budget():
    """The largest number of output faces a request may produce."""
    return _face_budget[0]


def set_face_budget(max_faces):
    """Change the default face budget (50 million faces to start with)."""
    if int(max_faces) < 1:
        raise OptionError(f"the face budget must be positive, got {max_faces}")
    _face_budget[0] = int(max_faces)


@dataclass
class Level:
    """One level of refinement: topology, crease sharpness and the way back.

    ``edge_s``/``vertex_s`` are the crease-derived sharpness (decaying per level)
    without what the boundary rules add.  ``splits`` holds one Split per step
    from the base; the origins that map each element back to the base mesh
    are composed from them only when attributes need them.
    """
    topology: Topology
    edge_s: np.ndarray
    vertex_s: np.ndarray
    splits: list = field(default_factory=list)
    metadata: dict = field(default_factory=dict)

    def child(self, topology, edge_s, vertex_s, split):
        return Level(topology, edge_s, vertex_s, self.splits + [split], dict(self.metadata))

    def origin(self, kind):
        """(count,) the base element of each element of this level: kind is
        "face", "edge" (-1 for edges made inside a face), "point" or "corner"."""
        origin = None
        for split in self.splits:
            step = getattr(split, kind + "_origin")()
            origin = step if origin is None else compose_origin(origin, step)
        if origin is None:
            count = {"face": self.topology.n_faces, "edge": self.topology.n_edges,
                     "point": self.topology.n_vertices,
                     "corner": self.topology.n_corners}[kind]
            origin = np.arange(count, dtype=INDEX)
        return origin


# ------------------------------------------------------------ scheme registry
_SCHEMES = {}


def register_scheme(scheme):
    """Add a scheme object (the schemes are defined in ``registry.py``)."""
    _SCHEMES[scheme.name] = scheme
    return scheme


def scheme_names():
    return tuple(_SCHEMES)


def get_scheme(name):
    try:
        return _SCHEMES[name]
    except (KeyError, TypeError):
        raise OptionError(f"unknown scheme {name!r}; choose one of "
                          f"{', '.join(_SCHEMES)}") from None


# -------------------------------------------------------------------- refiner
class Refiner:
    """Refined topology and cached stencils for one cage, scheme and level count."""

    def __init__(self, mesh, scheme, levels=1, *, boundary="edge_only", limit=False,
                 use_creases=True, max_faces=None, uv_smooth=DEFAULT_UV_SMOOTH, **options):
        self.scheme = get_scheme(scheme)
        self.levels = _check_levels(levels)
        self.boundary = _check_boundary(boundary)
        self.limit = bool(limit)
        self.uv_smooth = check_uv_smooth(uv_smooth)
        self.options = self.scheme.check_options(options)
        budget = get_face_budget() if max_faces is None else int(max_faces)
        self.cage, self.base_vertices = mesh, mesh.n_vertices
        mesh, self.prepare_step = _prepared(self.scheme.prepare(mesh, self.options))
        self.mesh = mesh                     # what is refined (e.g. triangulated for Loop)
        topology = Topology.of_mesh(mesh)
        self.scheme.check_input(mesh, topology, self.options)
        predicted = self.scheme.predict_faces(topology, self.levels, self.options)
        if predicted > budget:
            raise BudgetError(f"{self.scheme.name} at {self.levels} levels would make "
                              f"{predicted:,} faces, over the budget of {budget:,}; "
                              f"lower the levels or raise the budget")
        level = self.scheme.base_level(mesh, topology, use_creases, self.options)
        self.steps, self.corner_steps, self.parent_levels = [], [], []
        for _ in range(self.levels):
            self.parent_levels.append(level)
            level, step, corner_step = self.scheme.refine(level, self.boundary,
                                                          self.options)
            self.steps.append(step)
            self.corner_steps.append(corner_step)
        self.limit_step = (self.scheme.limit(level, self.boundary, self.options)
                           if self.limit and self.levels > 0 else None)
        self.level = level
        self._tangents = None
        self._uv_refinements = []            # FVarRefinement per UV grouping seen

    @property
    def topology(self):
        return self.level.topology

    def all_steps(self):
        return ([self.prepare_step] if self.prepare_step is not None else []) + self.steps + \
            ([self.limit_step] if self.limit_step is not None else [])

    def evaluate(self, values, *, limit=None):
        """Child values from base values (N, ...) through the cached stencils.

        ``limit=False`` stops at the last level even if the refiner pushes to the
        limit; the default follows the refiner's own ``limit``."""
        values = np.asarray(values, dtype=REAL)
        if values.shape[0] != self.base_vertices:
            raise OptionError(f"expected {self.base_vertices} values, got {values.shape[0]}")
        shape = values.shape[1:]
        columns = np.ascontiguousarray(values.reshape(len(values), int(np.prod(shape))).T)
        if self.prepare_step is not None:
            columns = self.prepare_step.apply_columns(columns)
        for step in self.steps:
            columns = step.apply_columns(columns)
        if self.limit_step is not None and limit is not False:
            columns = self.limit_step._apply_columns(columns)
        return columns.T.reshape((len(columns[0]),) + shape)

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
        with ``uv_smooth`` (schemes/fvar.py).  The FVar stencils are built once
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
        if positions is None:
            positions = self.evaluate(cage.positions)
        level, topology = self.level, self.level.topology
        edge_creases = sh.sharpness_to_crease(level.edge_s)
        carried = sh.carried_vertex_sharpness(level.vertex_s, topology.edges,
                                              level.edge_s, topology.n_vertices)
        out = PolyMesh(positions, topology.face_offsets, topology.corner_verts,
                       edges=topology.edges, corner_edges=topology.corner_edges,
                       edge_creases=edge_creases,
                       vertex_creases=sh.sharpness_to_crease(carried),
                       metadata={**mesh.metadata, **level.metadata,
                                 "uv_smooth": self.uv_smooth_used}, validate=False)
        out.uv_maps = {name: self.evaluate_uv(uv) for name, uv in mesh.uv_maps.items()}
        out.point_attributes = {name: self._carry_points(values, mesh.point_attributes[name])
                                for name, values in cage.point_attributes.items()}
        out.corner_attributes = {name: self._carry_corners(values)
                                 for name, values in mesh.corner_attributes.items()}
        out.face_attributes = {name: np.asarray(values)[level.origin("face")]
                               for name, values in mesh.face_attributes.items()}
        out.edge_attributes = {name: take_or_zero(values, level.origin("edge"))
                               for name, values in mesh.edge_attributes.items()}
        return out

    def _carry_points(self, on_cage, on_mesh):
        """Point data as Blender's modifier carries it for Catmull-Clark and Simple
        (linear inside each face, ints rounded, bools or-ed, NaN = absent);
        other schemes: floats through the stencils, other data by origin.
        The rules are in ``carry.py``."""
        from .carry import carry_points
        return carry_points(self, on_cage, on_mesh)

    def _carry_corners(self, values):
        """Corner data: floats linearly; for Catmull-Clark and Simple ints rounded
        and bools or-ed as Blender does, for other schemes by origin (``carry.py``)."""
        from .carry import carry_corners
        return carry_corners(self, values)


def subdivide(mesh, scheme, levels=1, *, boundary="edge_only", limit=False,
              use_creases=True, max_faces=None, limit_normals=False,
              uv_smooth=DEFAULT_UV_SMOOTH, **scheme_options):
    """Subdivide ``mesh`` with ``scheme`` and return a new PolyMesh.

    The input is never modified.  ``boundary`` is ``"edge_only"`` (Blender's
    "All") or ``"edge_and_corner"`` ("Keep Corners").  ``limit=True`` moves the
    result's vertices to the limit surface; ``limit_normals=True`` adds the limit
    normals as the point attribute ``"limit_normal"`` (exact for Catmull-Clark
    and Loop, from tangent masks for the schemes that have them).  ``uv_smooth`` is Blender's UV Smooth (``UV_SMOOTH_MODES``, default
    ``"preserve_boundaries"``, "Keep Boundaries"; ``"none"`` is linear); schemes
    without face-varying rules carry UVs linearly, and ``metadata["uv_smooth"]``
    says which was used.  The result carries its creases, so subdividing it
    again continues the same surface.
    """
    if not isinstance(mesh, PolyMesh):
        raise OptionError(f"subdivide() needs a PolyMesh, got {type(mesh).__name__}")
    refiner = Refiner(mesh, scheme, levels, boundary=boundary, limit=limit,
                      use_creases=use_creases, max_faces=max_faces, uv_smooth=uv_smooth,
                      **scheme_options)
    if refiner.levels == 0:
        out = mesh.copy()
        out.metadata["uv_smooth"] = "none"
        return out
    result = refiner.result()
    if limit_normals:
        result.point_attributes["limit_normal"] = _limit_normals(
            mesh, refiner, result, boundary, use_creases, scheme_options)
    return result


def _limit_normals(mesh, refiner, result, boundary, use_creases, options):
    """(N', 3) limit normals at the result's vertices: exact for Catmull-Clark
    and Loop (evaluate.LimitEvaluator: patches, and eigen-analysis where no
    patch reaches), the scheme's tangent masks for the others.  Where the
    surface has no tangent plane (interior valence 2, cone points, corners
    whose faces meet at an angle) the masks' normal, or else the result's own
    area-weighted vertex normal."""
    from .evaluate import SCHEMES, LimitEvaluator
    name = refiner.scheme.name
    if name not in SCHEMES:
        return refiner.limit_normals()
    normals = LimitEvaluator(mesh, name, boundary=boundary, use_creases=use_creases,
                             **options).vertex_normals(refiner.levels, strict=False)
    missing = np.isnan(normals).any(axis=1)
    if missing.any():
        from .metrics import vertex_normals
        fallback = (refiner.limit_normals() if hasattr(refiner.scheme, "tangent_masks")
                    else vertex_normals(result))
        normals[missing] = fallback[missing]
    return normals


def _prepared(prepared):
    """``Scheme.prepare`` returns a mesh, or (mesh, LevelStencil from the cage's
    points to that mesh's points) when it adds points (Kobbelt's quad split)."""
    if isinstance(prepared, tuple):
        return prepared
    return prepared, None


def _check_levels(levels):
    if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)):
        raise OptionError(f"levels must be a whole number, got {levels!r}")
    if levels < 0:
        raise OptionError(f"levels must be 0 or more, got {levels}")
    return int(levels)


def _check_boundary(boundary):
    if boundary not in BOUNDARY_MODES:
        raise OptionError(f"boundary must be one of {BOUNDARY_MODES}, got {boundary!r}")
    return boundary


def compose_origin(parent_origin, child_origin):
    """Map child elements to the base through the parent's origins (-1 stays -1)."""
    return np.where(child_origin >= 0, parent_origin[np.maximum(child_origin, 0)], -1)


__all__ = ["Refiner", "subdivide", "register_scheme", "scheme_names", "get_scheme",
           "get_face_budget", "set_face_budget", "Level", "compose_origin", "INDEX",
           "_as_positions"]
