"""schemes/core/metrics.py on meshes with known answers (plain NumPy, no Blender).

References: closed-form areas, volumes and angles of cubes, grids and a
tetrahedron; the inscribed/circumscribed ball bounds for a polyhedral sphere;
Gauss-Bonnet (the angle defects sum to 2*pi*chi) for the curvature.
"""

import math

import numpy as np
import pytest

import meshes
from meshes import uv_sphere
import schemes
from schemes import metrics


def unit_cube():
    return meshes.cube(0.5)         # corners at +-0.5: side 1


def flat_grid(nx=4, ny=3):
    return meshes.open_grid(nx, ny, bump=0.0)


def tetrahedron():
    positions = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], float)
    return schemes.PolyMesh.from_faces(positions, [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])


# ------------------------------------------------------------- area, volume
def test_unit_cube_area_and_volume():
    cube = unit_cube()
    assert metrics.surface_area(cube) == pytest.approx(6.0, abs=1e-12)
    assert metrics.signed_volume(cube) == pytest.approx(1.0, abs=1e-12)
    assert metrics.is_closed(cube)


def test_volume_is_invariant_under_rigid_motion_and_flips_with_orientation():
    cube = meshes.cube(1.0)       # side 2
    angle = 0.7
    rotation = np.array([[math.cos(angle), -math.sin(angle), 0],
                         [math.sin(angle), math.cos(angle), 0], [0, 0, 1]])
    moved = cube.copy()
    moved.positions = cube.positions @ rotation.T + [3.0, -2.0, 5.0]
    assert metrics.signed_volume(moved) == pytest.approx(8.0, abs=1e-12)
    assert metrics.surface_area(moved) == pytest.approx(24.0, abs=1e-12)
    flipped = schemes.PolyMesh.from_faces(cube.positions, [f[::-1] for f in cube.faces()])
    assert metrics.signed_volume(flipped) == pytest.approx(-8.0, abs=1e-12)


def test_sphere_volume_and_area_within_the_discretisation_bounds():
    """The polyhedron's vertices lie on the sphere of radius r, so it lies
    inside that ball and (convex) contains the ball of its inradius h (the
    smallest distance from the centre to a face plane): its volume is in
    [4/3 pi h^3, 4/3 pi r^3] and its area in [4 pi h^2, 4 pi r^2]."""
    r = 2.0
    sphere = uv_sphere(r)
    points, triangles, _ = metrics.triangulation(sphere)
    a, b, c = (points[triangles[:, k]] for k in range(3))
    normal = np.cross(b - a, c - a)
    h = np.min(np.abs(np.einsum("ij,ij->i", normal, a)) / np.linalg.norm(normal, axis=1))
    assert 0.95 * r < h < r
    volume, area = metrics.signed_volume(sphere), metrics.surface_area(sphere)
    assert 4 / 3 * np.pi * h ** 3 <= volume <= 4 / 3 * np.pi * r ** 3
    assert 4 * np.pi * h ** 2 <= area <= 4 * np.pi * r ** 2
    # and finer spheres converge to the ball
    fine = uv_sphere(r, 64, 128)
    assert abs(metrics.signed_volume(fine) - 4 / 3 * np.pi * r ** 3) < \
        abs(volume - 4 / 3 * np.pi * r ** 3) / 10


def test_open_mesh_has_no_volume():
    assert metrics.signed_volume(flat_grid()) is None
    assert metrics.signed_volume(meshes.suzanne()) is None      # open eye sockets
    assert metrics.signed_volume(meshes.mixed_open()) is None
    assert not metrics.is_closed(flat_grid())


