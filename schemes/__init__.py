"""Subdivision schemes on NumPy arrays; no Blender needed.

    >>> import schemes
    >>> cube = schemes.PolyMesh.from_faces(positions, faces, edge_creases={(0, 1): 1.0})
    >>> smooth = schemes.subdivide(cube, "catmull_clark", levels=2)

Relative imports only: this package is imported as ``schemes`` from the
repository root and as a subpackage of the add-on inside Blender.
"""

from .errors import (BudgetError, GeometryError, OptionError, SubdivisionError,
                     TopologyError)
from .mesh import PolyMesh
from .refine import Refiner, get_face_budget, set_face_budget, subdivide
from .fvar import UV_SMOOTH_MODES
from .stencil import LevelStencil, Stencil, compose_levels
from .topology import Topology
from .curves import subdivide_curve, CURVE_SCHEMES
from .predict import predict_faces
from . import metrics
from .evaluate import LimitEvaluator, LimitSample, limit_evaluate
from .evaluate import SCHEMES as LIMIT_SCHEMES
from . import registry as _registry  # registers the schemes
from .region import Region, split_region
from .ray import RayHit, RayIntersector, intersect_ray
from .refine import scheme_names as _scheme_names
from .bounds import control_bounds, expansion, lebesgue_constant, limit_bounds
from .adaptive import adaptive_subdivide
from .selection import subdivide_selected

SCHEMES = _scheme_names()

__all__ = ["PolyMesh", "subdivide", "Refiner", "SCHEMES", "Stencil", "LevelStencil",
           "compose_levels", "Topology", "get_face_budget", "set_face_budget",
           "SubdivisionError", "TopologyError", "GeometryError", "BudgetError",
           "OptionError", "subdivide_curve", "CURVE_SCHEMES", "UV_SMOOTH_MODES", "predict_faces",
           "metrics", "LimitEvaluator", "LimitSample", "limit_evaluate", "LIMIT_SCHEMES",
           "Region", "split_region", "RayHit", "RayIntersector", "intersect_ray",
           "lebesgue_constant", "expansion", "control_bounds", "limit_bounds",
           "adaptive_subdivide", "subdivide_selected"]
