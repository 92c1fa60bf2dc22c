"""The scheme base classes: what every scheme answers, and the shared defaults.

A scheme object answers: which options it takes (``check_options``), what the
mesh must first become (``preparation``: as it is, triangulated or
quadrangulated), which input it accepts (``check_input``), how many faces a
request makes (``predict_faces``), the base ``Level``, one refinement step
(``refine``) and the limit stencil (``limit``), like OpenSubdiv's
``Sdc::Scheme<>`` specialised per scheme.  These classes know no concrete
scheme; each scheme's module in this folder holds its masks and its class.
"""

import numpy as np

from ..core.errors import OptionError, TopologyError
from ..core.stencil import Stencil
from ..refinement.level import Level
from ..refinement.local_limit import KnownLimit, LimitWalk
from ..rules import sharpness as sh
from ..rules.options import check_bool

AS_IS, TRIANGULATE, QUADRANGULATE = "as_is", "triangulate", "quadrangulate"


class Scheme:
    name = ""
    options = {}          # option name -> default
    # True when ``refine_level(topology, edge_s, vertex_s, options)`` refines any
    # topology with a split whose child corners follow the parent corners, so
    # UVs get face-varying refinement with these masks (fvar.py); else linear.
    face_varying = False

    def check_options(self, options):
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            allowed = ", ".join(self.options) or "none"
            raise OptionError(f"{self.name} has no option {unknown[0]!r} "
                              f"(its options: {allowed})")
        options = {**self.options, **options}
        for name, default in self.options.items():     # every on/off option alike
            if isinstance(default, bool):
                options[name] = check_bool(options[name], name)
        return options

    def preparation(self, mesh, options):
        """What ``mesh`` becomes before it is refined: ``AS_IS``, ``TRIANGULATE``
        (refinement/triangulate.py) or ``QUADRANGULATE`` (one linear quad split,
        which adds points; the Refiner does it, refiner/refiner.py ``prepare``)."""
        return AS_IS

    def check_input(self, mesh, topology, options):
        """Raise TopologyError for input this scheme refuses."""

    def base_level(self, mesh, topology, use_creases, options):
        edge_s, vertex_s = sh.blender_base_sharpness(
            topology, mesh.edge_creases, mesh.vertex_creases, use_creases)
        return Level(topology, edge_s, vertex_s, metadata={"scheme": self.name})

    def level_sharpness(self, level, boundary):
        """(edge, vertex) effective sharpness of ``level``: its creases with the
        boundary rules added (sharpness.effective_sharpness)."""
        return sh.effective_sharpness(level.topology, level.edge_s, level.vertex_s,
                                      boundary)

    def refine(self, level, boundary, options):
        """(child Level, LevelStencil, corner stencil) of one step: ``refine_level``
        on the effective sharpness, crease sharpness decaying by one (§1.6)."""
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        split, step = self.refine_level(level.topology, edge_s, vertex_s, options)
        child = level.child(split.topology,
                            split.inherit_edge_values(sh.decrement(level.edge_s)),
                            split.inherit_point_values(sh.decrement(level.vertex_s)),
                            split)
        return child, step, split.corner_stencil

    def limit(self, level, boundary, options):
        """The limit stencil on ``level``'s vertices (``limit_operator``'s)."""
        return self.limit_operator(level, boundary, options).stencil()

    def limit_operator(self, level, boundary, options):
        """The limit as an operator: ``apply_columns`` carries values there (a
        first evaluation), ``stencil()`` is its stencil (for re-evaluation).
        Here the scheme's ``limit_masks`` where they are exact, local
        refinement elsewhere (refinement/local_limit.py ``LimitWalk``)."""
        return LimitWalk(level, self, boundary, options)

    def inexact_limit_vertices(self, level, boundary, options):
        """Where closed-form limit masks are not exact: darts, interior valence 2
        and semi-sharp vertices or incident edges (sharpness.limit_mask_is_inexact)."""
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        return sh.limit_mask_is_inexact(level.topology, edge_s, vertex_s)


def check_face_size(topology, size, need):
    """TopologyError naming the first face that does not have ``size`` corners."""
    sizes = topology.face_sizes
    if len(sizes) and (sizes != size).any():
        f = int(np.flatnonzero(sizes != size)[0])
        raise TopologyError(f"face {f} has {sizes[f]} corners; {need}")


class Interpolating:
    """Mixin of the interpolating schemes (and Simple): every vertex of every
    level is already on the limit surface, so the limit stencil is the identity."""

    def limit_operator(self, level, boundary, options):
        return KnownLimit(Stencil.identity(level.topology.n_vertices))


class QuadSplitScheme(Scheme):
    """Schemes on Catmull-Clark's split: m-gons become m quads per level.
    A subclass gives ``refine_level(topology, edge_s, vertex_s, options)``."""
    face_varying = True

    def predict_faces(self, topology, levels, options, budget=None):
        return topology.n_corners * 4 ** (levels - 1) if levels else topology.n_faces


class TriangleScheme(Scheme):
    """Schemes on triangle meshes; other polygons are triangulated first
    (``triangulate.py``) unless ``triangulate=False``, which refuses them."""
    options = {"triangulate": True}

    def preparation(self, mesh, options):
        return TRIANGULATE if options["triangulate"] else AS_IS

    def check_input(self, mesh, topology, options):
        check_face_size(topology, 3, f"{self.name} needs triangles (use triangulate=True)")


class OneToFourScheme(TriangleScheme):
    """Triangle schemes on the 1-to-4 split (Loop, Butterfly); a subclass gives
    ``refine_level``."""
    face_varying = True

    def predict_faces(self, topology, levels, options, budget=None):
        return topology.n_faces * 4 ** levels