def test_triangulation_of_mixed_faces():
    """Triangles stay, an n-gon becomes n triangles around its centre (an
    extra point after the vertices), in the face's orientation."""
    mesh = meshes.mixed_open()      # a triangle, quads, a pentagon, a hexagon
    points, triangles, face = metrics.triangulation(mesh)
    sizes = mesh.face_sizes
    assert len(points) == mesh.n_vertices + int((sizes > 3).sum())
    assert np.array_equal(np.bincount(face), np.where(sizes == 3, 1, sizes))
    hexagon = mesh.faces()[3]
    centre = points[mesh.n_vertices + int((sizes[:3] > 3).sum())]
    assert np.allclose(centre, mesh.positions[list(hexagon)].mean(0))
    centre_index = mesh.n_vertices + int((sizes[:3] > 3).sum())
    assert triangles[face == 3].tolist() == [[hexagon[k], hexagon[(k + 1) % 6], centre_index]
                                             for k in range(6)]
    assert triangles[face == 0].tolist() == [list(mesh.faces()[0])]
    # the same quad starting at another corner is the same surface
    quad = schemes.PolyMesh.from_faces([[0, 0, 0], [1, 0, 0], [1, 1, 0.5], [0, 1, 0]],
                                       [[0, 1, 2, 3]])
    turned = schemes.PolyMesh.from_faces(quad.positions, [[1, 2, 3, 0]])
    assert metrics.surface_area(quad) == pytest.approx(metrics.surface_area(turned), abs=1e-15)
    # a planar regular hexagon: area 3*sqrt(3)/2 for unit radius
    angles = np.arange(6) * np.pi / 3
    hexagon_mesh = schemes.PolyMesh.from_faces(
        np.stack([np.cos(angles), np.sin(angles), np.zeros(6)], 1), [list(range(6))])
    assert metrics.surface_area(hexagon_mesh) == pytest.approx(3 * math.sqrt(3) / 2, abs=1e-12)


# ---------------------------------------------------------- dihedral angles
def test_cube_dihedral_angles_are_90_degrees():
    stats = metrics.dihedral_stats(unit_cube())
    assert stats["count"] == 12
    for key in ("mean", "rms", "max"):
        assert stats[key] == pytest.approx(90.0, abs=1e-12)


def test_flat_grid_dihedral_angles_are_zero():
    grid = flat_grid(4, 3)
    angles = metrics.dihedral_angles(grid)
    interior_edges = 3 * 3 + 4 * 2      # (nx - 1) * ny + nx * (ny - 1)
    assert len(angles) == interior_edges
    assert np.abs(angles).max() < 1e-12


def test_tetrahedron_dihedral_angle():
    """Between face normals: 180 deg - arccos(1/3) (the interior dihedral angle)."""
    angles = metrics.dihedral_angles(tetrahedron())
    assert len(angles) == 6
    assert np.allclose(angles, 180.0 - math.degrees(math.acos(1 / 3)), atol=1e-12)


def test_no_interior_edge_gives_nan_statistics():
    triangle = schemes.PolyMesh.from_faces(np.eye(3), [[0, 1, 2]])
    stats = metrics.dihedral_stats(triangle)
    assert stats["count"] == 0 and math.isnan(stats["mean"]) and math.isnan(stats["p99"])


def test_the_99th_percentile_is_not_moved_by_one_outlier():
    values = np.concatenate([np.linspace(0.0, 1.0, 1001), [1e6, np.nan]])
    stats = metrics.statistics(values)
    assert stats["max"] == 1e6 and stats["count"] == 1002
    assert stats["p99"] == pytest.approx(np.percentile(values[:-1], 99)) and stats["p99"] < 1.0


# ---------------------------------------------------------------- curvature
@pytest.mark.parametrize("name", ["cube", "torus", "mixed_closed", "sphere", "tetrahedron"])
def test_gauss_bonnet_on_closed_meshes(name):
    """Exact with the face centres' defects; those vanish for planar faces
    (all but mixed_closed's side quads, which are twisted)."""
    mesh = {"sphere": uv_sphere, "tetrahedron": tetrahedron}.get(name, meshes.ALL.get(name))()
    assert metrics.is_closed(mesh)
    chi = mesh.n_vertices - mesh.n_edges + mesh.n_faces
    assert chi == {"torus": 0}.get(name, 2)
    defects = metrics.angle_defects(mesh, centres=True)
    assert defects.sum() == pytest.approx(2 * np.pi * chi, abs=1e-9)
    if name != "mixed_closed":
        assert np.abs(defects[mesh.n_vertices:]).max(initial=0) < 1e-9
        assert metrics.angle_defects(mesh).sum() == pytest.approx(2 * np.pi * chi, abs=1e-9)
    else:
        assert np.abs(defects[mesh.n_vertices:]).max() > 1e-3


