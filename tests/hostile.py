"""Hostile input for the tests in api/: broken meshes and a guard against hangs.

``within(seconds)`` fails a test whose code is still running after ``seconds``
(SIGALRM, so it interrupts Python loops: every hang issue 17 found was one);
``snapshot`` / ``assert_unchanged`` check that a call left its input alone.
"""

import contextlib
import copy
import signal
import time

import numpy as np

import meshes
import schemes


class Hang(AssertionError):
    """The code under test ran past its time limit."""


@contextlib.contextmanager
def within(seconds):
    """Fail (Hang) if the block runs longer than ``seconds`` (wall clock)."""
    def alarm(signum, frame):
        raise Hang(f"still running after {seconds} s")
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    start = time.perf_counter()
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    elapsed = time.perf_counter() - start
    if elapsed > seconds:         # a C call the alarm could not interrupt
        raise Hang(f"took {elapsed:.1f} s, over {seconds} s")


def snapshot(value):
    """A deep copy of ``value`` to compare with after a call (PolyMesh included)."""
    if isinstance(value, schemes.PolyMesh):
        return value.copy()
    try:
        return copy.deepcopy(value)
    except Exception:           # an object that cannot be copied: compare nothing
        return None


def same(a, b):
    """True when ``a`` and ``b`` hold the same values (NaN equal to NaN)."""
    if isinstance(a, schemes.PolyMesh) and isinstance(b, schemes.PolyMesh):
        return all(same(getattr(a, k), getattr(b, k)) for k in (
            "positions", "face_offsets", "corner_verts", "edges", "corner_edges",
            "edge_creases", "vertex_creases", "uv_maps", "point_attributes",
            "corner_attributes", "face_attributes", "edge_attributes", "metadata"))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape or a.dtype != b.dtype:
            return False
        if a.dtype.kind in "fc":
            return bool(np.array_equal(a, b, equal_nan=True))
        return bool(np.array_equal(a, b))
    if isinstance(a, (int, float, complex, str, bytes, type(None), np.generic)):
        return type(a) is type(b) and (bool(a == b) or (a != a and b != b))
    return True               # an object without a value to compare (object())


# ------------------------------------------------------------------ meshes
def cube_with_uv(nan_corner=None):
    """The cube with a random UV map; one NaN coordinate at ``nan_corner``."""
    cube = meshes.cube()
    uv = np.random.default_rng(0).random((cube.n_corners, 2))
    if nan_corner is not None:
        uv[nan_corner, 1] = np.nan
    out = cube.copy()
    out.uv_maps = {"UVMap": uv}
    return out


def non_manifold_edge():
    """Three triangles on edge (0, 1)."""
    return schemes.PolyMesh.from_faces(
        np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]]),
        [[0, 1, 2], [1, 0, 3], [0, 1, 4]])


def bow_tie():
    """Two triangles that share only vertex 0."""
    return schemes.PolyMesh.from_faces(
        np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0.0]]),
        [[0, 1, 2], [0, 3, 4]])


def mobius(n=6):
    """A Möbius strip of n quads (inconsistently oriented across its seam)."""
    points, faces = [], []
    for i in range(n):
        a, t = np.pi * i / n, 2 * np.pi * i / n
        for s in (-0.3, 0.3):
            r = 1 + s * np.cos(a)
            points.append([r * np.cos(t), r * np.sin(t), s * np.sin(a)])
    for i in range(n):
        c, d = (2 * i + 2, 2 * i + 3) if i < n - 1 else (1, 0)
        faces.append([2 * i, c, d, 2 * i + 1])
    return schemes.PolyMesh.from_faces(np.array(points), faces)


def ngon(n):
    """One flat n-sided face."""
    a = np.arange(n) * 2 * np.pi / n
    return schemes.PolyMesh.from_faces(np.stack([np.cos(a), np.sin(a), 0 * a], 1),
                                       [list(range(n))])


BROKEN_TOPOLOGY = {"non-manifold edge": (non_manifold_edge, "has 3 faces"),
                   "bow-tie": (bow_tie, "bow-tie"),
                   "Möbius strip": (mobius, "oriented inconsistently")}
