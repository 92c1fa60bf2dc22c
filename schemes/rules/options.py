"""Checks of the options every scheme and operation shares, and the face budget.

Levels, the boundary mode (Blender's Boundary Smooth), the UV smoothing mode
(Blender's UV Smooth, DNA_modifier_defaults.h), tensions and the face budget
are checked here, once, so every entry point refuses them with the same
message.  Each scheme checks its own options in ``catalog/``.
"""

import numpy as np

from ..core.errors import OptionError

BOUNDARY_MODES = ("edge_only", "edge_and_corner")     # Blender's "All", "Keep Corners"
UV_SMOOTH_MODES = ("none", "preserve_corners", "preserve_corners_and_junctions",
                   "preserve_corners_junctions_and_concave", "preserve_boundaries",
                   "smooth_all")
DEFAULT_UV_SMOOTH = "preserve_boundaries"     # DNA_modifier_defaults.h
_face_budget = [50_000_000]


def get_face_budget():
    """The largest number of output faces a request may produce."""
    return _face_budget[0]


def set_face_budget(max_faces):
    """Change the default face budget (50 million faces to start with)."""
    if int(max_faces) < 1:
        raise OptionError(f"the face budget must be positive, got {max_faces}")
    _face_budget[0] = int(max_faces)


def check_levels(levels):
    """``levels`` as an int >= 0."""
    if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)):
        raise OptionError(f"levels must be a whole number, got {levels!r}")
    if levels < 0:
        raise OptionError(f"levels must be 0 or more, got {levels}")
    return int(levels)


def check_boundary(boundary):
    if boundary not in BOUNDARY_MODES:
        raise OptionError(f"boundary must be one of {BOUNDARY_MODES}, got {boundary!r}")
    return boundary


def check_uv_smooth(mode):
    if mode not in UV_SMOOTH_MODES:
        raise OptionError(f"uv_smooth must be one of {', '.join(UV_SMOOTH_MODES)}; "
                          f"got {mode!r}")
    return mode


def check_tension(value, low, high, meaning):
    """A finite number in low..high, as float; ``meaning`` says what a typical value does."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not np.isfinite(value):
        raise OptionError(f"tension must be a number, got {value!r}")
    if not low <= value <= high:
        raise OptionError(f"tension must be in {low:.4g}..{high:.4g} ({meaning}), got {value}")
    return float(value)
