"""Layer 4, the schemes (like OpenSubdiv's ``sdc`` schemes), and the explicit
name table every entry point looks names up in.

Each module here holds one scheme's masks and its class (``base.py`` has the
base classes, which know no concrete scheme); ``curves.py`` holds the
univariate curve schemes.
"""

from ..core.errors import OptionError
from .butterfly import ButterflyScheme
from .catmull_clark import CatmullClarkScheme
from .doo_sabin import DooSabinScheme
from .kobbelt import KobbeltScheme
from .loop import LoopScheme
from .mid_edge import MidEdgeScheme
from .simple import SimpleScheme
from .sqrt3 import Sqrt3Scheme
from .sqrt3_interpolating import InterpolatingSqrt3Scheme

SCHEMES = {scheme.name: scheme for scheme in (
    SimpleScheme(), CatmullClarkScheme(), LoopScheme(), ButterflyScheme(), Sqrt3Scheme(),
    InterpolatingSqrt3Scheme(), DooSabinScheme(), MidEdgeScheme(), KobbeltScheme())}


def scheme_names():
    """The scheme names, in the table's order."""
    return tuple(SCHEMES)


def get_scheme(name):
    """The scheme object called ``name``; OptionError naming the choices otherwise."""
    try:
        return SCHEMES[name]
    except (KeyError, TypeError):
        raise OptionError(f"unknown scheme {name!r}; choose one of "
                          f"{', '.join(SCHEMES)}") from None
