"""Stencil tables: sparse child-from-parent weights.

A ``Stencil`` is a sparse matrix S in coordinate form (rows, cols, weights,
duplicates allowed and summed) with child = S @ parent.  It applies to any
(N, k) array of per-point data, and stencils compose across levels, as
OpenSubdiv's ``Far::StencilTable`` or the matrix ``S`` of libigl's ``loop()``.

A ``LevelStencil`` is one refinement step in two stages, the way OpenSubdiv's
primvar refiner computes face points before the edge and vertex points that
use them: ``aux = A @ parent``, then ``child = M @ [parent; aux]``.  This keeps
the tables about half as large as the expanded child-from-parent matrix.
``LevelStencil.to_stencil()`` gives that expanded matrix.

Large applications run the data's columns (x, y, z) on a small thread pool
(``threads.py``); each column is summed exactly as on one thread.
"""

import numpy as np

from .mesh import INDEX, REAL, ranges
from .threads import map_columns


class Stencil:
    """child = S @ parent, with S (n_rows, n_cols) stored as coordinates.

    The coordinates are kept in blocks, each covering a range of rows, so a
    stencil assembled from several masks is never copied into one array and
    each block's sum is written straight into its rows.
    """

    __slots__ = ("blocks", "n_rows", "n_cols", "_flat", "_coalesced")

    def __init__(self, rows, cols, weights, n_rows, n_cols):
        self.n_rows = int(n_rows)
        self.n_cols = int(n_cols)
        self.blocks = [_block(rows, cols, weights, 0, self.n_rows)]
        self._flat = None
        self._coalesced = None      # (tolerance) when made by ``coalesced``

    @classmethod
    def concatenate(cls, parts, n_rows, n_cols):
        """One stencil from parts ``(rows, cols, weights)``, or
        ``(local_rows, cols, weights, row_start, row_count)`` for a part whose
        rows all lie in ``row_start:row_start + row_count``."""
        stencil = cls.empty(n_rows, n_cols)
        stencil.blocks = [_block(*part) if len(part) == 5
                          else _block(*part, 0, stencil.n_rows) for part in parts]
        return stencil

    @classmethod
    def empty(cls, n_rows, n_cols):
        return cls(np.zeros(0, INDEX), np.zeros(0, INDEX), np.zeros(0, REAL),
                   n_rows, n_cols)

    @classmethod
    def identity(cls, n):
        index = np.arange(n, dtype=INDEX)
        return cls(index, index, np.ones(n, REAL), n, n)

    def _coordinates(self):
        if self._flat is None:
            if len(self.blocks) == 1 and self.blocks[0][0] == 0:
                _, _, rows, cols, weights, _ = self.blocks[0]
            else:
                rows = np.concatenate([block[0] + block[2] for block in self.blocks])
                cols = np.concatenate([block[3] for block in self.blocks])
                weights = np.concatenate([block[4] for block in self.blocks])
            self._flat = (rows, cols, weights)
        return self._flat

    @property
    def rows(self):
        return self._coordinates()[0]

    @property
    def cols(self):
        return self._coordinates()[1]

    @property
    def weights(self):
        return self._coordinates()[2]

    @property
    def nnz(self):
        return sum(len(block[2]) for block in self.blocks)

    def apply(self, values):
        """S @ values for values of shape (n_cols,) or (n_cols, k)."""
        values = np.asarray(values)
        if values.shape[0] != self.n_cols:
            raise ValueError(f"stencil reads {self.n_cols} points, got {values.shape[0]}")
        if values.ndim == 1:
            return self.apply_columns(values[None, :].astype(REAL))[0]
        flat = values.reshape(values.shape[0], int(np.prod(values.shape[1:])))
        columns = np.ascontiguousarray(flat.T, dtype=REAL)
        return self.apply_columns(columns).T.reshape((self.n_rows,) + values.shape[1:])

    def apply_columns(self, columns):
        """S applied to each row of ``columns`` (k, n_cols) -> (k, n_rows).

        A block whose rows come in order, ``group`` entries per row, sums its
        terms per row by slicing (one entry per row is a plain gather and
        multiply); other blocks sum theirs with ``bincount``.  Either way each
        row's terms are added in entry order, so the results are the same."""
        out = np.zeros((columns.shape[0], self.n_rows), dtype=REAL)

        def one_column(k):
            column, row = columns[k], out[k]
            for start, count, rows, cols, weights, group in self.blocks:
                target = row[start:start + count]
                terms = weights * column[cols]
                if group == 1:
                    target += terms
                elif group:
                    terms = terms.reshape(count, group)
                    total = terms[:, 0].copy()
                    for j in range(1, group):
                        total += terms[:, j]
                    target += total
                else:
                    target += np.bincount(rows, terms, minlength=count)
        map_columns(one_column, columns.shape[0], self.nnz)
        return out

    def coalesced(self, tolerance=0.0):
        """The same matrix with one entry per (row, col), sorted, tiny ones dropped."""
        if self._coalesced is not None and self._coalesced >= tolerance:
            return self
        keys = self.rows * INDEX(max(self.n_cols, 1)) + self.cols
        unique, inverse = np.unique(keys, return_inverse=True)
        weights = np.bincount(inverse.reshape(-1), self.weights, minlength=len(unique))
        keep = np.abs(weights) > tolerance
        unique, weights = unique[keep], weights[keep]
        out = Stencil(unique // max(self.n_cols, 1), unique % max(self.n_cols, 1),
                      weights, self.n_rows, self.n_cols)
        out._coalesced = tolerance
        return out

    def compose(self, first):
        """The stencil of ``self`` applied after ``first``: (self @ first)."""
        if first.n_rows != self.n_cols:
            raise ValueError("stencil sizes do not chain")
        a = self.coalesced()
        b_rows, b_cols, b_weights = first._rows_in_order(a.cols)
        starts = np.searchsorted(b_rows, np.arange(first.n_rows + 1))
        counts = starts[1:] - starts[:-1]
        per_entry = counts[a.cols]
        rows = np.repeat(a.rows, per_entry)
        picks = ranges(starts[a.cols], per_entry)
        weights = np.repeat(a.weights, per_entry) * b_weights[picks]
        return Stencil(rows, b_cols[picks], weights, a.n_rows, first.n_cols).coalesced()

    def _rows_in_order(self, wanted):
        """(rows, cols, weights) sorted by row, holding at least the rows in
        ``wanted``: the coalesced entries when at hand, else only the entries
        of those rows, sorted by row alone (duplicates are summed by the
        caller's coalesce)."""
        if self._coalesced is not None:
            return self._coordinates()
        rows, cols, weights = self._coordinates()
        needed = np.zeros(self.n_rows, dtype=bool)
        needed[wanted] = True
        pick = needed[rows]
        if not pick.all():
            rows, cols, weights = rows[pick], cols[pick], weights[pick]
        order = np.argsort(rows, kind="stable")
        return rows[order], cols[order], weights[order]

    def parts_without_rows(self, rows):
        """This stencil's entries as ``concatenate`` parts, block by block, with
        the weights of ``rows`` set to zero: the rows read nothing, and the
        blocks keep their layout (and their fast paths in ``apply_columns``);
        ``coalesced`` drops the zeros."""
        drop = np.zeros(self.n_rows, dtype=bool)
        drop[np.asarray(rows, dtype=INDEX)] = True
        parts = []
        for start, count, local, cols, weights, _ in self.blocks:
            dropped = drop[start:start + count][local]
            if dropped.any():
                weights = np.where(dropped, 0.0, weights)
            parts.append((local, cols, weights, start, count))
        return parts

    def take_rows(self, rows):
        """The stencil restricted to ``rows`` (distinct), renumbered 0..len(rows)-1
        in that order."""
        row_map = np.full(self.n_rows, -1, INDEX)
        row_map[rows] = np.arange(len(rows))
        new_rows = row_map[self.rows]
        keep = new_rows >= 0
        return Stencil(new_rows[keep], self.cols[keep], self.weights[keep],
                       len(rows), self.n_cols)

    def to_dense(self):
        dense = np.zeros((self.n_rows, self.n_cols))
        np.add.at(dense, (self.rows, self.cols), self.weights)
        return dense

    def row_sums(self):
        return np.bincount(self.rows, self.weights, minlength=self.n_rows)

    def __repr__(self):
        return f"Stencil({self.n_rows} x {self.n_cols}, {self.nnz} entries)"


