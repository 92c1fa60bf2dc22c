"""Rays for the ray-intersection tests and bench: random rays at a mesh, and
whether a ray grazes the reference surface (its hit or miss flips when the
origin moves a little sideways)."""

import numpy as np


def random_rays(mesh, n, seed):
    """[(origin, direction)]: origins outside the bounding sphere, aimed at
    random points of the bounding box (some miss)."""
    rng = np.random.default_rng(seed)
    lo, hi = mesh.positions.min(0), mesh.positions.max(0)
    centre, radius = (lo + hi) / 2, np.linalg.norm(hi - lo)
    out = []
    for _ in range(n):
        d = rng.normal(size=3)
        origin = centre + 1.2 * radius * d / np.linalg.norm(d)
        target = lo + (hi - lo) * rng.random(3)
        out.append((origin, target - origin))
    return out


def is_grazing(cast, origin, unit, eps):
    """True when ``cast(origin, unit)`` (a hit or None) changes between hit and
    miss for an origin moved by ``eps`` across the ray."""
    side = np.cross(unit, [1.0, 0.3, 0.1])
    side /= np.linalg.norm(side)
    other = np.cross(unit, side)
    base = cast(origin, unit) is None
    return any((cast(origin + s * eps * v, unit) is None) != base
               for v in (side, other) for s in (-1, 1))
