"""Loop subdivision against pymeshlab's Loop filter and Loop's published analysis."""

import numpy as np
import pytest

import meshes
import schemes
from schemes.catalog.loop import loop_beta, warren_beta
from schemes.refinement.triangulate import triangulate

pymeshlab = pytest.importorskip("pymeshlab")
spatial = pytest.importorskip("scipy.spatial")


def pymeshlab_loop(mesh, levels):
    """pymeshlab's Loop with Loop's original β; the threshold must be a tiny
    positive percentage for every edge to be split (0 hangs)."""
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(mesh.positions, np.array(mesh.faces())))
    ms.meshing_surface_subdivision_loop(loopweight="Loop", iterations=levels,
                                        threshold=pymeshlab.PercentageValue(1e-9))
    out = ms.current_mesh()
    return out.vertex_matrix(), out.face_matrix()


def same_mesh(ours, positions, faces, tolerance):
    distance, index = spatial.cKDTree(positions).query(ours.positions)
    assert len(np.unique(index)) == len(positions) == ours.n_vertices
    assert distance.max() <= tolerance, distance.max()
    theirs = {frozenset(f) for f in np.asarray(faces).tolist()}
    mine = {frozenset(index[list(f)].tolist()) for f in ours.faces()}
    assert mine == theirs


@pytest.mark.parametrize("levels", [1, 2, 3])
@pytest.mark.parametrize("name", list(meshes.ALL))
def test_loop_matches_pymeshlab(name, levels):
    mesh = triangulate(meshes.ALL[name]())
    same_mesh(schemes.subdivide(mesh, "loop", levels), *pymeshlab_loop(mesh, levels), 1e-12)


def closed_fan(n):
    """A bipyramid: two apexes of valence n over an n-gon ring (all triangles)."""
    angles = 2 * np.pi * np.arange(n) / n
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros(n)], 1)
    positions = np.vstack([ring, [[0, 0, 1], [0, 0, -1]]])
    faces = [[k, (k + 1) % n, n] for k in range(n)] + \
            [[(k + 1) % n, k, n + 1] for k in range(n)]
    return schemes.PolyMesh.from_faces(positions, faces)


@pytest.mark.parametrize("n", [3, 4, 5, 7, 8, 12])
def test_one_ring_eigenvalues_are_loops(n):
    """The apex's 1-ring subdivision matrix has eigenvalues 1, 5/8 − nβ and
    3/8 + ¼ cos(2πk/n) (subdivision-rules.md §9.3); with Loop's β the ring-average
    mode equals λ_1² (Loop's design condition)."""
    mesh = closed_fan(n)
    refiner = schemes.Refiner(mesh, "loop", 1)
    dense = refiner.steps[0].to_stencil().to_dense()
    apex = n
    ring = list(range(n))
    child_ring = [mesh.n_vertices + int(mesh.edge_index([[apex, k]])[0]) for k in ring]
    rows = [apex] + child_ring
    local = dense[np.ix_(rows, [apex] + ring)]
    assert np.allclose(dense[np.ix_(rows, [n + 1])], 0)      # the 1-ring is closed
    eigen = np.sort(np.linalg.eigvals(local).real)
    expected = np.sort([1.0, 0.625 - n * loop_beta(n)] +
                       [0.375 + 0.25 * np.cos(2 * np.pi * k / n) for k in range(1, n)])
    assert np.allclose(eigen, expected)
    lambda_1 = 0.375 + 0.25 * np.cos(2 * np.pi / n)
    assert np.isclose(0.625 - n * loop_beta(n), lambda_1 ** 2)


def test_warren_beta_is_an_option():
    """Warren's β equals Loop's at n = 3 and 6 and differs elsewhere."""
    assert np.isclose(warren_beta(6), loop_beta(6)) and warren_beta(3) == loop_beta(3) == 3 / 16
    mesh = closed_fan(4)
    loop = schemes.subdivide(mesh, "loop", 1)
    warren = schemes.subdivide(mesh, "loop", 1, beta="warren")
    apex = mesh.n_vertices - 2
    ring_mean = mesh.positions[:4].mean(0)
    expected = (1 - 4 * 3 / 32) * mesh.positions[apex] + 4 * 3 / 32 * ring_mean
    assert np.allclose(warren.positions[apex], expected)
    assert not np.allclose(loop.positions[apex], warren.positions[apex])
    with pytest.raises(schemes.OptionError, match="beta must be one of"):
        schemes.subdivide(mesh, "loop", 1, beta="stam")


