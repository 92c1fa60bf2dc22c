# SPDX-License-Identifier: GPL-3.0-or-later
"""Where a refused mesh's problem is, in the numbering of the asset's own file.

The core names vertices and faces by their index in the mesh it was given
(``edge (0, 1) has 3 faces``), which is Blender's numbering of the imported
object, from 0. ``locate`` rewrites such a message for the file:

- **OBJ** counts vertices from 1 over the whole file. Blender's importer
  gives each object the vertices its faces use, in the file's order, so each
  imported vertex is matched to a ``v`` line by position (the k-th vertex at
  a position to the k-th line at it); the match is used only when it keeps
  the file's order, else Blender's numbering is kept and said. Faces are
  named by their corners in the file's numbering, as they appear on ``f``
  lines.
- **.blend** numbers from 0, as Blender's spreadsheet shows.
- **PLY, STL, glTF** are numbered from 0 as imported (after seams are
  stitched, which renumbers); there the positions are what finds the spot.

Every named vertex is followed by its position.
"""

import re

import numpy as np

__all__ = ["obj_vertex_numbers", "locate"]

_EDGE = re.compile(r"\bedge \((\d+), (\d+)\)")
_FACES = re.compile(r"\bfaces (\d+) and (\d+)")
_FACE = re.compile(r"\bface (\d+)")
_VERTEX = re.compile(r"\bvertex (\d+)")


def obj_vertex_numbers(lines, positions):
    """(N,) the 1-based ``v`` line number of each of an imported object's
    vertices (``positions``, (N, 3) in Blender's order), or None when they do
    not match the file's vertices in its order. ``lines``: the OBJ file's
    lines (bytes or str)."""
    values = []
    for line in lines:
        if line[:2] in (b"v ", "v ", b"v\t", "v\t"):
            values.append(line.split()[1:4])
    try:
        table = np.asarray(values, dtype=np.float64).astype(np.float32).reshape(-1, 3)
    except ValueError:
        return None
    local = np.ascontiguousarray(positions, dtype=np.float32).reshape(-1, 3)
    if len(local) == 0 or len(table) < len(local):
        return None
    # one key per distinct position, shared by the file's and the object's vertices
    _, keys = np.unique(np.concatenate([table, local]), axis=0, return_inverse=True)
    keys = keys.ravel()
    keys_file, keys_local = keys[:len(table)], keys[len(table):]
    order_file = np.lexsort((np.arange(len(table)), keys_file))
    sorted_file = keys_file[order_file]
    order_local = np.lexsort((np.arange(len(local)), keys_local))
    sorted_local = keys_local[order_local]
    # the k-th vertex at a position is the k-th line at it ...
    rank = np.arange(len(local)) - np.searchsorted(sorted_local, sorted_local)
    at = np.minimum(np.searchsorted(sorted_file, sorted_local) + rank, len(table) - 1)
    numbers = np.empty(len(local), dtype=np.int64)
    numbers[order_local] = order_file[at]
    if (sorted_file[at] != sorted_local).any() or (np.diff(numbers) <= 0).any():
        numbers = _in_order(keys_local, order_file, sorted_file)
    # ... unless a position repeats in the file: then the next line at it
    return None if numbers is None else numbers + 1


def _in_order(keys_local, order_file, sorted_file):
    """The increasing match, one vertex at a time (only when a position
    repeats in the file; this runs for an error message, not a result)."""
    numbers, last = np.empty(len(keys_local), dtype=np.int64), -1
    for i, key in enumerate(keys_local.tolist()):
        lo, hi = np.searchsorted(sorted_file, [key, key + 1])
        lines = order_file[lo:hi]              # the file's lines at this position, in order
        k = int(np.searchsorted(lines, last, side="right"))
        if k == len(lines):
            return None
        numbers[i] = last = int(lines[k])
    return numbers


def locate(message, positions, corner_lists=None, numbers=None, *, file_kind=""):
    """``message`` with its vertex and face indices in the file's numbering.

    ``positions`` (N, 3): the mesh the message is about; ``corner_lists``: a
    function face index -> its vertex indices (for naming faces by their
    corners; None keeps face indices); ``numbers``: (N,) the file's number of
    each vertex (None: Blender's, from 0); ``file_kind``: what the numbers
    are, for the note at the end ("the OBJ file's, from 1")."""
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    named = []

    def number(index):
        index = int(index)
        if index >= len(positions):
            return str(index)
        if index not in named:
            named.append(index)
        return str(int(numbers[index]) if numbers is not None else index)

    def face(index):
        index = int(index)
        if corner_lists is None:
            return str(index)
        return "(f " + " ".join(number(v) for v in corner_lists(index)) + ")"

    text = _EDGE.sub(lambda m: f"edge ({number(m[1])}, {number(m[2])})", message)
    text = _FACES.sub(lambda m: f"faces {face(m[1])} and {face(m[2])}", text)
    text = _FACE.sub(lambda m: f"face {face(m[1])}", text)
    text = _VERTEX.sub(lambda m: f"vertex {number(m[1])}", text)
    if not named:
        return text
    kind = file_kind or "Blender's, from 0"
    where = ", ".join(f"{number(i)} at ({', '.join(f'{c:.6g}' for c in positions[i])})"
                      for i in named[:4])
    return f"{text} (vertex numbers are {kind}: {where})"
