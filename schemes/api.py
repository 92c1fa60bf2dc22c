"""``subdivide()``: the one call that refines a mesh and returns the result.

It sits above the refiner and the surface evaluation: a ``Refiner`` used
once, with the exact limit normals of ``surface/evaluate.py`` added on
request, so the refiner itself never needs the evaluator.
"""

import numpy as np

from .core.metrics import vertex_normals
from .core.checks import check_finite_result
from .catalog import get_scheme
from .refiner.refiner import Refiner
from .rules.options import DEFAULT_UV_SMOOTH, check_bool, check_mesh
from .surface.evaluate import SCHEMES, LimitEvaluator


def subdivide(mesh, scheme, levels=1, *, boundary="edge_only", limit=False,
              use_creases=True, max_faces=None, limit_normals=False,
              uv_smooth=DEFAULT_UV_SMOOTH, **scheme_options):
    """Subdivide ``mesh`` with ``scheme`` and return a new PolyMesh.

    The input is never modified.  ``boundary`` is ``"edge_only"`` (Blender's
    "All") or ``"edge_and_corner"`` ("Keep Corners").  ``limit=True`` moves the
    result's vertices to the limit surface; ``limit_normals=True`` adds the limit
    normals as the point attribute ``"limit_normal"`` (exact for Catmull-Clark
    and Loop, from tangent masks for the schemes that have them).  ``uv_smooth``
    is Blender's UV Smooth (``UV_SMOOTH_MODES``, default ``"preserve_boundaries"``,
    "Keep Boundaries"; ``"none"`` is linear); schemes
    without face-varying rules carry UVs linearly, and ``metadata["uv_smooth"]``
    says which was used.  The result carries its creases, so subdividing it
    again continues the same surface.
    """
    check_mesh(mesh, "subdivide")
    limit_normals = check_bool(limit_normals, "limit_normals")
    if "evaluate_cage" in scheme_options:     # the Refiner's keyword, no scheme's option
        get_scheme(scheme).check_options(scheme_options)      # names it
    refiner = Refiner(mesh, scheme, levels, boundary=boundary, limit=limit,
                      use_creases=use_creases, max_faces=max_faces, uv_smooth=uv_smooth,
                      evaluate_cage=True, **scheme_options)
    if refiner.levels == 0:
        out = mesh.copy()
        out.metadata["uv_smooth"] = "none"
        return out
    result = refiner.result()
    if limit_normals:
        result.point_attributes["limit_normal"] = check_finite_result(_limit_normals(
            mesh, refiner, result, boundary, use_creases, scheme_options), mesh.positions)
    return result


def _limit_normals(mesh, refiner, result, boundary, use_creases, options):
    """(N', 3) limit normals at the result's vertices: exact for Catmull-Clark
    and Loop (surface/evaluate.py LimitEvaluator: patches, and eigen-analysis where no
    patch reaches), the scheme's tangent masks for the others.  Where the
    surface has no tangent plane (interior valence 2, cone points, corners
    whose faces meet at an angle) the masks' normal, or else the result's own
    area-weighted vertex normal."""
    name = refiner.scheme.name
    if name not in SCHEMES:
        return refiner.limit_normals()
    normals = LimitEvaluator(mesh, name, boundary=boundary, use_creases=use_creases,
                             **options).vertex_normals(refiner.levels, strict=False)
    missing = np.isnan(normals).any(axis=1)
    if missing.any():
        fallback = (refiner.limit_normals() if hasattr(refiner.scheme, "tangent_masks")
                    else vertex_normals(result))
        normals[missing] = fallback[missing]
    return normals
