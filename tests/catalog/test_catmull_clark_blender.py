"""Our catmull_clark and simple against Blender's Subdivision Surface modifier.

Reference: the modifier itself, evaluated through bpy (tests/blender_reference.py).
Tolerance 1e-5 on the largest vertex distance after matching; faces must agree.
"""

import numpy as np
import pytest

import meshes
import schemes

bpy = pytest.importorskip("bpy")
from blender_reference import blender_subsurf, match_meshes  # noqa: E402

pytestmark = pytest.mark.blender
TOLERANCE = 1e-5
MESHES = list(meshes.ALL)


@pytest.fixture(scope="module", autouse=True)
def clean_scene():
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)


def assert_matches(ours, blender_result):
    distance, same_faces, message = match_meshes(ours, *blender_result)
    assert same_faces, message
    assert distance <= TOLERANCE, f"largest vertex distance {distance:.3g}"


@pytest.mark.parametrize("levels", [1, 2, 3, 4])
@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("creased", [False, True], ids=["smooth", "creased"])
@pytest.mark.parametrize("name", MESHES)
def test_catmull_clark_matches_blender(name, creased, boundary, levels):
    mesh = meshes.ALL[name]()
    if creased:
        mesh = meshes.with_random_creases(mesh, seed=levels + 10 * MESHES.index(name))
        assert mesh.edge_creases.any() and mesh.vertex_creases.any()
    ours = schemes.subdivide(mesh, "catmull_clark", levels, boundary=boundary)
    assert_matches(ours, blender_subsurf(mesh, levels, boundary))


@pytest.mark.parametrize("levels", [1, 2, 3])
@pytest.mark.parametrize("name", MESHES)
def test_simple_matches_blender(name, levels):
    mesh = meshes.with_random_creases(meshes.ALL[name](), seed=levels)
    ours = schemes.subdivide(mesh, "simple", levels)
    assert_matches(ours, blender_subsurf(mesh, levels, simple=True))


@pytest.mark.parametrize("levels", [1, 2, 3])
@pytest.mark.parametrize("name", MESHES)
def test_limit_matches_blender_on_smooth_meshes(name, levels):
    """Keep Corners: every feature is regular or infinitely sharp, Blender's
    patches are exact and agree with the limit masks at the default quality."""
    mesh = meshes.ALL[name]()
    ours = schemes.subdivide(mesh, "catmull_clark", levels, boundary="edge_and_corner",
                             limit=True)
    assert_matches(ours, blender_subsurf(mesh, levels, "edge_and_corner", limit=True))


@pytest.mark.parametrize("levels", [1, 2])
@pytest.mark.parametrize("name", ["open_grid", "mixed_open", "suzanne"])
def test_limit_at_smooth_boundary_corners_matches_blender_at_high_quality(name, levels):
    """With "All", a one-face corner is a crease vertex: its exact limit is the
    (1/6, 2/3, 1/6) mask.  Blender's default quality 3 approximates the patch
    there (off by 3.8e-3 on open_grid) and converges to our value as quality
    rises (1e-6 at quality 10), so the reference is quality 10."""
    mesh = meshes.ALL[name]()
    ours = schemes.subdivide(mesh, "catmull_clark", levels, limit=True)
    assert_matches(ours, blender_subsurf(mesh, levels, "edge_only", limit=True,
                                         quality=10))


@pytest.mark.parametrize("levels", [1, 2, 3])
def test_limit_with_infinitely_sharp_creases_matches_blender(levels):
    """Creases at 1.0 make darts, where no closed-form mask is exact; ours
    refines them locally (schemes/refinement/local_limit.py).  Blender's default quality 3 is
    3e-4 away there and agrees with ours at quality 10 (4e-7)."""
    mesh = meshes.torus_grid()
    rng = np.random.default_rng(levels)
    mesh.edge_creases = np.where(rng.random(mesh.n_edges) < 0.3, 1.0, 0.0)
    mesh.vertex_creases = np.where(rng.random(mesh.n_vertices) < 0.1, 1.0, 0.0)
    ours = schemes.subdivide(mesh, "catmull_clark", levels, limit=True)
    assert_matches(ours, blender_subsurf(mesh, levels, limit=True, quality=10))
