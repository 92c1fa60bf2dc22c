"""The schemes ``subdivide`` knows, each a small object over its masks module.

A scheme object answers: which options it takes (``check_options``), which
input it accepts (``check_input``), how many faces a request makes
(``predict_faces``), the base ``Level``, one refinement step (``refine``) and
the limit stencil (``limit``).
"""

import numpy as np

from . import catmull_clark, loop
from . import sharpness as sh
from .errors import OptionError, TopologyError
from .limit import exact_limit_stencil
from .refine import Level, register_scheme
from .stencil import Stencil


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
        return {**self.options, **options}

    def prepare(self, mesh, options):
        """The mesh this scheme refines (for example triangulated); default: as is.

        A scheme that adds points here returns (mesh, step) with ``step`` a
        LevelStencil from the cage's points to the prepared mesh's points, so
        that ``Refiner.evaluate`` still takes the cage's positions."""
        return mesh

    def check_input(self, mesh, topology, options):
        """Raise TopologyError for input this scheme refuses."""

    def base_level(self, mesh, topology, use_creases, options):
        edge_s, vertex_s = sh.blender_base_sharpness(
            topology, mesh.edge_creases, mesh.vertex_creases, use_creases)
        return Level(topology, edge_s, vertex_s, metadata={"scheme": self.name})


def check_face_size(topology, size, need):
    """TopologyError naming the first face that does not have ``size`` corners."""
    sizes = topology.face_sizes
    if len(sizes) and (sizes != size).any():
        f = int(np.flatnonzero(sizes != size)[0])
        raise TopologyError(f"face {f} has {sizes[f]} corners; {need}")


class QuadSplitScheme(Scheme):
    """Schemes on Catmull-Clark's split: m-gons become m quads per level."""
    face_varying = True

    def predict_faces(self, topology, levels, options):
        return topology.n_corners * 4 ** (levels - 1) if levels else topology.n_faces

    def refine_level(self, topology, edge_s, vertex_s, options):
        """(Split, LevelStencil) of one step on any topology, from effective sharpness."""
        return catmull_clark.refine_level(topology, edge_s, vertex_s)

    def refine(self, level, boundary, options):
        topology = level.topology
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        split, step = self.refine_level(topology, edge_s, vertex_s, options)
        child = level.child(split.topology,
                            split.inherit_edge_values(sh.decrement(level.edge_s)),
                            split.inherit_point_values(sh.decrement(level.vertex_s)),
                            split)
        return child, step, split.corner_stencil

    def level_sharpness(self, level, boundary):
        return sh.effective_sharpness(level.topology, level.edge_s, level.vertex_s,
                                      boundary)


class CatmullClarkScheme(QuadSplitScheme):
    """Catmull-Clark as Blender's Subdivision Surface modifier computes it."""
    name = "catmull_clark"

    def limit(self, level, boundary, options):
        return exact_limit_stencil(level, self, boundary, options)

    def limit_masks(self, level, boundary, options):
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        return catmull_clark.limit_stencil(level.topology, edge_s, vertex_s)

    def inexact_limit_vertices(self, level, boundary, options):
        """Where the limit masks are not exact: darts, interior valence 2 and
        semi-sharp vertices or incident edges (limit.py)."""
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        return sh.limit_mask_is_inexact(level.topology, edge_s, vertex_s)


class SimpleScheme(QuadSplitScheme):
    """Blender's Simple type: Catmull-Clark's split with every edge infinitely sharp.

    Every edge and vertex is infinitely sharp, so each UV smoothing mode gives
    the linear UVs (OpenSubdiv tags every value a corner); they are carried
    linearly and the result says ``uv_smooth="none"``."""
    name = "simple"
    face_varying = False

    def level_sharpness(self, level, boundary):
        topology = level.topology
        return (np.full(topology.n_edges, sh.INFINITE),
                np.full(topology.n_vertices, sh.INFINITE))

    def limit(self, level, boundary, options):
        """The limit of Simple is the bilinear surface the vertices already lie on."""
        return Stencil.identity(level.topology.n_vertices)


