"""Splitting a subdivision surface (schemes/surface/region.py)."""

import numpy as np
import pytest

import meshes
import schemes
from schemes.refiner.refiner import Refiner
from schemes.surface.region import (SUPPORT_RINGS, chosen_child_faces, region_matches,
                            split_region)

HALF = [0, 2, 4]                      # three faces of the cube meeting at vertex 0
OTHER = [1, 3, 5]
CUBE_SCHEMES = ["catmull_clark", "loop", "doo_sabin", "butterfly", "kobbelt",
                "mid_edge", "sqrt3", "sqrt3_interpolating"]


def _corner_points(refiner, faces, positions):
    topology = refiner.level.topology
    return np.concatenate([positions[topology.corner_verts[
        topology.face_offsets[f]:topology.face_offsets[f + 1]]] for f in faces])


def _full_and_part(mesh, scheme, faces, levels, rings=None, limit=False):
    full = Refiner(mesh, scheme, levels, limit=limit)
    region = split_region(mesh, scheme, faces, rings=rings)
    part = region.refiner(levels, limit=limit)
    chosen = np.zeros(mesh.n_faces, bool)
    chosen[faces] = True
    base = np.flatnonzero(chosen[region.face_origin[region.faces]])   # sanity
    assert len(base) == len(region.faces)
    want_faces = chosen_child_faces(full, _prepared_faces(mesh, scheme, faces))
    return (full, want_faces, full.evaluate(mesh.positions),
            part, region.child_faces(part), part.evaluate(region.mesh.positions))


def _prepared_faces(mesh, scheme, faces):
    region = split_region(mesh, scheme, faces, rings=0)
    chosen = np.zeros(mesh.n_faces, bool)
    chosen[faces] = True
    if region.source is mesh:
        return np.asarray(faces)
    return np.flatnonzero(chosen[_origin(mesh, region)])


def _origin(mesh, region):
    return region.source_face_origin


@pytest.mark.parametrize("scheme", CUBE_SCHEMES)
@pytest.mark.parametrize("limit", [False, True])
def test_cube_halves(scheme, limit):
    """The lecture's figure: the naive halves (just their three faces) differ from
    the whole cube's surface; split_region's halves reproduce it exactly."""
    if limit and scheme in ("mid_edge", "sqrt3", "sqrt3_interpolating"):
        pytest.skip("limit checked for the schemes the splitting tests cover")
    cube = meshes.cube()
    for half in (HALF, OTHER):
        full, wf, wp, part, pf, pp = _full_and_part(cube, scheme, half, 5, rings=0,
                                                    limit=limit)
        naive_differs = (len(wf) != len(pf)) or \
            np.abs(_corner_points(full, wf, wp) - _corner_points(part, pf, pp)).max() > 1e-3
        assert naive_differs
        full, wf, wp, part, pf, pp = _full_and_part(cube, scheme, half, 5, limit=limit)
        assert len(wf) == len(pf)
        np.testing.assert_allclose(_corner_points(part, pf, pp),
                                   _corner_points(full, wf, wp), rtol=0, atol=1e-12)


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop", "doo_sabin", "butterfly",
                                    "kobbelt", "mid_edge", "sqrt3", "sqrt3_interpolating"])
@pytest.mark.parametrize("seed", [0, 1])
def test_random_suzanne_subsets(scheme, seed):
    """Random face subsets of Suzanne with random semi-sharp creases, 3 levels,
    with the limit where the scheme has a closed form everywhere."""
    rng = np.random.default_rng(seed)
    mesh = meshes.with_random_creases(meshes.suzanne(), seed) if seed else meshes.suzanne()
    faces = rng.choice(mesh.n_faces, int(rng.integers(1, 40)), replace=False)
    limit = scheme in ("catmull_clark", "loop") or (seed == 0 and scheme == "doo_sabin")
    exact, diff = region_matches(mesh, scheme, faces, SUPPORT_RINGS[scheme], 3,
                                 limit=limit)
    assert exact, diff


# (mesh, faces, levels) probes on which one ring fewer than SUPPORT_RINGS is not exact
def _probes():
    torus = meshes.torus_grid(16, 12)
    creased = meshes.with_random_creases(meshes.suzanne(), 5)
    rng = np.random.default_rng(2)
    some = rng.choice(creased.n_faces, 30, replace=False)
    return {"torus": (torus, [5, 6, 40], 6), "creased_suzanne": (creased, some, 4),
            "grid": (meshes.open_grid(8, 8), [0, 30], 3)}


