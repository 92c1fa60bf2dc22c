"""The core API without Blender: PolyMesh, errors, Refiner, stencils, invariants."""

import re

import numpy as np
import pytest

import meshes
import schemes
from schemes.rules.sharpness import crease_to_sharpness, sharpness_to_crease


# ------------------------------------------------------------------ PolyMesh
def test_from_faces_accepts_lists_arrays_and_both_crease_forms():
    grid = meshes.open_grid(2, 1)
    as_array = schemes.PolyMesh.from_faces(grid.positions, np.array(grid.faces()))
    assert as_array.faces() == grid.faces()
    by_dict = schemes.PolyMesh.from_faces(grid.positions, grid.faces(),
                                          edge_creases={(1, 0): 0.5}, vertex_creases={2: 1.0})
    by_pairs = schemes.PolyMesh.from_faces(grid.positions, grid.faces(),
                                           edge_creases=([[0, 1]], [0.5]),
                                           vertex_creases=np.eye(1, 6, 2)[0])
    assert np.array_equal(by_dict.edge_creases, by_pairs.edge_creases)
    assert np.array_equal(by_dict.vertex_creases, by_pairs.vertex_creases)
    assert by_dict.edge_crease_dict() == {(0, 1): 0.5}


def test_polymesh_layout():
    mesh = meshes.mixed_open()
    assert mesh.face_offsets[-1] == mesh.n_corners == len(mesh.corner_verts)
    nxt = np.roll(np.arange(3), -1)
    first = mesh.corner_verts[:3]
    assert {tuple(sorted(mesh.edges[e])) for e in mesh.corner_edges[:3]} == \
        {tuple(sorted((first[i], first[nxt[i]]))) for i in range(3)}
    assert mesh.positions.dtype == np.float64 and mesh.positions.shape == (12, 3)


BAD_INPUT = [
    ("edge (0, 1) has 3 faces", np.zeros((5, 3)), [[0, 1, 2], [1, 0, 3], [0, 1, 4]]),
    ("face 0 has 2 corners", np.zeros((3, 3)), [[0, 1]]),
    ("face 0 uses vertex 1 more than once", np.zeros((3, 3)), [[0, 1, 1]]),
    ("face 1 uses vertex 7, out of range", np.zeros((4, 3)), [[0, 1, 2], [0, 2, 7]]),
    ("face 0 uses vertex -1", np.zeros((4, 3)), [[0, 1, -1]]),
    ("oriented inconsistently", np.eye(4, 3), [[0, 1, 2], [0, 1, 3]]),
    ("vertex 0 joins 2 separate fans", np.random.default_rng(0).random((5, 3)),
     [[0, 1, 2], [0, 3, 4]]),
    ("non-finite position", np.array([[0, 0, 0], [1, np.nan, 0], [0, 1, 0]]), [[0, 1, 2]]),
    ("non-finite position", np.array([[0, 0, 0], [1, np.inf, 0], [0, 1, 0]]), [[0, 1, 2]]),
    ("positions must have shape", np.zeros((3, 2)), [[0, 1, 2]]),
]


@pytest.mark.parametrize("message, positions, faces", BAD_INPUT,
                         ids=[b[0] for b in BAD_INPUT])
def test_bad_input_is_refused_with_a_named_problem(message, positions, faces):
    with pytest.raises(schemes.SubdivisionError, match=re.escape(message)):
        mesh = schemes.PolyMesh.from_faces(positions, faces)
        schemes.subdivide(mesh, "catmull_clark", 1)


def test_bad_options_are_refused():
    cube = meshes.cube()
    for kwargs, message in [({"levels": -1}, "levels must be 0 or more"),
                            ({"levels": 1.5}, "whole number"),
                            ({"boundary": "ALL"}, "boundary must be one of"),
                            ({"tension": 0.1}, "has no option 'tension'")]:
        with pytest.raises(schemes.OptionError, match=message):
            schemes.subdivide(cube, "catmull_clark", **{"levels": 1, **kwargs})
    with pytest.raises(schemes.OptionError, match="unknown scheme 'loopy'"):
        schemes.subdivide(cube, "loopy")
    with pytest.raises(schemes.TopologyError, match=r"edge_creases names \(0, 7\)"):
        meshes.cube(edge_creases={(0, 7): 0.5})
    with pytest.raises(schemes.GeometryError, match="creases must be in 0..1"):
        meshes.cube(edge_creases={(0, 1): 1.5})


def test_face_budget_is_checked_before_refining(monkeypatch):
    calls = []
    monkeypatch.setattr(schemes.catalog.catmull_clark, "refine_level",
                        lambda *a: calls.append(a))
    with pytest.raises(schemes.BudgetError, match="would make 100,663,296 faces"):
        schemes.subdivide(meshes.cube(), "catmull_clark", 12)
    with pytest.raises(schemes.BudgetError, match="would make 96 faces, over the budget of 90"):
        schemes.subdivide(meshes.cube(), "catmull_clark", 2, max_faces=90)
    assert calls == []
    previous = schemes.get_face_budget()
    try:
        schemes.set_face_budget(20)
        with pytest.raises(schemes.BudgetError):
            schemes.subdivide(meshes.cube(), "catmull_clark", 1)
    finally:
        schemes.set_face_budget(previous)


