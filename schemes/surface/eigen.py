"""Eigenspaces of local subdivision matrices, for Stam's evaluation
(``stam.py``) and the exact normals at vertices without a patch
(``vertex_tangents.py``).

Small matrices take each eigenvalue's null space from an SVD (``null_space``).
That is one O(k^3) SVD per eigenvalue, O(k^4) in all, which took minutes at the
centre of a 400-sided face; above ``NULL_SPACE_SIZE`` rows the vectors come
from one ``eig()`` instead, each eigenvalue's checked by ``eigen_span`` (eig's
vectors of a multiple eigenvalue can be nearly parallel: then two steps of
``inverse_iteration``, then the SVD).
"""

import numpy as np

NULL_SPACE_SIZE = 100       # rows (valence 46 for Catmull-Clark, 94 for Loop patches)


def clusters_of(lam, tol=1e-7):
    """[(value, multiplicity)] of real eigenvalues sorted by decreasing size."""
    out = []
    for value in lam.real:
        if out and abs(out[-1][0] - value) < tol:
            out[-1][1] += 1
        else:
            out.append([value, 1])
    return [(float(v), c) for v, c in out]


def eigen_span(residual, block, scale, tol=1e-8):
    """An orthonormal basis of the span of ``block`` (eig()'s vectors for one
    eigenvalue, or the real and imaginary parts of a complex pair's) when they
    are independent and ``residual`` (u -> (S - λ) u, or (S² - 2 Re λ S + |λ|²) u)
    sends them to zero to round-off (relative to ``scale``, the size of S);
    None otherwise (the caller then takes the null space from an SVD)."""
    u, s, _ = np.linalg.svd(block, full_matrices=False)
    if len(s) and s[-1] > tol * s[0] and np.abs(residual(u)).max() < 1e-10 * max(1.0, scale):
        return u
    return None


def inverse_iteration(a, mu, count, steps=2):
    """(k, count) vectors near the eigenspace of ``mu``: ``steps`` of inverse
    iteration with a slightly shifted ``mu`` (one LU) from fixed random vectors.
    ``eigen_span`` checks them."""
    k = len(a)
    shifted = a - (mu + 1e-9 * max(1.0, abs(mu))) * np.eye(k)
    x = np.random.default_rng(k).standard_normal((k, count))
    for _ in range(steps):
        x = np.linalg.solve(shifted, x)
        x /= np.linalg.norm(x, axis=0)
    return x


def null_space(m, tol=1e-9):
    """An orthonormal basis (columns) of the null space of ``m``: its right singular
    vectors of singular value below ``tol`` (relative)."""
    _, s, vt = np.linalg.svd(m)
    return vt[s < tol * max(1.0, s[0])].T


def projector(a, mu):
    """Spectral projector onto a semisimple eigenvalue mu: R (L^T R)^-1 L^T."""
    k = len(a)
    right = null_space(a - mu * np.eye(k), 1e-7)
    left = null_space(a.T - mu * np.eye(k), 1e-7)
    return right @ np.linalg.solve(left.T @ right, left.T)


__all__ = ["NULL_SPACE_SIZE", "clusters_of", "eigen_span", "inverse_iteration", "null_space",
           "projector"]
