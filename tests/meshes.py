"""Test meshes as PolyMesh: cube, Suzanne, torus grid, open grid, mixed faces.

Pure NumPy; the same meshes go to Blender's modifier in the reference tests.
"""

from pathlib import Path

import numpy as np

import schemes
from schemes.core.obj_io import read_obj

SAMPLES = Path(__file__).resolve().parent.parent / "samples"

CUBE_FACES = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4],
              [1, 5, 7, 3]]


def cube(size=1.0, **creases):
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)],
                       float) * size
    return schemes.PolyMesh.from_faces(corners, CUBE_FACES, **creases)


def suzanne():
    return read_obj(SAMPLES / "suzanne.obj")


def torus_grid(nu=12, nv=8, major=1.0, minor=0.35):
    """A closed torus of nu x nv quads (every vertex valence 4)."""
    u = np.arange(nu) * 2 * np.pi / nu
    v = np.arange(nv) * 2 * np.pi / nv
    uu, vv = np.meshgrid(u, v, indexing="ij")
    ring = major + minor * np.cos(vv)
    positions = np.stack([ring * np.cos(uu), ring * np.sin(uu), minor * np.sin(vv)],
                         axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = i * nv + j
    b = ((i + 1) % nu) * nv + j
    c = ((i + 1) % nu) * nv + (j + 1) % nv
    d = i * nv + (j + 1) % nv
    return schemes.PolyMesh.from_faces(positions, np.stack([a, b, c, d], -1).reshape(-1, 4))


def open_grid(nx=5, ny=4, bump=0.3, seed=0):
    """An open, slightly bumpy grid of nx x ny quads with a boundary."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="ij")
    z = bump * rng.standard_normal(x.shape)
    positions = np.stack([x, y, z], -1).reshape(-1, 3).astype(float)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    a = i * (ny + 1) + j
    faces = np.stack([a, a + ny + 1, a + ny + 2, a + 1], -1).reshape(-1, 4)
    return schemes.PolyMesh.from_faces(positions, faces)


def mixed_closed():
    """A closed pentagonal prism capped by a pentagon and a fan of triangles."""
    angles = np.arange(5) * 2 * np.pi / 5
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros(5)], 1)
    positions = np.concatenate([ring + [0, 0, -1], ring * [1.2, 0.9, 1] + [0, 0, 1],
                                [[0.1, 0.0, 1.8]]])
    bottom = [list(range(4, -1, -1))]
    sides = [[k, (k + 1) % 5, 5 + (k + 1) % 5, 5 + k] for k in range(5)]
    top = [[5 + k, 5 + (k + 1) % 5, 10] for k in range(5)]
    return schemes.PolyMesh.from_faces(positions, bottom + sides + top)


def mixed_open():
    """An open mesh with a triangle, quads, a pentagon and a hexagon."""
    positions = np.array([[0, 0, 0], [1, 0, 0.1], [2, 0, 0], [3, 0, 0.2], [0, 1, 0.1],
                          [1, 1, 0.3], [2, 1.2, 0], [3, 1, 0], [0.5, 2, 0.1],
                          [1.5, 2.2, 0.2], [2.5, 2, 0], [3.2, 2, 0.1]], float)
    faces = [[0, 1, 5], [0, 5, 4], [1, 2, 6, 5], [2, 3, 7, 11, 10, 6], [4, 5, 9, 8],
             [5, 6, 10, 9]]
    return schemes.PolyMesh.from_faces(positions, faces)


def dyadic_grid(k, size):
    """(m, 2) parameters (i / 2^k, j / 2^k) of a quad patch (size 4) or a
    triangle patch (size 3: u + v <= 1)."""
    i, j = np.meshgrid(np.arange(2 ** k + 1), np.arange(2 ** k + 1), indexing="ij")
    grid = np.stack([i.ravel(), j.ravel()], 1) / 2 ** k
    return grid[grid.sum(1) <= 1] if size == 3 else grid


ALL = {"cube": cube, "suzanne": suzanne, "torus": torus_grid, "open_grid": open_grid,
       "mixed_closed": mixed_closed, "mixed_open": mixed_open}


def with_random_creases(mesh, seed, edge_fraction=0.3, vertex_fraction=0.1):
    """The same mesh with random semi-sharp edge and vertex creases, some at 1.0."""
    rng = np.random.default_rng(seed)
    edges = rng.random(mesh.n_edges) < edge_fraction
    values = np.round(rng.choice([0.2, 0.45, 0.7, 0.9, 1.0], mesh.n_edges)
                      * rng.uniform(0.9, 1.0, mesh.n_edges), 3)
    edge_creases = np.where(edges, np.minimum(values, 1.0), 0.0)
    vertices = rng.random(mesh.n_vertices) < vertex_fraction
    vertex_creases = np.where(vertices, rng.choice([0.3, 0.6, 1.0], mesh.n_vertices), 0.0)
    vertex_creases[rng.integers(mesh.n_vertices)] = 0.6   # at least one
    edge_creases[rng.integers(mesh.n_edges)] = 0.45
    out = mesh.copy()
    out.edge_creases = edge_creases
    out.vertex_creases = vertex_creases
    return out


def uv_sphere(radius=1.0, rings=16, segments=32):
    """A UV sphere: poles, rings x segments quads between them, triangle fans
    at the poles; every vertex on the sphere of ``radius``."""
    theta = np.arange(1, rings) * np.pi / rings
    phi = np.arange(segments) * 2 * np.pi / segments
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    positions = np.concatenate([[[0, 0, 1]], ring, [[0, 0, -1]]]) * radius
    south = len(positions) - 1

    def at(r, s):
        return 1 + r * segments + s % segments

    faces = [[0, at(0, s), at(0, s + 1)] for s in range(segments)]
    faces += [[at(r, s), at(r + 1, s), at(r + 1, s + 1), at(r, s + 1)]
              for r in range(rings - 2) for s in range(segments)]
    faces += [[at(rings - 2, s), south, at(rings - 2, s + 1)] for s in range(segments)]
    return schemes.PolyMesh.from_faces(positions, faces)
