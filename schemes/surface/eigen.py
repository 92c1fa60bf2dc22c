"""Eigenspaces of local subdivision matrices, for Stam's evaluation
(``stam.py``) and the exact normals at vertices without a patch
(``vertex_tangents.py``).

Small matrices take each eigenvalue's null space from an SVD (``eigenspaces``).
That is one O(k^3) SVD per eigenvalue, O(k^4) in all, which took minutes at the
centre of a 400-sided face.  Above ``NULL_SPACE_SIZE`` rows a patch's matrix is
split by its rotational symmetry instead (``rotational_eigenspaces``: a Fourier
basis makes it block-diagonal, one small block per frequency, as in Stam 1998),
and a sector matrix of ``vertex_tangents`` (no symmetry) takes one ``eig()``,
each eigenvalue's vectors checked by ``eigen_span``.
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


def eigen_span(block, residual, scale, tol=1e-8):
    """An orthonormal basis of the span of ``block`` (eig()'s vectors for one
    eigenvalue, or the real and imaginary parts of a complex pair's) when they
    are independent and the residual map (u -> (S - λ) u, or
    (S² - 2 Re λ S + |λ|²) u), whose values on ``block`` are ``residual``,
    sends the basis to zero to round-off (relative to ``scale``, the size of S);
    None otherwise (the caller then takes the null space from an SVD)."""
    u, s, vt = np.linalg.svd(block, full_matrices=False)
    if not (len(s) and s[-1] > tol * s[0]):
        return None
    if np.abs(residual @ (vt.T / s)).max() < 1e-10 * max(1.0, scale):    # residual(u)
        return u
    return None


def null_space(m, tol=1e-9):
    """An orthonormal basis (columns) of the null space of ``m``: its right singular
    vectors of singular value below ``tol`` (relative), and those beyond its rows."""
    _, s, vt = np.linalg.svd(m)
    s = np.concatenate([s, np.zeros(len(vt) - len(s))])
    return vt[s < tol * max(1.0, s[0])].T


def projector(a, mu):
    """Spectral projector onto a semisimple eigenvalue mu: R (L^T R)^-1 L^T."""
    k = len(a)
    right = null_space(a - mu * np.eye(k), 1e-7)
    left = null_space(a.T - mu * np.eye(k), 1e-7)
    return right @ np.linalg.solve(left.T @ right, left.T)


def eigenspaces(a):
    """(lam, spaces): the eigenvalues of ``a`` by decreasing size, and per
    eigenvalue (``clusters_of``) (value, multiplicity, basis of the null space of
    a - value), one SVD each; ``spaces`` is None when an eigenvalue is complex.
    A basis with fewer columns than the multiplicity marks a Jordan block."""
    lam = np.linalg.eigvals(a)
    lam = lam[np.argsort(-np.abs(lam), kind="stable")]
    if np.abs(lam.imag).max() >= 1e-10:
        return lam, None
    k = len(a)
    return lam, [(mu, count, null_space(a - mu * np.eye(k))) for mu, count in clusters_of(lam)]


def fourier_basis(n, head, sector):
    """(Q, groups): an orthogonal (m, m) Q, m = head + sector·n, whose columns are
    the real Fourier modes (cos and sin of each frequency) of a ring of n
    sectors of ``sector`` points each after ``head`` centre points, and each
    frequency's slice of columns (the centre goes with frequency 0).  A matrix
    that commutes with turning the ring by one sector is block-diagonal in it."""
    j = np.arange(n)[:, None]
    freqs = np.arange(n // 2 + 1)
    single = (freqs == 0) | (2 * freqs == n)                 # no sine mode there
    cos = np.cos(2 * np.pi * j * freqs / n) * np.sqrt(np.where(single, 1, 2) / n)
    sin = np.sin(2 * np.pi * j * freqs / n) * np.sqrt(2 / n)
    keep = np.stack([np.ones_like(single), ~single], axis=1).reshape(-1)
    modes = np.stack([cos, sin], axis=2).reshape(n, -1)[:, keep]    # cos, sin per frequency
    labels = np.repeat(freqs, 2)[keep]
    q = np.zeros((head + sector * n,) * 2)
    q[:head, :head] = np.eye(head)
    q[head:, head:] = np.kron(modes, np.eye(sector))         # each mode on each slot
    ends = head + sector * np.cumsum(np.bincount(labels))
    starts = np.concatenate([[0], ends[:-1]])
    return q, [slice(a, b) for a, b in zip(starts, ends)]


def rotational_eigenspaces(a, n, head, sector, tol=1e-10):
    """``eigenspaces(a)`` for a patch's subdivision matrix, in O(k^3) rather than
    an SVD per eigenvalue; None when ``a`` lacks the structure used.

    Its first m = head + sector·n points (the centre and n alike sectors) map to
    themselves (a[:m, m:] = 0) by S = a[:m, :m], which ``fourier_basis`` makes
    block-diagonal; the other points follow by T = a[m:, m:] and L = a[m:, :m].
    An eigenvector (x, z) of ``a`` for λ has S x = λ x and L x + T z = λ z: x
    from the small blocks, z = (λ - T)^-1 L x, or, where λ is also an
    eigenvalue of T, from the null space of [L X, T - λ] (Stam 1998, §4)."""
    m = head + sector * n
    scale = max(1.0, float(np.abs(a).max()))
    q, groups = fourier_basis(n, head, sector)
    d = q.T @ a[:m, :m] @ q
    blocks = [d[g, g].copy() for g in groups]
    for g in groups:
        d[g, g] = 0.0
    if np.abs(a[:m, m:]).max(initial=0.0) > tol * scale or np.abs(d).max() > tol * scale:
        return None
    tail, coupling = a[m:, m:], a[m:, :m]
    parts = [np.linalg.eigvals(b) for b in blocks] + [np.linalg.eigvals(tail)]
    lam = np.concatenate(parts)
    owner = np.repeat(np.arange(len(parts)), [len(p) for p in parts])    # last: T
    order = np.argsort(-np.abs(lam), kind="stable")
    lam, owner = lam[order], owner[order]
    if np.abs(lam.imag).max() >= 1e-10:
        return None
    lam = lam.real
    spaces, start = [], 0
    for mu, count in clusters_of(lam):
        members = slice(start, start + count)
        start += count
        x = [q[:, groups[g]] @ null_space(blocks[g] - lam[members][owner[members] == g].mean()
                                          * np.eye(len(blocks[g])))
             for g in np.unique(owner[members]) if g < len(blocks)]
        x = np.concatenate(x, axis=1) if x else np.zeros((m, 0))
        in_tail = owner[members] == len(blocks)
        if in_tail.any():
            shift = lam[members][in_tail].mean() * np.eye(len(tail))
            null = null_space(np.concatenate([coupling @ x, tail - shift], axis=1))
            vectors = np.concatenate([x @ null[:x.shape[1]], null[x.shape[1]:]])
        else:
            vectors = np.concatenate([x, np.linalg.solve(mu * np.eye(len(tail)) - tail,
                                                         coupling @ x)])
        spaces.append((mu, count, np.linalg.qr(vectors)[0]))
    return lam, spaces


__all__ = ["NULL_SPACE_SIZE", "clusters_of", "eigen_span", "eigenspaces", "fourier_basis",
           "null_space", "projector", "rotational_eigenspaces"]
