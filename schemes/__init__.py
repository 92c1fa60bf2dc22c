"""Subdivision schemes on NumPy arrays; no Blender needed.

    >>> import schemes
    >>> cube = schemes.PolyMesh.from_faces(positions, faces, edge_creases={(0, 1): 1.0})
    >>> smooth = schemes.subdivide(cube, "catmull_clark", levels=2)

The package is layered like OpenSubdiv (``sdc`` -> ``vtr`` -> ``far`` ->
``osd``); each folder imports only from the folders listed before it:

- ``core/``: mesh arrays, errors, topology, stencils, OBJ files, surface metrics;
- ``rules/``: scheme-independent rules: crease sharpness, the 4-point rule,
  option checks and the face budget;
- ``refinement/``: ``Level``, split patterns, triangulation, the dual
  construction, face-varying (UV) refinement, local limit refinement;
- ``catalog/``: the schemes, each with its masks and class, by name;
- ``refiner/``: ``Refiner`` (refine once, evaluate many), face prediction,
  carried data;
- ``surface/``: exact limit evaluation, bounds, regions, rays, selections,
  adaptive tessellation;
- ``api.py``: ``subdivide()``.

Relative imports only: this package is imported as ``schemes`` from the
repository root and as a subpackage of the add-on inside Blender.
"""

from .api import subdivide
from .catalog import scheme_names as _scheme_names
from .catalog.curves import CURVE_SCHEMES, subdivide_curve
from .core import metrics
from .core.errors import (BudgetError, GeometryError, OptionError, SubdivisionError,
                          TopologyError)
from .core.mesh import PolyMesh
from .core.stencil import LevelStencil, Stencil, compose_levels
from .core.topology import Topology
from .refiner.predict import predict_faces
from .refiner.refiner import Refiner
from .rules.options import UV_SMOOTH_MODES, get_face_budget, set_face_budget
from .surface.adaptive import adaptive_subdivide
from .surface.bounds import control_bounds, expansion, lebesgue_constant, limit_bounds
from .surface.evaluate import SCHEMES as LIMIT_SCHEMES
from .surface.evaluate import LimitEvaluator, LimitSample, limit_evaluate
from .surface.ray import RayHit, RayIntersector, intersect_ray
from .surface.region import Region, split_region
from .surface.selection import subdivide_selected

SCHEMES = _scheme_names()

__all__ = ["PolyMesh", "subdivide", "Refiner", "SCHEMES", "Stencil", "LevelStencil",
           "compose_levels", "Topology", "get_face_budget", "set_face_budget",
           "SubdivisionError", "TopologyError", "GeometryError", "BudgetError",
           "OptionError", "subdivide_curve", "CURVE_SCHEMES", "UV_SMOOTH_MODES", "predict_faces",
           "metrics", "LimitEvaluator", "LimitSample", "limit_evaluate", "LIMIT_SCHEMES",
           "Region", "split_region", "RayHit", "RayIntersector", "intersect_ray",
           "lebesgue_constant", "expansion", "control_bounds", "limit_bounds",
           "adaptive_subdivide", "subdivide_selected"]
