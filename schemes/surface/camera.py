"""A patch's projected size in pixels, for continuous level of detail.

``camera_pixel_size(points, k, camera)`` projects each patch's limit samples
through a camera given as a plain dict (Blender's conventions, so the
add-on's ``operators/adaptive.py`` fills it from a camera object and a
pipeline can write it by hand): the adaptive tessellator's levels follow
size / pixel tolerance (the lecture's "continuous level of detail").
"""

from collections.abc import Mapping

import numpy as np

from ..core.checks import finite_rows, short
from ..core.errors import OptionError
from ..core.mesh import REAL
from ..rules.options import check_number

# the keys a camera dict may have, and how each is checked
_POSITIVE = ("focal_px", "lens", "sensor_width", "ortho_scale", "near")
CAMERA_KEYS = ("matrix", "position", "resolution", "type", "fov", "offscreen_scale") + _POSITIVE


def check_camera(camera):
    """``camera`` (see ``camera_pixel_size``) checked: a dict with a finite (4, 4)
    ``matrix`` or 3-number ``position``, positive sizes; OptionError naming the
    key and the value otherwise."""
    if not isinstance(camera, Mapping):
        raise OptionError(f"camera must be a dict (matrix or position, resolution, ...), "
                          f"got {short(camera)}")
    unknown = sorted(str(k) for k in camera if k not in CAMERA_KEYS)
    if unknown:
        raise OptionError(f"camera has no key {unknown[0]!r} (its keys: "
                          f"{', '.join(CAMERA_KEYS)})")
    out = dict(camera)
    if "matrix" in camera:
        out["matrix"] = finite_rows(camera["matrix"], "camera['matrix']", 4)
        if out["matrix"].shape != (4, 4):
            raise OptionError(f"camera['matrix'] must be 4 x 4, got {out['matrix'].shape}")
    elif "position" in camera:
        out["position"] = finite_rows(camera["position"], "camera['position']", single=True)[0]
    else:
        raise OptionError("camera needs a 'matrix' (mesh to camera) or a 'position'")
    if "resolution" in camera:
        size = finite_rows(camera["resolution"], "camera['resolution']", 2, single=True)[0]
        if not (size > 0).all():
            raise OptionError(f"camera['resolution'] must be positive, got {tuple(size)}")
        out["resolution"] = tuple(size)
    kind = camera.get("type", "PERSP")
    if not isinstance(kind, str) or kind.upper() not in ("PERSP", "ORTHO", "ORTHOGRAPHIC",
                                                           "PERSPECTIVE"):
        raise OptionError(f"camera['type'] must be 'PERSP' or 'ORTHO', got {short(kind)}")
    for key in _POSITIVE:
        if key in camera:
            out[key] = check_number(camera[key], f"camera[{key!r}]", positive=True)
    if "fov" in camera:
        out["fov"] = check_number(camera["fov"], "camera['fov']", positive=True)
        if not out["fov"] < np.pi:
            raise OptionError(f"camera['fov'] must be below pi, got {camera['fov']}")
    if "offscreen_scale" in camera:
        out["offscreen_scale"] = check_number(camera["offscreen_scale"],
                                              "camera['offscreen_scale']", minimum=0.0)
    return out


def camera_pixel_size(points, k, camera):
    """(F,) projected size in pixels of patches given their limit samples
    (F, S, 3), the first k being the corners.

    ``camera`` is a dict:
      - ``matrix``: (4, 4) from the mesh's coordinates to the camera's (Blender
        convention: the camera looks down -Z, +Y up), i.e. world-to-camera @
        object-to-world; or only ``position`` (mesh coordinates): then the
        size is the patch's extent over its distance, without a view frustum;
      - ``resolution``: (width, height) in pixels;
      - ``type``: "PERSP" (default) with ``focal_px``, or ``lens`` (mm) and
        ``sensor_width`` (mm, default 36, fitted to the larger dimension), or
        ``fov`` (radians, of the larger dimension); or "ORTHO" with
        ``ortho_scale`` (the larger dimension's extent in units);
      - ``near`` (default 1e-3) and ``offscreen_scale`` (default 0.25: a patch
        wholly outside the view is sized as if this many times smaller).

    In front of the camera the size is the largest distance between the
    projected corners; a patch crossing the near plane uses its extent over
    the near distance (conservative).
    """
    points = np.asarray(points, REAL)
    camera = check_camera(camera)
    width, height = (float(x) for x in camera.get("resolution", (1920, 1080)))
    big = max(width, height)
    ortho = str(camera.get("type", "PERSP")).upper().startswith("ORTHO")
    if ortho:
        focal = big / float(camera.get("ortho_scale", 1.0))
    elif "focal_px" in camera:
        focal = float(camera["focal_px"])
    elif "fov" in camera:
        focal = 0.5 * big / np.tan(0.5 * float(camera["fov"]))
    else:
        focal = float(camera.get("lens", 50.0)) / float(camera.get("sensor_width", 36.0)) * big
    near = float(camera.get("near", 1e-3))
    offscreen = float(camera.get("offscreen_scale", 0.25))
    corners = points[:, :k]
    pairs = [(a, b) for a in range(k) for b in range(a + 1, k)]
    extent = np.max([np.linalg.norm(corners[:, a] - corners[:, b], axis=1)
                     for a, b in pairs], axis=0)
    if "matrix" not in camera:
        position = np.asarray(camera["position"], REAL)
        distance = np.linalg.norm(points - position, axis=2).min(axis=1)
        return extent * focal / (1.0 if ortho else np.maximum(distance, near))
    matrix = np.asarray(camera["matrix"], REAL)
    p = points @ matrix[:3, :3].T + matrix[:3, 3]
    depth = -p[..., 2]
    if ortho:
        x, y = p[..., 0] * focal, p[..., 1] * focal
        in_front = np.ones(len(p), bool)
    else:
        safe = np.maximum(depth, near)
        x, y = p[..., 0] * focal / safe, p[..., 1] * focal / safe
        in_front = (depth > near).all(axis=1)
    xy = np.stack([x, y], axis=2)
    projected = np.max([np.linalg.norm(xy[:, a] - xy[:, b], axis=1) for a, b in pairs],
                       axis=0)
    size = np.where(in_front, projected, extent * focal / near)
    # outside the view: every sample beyond one side of the frustum
    hx, hy = 0.5 * width, 0.5 * height
    outside = ((x < -hx).all(axis=1) | (x > hx).all(axis=1) | (y < -hy).all(axis=1)
               | (y > hy).all(axis=1) | (depth <= near).all(axis=1))
    return np.where(outside, size * offscreen, size)
