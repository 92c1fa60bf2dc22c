"""Fuzz: random malformed meshes get a SubdivisionError, never a crash or a
silently wrong result; random valid meshes subdivide into valid meshes."""

import numpy as np
import pytest

import meshes
import schemes

SEEDS = range(300)


def brute_force_problem(faces, n_vertices):
    """The first reason a face list cannot be subdivided, found the slow way
    (dicts and a walk around each vertex), or None.  Independent of schemes/."""
    directed = {}
    for f, face in enumerate(faces):
        for a, b in zip(face, list(face[1:]) + [face[0]]):
            directed.setdefault((a, b), []).append(f)
    undirected = {}
    for (a, b), fs in directed.items():
        undirected.setdefault(frozenset((a, b)), []).extend(fs)
    if any(len(fs) > 2 for fs in undirected.values()):
        return "3 faces"
    if any(len(fs) > 1 for fs in directed.values()):
        return "oriented inconsistently"
    for v in range(n_vertices):
        around = [f for f, face in enumerate(faces) if v in face]
        if not around:
            continue
        seen, todo = {around[0]}, [around[0]]
        while todo:                      # faces around v connected through edges at v
            f = todo.pop()
            for e, fs in undirected.items():
                if v in e and f in fs:
                    for g in fs:
                        if g not in seen:
                            seen.add(g)
                            todo.append(g)
        if len(seen) != len(around):
            return "separate fans"
    return None


def random_candidate_mesh(rng):
    """A grid or torus with some quads split into triangles and some faces removed."""
    base = meshes.open_grid(int(rng.integers(1, 5)), int(rng.integers(1, 5)),
                            seed=int(rng.integers(1000))) if rng.random() < 0.5 else \
        meshes.torus_grid(int(rng.integers(3, 6)), int(rng.integers(3, 6)))
    faces = base.faces()
    out = []
    for face in faces:                     # split some quads into triangles
        if len(face) == 4 and rng.random() < 0.3:
            out += [face[:3], (face[0], face[2], face[3])]
        else:
            out.append(face)
    keep = rng.random(len(out)) > 0.1 if rng.random() < 0.3 else np.ones(len(out), bool)
    out = [f for f, k in zip(out, keep) if k] or out[:1]
    used = sorted({v for f in out for v in f})
    remap = {v: i for i, v in enumerate(used)}
    return base.positions[used], [[remap[v] for v in f] for f in out]


def random_valid_mesh(rng):
    while True:
        positions, faces = random_candidate_mesh(rng)
        if brute_force_problem(faces, len(positions)) is None:
            return positions, faces


MUTATIONS = {
    "index out of range": lambda p, f, rng: (p, f[:-1] + [[f[-1][0], f[-1][1], len(p) + 3]]),
    "negative index": lambda p, f, rng: (p, [[-1] + list(f[0][1:])] + f[1:]),
    "repeated vertex": lambda p, f, rng: (p, [[f[0][0], f[0][0]] + list(f[0][2:])] + f[1:]),
    "two corners": lambda p, f, rng: (p, f + [[0, 1]]),
    "nan": lambda p, f, rng: (np.where(np.arange(len(p))[:, None] == rng.integers(len(p)),
                                       np.nan, p), f),
    "inf": lambda p, f, rng: (np.where(np.arange(len(p))[:, None] == rng.integers(len(p)),
                                       -np.inf, p), f),
    "third face on an edge": lambda p, f, rng: (np.vstack([p, [[9, 9, 9]]]),
                                                f + [[f[0][0], f[0][1], len(p)]]),
    "flipped face": lambda p, f, rng: (p, [list(f[0])[::-1]] + f[1:]) if len(f) > 1 else
    (p, f + [list(f[0])[::-1]]),
    "bow-tie": lambda p, f, rng: (np.vstack([p, [[5, 5, 5], [6, 5, 5]]]),
                                  f + [[f[0][0], len(p), len(p) + 1]]),
}


def expect_refusal(positions, faces):
    with pytest.raises(schemes.SubdivisionError):
        mesh = schemes.PolyMesh.from_faces(positions, faces)
        schemes.subdivide(mesh, "catmull_clark", 1)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_valid_meshes_subdivide_into_valid_meshes(seed):
    rng = np.random.default_rng(seed)
    positions, faces = random_valid_mesh(rng)
    mesh = schemes.PolyMesh.from_faces(positions, faces)
    mesh = meshes.with_random_creases(mesh, seed)
    levels = int(rng.integers(1, 3))
    result = schemes.subdivide(mesh, "catmull_clark", levels, limit=bool(rng.random() < 0.5),
                               boundary=["edge_only", "edge_and_corner"][seed % 2])
    schemes.Topology.of_mesh(result)                   # full manifold checks
    assert np.isfinite(result.positions).all()
    assert result.n_faces == mesh.n_corners * 4 ** (levels - 1)
    lo, hi = positions.min(0) - 1e-9, positions.max(0) + 1e-9
    assert ((result.positions >= lo) & (result.positions <= hi)).all()  # convex hull box


@pytest.mark.parametrize("seed", SEEDS)
def test_each_malformation_gets_an_error(seed):
    rng = np.random.default_rng(seed)
    positions, faces = random_valid_mesh(rng)
    name = list(MUTATIONS)[seed % len(MUTATIONS)]
    bad_positions, bad_faces = MUTATIONS[name](positions, faces, rng)
    expect_refusal(bad_positions, bad_faces)


@pytest.mark.parametrize("seed", range(100))
def test_vectorised_checks_agree_with_brute_force(seed):
    rng = np.random.default_rng(20_000 + seed)
    positions, faces = random_candidate_mesh(rng)
    if rng.random() < 0.5:
        name = list(MUTATIONS)[-3:][seed % 3]        # topological mutations only
        positions, faces = MUTATIONS[name](positions, faces, rng)
    problem = brute_force_problem(faces, len(positions))
    try:
        schemes.Topology.of_mesh(schemes.PolyMesh.from_faces(positions, faces))
    except schemes.TopologyError as error:
        assert problem is not None and problem in str(error), (problem, str(error))
    else:
        assert problem is None


@pytest.mark.parametrize("seed", range(200))
def test_random_garbage_never_crashes(seed):
    """Faces of random sizes and indices: either a valid result or a SubdivisionError."""
    rng = np.random.default_rng(10_000 + seed)
    n = int(rng.integers(0, 8))
    positions = rng.normal(size=(n, 3))
    faces = [list(rng.integers(-1, n + 1, size=int(rng.integers(0, 6))))
             for _ in range(int(rng.integers(0, 5)))]
    try:
        mesh = schemes.PolyMesh.from_faces(positions, faces)
        result = schemes.subdivide(mesh, "catmull_clark", int(rng.integers(0, 3)))
    except schemes.SubdivisionError:
        return
    schemes.Topology.of_mesh(result)
    assert np.isfinite(result.positions).all()
