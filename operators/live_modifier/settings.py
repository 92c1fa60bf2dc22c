# SPDX-License-Identifier: GPL-3.0-or-later
"""The live modifier's settings, stored on the cage object.

``SubdivisionSchemesSettings`` is one entry of the object's collection
``subdivision_schemes_modifiers`` (named after its modifier), so the
settings are saved, undone and animated with the cage (hidden objects'
animation is not evaluated); changing one schedules an update.
``SubdivisionSchemesResult`` marks a hidden result object and its cage.
"""

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, PointerProperty

from ... import schemes
from ..common import (boundary_property, levels_property, limit_surface_property,
                      scheme_option_names, scheme_property, use_creases_property,
                      uv_smooth_property)
from .cache import state
from .scheduling import schedule

__all__ = ["SubdivisionSchemesResult", "SubdivisionSchemesSettings", "classes"]


def _on_setting_changed(self, context):
    if not state.busy:
        schedule(self.id_data, full=True)


def _setting(prop, *args, **kwargs):
    """A property (``bpy.props`` or a ``common`` one) that schedules an update."""
    return prop(*args, update=_on_setting_changed, **kwargs)


class SubdivisionSchemesResult(bpy.types.PropertyGroup):
    """Marks a hidden result object and the cage it belongs to."""

    is_result: BoolProperty(default=False, options={'HIDDEN'})
    owner: PointerProperty(type=bpy.types.Object, options={'HIDDEN'},
                           description="The cage object whose modifier this serves")


class SubdivisionSchemesSettings(bpy.types.PropertyGroup):
    """Settings of one live modifier, in the cage object's collection
    ``subdivision_schemes_modifiers`` (named after the modifier), so that they
    are saved, undone and animated with the cage."""

    viewport_result: PointerProperty(type=bpy.types.Object, options={'HIDDEN'})
    render_result: PointerProperty(type=bpy.types.Object, options={'HIDDEN'})

    scheme: _setting(scheme_property, "Subdivision scheme")
    levels: _setting(levels_property, "Number of subdivisions in the viewport",
                     name="Levels Viewport", min=0)
    render_levels: _setting(levels_property, "Number of subdivisions when rendering",
                            name="Render", default=2, min=0)
    use_creases: _setting(use_creases_property)
    boundary: _setting(boundary_property, "How open boundaries are smoothed")
    uv_smooth: _setting(uv_smooth_property,
                        "How UV maps are smoothed (schemes with face-varying smoothing)")
    use_limit_surface: _setting(limit_surface_property)
    # Adaptive: the viewport result tessellated on the limit surface from the
    # active camera (Catmull-Clark and Loop; operators/adaptive.py).
    use_adaptive: _setting(BoolProperty, name="Adaptive (Camera)", default=False,
                           description="Viewport: refine by projected size in the active "
                                       "camera, on the limit surface, crack-free "
                                       "(Catmull-Clark and Loop)")
    adaptive_pixels: _setting(FloatProperty, name="Pixel Tolerance", default=8.0, min=0.1,
                              soft_max=64.0,
                              description="Largest projected size of a face, in pixels")
    adaptive_max_level: _setting(levels_property, "Finest adaptive level", name="Max Level",
                                 default=4, min=0)
    # Scheme options: "<scheme>_<option>" where the default differs per scheme
    # (see option_property).
    triangulate: _setting(BoolProperty, name="Triangulate", default=True,
                          description="Triangulate quads and n-gons first (triangle schemes)")
    quadrangulate: _setting(BoolProperty, name="Quadrangulate", default=True,
                            description="Split non-quads into quads first (Kobbelt)")
    loop_beta: _setting(EnumProperty, name="Beta", default="loop",
                        items=(("loop", "Loop", "Loop's original vertex weight"),
                               ("warren", "Warren", "Warren's simplified vertex weight")),
                        description="Vertex weight formula")
    butterfly_tension: _setting(FloatProperty, name="Tension", default=0.0,
                                soft_min=-0.0625, soft_max=0.1,
                                description="Butterfly tension w (0: modified butterfly)")
    butterfly_variant: _setting(EnumProperty, name="Variant", default="modified",
                                items=(("modified", "Modified", "Zorin et al. 1996"),
                                       ("classic", "Classic", "Dyn, Levin, Gregory 1990")),
                                description="Butterfly rule set")
    kobbelt_tension: _setting(FloatProperty, name="Tension", default=1.0 / 16.0,
                              min=0.0, max=(5 ** 0.5 - 1) / 8,
                              description="Kobbelt's 4-point tension w")
    doo_sabin_weights: _setting(EnumProperty, name="Weights", default="doo_sabin",
                                items=(("doo_sabin", "Doo-Sabin", "Doo-Sabin's weights"),
                                       ("catmull_clark", "Catmull-Clark",
                                        "Catmull-Clark's weights")),
                                description="Corner point weights")

    # ------------------------------------------------------------ reading
    def option_property(self, option):
        """The property that holds the scheme's option ``option``:
        "<scheme>_<option>" when that exists, else "<option>"."""
        own = f"{self.scheme}_{option}"
        return own if own in SubdivisionSchemesSettings.__annotations__ else option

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

    def copy_settings_from(self, source):
        for name in SubdivisionSchemesSettings.__annotations__:
            setattr(self, name, getattr(source, name))


classes = (SubdivisionSchemesResult, SubdivisionSchemesSettings)
