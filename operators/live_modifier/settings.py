# SPDX-License-Identifier: GPL-3.0-or-later
"""The live modifier's settings: inputs of its Geometry Nodes modifier.

Every setting is an input socket of the carrier node group (``SETTINGS``), so
it sits in the modifier's own box, and Blender copies, renames, applies,
removes, animates, links and overrides it with the modifier.  The handler
reads them; ``CarrierSettings`` is the Python view of one modifier's inputs
(reading and writing them by name).  ``SubdivisionSchemesResult`` marks the
hidden helper objects (results and stack inputs) and names their cage.
"""

from dataclasses import dataclass, field

import bpy
from bpy.props import BoolProperty, StringProperty

from ... import schemes
from ..common import (BOUNDARY_ITEMS, MAX_LEVELS, SCHEME_ITEMS, UV_SMOOTH_ITEMS,
                      scheme_option_names)

__all__ = ["Setting", "SETTINGS", "SETTING_NAMES", "PANELS", "CarrierSettings",
           "SubdivisionSchemesResult", "classes"]


@dataclass(frozen=True)
class Setting:
    """One input of the carrier: ``key`` is its Python name, ``label`` the
    socket's name in the modifier box."""
    key: str
    label: str
    kind: str                    # "MENU", "INT", "FLOAT" or "BOOLEAN"
    default: object
    description: str
    panel: str = ""              # "" or the name of the panel it sits in
    items: tuple = ()            # MENU: (value, label, description)
    limits: dict = field(default_factory=dict)   # min_value, max_value


BETA_ITEMS = (("loop", "Loop", "Loop's original vertex weight"),
              ("warren", "Warren", "Warren's simplified vertex weight"))
VARIANT_ITEMS = (("modified", "Modified", "Zorin, Schröder and Sweldens 1996"),
                 ("classic", "Classic", "Dyn, Levin and Gregory 1990"))
WEIGHT_ITEMS = (("doo_sabin", "Doo-Sabin", "Doo and Sabin's weights"),
                ("catmull_clark", "Catmull-Clark", "Catmull and Clark's weights"))
OPTIONS, ADVANCED, ADAPTIVE = "Scheme Options", "Advanced", "Adaptive"
PANELS = (OPTIONS, ADVANCED, ADAPTIVE)

SETTINGS = (
    Setting("scheme", "Scheme", "MENU", "catmull_clark", "Subdivision scheme",
            items=SCHEME_ITEMS),
    Setting("levels", "Levels Viewport", "INT", 1, "Number of subdivisions in the viewport",
            limits={"min_value": 0, "max_value": MAX_LEVELS}),
    Setting("render_levels", "Render", "INT", 2, "Number of subdivisions when rendering",
            limits={"min_value": 0, "max_value": MAX_LEVELS}),
    Setting("use_limit_surface", "Use Limit Surface", "BOOLEAN", False,
            "Place vertices on the scheme's limit surface"),
    Setting("triangulate", "Triangulate", "BOOLEAN", True,
            "Triangulate quads and n-gons first (triangle schemes)", OPTIONS),
    Setting("quadrangulate", "Quadrangulate", "BOOLEAN", True,
            "Split non-quads into quads first (Kobbelt)", OPTIONS),
    Setting("loop_beta", "Loop Beta", "MENU", "loop", "Loop's vertex weight formula",
            OPTIONS, BETA_ITEMS),
    Setting("butterfly_tension", "Butterfly Tension", "FLOAT", 0.0,
            "Butterfly tension w (0: the modified butterfly)", OPTIONS,
            limits={"min_value": -1.0 / 16.0, "max_value": 1.0 / 8.0}),
    Setting("butterfly_variant", "Butterfly Variant", "MENU", "modified",
            "Butterfly rule set", OPTIONS, VARIANT_ITEMS),
    Setting("kobbelt_tension", "Kobbelt Tension", "FLOAT", 1.0 / 16.0,
            "Kobbelt's 4-point tension w", OPTIONS,
            limits={"min_value": 0.0, "max_value": (5 ** 0.5 - 1) / 8}),
    Setting("doo_sabin_weights", "Doo-Sabin Weights", "MENU", "doo_sabin",
            "Doo-Sabin's corner point weights", OPTIONS, WEIGHT_ITEMS),
    Setting("use_creases", "Use Creases", "BOOLEAN", True,
            "Use the mesh's edge and vertex creases", ADVANCED),
    Setting("boundary", "Boundary Smooth", "MENU", "edge_only",
            "Controls how open boundaries are smoothed", ADVANCED, BOUNDARY_ITEMS),
    Setting("uv_smooth", "UV Smooth", "MENU", "preserve_boundaries",
            "How UV maps are smoothed (schemes with face-varying smoothing)", ADVANCED,
            UV_SMOOTH_ITEMS),
    Setting("use_adaptive", "Adaptive (Camera)", "BOOLEAN", False,
            "Viewport: refine by projected size in the active camera, on the limit "
            "surface, crack-free (Catmull-Clark and Loop)", ADAPTIVE),
    Setting("adaptive_pixels", "Pixel Tolerance", "FLOAT", 8.0,
            "Largest projected size of a face, in pixels", ADAPTIVE,
            limits={"min_value": 0.1, "max_value": 1000.0}),
    Setting("adaptive_max_level", "Max Level", "INT", 4, "Finest adaptive level", ADAPTIVE,
            limits={"min_value": 0, "max_value": MAX_LEVELS}),
)
SETTING_NAMES = tuple(setting.key for setting in SETTINGS)
_BY_KEY = {setting.key: setting for setting in SETTINGS}


