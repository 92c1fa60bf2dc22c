# SPDX-License-Identifier: GPL-3.0-or-later
"""A 3x5 bitmap font drawn into NumPy pictures: upper-case letters, digits
and a few signs, scaled by whole pixels (no font files)."""

import numpy as np

__all__ = ["draw_text", "text_width", "GLYPH_HEIGHT"]

GLYPH_HEIGHT = 5


# A 3x5 bitmap font, rows top to bottom, '#' = ink.
_GLYPHS = {
    "A": ".#. #.# ### #.# #.#", "B": "##. #.# ##. #.# ##.", "C": ".## #.. #.. #.. .##",
    "D": "##. #.# #.# #.# ##.", "E": "### #.. ##. #.. ###", "F": "### #.. ##. #.. #..",
    "G": ".## #.. #.# #.# .##", "H": "#.# #.# ### #.# #.#", "I": "### .#. .#. .#. ###",
    "J": "..# ..# ..# #.# .#.", "K": "#.# #.# ##. #.# #.#", "L": "#.. #.. #.. #.. ###",
    "M": "#.# ### ### #.# #.#", "N": "##. #.# #.# #.# #.#", "O": ".#. #.# #.# #.# .#.",
    "P": "##. #.# ##. #.. #..", "Q": ".#. #.# #.# ##. .##", "R": "##. #.# ##. #.# #.#",
    "S": ".## #.. .#. ..# ##.", "T": "### .#. .#. .#. .#.", "U": "#.# #.# #.# #.# ###",
    "V": "#.# #.# #.# #.# .#.", "W": "#.# #.# ### ### #.#", "X": "#.# #.# .#. #.# #.#",
    "Y": "#.# #.# .#. .#. .#.", "Z": "### ..# .#. #.. ###", "0": "### #.# #.# #.# ###",
    "1": ".#. ##. .#. .#. ###", "2": "##. ..# .#. #.. ###", "3": "##. ..# .#. ..# ##.",
    "4": "#.# #.# ### ..# ..#", "5": "### #.. ##. ..# ##.", "6": ".## #.. ### #.# ###",
    "7": "### ..# .#. .#. .#.", "8": "### #.# ### #.# ###", "9": "### #.# ### ..# ##.",
    ".": "... ... ... ... .#.", "-": "... ... ### ... ...", "+": "... .#. ### .#. ...",
    ":": "... .#. ... .#. ...", "/": "..# ..# .#. #.. #..", "(": ".#. #.. #.. #.. .#.",
    ")": ".#. ..# ..# ..# .#.", "=": "... ### ... ### ...", "%": "#.# ..# .#. #.. #.#",
    " ": "... ... ... ... ...",
}
assert all(len(g.split()) == 5 and all(len(r) == 3 for r in g.split())
           for g in _GLYPHS.values())


def _glyph(char):
    rows = _GLYPHS.get(char.upper(), _GLYPHS[" "]).split()
    return np.array([[c == "#" for c in row] for row in rows])


def text_width(text, scale):
    """Pixels ``text`` takes at ``scale``: 3 per glyph and 1 between, times scale."""
    return len(text) * 4 * scale - scale


def draw_text(picture, text, at, scale, *, align="left", colour=0.1, clip=None):
    """Draw ``text`` (upper case, digits, a few signs; others as spaces) into
    ``picture`` with its top at row at[0] and its left / centre / right at
    column at[1], ``scale`` pixels per font pixel, in ``colour``. Glyphs
    outside the picture or outside the columns ``clip`` (lo, hi) are left out."""
    width = text_width(text, scale)
    row, col = at
    col = {"left": col, "centre": col - width // 2, "right": col - width}[align]
    lo, hi = clip if clip is not None else (0, picture.shape[1])
    for i, char in enumerate(text):
        mask = np.kron(_glyph(char), np.ones((scale, scale), bool))
        x = col + i * 4 * scale
        if (x < lo or x + 3 * scale > hi or row < 0
                or row + GLYPH_HEIGHT * scale > picture.shape[0]):
            continue
        picture[row:row + GLYPH_HEIGHT * scale, x:x + 3 * scale][mask] = colour
