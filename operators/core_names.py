# SPDX-License-Identifier: GPL-3.0-or-later
"""The NumPy core's names that the Blender layer uses beyond ``schemes``'
public interface, imported here only, so that they follow the core's folders
in one place."""

from ..schemes.catalog import get_scheme
from ..schemes.catalog.curves import curve_point_count, edge_chains, get_point_budget
from ..schemes.core.mesh import next_corner
from ..schemes.surface.adaptive import MAX_LEVEL as ADAPTIVE_MAX_LEVEL
from ..schemes.surface.adaptive import AdaptiveTessellator

__all__ = ["ADAPTIVE_MAX_LEVEL", "AdaptiveTessellator", "curve_point_count", "edge_chains",
           "get_point_budget", "next_corner", "get_scheme"]