class LevelStencil:
    """One refinement step: aux = A @ parent, child = M @ [parent; aux]."""

    __slots__ = ("aux", "main")

    def __init__(self, main, aux=None):
        self.main = main
        self.aux = aux

    @property
    def n_parent(self):
        return self.main.n_cols - (self.aux.n_rows if self.aux is not None else 0)

    @property
    def n_child(self):
        return self.main.n_rows

    def apply(self, values):
        """Child values from parent values, (n_parent, ...) -> (n_child, ...)."""
        values = np.asarray(values, dtype=REAL)
        shape = values.shape[1:]
        columns = np.ascontiguousarray(values.reshape(len(values), int(np.prod(shape))).T)
        out = self.apply_columns(columns)
        return out.T.reshape((self.n_child,) + shape)

    def apply_columns(self, columns):
        """The step on data stored one row per component: (k, n_parent) -> (k, n_child)."""
        if self.aux is not None:
            columns = np.concatenate([columns, self.aux.apply_columns(columns)], axis=1)
        return self.main.apply_columns(columns)

    def to_stencil(self):
        """The expanded child-from-parent stencil."""
        if self.aux is None:
            return self.main.coalesced()
        n = self.n_parent
        on_parent = self.main.cols < n
        direct = Stencil(self.main.rows[on_parent], self.main.cols[on_parent],
                         self.main.weights[on_parent], self.main.n_rows, n)
        via = Stencil(self.main.rows[~on_parent], self.main.cols[~on_parent] - n,
                      self.main.weights[~on_parent], self.main.n_rows, self.aux.n_rows)
        expanded = via.compose(self.aux)
        return Stencil.concatenate(
            [(direct.rows, direct.cols, direct.weights),
             (expanded.rows, expanded.cols, expanded.weights)],
            self.main.n_rows, n).coalesced()

    def premultiply(self, rows):
        """``rows @ S`` for the expanded step S, without expanding it: ``rows``
        (a Stencil on this step's children) through the main stage, then its
        entries on the aux points through the aux stage."""
        through = rows.compose(self.main)
        if self.aux is None:
            return through
        n = self.n_parent
        on_parent = through.cols < n
        via = Stencil(through.rows[~on_parent], through.cols[~on_parent] - n,
                      through.weights[~on_parent], through.n_rows, self.aux.n_rows)
        via = via.compose(self.aux)
        return Stencil.concatenate(
            [(through.rows[on_parent], through.cols[on_parent], through.weights[on_parent]),
             (via.rows, via.cols, via.weights)], through.n_rows, n).coalesced()

    @property
    def nnz(self):
        return self.main.nnz + (self.aux.nnz if self.aux is not None else 0)


