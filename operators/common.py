# SPDX-License-Identifier: GPL-3.0-or-later
"""What the operators, the live modifier and the panels share: the enum items
of the schemes, boundary and UV smoothing modes, the scheme facts the panels
show, the level and face-count limits, the properties built from them, and
the text of an operator's error."""

from bpy.props import BoolProperty, EnumProperty, IntProperty

from .. import schemes
from ..pipeline.labels import scheme_label
from . import core_names

__all__ = ["MAX_LEVELS", "CONFIRM_FACES", "SCHEME_ITEMS", "UV_SMOOTH_ITEMS", "BOUNDARY_ITEMS",
           "scheme_label", "scheme_option_names", "smooths_uvs", "operator_error", "scheme_property",
           "levels_property", "boundary_property", "uv_smooth_property",
           "use_creases_property", "limit_surface_property", "SubdivideProperties"]

MAX_LEVELS = 6               # the most levels a property offers
CONFIRM_FACES = 2_000_000    # invoke asks before making more faces than this

# Built once at import time: Blender keeps references to the strings of
# static enum items, so they must not be rebuilt on the fly.
SCHEME_ITEMS = tuple(
    (name, scheme_label(name), f"Subdivide with the {scheme_label(name)} scheme")
    for name in schemes.SCHEMES
)

# Blender's UV Smooth menu, with the core's names (schemes.UV_SMOOTH_MODES).
UV_SMOOTH_ITEMS = (
    ("none", "None", "UVs are not smoothed, boundaries are kept sharp"),
    ("preserve_corners", "Keep Corners", "UVs are smoothed, corners on discontinuous "
     "boundary are kept sharp"),
    ("preserve_corners_and_junctions", "Keep Corners, Junctions",
     "UVs are smoothed, corners on discontinuous boundary and junctions of 3 or more "
     "regions are kept sharp"),
    ("preserve_corners_junctions_and_concave", "Keep Corners, Junctions, Concave",
     "UVs are smoothed, corners on discontinuous boundary, junctions of 3 or more "
     "regions and darts and concave corners are kept sharp"),
    ("preserve_boundaries", "Keep Boundaries", "UVs are smoothed, boundaries are kept sharp"),
    ("smooth_all", "All", "UVs and boundaries are smoothed"),
)
assert tuple(item[0] for item in UV_SMOOTH_ITEMS) == tuple(schemes.UV_SMOOTH_MODES)

BOUNDARY_ITEMS = (
    ("edge_only", "All",
     "Smooth boundaries, including corners (Blender's \"All\")"),
    ("edge_and_corner", "Keep Corners",
     "Smooth boundaries, but keep corners sharp (Blender's \"Keep Corners\")"),
)


# ------------------------------------------------------------ scheme facts
def scheme_option_names(name):
    """The scheme's own options (tension, triangulate, ...), in its order."""
    return tuple(core_names.get_scheme(name).options)


def smooths_uvs(name):
    """True when the scheme smooths UV maps (face-varying rules); the others
    carry them linearly, whatever the UV Smooth mode."""
    return bool(core_names.get_scheme(name).face_varying)


def operator_error(err):
    """The text of a Blender operator's RuntimeError, without Blender's
    "Error: " before each line (lines joined by "; ")."""
    lines = [line.strip() for line in str(err).strip().splitlines() if line.strip()]
    lines = [line.removeprefix("Error: ") for line in lines]
    return "; ".join(lines) or type(err).__name__


# -------------------------------------------------------------- properties
def scheme_property(description, *, default="catmull_clark", **options):
    return EnumProperty(name="Scheme", description=description, items=SCHEME_ITEMS,
                        default=default, **options)


def levels_property(description, *, name="Levels", default=1, min=1, max=MAX_LEVELS,
                    **options):
    return IntProperty(name=name, description=description, default=default, min=min,
                       max=max, **options)


def boundary_property(description="Controls how open boundaries are smoothed", **options):
    return EnumProperty(name="Boundary Smooth", description=description, items=BOUNDARY_ITEMS,
                        default="edge_only", **options)


def uv_smooth_property(description, **options):
    return EnumProperty(name="UV Smooth", description=description, items=UV_SMOOTH_ITEMS,
                        default="preserve_boundaries", **options)


def use_creases_property(description="Use the mesh's edge and vertex creases", **options):
    return BoolProperty(name="Use Creases", description=description, default=True, **options)


def limit_surface_property(description="Place vertices on the scheme's limit surface",
                           **options):
    return BoolProperty(name="Use Limit Surface", description=description, default=False,
                        **options)


class SubdivideProperties:
    """The settings every subdivide operator shares (a mix-in: Blender also
    registers the annotated properties of an operator's base classes)."""

    scheme: scheme_property("Subdivision scheme")
    levels: levels_property("Number of subdivision steps")
    boundary: boundary_property()
    use_limit_surface: limit_surface_property()
    use_creases: use_creases_property()