@pytest.mark.parametrize("name", ["open_grid", "mixed_open", "suzanne"])
def test_gauss_bonnet_with_boundary(name):
    """Interior defects plus boundary turning (pi - angle sum) = 2*pi*chi."""
    mesh = meshes.ALL[name]()
    chi = metrics.euler_characteristic(mesh)
    defects = metrics.angle_defects(mesh, centres=True)
    assert defects.sum() == pytest.approx(2 * np.pi * chi, abs=1e-9)


def test_cube_angle_defects_and_flat_grid_curvature():
    defects = metrics.angle_defects(unit_cube())
    assert np.allclose(defects, np.pi / 2)          # three right angles per corner
    grid = flat_grid()
    curvature = metrics.gaussian_curvature(grid)
    interior = ~metrics.boundary_vertices(grid)
    assert np.abs(curvature[interior]).max() < 1e-12
    assert np.isnan(curvature[~interior]).all()


def test_sphere_gaussian_curvature_integrates_to_four_pi():
    """sum(K * A) = 4 pi exactly; K averages 1/r^2 (area-weighted, to the
    area's discretisation error) and is about 1/r^2 at a typical vertex."""
    r = 1.5
    sphere = uv_sphere(r, 32, 64)
    curvature, area = metrics.gaussian_curvature(sphere), metrics.vertex_areas(sphere)
    assert np.sum(curvature * area) == pytest.approx(4 * np.pi, abs=1e-9)   # planar faces
    assert area.sum() == pytest.approx(metrics.surface_area(sphere), abs=1e-12)
    assert np.sum(curvature * area) / area.sum() == pytest.approx(1 / r ** 2, rel=1e-2)
    interior = np.arange(1, sphere.n_vertices - 1)    # away from the poles' fans
    assert np.median(curvature[interior]) == pytest.approx(1 / r ** 2, rel=2e-2)


def test_smoothness_keys_and_finer_is_smoother():
    cage = meshes.cube()
    coarse = metrics.smoothness(schemes.subdivide(cage, "catmull_clark", 1))
    fine = metrics.smoothness(schemes.subdivide(cage, "catmull_clark", 3))
    assert set(coarse) == {"dihedral_deg", "gaussian_curvature"}
    assert {"mean", "rms", "max", "count"} <= set(coarse["dihedral_deg"])
    assert fine["dihedral_deg"]["max"] < coarse["dihedral_deg"]["max"]
    for stats in (coarse, fine):
        assert stats["gaussian_curvature"]["angle_defect_sum"] == pytest.approx(4 * np.pi)


def test_chordal_error_bounds_the_distance_to_the_sphere_sampled():
    """Cube faces split 16 x 16 and pushed onto the unit sphere: every face
    centre and edge midpoint lies within chordal_error of the sphere; a flat
    grid has none."""
    mesh = schemes.subdivide(meshes.cube(), "simple", 4)
    mesh.positions /= np.linalg.norm(mesh.positions, axis=1, keepdims=True)
    bound = metrics.chordal_error(mesh)
    points, triangles, _ = metrics.triangulation(mesh)
    a, b, c = (points[triangles[:, k]] for k in range(3))
    samples = np.concatenate([(a + b + c) / 3, (a + b) / 2, (b + c) / 2])
    gap = 1 - np.linalg.norm(samples, axis=1)
    assert 0 < gap.max() <= bound < 4 * gap.max()
    flat = meshes.open_grid(bump=0.0)
    assert metrics.chordal_error(flat) == 0.0


def test_vertex_normals_of_a_cube_and_a_sphere():
    """A cube's corners point along the diagonals (by symmetry).  On a UV
    sphere the faces above and below a ring differ in area, so area weighting
    is only first-order accurate: within h / 8 of the position, h = pi / rings
    (measured 0.006 at h = 0.098)."""
    normals = metrics.vertex_normals(unit_cube())
    expected = unit_cube().positions / np.linalg.norm(unit_cube().positions, axis=1,
                                                      keepdims=True)
    assert np.abs(normals - expected).max() < 1e-12
    sphere = uv_sphere(rings=32, segments=64)
    assert np.abs(metrics.vertex_normals(sphere) - sphere.positions).max() < np.pi / 32 / 8
