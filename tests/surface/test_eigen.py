"""schemes/surface/eigen.py: the rotational split of a patch's subdivision
matrix, checked against NumPy's own eigen-solvers and the SVD null spaces.

- ``fourier_basis`` is orthogonal and block-diagonalises any matrix that
  commutes with turning a ring of sectors (a random one built here).
- ``rotational_eigenspaces`` gives the same eigenvalues as ``np.linalg.eigvals``
  and the same eigenspaces (as projectors) as the SVD path ``eigenspaces``,
  Jordan blocks included (Loop at valence 3), for both patch kinds, at
  valences where the outer points share an eigenvalue with the ring (1/8).
- Without the symmetry it declines (None), so the caller takes the SVD path.
"""

import numpy as np
import pytest

from schemes.surface import eigen, stam


def rotation_invariant(n, head, sector, extra, seed):
    """A random (head + sector·n + extra)² matrix whose ring part commutes with a
    turn by one sector and whose ring maps to itself."""
    rng = np.random.default_rng(seed)
    m = head + sector * n
    a = np.zeros((m + extra, m + extra))
    a[:head, :head] = rng.random((head, head))
    row = rng.random((head, sector))                 # the centre sees every sector alike
    col = rng.random((sector, head))
    around = rng.random((n, sector, sector))         # sector j sees sector j + d by around[d]
    for j in range(n):
        a[:head, head + j * sector:head + (j + 1) * sector] = row
        a[head + j * sector:head + (j + 1) * sector, :head] = col
        for d in range(n):
            k = (j + d) % n
            a[head + j * sector:head + (j + 1) * sector,
              head + k * sector:head + (k + 1) * sector] = around[d]
    a[m:] = rng.random((extra, m + extra))
    return a


@pytest.mark.parametrize("n, sector", [(3, 1), (4, 2), (7, 2), (8, 1)])
def test_fourier_basis_is_orthogonal_and_splits_a_turning_invariant_matrix(n, sector):
    q, groups = eigen.fourier_basis(n, 1, sector)
    m = 1 + sector * n
    assert np.allclose(q.T @ q, np.eye(m), atol=1e-12)
    assert groups[0].start == 0 and groups[-1].stop == m
    assert all(a.stop == b.start for a, b in zip(groups, groups[1:]))
    a = rotation_invariant(n, 1, sector, 0, n)
    d = q.T @ a @ q
    for g in groups:
        d[g, g] = 0.0
    assert np.abs(d).max() < 1e-12


@pytest.mark.parametrize("n", [3, 5, 8, 47, 60])
@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_rotational_eigenspaces_equal_the_null_spaces(scheme, n):
    rules = stam.RULES[scheme]
    a = stam.eigenstructure(scheme, n).a
    lam, spaces = eigen.rotational_eigenspaces(a, n, 1, rules.sector)
    reference = np.sort(np.linalg.eigvals(a).real)[::-1]
    assert np.allclose(np.sort(lam)[::-1], reference, atol=1e-7)
    slow_lam, slow = eigen.eigenspaces(a)
    assert [(round(mu, 9), c) for mu, c, _ in spaces] == \
        [(round(mu, 9), c) for mu, c, _ in slow]
    for (_, _, fast), (_, _, ref) in zip(spaces, slow):
        assert fast.shape == ref.shape
        assert np.allclose(fast @ fast.T, ref @ ref.T, atol=1e-8)    # the same span
        assert np.allclose(a @ fast, fast @ (fast.T @ a @ fast), atol=1e-9), "invariant"


def test_a_jordan_block_is_found_by_both_paths():
    """Loop at valence 3: eigenvalue 1/16 three times with two vectors."""
    a = stam.eigenstructure("loop", 3).a
    _, spaces = eigen.rotational_eigenspaces(a, 3, 1, 1)
    short = [(mu, c, b.shape[1]) for mu, c, b in spaces if b.shape[1] != c]
    assert len(short) == 1 and short[0][0] == pytest.approx(1 / 16) and short[0][1:] == (3, 2)


def test_without_the_symmetry_it_declines():
    """Declines on a lopsided ring, an inward leak, and complex eigenvalues."""
    a = stam.eigenstructure("catmull_clark", 6).a
    assert eigen.rotational_eigenspaces(a, 6, 1, 2) is not None
    broken = a.copy()
    broken[1, 5] += 0.01                                   # one sector sees another differently
    assert eigen.rotational_eigenspaces(broken, 6, 1, 2) is None
    leaking = a.copy()
    leaking[0, -1] = 0.5                                   # the ring depends on an outer point
    assert eigen.rotational_eigenspaces(leaking, 6, 1, 2) is None
    turning = rotation_invariant(6, 1, 2, 3, 1)            # random: complex eigenvalues
    assert np.abs(np.linalg.eigvals(turning).imag).max() > 1e-3
    assert eigen.rotational_eigenspaces(turning, 6, 1, 2) is None