class CarrierSettings:
    """A carrier modifier's settings by name (``settings.levels = 2``): reads
    and writes the modifier's inputs through ``carrier.py``."""

    def __init__(self, mod, read, write):
        object.__setattr__(self, "modifier", mod)
        object.__setattr__(self, "_read", read)
        object.__setattr__(self, "_write", write)

    def __getattr__(self, key):
        if key not in _BY_KEY:
            raise AttributeError(f"a Subdivision Schemes modifier has no setting {key!r}")
        return self._read(self.modifier, _BY_KEY[key])

    def __setattr__(self, key, value):
        if key not in _BY_KEY:
            raise AttributeError(f"a Subdivision Schemes modifier has no setting {key!r}")
        self._write(self.modifier, _BY_KEY[key], value)

    def values(self):
        """{key: value} of every setting (one read of each input)."""
        return {key: getattr(self, key) for key in SETTING_NAMES}

    # ------------------------------------------------------------ derived
    def option_property(self, option):
        """The setting that holds the scheme's option ``option``:
        "<scheme>_<option>" when that exists, else "<option>"."""
        own = f"{self.scheme}_{option}"
        return own if own in _BY_KEY else option

    def scheme_options(self):
        """The scheme's own options, read from the settings."""
        return {option: getattr(self, self.option_property(option))
                for option in scheme_option_names(self.scheme)}

    def core_options(self):
        """Keyword arguments of ``schemes.Refiner`` besides scheme and levels."""
        return dict(boundary=self.boundary, limit=self.use_limit_surface,
                    use_creases=self.use_creases, uv_smooth=self.uv_smooth,
                    **self.scheme_options())

    def refiner_key(self, levels):
        """What a uniform result at ``levels`` depends on."""
        return (self.scheme, levels, self.use_creases, self.boundary, self.uv_smooth,
                self.use_limit_surface, tuple(sorted(self.scheme_options().items())))

    def adaptive_key(self):
        """What an adaptive tessellator depends on (besides the camera)."""
        return ("adaptive", self.scheme, self.use_creases, self.boundary,
                tuple(sorted(self.scheme_options().items())))

    def adaptive_available(self):
        """Adaptive tessellation needs the scheme's limit evaluator."""
        return self.scheme in schemes.LIMIT_SCHEMES

    def uses_adaptive(self):
        return self.use_adaptive and self.adaptive_available()

    def separate_render_result(self):
        """True when the render result differs from the viewport one."""
        return self.render_levels != self.levels or self.uses_adaptive()


class SubdivisionSchemesResult(bpy.types.PropertyGroup):
    """Marks a hidden helper object of a carrier: its result (``role``
    "viewport" or "render") or the input it evaluates the modifiers above the
    carrier on ("viewport_input", "render_input").  ``owner_name`` is the cage's
    name when it was last claimed: a name, not a pointer, so the helper does
    not keep a deleted cage alive."""

    is_result: BoolProperty(default=False, options={'HIDDEN'})
    role: StringProperty(default="", options={'HIDDEN'})
    owner_name: StringProperty(default="", options={'HIDDEN'},
                          description="The cage object whose modifier this serves")


classes = (SubdivisionSchemesResult,)
