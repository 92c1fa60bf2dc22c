# SPDX-License-Identifier: GPL-3.0-or-later
"""The distance heat colours (blue -> green -> yellow -> red) and the sRGB
transfer functions they are built with."""

import numpy as np

__all__ = ["heat_colors", "heat_ramp", "srgb_to_linear", "linear_to_srgb", "positive"]

_RAMP = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def srgb_to_linear(c):
    c = np.asarray(c, float)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c):
    c = np.clip(np.asarray(c, float), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)


def heat_colors(values, maximum=None):
    """(N, 4) float32 linear RGBA: blue -> green -> yellow -> red over
    0 .. ``maximum`` (default the largest finite value; everything blue when
    that is 0), interpolated in sRGB and converted to scene-linear as
    Blender's FLOAT_COLOR attributes hold colour. NaN (not measured) is blue."""
    values = np.asarray(values, dtype=np.float64)
    if maximum is None:
        maximum = float(values[np.isfinite(values)].max(initial=0.0))
    t = np.clip(np.nan_to_num(values / maximum if maximum > 0 else values * 0.0), 0.0, 1.0)
    x = t * (len(_RAMP) - 1)
    low = np.minimum(x.astype(np.int64), len(_RAMP) - 2)
    w = (x - low)[:, None]
    srgb = _RAMP[low] * (1 - w) + _RAMP[low + 1] * w
    linear = srgb_to_linear(srgb)
    return np.concatenate([linear, np.ones((len(t), 1))], axis=1).astype(np.float32)


def heat_ramp(maximum, n=256):
    """(n, 3) sRGB floats: the colours ``heat_colors`` gives to 0 .. maximum
    (a colour bar)."""
    top = positive(maximum)
    return linear_to_srgb(heat_colors(np.linspace(0.0, top, n), top)[:, :3])


def positive(value):
    """``value``, or a tiny positive number in place of 0 (a scale's top)."""
    return float(value) if value > 0 else 1e-12
