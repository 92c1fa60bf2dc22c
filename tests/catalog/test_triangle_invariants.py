"""Invariants every triangle scheme keeps, on closed and open meshes,
with and without creases."""

import numpy as np
import pytest

import meshes
import schemes
from schemes.refinement.triangulate import triangulate

TRIANGLE_SCHEMES = ["loop", "butterfly", "sqrt3", "sqrt3_interpolating"]
INTERPOLATING = {"butterfly", "sqrt3_interpolating"}
GROWTH = {"loop": 4, "butterfly": 4, "sqrt3": 3, "sqrt3_interpolating": 3}
CLOSED = ["cube", "suzanne_closed_part", "torus", "mixed_closed"]


def closed_mesh(name):
    if name == "suzanne_closed_part":          # Suzanne has holes: use an icosphere-like torus
        return meshes.torus_grid(7, 5)
    return meshes.ALL[name]()


def euler(mesh):
    return mesh.n_vertices - mesh.n_edges + mesh.n_faces


@pytest.mark.parametrize("creased", [False, True], ids=["smooth", "creased"])
@pytest.mark.parametrize("name", CLOSED)
@pytest.mark.parametrize("scheme", TRIANGLE_SCHEMES)
def test_closed_stays_closed_and_keeps_euler(scheme, name, creased):
    mesh = triangulate(closed_mesh(name))
    if creased:
        mesh = meshes.with_random_creases(mesh, seed=4)
    for levels in (1, 2):
        result = schemes.subdivide(mesh, scheme, levels)
        topology = schemes.Topology.of_mesh(result)          # full manifold checks
        assert not topology.boundary_edges.any()
        assert euler(result) == euler(mesh)
        assert result.n_faces == mesh.n_faces * GROWTH[scheme] ** levels
        assert np.isfinite(result.positions).all()


@pytest.mark.parametrize("creased", [False, True], ids=["smooth", "creased"])
@pytest.mark.parametrize("name", ["open_grid", "mixed_open"])
@pytest.mark.parametrize("scheme", TRIANGLE_SCHEMES)
def test_open_meshes_keep_euler_and_face_growth(scheme, name, creased):
    mesh = triangulate(meshes.ALL[name]())
    if creased:
        mesh = meshes.with_random_creases(mesh, seed=5)
    for levels in (1, 2, 3):
        result = schemes.subdivide(mesh, scheme, levels)
        schemes.Topology.of_mesh(result)
        assert euler(result) == euler(mesh)
        assert result.n_faces == mesh.n_faces * GROWTH[scheme] ** levels


@pytest.mark.parametrize("scheme", TRIANGLE_SCHEMES)
def test_flat_grid_stays_flat(scheme):
    grid = triangulate(meshes.open_grid(6, 5, bump=0.0))
    for boundary in ("edge_only", "edge_and_corner"):
        result = schemes.subdivide(grid, scheme, 3, boundary=boundary)
        assert np.abs(result.positions[:, 2]).max() < 1e-12


@pytest.mark.parametrize("scheme", TRIANGLE_SCHEMES)
def test_fully_creased_cube_stays_the_cube(scheme):
    cube = triangulate(meshes.cube())
    original = {tuple(sorted(e)) for e in meshes.cube().edges.tolist()}
    creases = {tuple(sorted(e)): 1.0 for e in cube.edges.tolist() if tuple(sorted(e)) in original}
    creased = schemes.PolyMesh.from_faces(cube.positions, cube.faces(), edge_creases=creases)
    result = schemes.subdivide(creased, scheme, 3)
    on_surface = np.isclose(np.abs(result.positions).max(axis=1), 1.0, atol=1e-12)
    assert on_surface.all()
    assert np.allclose(result.positions.min(0), -1) and np.allclose(result.positions.max(0), 1)


