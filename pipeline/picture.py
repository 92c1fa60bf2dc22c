# SPDX-License-Identifier: GPL-3.0-or-later
"""The report picture: the cage, the scheme's heat-coloured result and the
Catmull-Clark result side by side, a title strip above and a legend strip
below (the colour bar with its distance scale and the face counts)."""

import numpy as np

from .font import draw_text

__all__ = ["picture_shape", "strip_heights", "font_scale", "compose"]


def font_scale(size):
    """Pixels per font pixel for panels of ``size`` x ``size``."""
    return max(1, round(size / 160))


def strip_heights(size):
    """(title strip, legend strip) heights in pixels."""
    s = font_scale(size)
    return 11 * s, 20 * s


def picture_shape(size):
    """(height, width) of a report picture for panels of ``size`` x ``size``:
    three panels side by side, a title strip above and a legend strip below."""
    top, bottom = strip_heights(size)
    return size + top + bottom, 3 * size


def compose(cage_panel, heat_panel, cc_panel, ramp, maximum, size, name, levels, cage,
            comparison):
    """The report picture, floats 0..1, (h, w, 3) of ``picture_shape(size)``:
    titles, the three (size, size, 3) panels, the face counts of the cage and
    of ``comparison.reference``, and the colour bar ``ramp`` ((n, 3) sRGB)
    labelled 0 .. ``maximum``."""
    top, bottom = strip_heights(size)
    s = font_scale(size)
    height, width = picture_shape(size)
    picture = np.ones((height, width, 3), np.float32)
    picture[top:top + size] = np.concatenate([cage_panel, heat_panel, cc_panel], axis=1)
    titles = ("CAGE", f"{name.replace('_', ' ')} L{levels}", f"CATMULL-CLARK L{levels}")
    for i, title in enumerate(titles):
        draw_text(picture, title, (3 * s, i * size + size // 2), s, align="centre",
                  clip=(i * size, (i + 1) * size))
    y = top + size
    counts = (cage.n_faces, comparison.result.n_faces, comparison.reference.n_faces)
    for i in (0, 2):
        draw_text(picture, f"{counts[i]} FACES", (y + 8 * s, i * size + size // 2), s,
                  align="centre", clip=(i * size, (i + 1) * size))
    # The colour bar under the middle panel, 0 .. maximum.
    x0, x1 = size + size // 10, 2 * size - size // 10
    bar = ramp[np.linspace(0, len(ramp) - 1, x1 - x0).round().astype(int)]
    picture[y + 3 * s:y + 9 * s, x0:x1] = bar[None]
    picture[y + 3 * s:y + 9 * s, [x0 - 1, x1]] = 0.0
    picture[[y + 3 * s - 1, y + 9 * s], x0 - 1:x1 + 1] = 0.0
    label_y = y + 12 * s
    draw_text(picture, "0", (label_y, x0), s, align="left")
    draw_text(picture, f"{maximum:.3g}", (label_y, x1), s, align="right")
    draw_text(picture, "DISTANCE", (label_y, (x0 + x1) // 2), s, align="centre")
    return picture
