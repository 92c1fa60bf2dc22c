"""Blender's Simple subdivision: Catmull-Clark's split, every edge infinitely sharp.

With every edge and vertex infinitely sharp, Catmull-Clark's masks
(subdivision-rules.md §1.3-1.5, crease and corner rules) are the linear
ones: edge midpoints, face centroids, vertices stay.  So this is Catmull-
Clark's ``refine_level`` on infinite sharpness, not a second set of masks.
"""

import numpy as np

from ..rules import sharpness as sh
from . import catmull_clark
from .base import Interpolating, QuadSplitScheme


class SimpleScheme(Interpolating, QuadSplitScheme):
    """Blender's Simple type: Catmull-Clark's split with every edge infinitely sharp.

    Every edge and vertex is infinitely sharp, so each UV smoothing mode gives
    the linear UVs (OpenSubdiv tags every value a corner); they are carried
    linearly and the result says ``uv_smooth="none"``.  The limit is the
    bilinear surface the vertices already lie on."""
    name = "simple"
    face_varying = False

    def level_sharpness(self, level, boundary):
        topology = level.topology
        return (np.full(topology.n_edges, sh.INFINITE),
                np.full(topology.n_vertices, sh.INFINITE))

    def refine_level(self, topology, edge_s, vertex_s, options):
        return catmull_clark.refine_level(topology, edge_s, vertex_s)