def _block(rows, cols, weights, row_start, row_count):
    """(row_start, row_count, local rows, cols, weights, group): ``group`` is g
    when the rows are 0, ..., 0, 1, ..., 1, ... with g entries each, else 0."""
    rows = np.ascontiguousarray(rows, dtype=INDEX)
    return (int(row_start), int(row_count), rows, np.ascontiguousarray(cols, dtype=INDEX),
            np.ascontiguousarray(weights, dtype=REAL), _row_group(rows, int(row_count)))


def _row_group(rows, count):
    """g when ``rows`` is each of 0 .. count - 1 g times in order (g <= 8), else 0."""
    if count == 0 or len(rows) % count or not 0 < len(rows) // count <= 8:
        return 0
    group = len(rows) // count
    if rows[0] != 0 or rows[-1] != count - 1:
        return 0
    if group == 1:
        return 1 if bool((np.diff(rows) == 1).all()) else 0
    grouped = rows.reshape(count, group)
    in_order = (np.diff(grouped[:, 0]) == 1).all() and (grouped == grouped[:, :1]).all()
    return group if in_order else 0


def compose_levels(levels):
    """One child-from-base stencil for a list of LevelStencil or Stencil steps."""
    total = None
    for step in levels:
        table = step.to_stencil() if isinstance(step, LevelStencil) else step.coalesced()
        total = table if total is None else table.compose(total)
    return total