def test_input_is_never_modified():
    mesh = meshes.with_random_creases(meshes.suzanne(), seed=1)
    before = mesh.copy()
    schemes.subdivide(mesh, "catmull_clark", 2, limit=True)
    for name in ("positions", "face_offsets", "corner_verts", "edges", "edge_creases",
                 "vertex_creases"):
        assert np.array_equal(getattr(mesh, name), getattr(before, name)), name


# --------------------------------------------------------------- stencils
def test_refiner_reevaluates_moved_cage_like_a_fresh_subdivision():
    mesh = meshes.with_random_creases(meshes.mixed_closed(), seed=2)
    refiner = schemes.Refiner(mesh, "catmull_clark", 3, limit=True)
    moved = mesh.positions + np.random.default_rng(3).normal(0, 0.1, mesh.positions.shape)
    fresh = mesh.copy()
    fresh.positions = moved
    expected = schemes.subdivide(fresh, "catmull_clark", 3, limit=True).positions
    assert np.allclose(refiner.evaluate(moved), expected, atol=1e-12)


def test_stencils_compose_across_levels_and_apply_to_any_width():
    mesh = meshes.with_random_creases(meshes.cube(), seed=5)
    refiner = schemes.Refiner(mesh, "catmull_clark", 3)
    composed = refiner.stencil()
    data = np.random.default_rng(0).random((mesh.n_vertices, 5))
    assert np.allclose(composed.apply(data), refiner.evaluate(data))
    assert np.allclose(composed.row_sums(), 1.0)
    dense = np.eye(refiner.topology.n_vertices, 0)
    step_by_step = np.eye(mesh.n_vertices)
    for step in refiner.steps:
        step_by_step = step.to_stencil().to_dense() @ step_by_step
    assert np.allclose(composed.to_dense(), step_by_step)
    assert dense.shape[0] == composed.n_rows


def test_point_attributes_are_carried_linearly_like_blender():
    """Blender's modifier interpolates float point attributes linearly (as
    Simple does), not through the smoothing masks (tests/refiner/test_carried_data_blender.py
    checks this against Blender); other schemes smooth them with their masks."""
    mesh = meshes.torus_grid(6, 5)
    mesh.point_attributes["height"] = mesh.positions[:, 2].copy()
    mesh.point_attributes["group"] = np.arange(mesh.n_vertices) % 3
    result = schemes.subdivide(mesh, "catmull_clark", 2)
    linear = schemes.Refiner(mesh, "simple", 2).evaluate(mesh.positions[:, 2])
    assert np.allclose(result.point_attributes["height"], linear)
    assert not np.allclose(result.point_attributes["height"], result.positions[:, 2])
    assert result.point_attributes["group"].dtype == mesh.point_attributes["group"].dtype
    assert np.array_equal(result.point_attributes["group"][:mesh.n_vertices],
                          mesh.point_attributes["group"])
    loop = schemes.subdivide(mesh, "loop", 2)
    assert np.allclose(loop.point_attributes["height"], loop.positions[:, 2])


def test_face_edge_and_corner_data_are_carried():
    mesh = meshes.mixed_open()
    mesh.face_attributes["material_index"] = np.arange(mesh.n_faces, dtype=np.int32)
    mesh.edge_attributes["sharp_edge"] = np.zeros(mesh.n_edges, bool)
    mesh.edge_attributes["sharp_edge"][0] = True
    uv = np.random.default_rng(1).random((mesh.n_corners, 2))
    mesh.uv_maps["UVMap"] = uv
    result = schemes.subdivide(mesh, "catmull_clark", 1, uv_smooth="none")   # linear UVs
    sizes = mesh.face_sizes
    assert np.array_equal(result.face_attributes["material_index"],
                          np.repeat(np.arange(mesh.n_faces), sizes))
    assert result.edge_attributes["sharp_edge"].sum() == 2       # both halves
    assert np.allclose(result.uv_maps["UVMap"][0::4], uv)       # corners keep their UV
    # the face-point corner of each child face is the mean UV of its parent face
    means = np.add.reduceat(uv, mesh.face_offsets[:-1]) / sizes[:, None]
    assert np.allclose(result.uv_maps["UVMap"][2::4], np.repeat(means, sizes, axis=0))


# ------------------------------------------------------------------ creases
def test_blender_crease_mapping():
    assert crease_to_sharpness(1.0) == 10.0 and crease_to_sharpness(0.5) == 2.5
    assert np.isclose(sharpness_to_crease(2.5), 0.5)