def aitken(sequence):
    a, b, c = sequence[-3:]
    change = (c - b) - (b - a)
    safe = np.abs(change) > 1e-14
    return np.where(safe, c - (c - b) ** 2 / np.where(safe, change, 1.0), c)


@pytest.mark.parametrize("name", ["cube", "mixed_closed", "mixed_open"])
def test_limit_positions_equal_extrapolated_deep_subdivision(name):
    """Loop's limit mask ε = 1/(n + 3/(8β)) (loopScheme.h), and the crease
    (1/6, 2/3, 1/6), against the limit of the vertex sequence itself."""
    mesh = meshes.with_random_creases(triangulate(meshes.ALL[name]()), seed=1) \
        if name == "mixed_open" else triangulate(meshes.ALL[name]())
    if name == "mixed_open":
        mesh.edge_creases = np.where(mesh.edge_creases > 0, 1.0, 0.0)   # darts and creases
        mesh.vertex_creases[:] = 0
    ours = schemes.subdivide(mesh, "loop", 1, limit=True)
    refiner = schemes.Refiner(mesh, "loop", 9)
    columns = mesh.positions.T.copy()
    sequence = []
    for step in refiner.steps:
        columns = step.apply_columns(columns)
        sequence.append(columns[:, :ours.n_vertices].T.copy())
    assert np.abs(ours.positions - aitken(sequence)).max() < 1e-6


def test_limit_normals_are_normal_to_the_deep_surface():
    mesh = triangulate(meshes.with_random_creases(meshes.mixed_closed(), seed=2))
    mesh.edge_creases = np.where(mesh.edge_creases > 0, 1.0, 0.0)
    mesh.vertex_creases[:] = 0
    result = schemes.subdivide(mesh, "loop", 2, limit=True, limit_normals=True)
    normals = result.point_attributes["limit_normal"]
    assert np.allclose(np.linalg.norm(normals, axis=1), 1.0)
    deep = schemes.subdivide(mesh, "loop", 7, limit=True)
    topology = schemes.Topology.of_mesh(deep)
    p = deep.positions[deep.corner_verts].reshape(-1, 3, 3)
    face_normals = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    face_normals /= np.linalg.norm(face_normals, axis=1, keepdims=True)
    sharp = np.flatnonzero(schemes.rules.sharpness.count_sharp_edges(
        topology.edges, deep.edge_creases, deep.n_vertices) > 0)
    checked = 0
    for v in range(result.n_vertices):
        if v in set(sharp):          # creases have one normal per side
            continue
        around = topology.corner_faces[topology.corner_verts == v]
        local = face_normals[around].mean(0)
        local /= np.linalg.norm(local)
        assert local @ normals[v] > np.cos(np.radians(1.0)), v
        checked += 1
    assert checked > 50


def test_fully_creased_boundary_follows_the_cubic_b_spline_rule():
    """Boundary vertices: (1/8, 3/4, 1/8); boundary edge points: midpoints."""
    grid = triangulate(meshes.open_grid(4, 3, bump=0.5))
    result = schemes.subdivide(grid, "loop", 1)
    topology = schemes.Topology.of_mesh(grid)
    boundary = topology.edges[topology.boundary_edges]
    corner = 0                                   # (0, 0) has boundary neighbours 1 and 4
    neighbours = [int(v) for e in boundary for v in e if corner in e and v != corner]
    p = grid.positions
    assert np.allclose(result.positions[corner],
                       0.75 * p[corner] + 0.125 * p[neighbours].sum(0))
    e = int(np.flatnonzero(topology.boundary_edges)[0])
    a, b = grid.edges[e]
    assert np.allclose(result.positions[grid.n_vertices + e], (p[a] + p[b]) / 2)


def test_semi_sharp_crease_moves_monotonically_between_smooth_and_sharp():
    """The square of cube face 0 creased at c: its corner moves less as c grows."""
    cube = triangulate(meshes.cube())
    square = [(0, 1), (1, 3), (3, 2), (2, 0)]
    points = []
    for c in (0.0, 0.2, 0.3, 0.45, 0.5, 1.0):     # sharpness 0, 0.4, 0.9, 2.0, 2.5, 10
        mesh = schemes.PolyMesh.from_faces(cube.positions, cube.faces(),
                                           edge_creases={e: c for e in square})
        points.append(schemes.subdivide(mesh, "loop", 3).positions[0])
    distance = [np.linalg.norm(p - cube.positions[0]) for p in points]
    assert all(a > b for a, b in zip(distance, distance[1:]))
