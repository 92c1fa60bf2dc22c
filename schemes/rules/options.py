"""Checks of the options every scheme and operation shares, and the face budget.

Levels, booleans, budgets, the mesh argument, the boundary mode (Blender's
Boundary Smooth), the UV smoothing mode (Blender's UV Smooth,
DNA_modifier_defaults.h) and tensions are checked here, once, so every entry
point refuses them with the same message (an ``OptionError`` naming the
argument and the value).  Each scheme checks its own options in ``catalog/``;
generic number and index checks are in ``core/checks.py``.
"""

import numbers

import numpy as np

from ..core.checks import count_text, short
from ..core.errors import OptionError
from ..core.mesh import PolyMesh

BOUNDARY_MODES = ("edge_only", "edge_and_corner")     # Blender's "All", "Keep Corners"
UV_SMOOTH_MODES = ("none", "preserve_corners", "preserve_corners_and_junctions",
                   "preserve_corners_junctions_and_concave", "preserve_boundaries",
                   "smooth_all")
DEFAULT_UV_SMOOTH = "preserve_boundaries"     # DNA_modifier_defaults.h
# No more levels than this are refined: every scheme multiplies a face by at
# least 1.5 per level, so a mesh with a face is far over any face budget long
# before (and a mesh without faces gains nothing from more levels).
MAX_LEVELS = 64
_face_budget = [50_000_000]


def get_face_budget():
    """The largest number of output faces a request may produce."""
    return _face_budget[0]


def set_face_budget(max_faces):
    """Change the default face budget (50 million faces to start with)."""
    _face_budget[0] = check_budget(max_faces, "the face budget")


def check_budget(value, name="max_faces"):
    """A budget (faces, points) as an int >= 1: a whole number, also as a float
    (1e6), but not NaN, infinity, a fraction, a bool or a string."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise OptionError(f"{name} must be a whole number >= 1, got {short(value)}")
    if isinstance(value, numbers.Integral):
        count = int(value)
    elif not (np.isfinite(value) and float(value).is_integer()):
        raise OptionError(f"{name} must be a whole number >= 1, got {short(value)}")
    else:
        count = int(value)
    if count < 1:
        raise OptionError(f"{name} must be a whole number >= 1, got {short(value)}")
    return count


def face_budget(max_faces):
    """``max_faces`` checked, or the default budget when it is None."""
    return get_face_budget() if max_faces is None else check_budget(max_faces)


def check_levels(levels, name="levels"):
    """``levels`` as an int in 0..MAX_LEVELS."""
    if isinstance(levels, (bool, np.bool_)) or not isinstance(levels, numbers.Integral):
        raise OptionError(f"{name} must be a whole number, got {short(levels)}")
    if levels < 0:
        raise OptionError(f"{name} must be 0 or more, got {levels}")
    if levels > MAX_LEVELS:
        raise OptionError(f"{name} must be at most {MAX_LEVELS}, got {count_text(levels)} "
                          f"(far over any face budget)")
    return int(levels)


def check_bool(value, name):
    """``value`` as a bool: True or False (NumPy's too), nothing else."""
    if not isinstance(value, (bool, np.bool_)):
        raise OptionError(f"{name} must be True or False, got {short(value)}")
    return bool(value)


def check_mesh(mesh, caller):
    """``mesh`` when it is a PolyMesh; OptionError naming ``caller`` otherwise."""
    if not isinstance(mesh, PolyMesh):
        raise OptionError(f"{caller}() needs a PolyMesh as its mesh, got "
                          f"{type(mesh).__name__}")
    return mesh


def check_boundary(boundary):
    if not isinstance(boundary, str) or boundary not in BOUNDARY_MODES:
        raise OptionError(f"boundary must be one of {BOUNDARY_MODES}, got {short(boundary)}")
    return boundary


def check_uv_smooth(mode):
    if not isinstance(mode, str) or mode not in UV_SMOOTH_MODES:
        raise OptionError(f"uv_smooth must be one of {', '.join(UV_SMOOTH_MODES)}; "
                          f"got {short(mode)}")
    return mode


def check_choice(value, name, choices):
    """``value`` when it is one of the strings ``choices``."""
    if not isinstance(value, str) or value not in choices:
        raise OptionError(f"{name} must be one of {tuple(choices)}, got {short(value)}")
    return value


def check_number(value, name, *, positive=False, minimum=None):
    """A finite real number (not a bool or a string) as float; ``positive``:
    > 0, ``minimum``: >= it."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) \
            or not np.isfinite(value):
        raise OptionError(f"{name} must be a finite number, got {short(value)}")
    if positive and not value > 0:
        raise OptionError(f"{name} must be positive, got {value}")
    if minimum is not None and not value >= minimum:
        raise OptionError(f"{name} must be {minimum} or more, got {value}")
    return float(value)


def check_tension(value, low, high, meaning):
    """A finite number in low..high, as float; ``meaning`` says what a typical value does."""
    if isinstance(value, (bool, np.bool_)) \
            or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not np.isfinite(value):
        raise OptionError(f"tension must be a number, got {short(value)}")
    if not low <= value <= high:
        raise OptionError(f"tension must be in {low:.4g}..{high:.4g} ({meaning}), got {value}")
    return float(value)