@pytest.mark.parametrize("scheme", sorted(SUPPORT_RINGS))
def test_support_rings_are_the_minimum(scheme):
    """The ring width table: exact on every probe, and one ring fewer is not
    exact on at least one (the support derived from the refinement itself)."""
    rings = SUPPORT_RINGS[scheme]
    fewer_fails = rings == 0
    for name, (mesh, faces, levels) in _probes().items():
        if levels > 4 and scheme not in ("sqrt3_interpolating", "sqrt3", "catmull_clark"):
            levels = 4
        exact, diff = region_matches(mesh, scheme, faces, rings, levels)
        assert exact, (name, diff)
        if rings and not fewer_fails:
            fewer_fails = not region_matches(mesh, scheme, faces, rings - 1, levels)[0]
    assert fewer_fails


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop", "butterfly"])
def test_nested_splitting_stays_exact(scheme):
    """Split, refine one level, split again around a child group, ...: the pieces
    the ray caster works on reproduce the full level-k surface."""
    mesh = meshes.suzanne()
    full = Refiner(mesh, scheme, 4)
    full_points = full.evaluate(mesh.positions)
    region = split_region(mesh, scheme, [123])
    local, core = region.mesh, region.faces
    for level in range(4):
        refiner = Refiner(local, scheme, 1)
        child = refiner.result()
        origin = refiner.level.origin("face")
        group = np.flatnonzero(origin == core[-1])
        sub = split_region(child, scheme, group)
        local, core = sub.mesh, sub.faces
    # the last core faces are the level-4 descendants of one level-3 face; find
    # them in the full refinement by position
    topo = Refiner(local, scheme, 0).level.topology
    got = np.concatenate([local.positions[topo.corner_verts[
        topo.face_offsets[f]:topo.face_offsets[f + 1]]] for f in core])
    cKDTree = pytest.importorskip("scipy.spatial").cKDTree
    distance, _ = cKDTree(full_points).query(got)
    assert distance.max() < 1e-12


@pytest.mark.parametrize("scheme", ["mid_edge", "catmull_clark"])
def test_nested_splitting_with_creases_stays_exact(scheme):
    """The same with random creases: a Mid-Edge result on an odd level lists
    its crease stars by point index in its metadata, and a cut renumbers them
    (copied unchanged they pinned the wrong points: up to 0.025 off)."""
    mesh = meshes.with_random_creases(meshes.suzanne(), 2)
    full_points = Refiner(mesh, scheme, 4).evaluate(mesh.positions)
    cKDTree = pytest.importorskip("scipy.spatial").cKDTree
    tree = cKDTree(full_points)
    for start in (123, 200, 300):
        region = split_region(mesh, scheme, [start])
        local, core = region.mesh, region.faces
        for level in range(4):
            refiner = Refiner(local, scheme, 1)
            group = np.flatnonzero(refiner.level.origin("face") == core[-1])
            sub = split_region(refiner.result(), scheme, group)
            local, core = sub.mesh, sub.faces
        topo = Refiner(local, scheme, 0).level.topology
        got = np.concatenate([local.positions[topo.corner_verts[
            topo.face_offsets[f]:topo.face_offsets[f + 1]]] for f in core])
        assert tree.query(got)[0].max() < 1e-12


def test_creases_attributes_and_maps_carried():
    mesh = meshes.with_random_creases(meshes.torus_grid(), 3)
    mesh.uv_maps["UVMap"] = np.random.default_rng(0).random((mesh.n_corners, 2))
    mesh.face_attributes["material_index"] = np.arange(mesh.n_faces) % 3
    mesh.point_attributes["weight"] = np.linspace(0, 1, mesh.n_vertices)
    region = split_region(mesh, "catmull_clark", [7, 8])
    r = region.mesh
    np.testing.assert_array_equal(r.positions, mesh.positions[region.vertices])
    np.testing.assert_array_equal(r.vertex_creases, mesh.vertex_creases[region.vertices])
    np.testing.assert_array_equal(r.point_attributes["weight"],
                                  mesh.point_attributes["weight"][region.vertices])
    np.testing.assert_array_equal(r.face_attributes["material_index"],
                                  mesh.face_attributes["material_index"][region.face_origin])
    original = {tuple(sorted(e)): c for e, c in mesh.edge_crease_dict().items()}
    for (a, b), c in r.edge_crease_dict().items():
        assert original[tuple(sorted((region.vertices[a], region.vertices[b])))] == c
    assert r.uv_maps["UVMap"].shape == (r.n_corners, 2)
    assert sorted(region.face_origin[region.faces]) == [7, 8]
    # the result still refines with UVs and attributes
    schemes.subdivide(r, "catmull_clark", 2)


def test_region_boundary_is_not_the_part_that_matters():
    """The region's cut edges are boundaries of region.mesh, but none of them
    touches a chosen face (that is what the ring is for)."""
    mesh = meshes.torus_grid()
    region = split_region(mesh, "catmull_clark", [20])
    topology = schemes.Topology.of_mesh(region.mesh)
    boundary_vertices = np.unique(topology.edges[topology.boundary_edges])
    chosen_vertices = np.unique(region.mesh.corner_verts[
        region.mesh.face_offsets[region.faces[0]]:
        region.mesh.face_offsets[region.faces[0] + 1]])
    assert len(boundary_vertices) and not np.isin(chosen_vertices, boundary_vertices).any()
    # a true mesh boundary stays a boundary
    grid = meshes.open_grid()
    region = split_region(grid, "catmull_clark", [0])
    assert schemes.Topology.of_mesh(region.mesh).boundary_edges.sum() > 0


def test_bow_ties_grow_into_a_manifold():
    """Rings whose outer faces touch at one vertex are grown until Topology accepts them."""
    mesh = meshes.suzanne()
    rng = np.random.default_rng(7)
    for _ in range(20):
        faces = rng.choice(mesh.n_faces, 3, replace=False)
        region = split_region(mesh, "catmull_clark", faces)
        schemes.Topology.of_mesh(region.mesh)          # raises on a bow-tie


def test_bad_faces_refused():
    with pytest.raises(schemes.OptionError):
        split_region(meshes.cube(), "catmull_clark", [6])
    with pytest.raises(schemes.OptionError):
        split_region(meshes.cube(), "catmull_clark", [0], rings=-1)