@pytest.mark.parametrize("name", list(meshes.ALL))
def test_subdividing_twice_equals_two_levels(name):
    """The result carries its creases: one level twice equals two levels."""
    mesh = meshes.with_random_creases(meshes.ALL[name](), seed=9)
    for boundary in ("edge_only", "edge_and_corner"):
        once = schemes.subdivide(mesh, "catmull_clark", 1, boundary=boundary)
        twice = schemes.subdivide(once, "catmull_clark", 1, boundary=boundary)
        direct = schemes.subdivide(mesh, "catmull_clark", 2, boundary=boundary)
        assert twice.faces() == direct.faces()
        assert np.allclose(twice.positions, direct.positions, atol=1e-12)
        assert np.allclose(twice.edge_creases, direct.edge_creases)


# --------------------------------------------------------------- invariants
def test_fully_creased_cube_stays_the_cube():
    cube = meshes.cube()
    creased = meshes.cube(edge_creases={tuple(e): 1.0 for e in cube.edges.tolist()})
    for scheme in ("catmull_clark", "simple"):
        result = schemes.subdivide(creased, scheme, 3, limit=True)
        on_surface = np.isclose(np.abs(result.positions).max(axis=1), 1.0)
        assert on_surface.all(), scheme
        assert np.allclose(result.positions.min(0), -1) and np.allclose(result.positions.max(0), 1)


@pytest.mark.parametrize("name", list(meshes.ALL))
@pytest.mark.parametrize("scheme", ["simple", "catmull_clark"])
def test_counts_euler_characteristic_and_closedness(name, scheme):
    mesh = meshes.ALL[name]()
    topology = schemes.Topology.of_mesh(mesh)
    euler = mesh.n_vertices - mesh.n_edges + mesh.n_faces
    for levels in (1, 2):
        result = schemes.subdivide(mesh, scheme, levels)
        assert result.n_faces == mesh.n_corners * 4 ** (levels - 1)
        assert result.n_vertices - result.n_edges + result.n_faces == euler
        child = schemes.Topology.of_mesh(result)          # re-checks manifoldness
        assert child.boundary_edges.sum() == topology.boundary_edges.sum() * 2 ** levels
        assert (result.face_sizes == 4).all()


def test_flat_grid_stays_flat_and_affine_maps_commute():
    grid = meshes.open_grid(bump=0.0)
    result = schemes.subdivide(grid, "catmull_clark", 3, limit=True)
    assert np.allclose(result.positions[:, 2], 0.0)
    matrix = np.array([[1.0, 0.3, 0.0], [0.0, 2.0, 0.1], [0.2, 0.0, 0.5]])
    mesh = meshes.with_random_creases(meshes.suzanne(), seed=2)
    moved = mesh.copy()
    moved.positions = mesh.positions @ matrix.T + [1, 2, 3]
    a = schemes.subdivide(mesh, "catmull_clark", 2).positions @ matrix.T + [1, 2, 3]
    b = schemes.subdivide(moved, "catmull_clark", 2).positions
    assert np.allclose(a, b)


def test_regular_patch_is_the_bicubic_b_spline():
    """Interior vertices of a subdivided regular grid pushed to the limit equal the
    uniform bicubic B-spline of the control grid (subdivision-rules.md §9.1)."""
    n = 8
    x, y = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float), indexing="ij")
    z = np.sin(x) * np.cos(0.7 * y)
    positions = np.stack([x, y, z], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    a = i * n + j
    grid = schemes.PolyMesh.from_faces(positions, np.stack([a, a + n, a + n + 1, a + 1], -1)
                                       .reshape(-1, 4))
    result = schemes.subdivide(grid, "catmull_clark", 2, limit=True)

    def bspline(t):                      # uniform cubic basis at local parameter t
        return np.array([(1 - t) ** 3, 3 * t ** 3 - 6 * t ** 2 + 4,
                         -3 * t ** 3 + 3 * t ** 2 + 3 * t + 1, t ** 3]) / 6

    checked = 0
    for p in result.positions:
        u, v = p[0], p[1]
        if not (1 <= u <= n - 3 and 1 <= v <= n - 3):
            continue
        cu, cv = min(int(u), n - 4 + 1), min(int(v), n - 4 + 1)
        cu, cv = min(cu, n - 3), min(cv, n - 3)
        bu, bv = bspline(u - cu), bspline(v - cv)
        patch = z[cu - 1:cu + 3, cv - 1:cv + 3]
        assert np.isclose(bu @ patch @ bv, p[2], atol=1e-9)
        checked += 1
    assert checked > 100


@pytest.mark.parametrize("scheme", schemes.SCHEMES)
def test_predict_faces_matches_the_result(scheme):
    for mesh in (meshes.mixed_closed(), meshes.torus_grid(6, 5)):
        for levels in (0, 1, 2):
            predicted = schemes.predict_faces(mesh, scheme, levels)
            assert predicted == schemes.subdivide(mesh, scheme, levels).n_faces


def test_predict_faces_refuses_what_subdivide_refuses():
    mesh = meshes.mixed_closed()
    with pytest.raises(schemes.TopologyError):
        schemes.predict_faces(mesh, "loop", 1, triangulate=False)
    with pytest.raises(schemes.OptionError):
        schemes.predict_faces(mesh, "loop", 1, tension=0.1)