@pytest.mark.parametrize("scheme", sorted(INTERPOLATING))
def test_interpolating_schemes_keep_the_original_vertices(scheme):
    mesh = meshes.with_random_creases(triangulate(meshes.suzanne()), seed=3)
    result = schemes.subdivide(mesh, scheme, 2)
    assert np.array_equal(result.positions[:mesh.n_vertices], mesh.positions)


@pytest.mark.parametrize("scheme", TRIANGLE_SCHEMES)
def test_meshes_sharing_a_boundary_stay_joined(scheme):
    """Split a bumpy grid into two halves along x = 3; subdivide each alone; the
    points on the shared polyline must coincide (no crack).

    The polyline's two ends are marked as corners (vertex crease 1): each half's
    boundary turns there, and a spline boundary that looks past an unpinned end
    follows its own side's turn (that is true of every scheme with a smooth
    boundary curve, Catmull-Clark included)."""
    grid = triangulate(meshes.open_grid(6, 4, bump=0.4, seed=8))
    x = grid.positions[:, 0]
    centroid_x = np.add.reduceat(x[grid.corner_verts], grid.face_offsets[:-1]) / 3
    halves = []
    for side in (centroid_x < 3, centroid_x > 3):
        faces = [f for f, keep in zip(grid.faces(), side) if keep]
        used = sorted({v for f in faces for v in f})
        remap = {v: i for i, v in enumerate(used)}
        points = grid.positions[used]
        ends = np.isclose(points[:, 0], 3.0) & np.isin(points[:, 1], [0.0, 4.0])
        half = schemes.PolyMesh.from_faces(points, [[remap[v] for v in f] for f in faces],
                                           vertex_creases=np.where(ends, 1.0, 0.0))
        result = schemes.subdivide(half, scheme, 2)
        on_seam = np.isclose(result.positions[:, 0], 3.0, atol=1e-9)
        halves.append(np.round(result.positions[on_seam], 9))
        seam_ends = np.isin(np.round(result.positions[:, 1], 9), [0.0, 4.0]) & on_seam
        assert seam_ends.sum() == 2                     # the pinned ends are on it
    left, right = (sorted(map(tuple, h)) for h in halves)
    assert len(left) >= 9 and left == right


@pytest.mark.parametrize("scheme", TRIANGLE_SCHEMES)
def test_input_untouched_and_non_triangles_refused_without_triangulate(scheme):
    quads = meshes.cube()
    before = quads.copy()
    result = schemes.subdivide(quads, scheme, 1)          # triangulate=True by default
    assert result.n_faces == 12 * GROWTH[scheme]
    assert np.array_equal(quads.corner_verts, before.corner_verts)
    with pytest.raises(schemes.TopologyError, match="face 0 has 4 corners"):
        schemes.subdivide(quads, scheme, 1, triangulate=False)


def test_triangulation_keeps_vertices_and_carries_data():
    mesh = meshes.mixed_open()
    mesh.uv_maps["UVMap"] = np.random.default_rng(0).random((mesh.n_corners, 2))
    mesh.face_attributes["material_index"] = np.arange(mesh.n_faces)
    mesh.edge_creases[:] = 0.5
    tri = triangulate(mesh)
    assert np.array_equal(tri.positions, mesh.positions)
    assert (tri.face_sizes == 3).all()
    assert tri.n_faces == int((mesh.face_sizes - 2).sum())
    old_edges = {tuple(sorted(e)) for e in mesh.edges.tolist()}
    for e, c in zip(tri.edges.tolist(), tri.edge_creases):
        assert c == (0.5 if tuple(sorted(e)) in old_edges else 0.0)
    uv_of = {}
    for f, face in enumerate(mesh.faces()):
        for k, v in enumerate(face):
            uv_of[(f, v)] = mesh.uv_maps["UVMap"][mesh.face_offsets[f] + k]
    for t, face in enumerate(tri.faces()):
        f = tri.face_attributes["material_index"][t]
        for k, v in enumerate(face):
            assert np.array_equal(tri.uv_maps["UVMap"][3 * t + k], uv_of[(f, v)])