class TriangleScheme(Scheme):
    """Schemes on triangle meshes; other polygons are triangulated first
    (``triangulate.py``) unless ``triangulate=False``, which refuses them."""
    options = {"triangulate": True}

    def prepare(self, mesh, options):
        if options["triangulate"]:
            from .triangulate import triangulate
            return triangulate(mesh)
        return mesh

    def check_input(self, mesh, topology, options):
        check_face_size(topology, 3, f"{self.name} needs triangles (use triangulate=True)")

    def level_sharpness(self, level, boundary):
        return sh.effective_sharpness(level.topology, level.edge_s, level.vertex_s,
                                      boundary)


class OneToFourScheme(TriangleScheme):
    """Triangle schemes on the 1-to-4 split (Loop, Butterfly)."""
    face_varying = True

    def predict_faces(self, topology, levels, options):
        return topology.n_faces * 4 ** levels

    def refine(self, level, boundary, options):
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        split, step = self.refine_level(level.topology, edge_s, vertex_s, options)
        child = level.child(split.topology,
                            split.inherit_edge_values(sh.decrement(level.edge_s)),
                            split.inherit_point_values(sh.decrement(level.vertex_s)),
                            split)
        return child, step, split.corner_stencil


class LoopScheme(OneToFourScheme):
    """Loop subdivision (OpenSubdiv's rules), Loop's β or Warren's."""
    name = "loop"
    options = {"triangulate": True, "beta": "loop"}

    def check_options(self, options):
        options = super().check_options(options)
        if options["beta"] not in loop.BETAS:
            raise OptionError(f"beta must be one of {tuple(loop.BETAS)}, "
                              f"got {options['beta']!r}")
        return options

    def refine_level(self, topology, edge_s, vertex_s, options):
        return loop.refine_level(topology, edge_s, vertex_s, options["beta"])

    def limit(self, level, boundary, options):
        return exact_limit_stencil(level, self, boundary, options)

    def limit_masks(self, level, boundary, options):
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        return loop.limit_stencil(level.topology, edge_s, vertex_s, options["beta"])

    def inexact_limit_vertices(self, level, boundary, options):
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        return sh.limit_mask_is_inexact(level.topology, edge_s, vertex_s)

    def tangent_masks(self, level, boundary, options):
        edge_s, vertex_s = self.level_sharpness(level, boundary)
        return loop.tangent_stencils(level.topology, edge_s, vertex_s)

    def limit_tangents(self, level, boundary, options):
        """(T1, T2) stencils on the level's vertices, exact as the limit positions."""
        return tuple(exact_limit_stencil(
            level, self, boundary, options,
            masks_of=lambda lv, k=k: self.tangent_masks(lv, boundary, options)[k])
            for k in (0, 1))


def check_tension(value, low, high, meaning):
    """A finite number in low..high, as float; ``meaning`` says what a typical value does."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not np.isfinite(value):
        raise OptionError(f"tension must be a number, got {value!r}")
    if not low <= value <= high:
        raise OptionError(f"tension must be in {low:.4g}..{high:.4g} ({meaning}), got {value}")
    return float(value)


for _scheme in (SimpleScheme(), CatmullClarkScheme(), LoopScheme()):
    register_scheme(_scheme)

# Schemes defined in their own modules register here, one block each.
from .butterfly import ButterflyScheme  # noqa: E402  (needs OneToFourScheme above)
register_scheme(ButterflyScheme())
from .sqrt3 import Sqrt3Scheme  # noqa: E402  (needs TriangleScheme above)
from .sqrt3_interpolating import InterpolatingSqrt3Scheme  # noqa: E402
register_scheme(Sqrt3Scheme())
register_scheme(InterpolatingSqrt3Scheme())
from .doo_sabin import DooSabinScheme  # noqa: E402  (needs Scheme above)
from .mid_edge import MidEdgeScheme  # noqa: E402
register_scheme(DooSabinScheme())
register_scheme(MidEdgeScheme())
from .kobbelt import KobbeltScheme  # noqa: E402  (needs QuadSplitScheme above)
register_scheme(KobbeltScheme())
