"""schemes/core/stencil.py against dense matrices built independently in the test.

Every stencil here comes from a random triplet set (rows, cols, weights) with
repeated (row, col) pairs; the reference is the dense matrix made from the same
triplets with ``np.add.at`` (duplicates summed), and every operation is checked
against plain dense linear algebra: apply == D @ x, compose == D1 @ D2,
take_rows == D[rows], a LevelStencil == M @ [x; A @ x].
"""

import numpy as np
import pytest

from schemes.core.stencil import LevelStencil, Stencil, compose_levels


def triplets(rng, n_rows, n_cols, nnz, duplicates=True):
    """Random COO triplets; about a third of them repeat an earlier (row, col)."""
    rows = rng.integers(0, n_rows, nnz)
    cols = rng.integers(0, n_cols, nnz)
    if duplicates and nnz > 3:
        again = rng.choice(nnz, nnz // 3, replace=False)
        source = rng.integers(0, nnz, len(again))
        rows[again], cols[again] = rows[source], cols[source]
    weights = rng.normal(size=nnz)
    return rows, cols, weights


def dense_of(rows, cols, weights, n_rows, n_cols):
    dense = np.zeros((n_rows, n_cols))
    np.add.at(dense, (np.asarray(rows), np.asarray(cols)), np.asarray(weights))
    return dense


def random_stencil(rng, n_rows, n_cols, nnz):
    rows, cols, weights = triplets(rng, n_rows, n_cols, nnz)
    return Stencil(rows, cols, weights, n_rows, n_cols), dense_of(rows, cols, weights,
                                                                  n_rows, n_cols)


def matrix_of(stencil):
    """The stencil's matrix, read back through its public coordinates (not to_dense)."""
    return dense_of(stencil.rows, stencil.cols, stencil.weights, stencil.n_rows,
                    stencil.n_cols)


SHAPES = [(), (3,), (5,), (2, 3)]


# ------------------------------------------------------------------ apply
@pytest.mark.parametrize("trailing", SHAPES, ids=["1d", "n3", "n5", "n2x3"])
def test_apply_is_the_dense_product_for_any_trailing_shape(trailing):
    rng = np.random.default_rng(1)
    stencil, dense = random_stencil(rng, 23, 17, 90)
    values = rng.normal(size=(17,) + trailing)
    out = stencil.apply(values)
    assert out.shape == (23,) + trailing
    expected = np.tensordot(dense, values, axes=(1, 0))
    assert np.allclose(out, expected, rtol=0, atol=1e-12)


def test_apply_reads_integer_and_float32_data_as_float64():
    rng = np.random.default_rng(2)
    stencil, dense = random_stencil(rng, 9, 7, 30)
    ints = rng.integers(-5, 5, size=(7, 2))
    assert stencil.apply(ints).dtype == np.float64
    assert np.allclose(stencil.apply(ints), dense @ ints, atol=1e-12)
    f32 = rng.normal(size=7).astype(np.float32)
    assert np.allclose(stencil.apply(f32), dense @ f32.astype(np.float64), atol=1e-12)


def test_apply_columns_is_the_product_on_transposed_data():
    rng = np.random.default_rng(3)
    stencil, dense = random_stencil(rng, 12, 15, 50)
    columns = rng.normal(size=(4, 15))
    out = stencil.apply_columns(columns)
    assert out.shape == (4, 12)
    assert np.allclose(out, (dense @ columns.T).T, atol=1e-12)


def test_duplicate_entries_are_summed():
    stencil = Stencil([0, 0, 0, 1], [2, 2, 1, 0], [0.25, 0.5, 1.0, -2.0], 2, 3)
    assert np.allclose(stencil.apply(np.array([1.0, 10.0, 100.0])), [85.0, -2.0])
    assert stencil.nnz == 4
    assert np.allclose(stencil.row_sums(), [1.75, -2.0])


def test_apply_refuses_data_of_the_wrong_length():
    stencil, _ = random_stencil(np.random.default_rng(4), 5, 6, 10)
    with pytest.raises(ValueError, match="stencil reads 6 points, got 5"):
        stencil.apply(np.zeros((5, 3)))


def test_rows_without_entries_give_zero():
    stencil = Stencil([2], [0], [3.0], 4, 1)
    assert np.array_equal(stencil.apply(np.array([2.0])), [0.0, 0.0, 6.0, 0.0])


# ------------------------------------------------------- building blocks
def test_identity_and_empty():
    values = np.random.default_rng(5).normal(size=(6, 3))
    assert np.array_equal(Stencil.identity(6).apply(values), values)
    empty = Stencil.empty(4, 6)
    assert empty.nnz == 0
    assert np.array_equal(empty.apply(values), np.zeros((4, 3)))


def test_concatenate_places_blocks_by_their_row_ranges():
    rng = np.random.default_rng(6)
    n_rows, n_cols = 20, 11
    full_rows, full_cols, full_w = triplets(rng, n_rows, n_cols, 25)
    local_rows, local_cols, local_w = triplets(rng, 6, n_cols, 18)   # rows 8..13
    more_rows, more_cols, more_w = triplets(rng, 4, n_cols, 9)       # rows 16..19
    stencil = Stencil.concatenate(
        [(full_rows, full_cols, full_w),
         (local_rows, local_cols, local_w, 8, 6),
         (more_rows, more_cols, more_w, 16, 4)], n_rows, n_cols)
    expected = dense_of(full_rows, full_cols, full_w, n_rows, n_cols)
    expected += dense_of(local_rows + 8, local_cols, local_w, n_rows, n_cols)
    expected += dense_of(more_rows + 16, more_cols, more_w, n_rows, n_cols)
    values = rng.normal(size=(n_cols, 3))
    assert np.allclose(stencil.apply(values), expected @ values, atol=1e-12)
    assert np.allclose(matrix_of(stencil), expected, atol=1e-12)
    assert stencil.nnz == 25 + 18 + 9
    assert np.allclose(stencil.row_sums(), expected.sum(axis=1), atol=1e-12)


@pytest.mark.parametrize("group", [1, 2, 4, 7])
def test_blocks_with_rows_in_order_apply_as_the_dense_product(group):
    """Rows 0, 0, 1, 1, ... (``group`` entries each, the face-point and
    one-entry-per-row layouts) take the sliced path; near misses (one row out
    of order, a row with one entry too few) take bincount; all equal D @ x."""
    rng = np.random.default_rng(group)
    count, n_cols = 9, 12
    rows = np.repeat(np.arange(count), group)
    swapped = rows.copy()
    swapped[[0, -1]] = swapped[[-1, 0]]
    short = rows[1:]
    for block_rows in (rows, swapped, short):
        cols = rng.integers(0, n_cols, len(block_rows))
        weights = rng.normal(size=len(block_rows))
        stencil = Stencil.concatenate([(block_rows, cols, weights, 3, count)], 15, n_cols)
        expected = dense_of(block_rows + 3, cols, weights, 15, n_cols)
        values = rng.normal(size=(n_cols, 3))
        assert np.allclose(stencil.apply(values), expected @ values, atol=1e-12)


def test_coalesced_twice_is_the_same_stencil():
    rng = np.random.default_rng(17)
    stencil, dense = random_stencil(rng, 15, 13, 80)
    single = stencil.coalesced()
    assert single.coalesced() is single
    loose = single.coalesced(tolerance=0.5)
    assert loose is not single and np.all(np.abs(loose.weights) > 0.5)
    assert np.allclose(matrix_of(single), dense, atol=1e-12)


def test_coalesced_has_one_sorted_entry_per_position():
    rng = np.random.default_rng(7)
    stencil, dense = random_stencil(rng, 15, 13, 80)
    single = stencil.coalesced()
    keys = single.rows * 13 + single.cols
    assert np.all(np.diff(keys) > 0), "entries sorted and unique"
    assert np.allclose(matrix_of(single), dense, atol=1e-12)
    assert single.nnz == np.count_nonzero(dense)


def test_coalesced_drops_cancelled_and_tiny_entries():
    stencil = Stencil([0, 0, 1, 1, 2], [0, 0, 1, 2, 0], [0.5, -0.5, 1e-9, 2.0, 1.0], 3, 3)
    exact = stencil.coalesced()
    assert {(r, c) for r, c in zip(exact.rows, exact.cols)} == {(1, 1), (1, 2), (2, 0)}
    loose = stencil.coalesced(tolerance=1e-6)
    assert {(r, c) for r, c in zip(loose.rows, loose.cols)} == {(1, 2), (2, 0)}


def test_take_rows_is_the_row_selection_in_the_given_order():
    rng = np.random.default_rng(8)
    stencil, dense = random_stencil(rng, 30, 9, 120)
    rows = rng.permutation(30)[:11]
    taken = stencil.take_rows(rows)
    assert (taken.n_rows, taken.n_cols) == (11, 9)
    assert np.allclose(matrix_of(taken), dense[rows], atol=1e-12)


# ----------------------------------------------------------- composition
def test_compose_is_the_matrix_product():
    rng = np.random.default_rng(9)
    first, d_first = random_stencil(rng, 14, 10, 45)     # 10 -> 14
    second, d_second = random_stencil(rng, 21, 14, 70)   # 14 -> 21
    both = second.compose(first)
    assert (both.n_rows, both.n_cols) == (21, 10)
    assert np.allclose(matrix_of(both), d_second @ d_first, atol=1e-12)
    values = rng.normal(size=(10, 3))
    assert np.allclose(both.apply(values), second.apply(first.apply(values)), atol=1e-12)


def test_compose_with_empty_rows_and_unused_columns():
    # rows 1 and 3 of ``first`` are empty; column 2 of ``second`` is never read
    first = Stencil([0, 0, 2, 4], [0, 1, 1, 2], [1.0, 2.0, 3.0, 4.0], 5, 3)
    second = Stencil([0, 0, 1, 2, 2], [1, 3, 0, 4, 0], [5.0, 6.0, 7.0, 8.0, 9.0], 4, 5)
    d1, d2 = matrix_of(first), matrix_of(second)
    assert np.allclose(matrix_of(second.compose(first)), d2 @ d1)


def test_compose_refuses_sizes_that_do_not_chain():
    rng = np.random.default_rng(10)
    a, _ = random_stencil(rng, 4, 5, 8)
    b, _ = random_stencil(rng, 6, 3, 8)
    with pytest.raises(ValueError, match="do not chain"):
        a.compose(b)


# ---------------------------------------------------------- LevelStencil
def random_level(rng, n_parent, n_aux, n_child, with_aux=True):
    """(LevelStencil, dense A, dense M): aux = A @ parent, child = M @ [parent; aux]."""
    aux, d_aux = random_stencil(rng, n_aux, n_parent, 3 * n_aux)
    width = n_parent + (n_aux if with_aux else 0)
    main, d_main = random_stencil(rng, n_child, width, 4 * n_child)
    return LevelStencil(main, aux if with_aux else None), d_aux, d_main


@pytest.mark.parametrize("trailing", SHAPES, ids=["1d", "n3", "n5", "n2x3"])
def test_level_stencil_applies_the_aux_stage_then_the_main_stage(trailing):
    rng = np.random.default_rng(11)
    step, d_aux, d_main = random_level(rng, 12, 7, 25)
    assert (step.n_parent, step.n_child) == (12, 25)
    values = rng.normal(size=(12,) + trailing)
    aux_values = np.tensordot(d_aux, values, axes=(1, 0))
    expected = np.tensordot(d_main, np.concatenate([values, aux_values]), axes=(1, 0))
    out = step.apply(values)
    assert out.shape == (25,) + trailing
    assert np.allclose(out, expected, atol=1e-12)
    columns = values.reshape(12, -1).T
    assert np.allclose(step.apply_columns(columns), expected.reshape(25, -1).T, atol=1e-12)


def test_level_stencil_expanded_matrix():
    rng = np.random.default_rng(12)
    step, d_aux, d_main = random_level(rng, 12, 7, 25)
    expanded = step.to_stencil()
    expected = d_main[:, :12] + d_main[:, 12:] @ d_aux
    assert (expanded.n_rows, expanded.n_cols) == (25, 12)
    assert np.allclose(matrix_of(expanded), expected, atol=1e-12)
    assert step.nnz == step.main.nnz + step.aux.nnz


def test_level_stencil_without_aux_is_its_main_stencil():
    rng = np.random.default_rng(13)
    step, _, d_main = random_level(rng, 9, 4, 14, with_aux=False)
    assert step.n_parent == 9
    values = rng.normal(size=(9, 3))
    assert np.allclose(step.apply(values), d_main @ values, atol=1e-12)
    assert np.allclose(matrix_of(step.to_stencil()), d_main, atol=1e-12)


def test_compose_levels_is_the_product_in_order():
    rng = np.random.default_rng(14)
    first, a1, m1 = random_level(rng, 8, 5, 13)
    second, d2 = random_stencil(rng, 20, 13, 60)          # a plain Stencil step
    third, a3, m3 = random_level(rng, 20, 9, 31)
    total = compose_levels([first, second, third])
    e1 = m1[:, :8] + m1[:, 8:] @ a1
    e3 = m3[:, :20] + m3[:, 20:] @ a3
    assert (total.n_rows, total.n_cols) == (31, 8)
    assert np.allclose(matrix_of(total), e3 @ d2 @ e1, atol=1e-11)
    values = rng.normal(size=(8, 2))
    stepwise = third.apply(second.apply(first.apply(values)))
    assert np.allclose(total.apply(values), stepwise, atol=1e-11)


def test_compose_levels_of_one_step_is_that_step():
    rng = np.random.default_rng(15)
    step, _, _ = random_level(rng, 6, 3, 10)
    values = rng.normal(size=(6, 3))
    assert np.allclose(compose_levels([step]).apply(values), step.apply(values), atol=1e-12)
