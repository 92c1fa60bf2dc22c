# SPDX-License-Identifier: GPL-3.0-or-later
"""The report picture: square panels side by side (the cage, the scheme's
heat-coloured result from two views, the Catmull-Clark result), a title
strip above and a legend strip below: every panel's face count, and the
colour bar with its distance scale under the heat panels. A ring marks the
largest distance where a view shows it."""

import numpy as np

from .font import draw_text

__all__ = ["PANELS", "picture_shape", "strip_heights", "font_scale", "compose", "draw_ring",
           "scale_note"]

PANELS = 4                # cage, heat (front), heat (second view), Catmull-Clark
_INK, _PAPER = 0.0, 1.0


def font_scale(size):
    """Pixels per font pixel for panels of ``size`` x ``size``."""
    return max(1, round(size / 160))


def strip_heights(size):
    """(title strip, legend strip) heights in pixels."""
    s = font_scale(size)
    return 11 * s, 20 * s


def picture_shape(size, panels=PANELS):
    """(height, width) of a report picture for ``panels`` panels of ``size``
    x ``size`` side by side, a title strip above and a legend strip below."""
    top, bottom = strip_heights(size)
    return size + top + bottom, panels * size


def draw_ring(panel, centre, radius, width):
    """A black ring with white edges around ``centre`` (row, column) in a
    (size, size, 3) panel, clipped to it."""
    rows, cols = np.ogrid[:panel.shape[0], :panel.shape[1]]
    distance = np.hypot(rows - centre[0], cols - centre[1])
    panel[np.abs(distance - radius) <= width / 2 + 1] = _PAPER
    panel[np.abs(distance - radius) <= width / 2] = _INK


def compose(panels, titles, faces, ramp, maximum, size, *, heat=(1, 2), note="", rings=()):
    """The report picture, floats 0..1, (h, w, 3) of ``picture_shape(size,
    len(panels))``: the (size, size, 3) ``panels`` with their ``titles`` above
    and "<faces> FACES" below each, the colour bar ``ramp`` ((n, 3) sRGB)
    under the panels ``heat`` (first, last) labelled 0 .. ``maximum`` and
    ``note`` between, and a ring at each (panel, row, column) of ``rings``."""
    top, bottom = strip_heights(size)
    s = font_scale(size)
    height, width = picture_shape(size, len(panels))
    picture = np.ones((height, width, 3), np.float32)
    panels = [np.array(p, np.float32) for p in panels]
    for k, row, col in rings:
        draw_ring(panels[k], (row, col), max(4.0, size / 14), max(2.0, s * 1.5))
    picture[top:top + size] = np.concatenate(panels, axis=1)
    y = top + size
    first, last = heat
    for i, (title, count) in enumerate(zip(titles, faces)):
        clip = (i * size, (i + 1) * size)
        draw_text(picture, title, (3 * s, i * size + size // 2), s, align="centre", clip=clip)
        if not first <= i <= last:
            draw_text(picture, f"{count} FACES", (y + 8 * s, i * size + size // 2), s,
                      align="centre", clip=clip)
    # The colour bar under the heat panels, 0 .. maximum; their face counts above it.
    x0, x1 = first * size + size // 10, (last + 1) * size - size // 10
    for i in range(first, last + 1):
        draw_text(picture, f"{faces[i]} FACES", (y + s, i * size + size // 2), s,
                  align="centre", clip=(i * size, (i + 1) * size))
    bar = ramp[np.linspace(0, len(ramp) - 1, x1 - x0).round().astype(int)]
    picture[y + 7 * s:y + 12 * s, x0:x1] = bar[None]
    picture[y + 7 * s:y + 12 * s, [x0 - 1, x1]] = _INK
    picture[[y + 7 * s - 1, y + 12 * s], x0 - 1:x1 + 1] = _INK
    label_y = y + 14 * s
    draw_text(picture, "0", (label_y, x0), s, align="left")
    draw_text(picture, f"{maximum:.3g}", (label_y, x1), s, align="right")
    draw_text(picture, note or "DISTANCE", (label_y, (x0 + x1) // 2), s, align="centre",
              clip=(x0 + 8 * s, x1 - 8 * 6 * s))
    return picture


def scale_note(maximum, diagonal):
    """The colour bar's middle label: the top of the scale relative to the
    bounding-box diagonal, e.g. "DISTANCE (TOP = 0.36% OF DIAGONAL)"."""
    if not diagonal > 0:
        return "DISTANCE"
    return f"DISTANCE (TOP = {maximum / diagonal:.2%} OF DIAGONAL)"
