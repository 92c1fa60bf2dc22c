"""limit=True: exact limit positions, checked against extrapolated deep subdivision.

Where the closed-form masks are exact (smooth, crease, corner) the Blender
tests compare with the modifier.  Darts and semi-sharp creases have no exact
mask; there the reference is the sequence of positions of the same vertex
under further subdivision (which itself matches Blender), extrapolated with
Aitken's delta-squared process.  Blender's own limit evaluation approximates
semi-sharp creases by patches: at quality 10 it is still 4e-4 away from this
reference on the torus with creases 0.3/0.5, so it is not used there.
"""

import numpy as np
import pytest

import meshes
import schemes


def aitken_limit(mesh, levels, boundary, extra):
    """Limit of each level-`levels` vertex from three deeper levels."""
    count = schemes.Refiner(mesh, "catmull_clark", levels).topology.n_vertices
    refiner = schemes.Refiner(mesh, "catmull_clark", levels + extra, boundary=boundary)
    columns = mesh.positions.T.copy()
    sequence = []
    for step in refiner.steps:
        columns = step.apply_columns(columns)
        sequence.append(columns[:, :count].T.copy())
    a, b, c = sequence[-3:]
    first, second = b - a, c - b
    change = second - first
    safe = np.abs(change) > 1e-13
    return np.where(safe, c - second * second / np.where(safe, change, 1.0), c)


CASES = {
    "dart": lambda: meshes.cube(edge_creases={(0, 1): 1.0}),
    "semi-sharp": lambda: meshes.cube(edge_creases={(0, 1): 0.5, (1, 3): 0.5, (0, 2): 0.3},
                                      vertex_creases={7: 0.4}),
    "grid semi-sharp": lambda: meshes.open_grid().__class__.from_faces(
        meshes.open_grid().positions, meshes.open_grid().faces(),
        edge_creases={(7, 8): 0.4, (8, 9): 0.4, (13, 14): 0.2}),
}


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("case", list(CASES))
def test_limit_matches_extrapolated_deep_subdivision(case, boundary):
    mesh = CASES[case]()
    ours = schemes.subdivide(mesh, "catmull_clark", 1, boundary=boundary, limit=True)
    reference = aitken_limit(mesh, 1, boundary, extra=7)
    assert np.abs(ours.positions - reference).max() < 1e-5


def test_limit_differs_from_last_level_masks_at_semi_sharp_creases():
    """The closed-form mask at the last level is not the limit while sharpness
    remains: the exact evaluation must move those vertices."""
    mesh = CASES["semi-sharp"]()
    refiner = schemes.Refiner(mesh, "catmull_clark", 1, limit=True)
    scheme = refiner.scheme
    masks = scheme.limit_masks(refiner.level, "edge_only", {})
    level_positions = schemes.subdivide(mesh, "catmull_clark", 1).positions
    assert np.abs(masks.apply(level_positions)
                  - refiner.evaluate(mesh.positions)).max() > 1e-3


def test_limit_points_lie_on_deeper_limit_surface():
    """Pushing level 1 to the limit and level 2 to the limit: the shared
    vertices (vertex points keep their index) get the same limit position."""
    mesh = meshes.with_random_creases(meshes.mixed_closed(), seed=3)
    one = schemes.subdivide(mesh, "catmull_clark", 1, limit=True)
    two = schemes.subdivide(mesh, "catmull_clark", 2, limit=True)
    assert np.abs(two.positions[:one.n_vertices] - one.positions).max() < 1e-6


def test_limit_stencil_rows_sum_to_one():
    mesh = meshes.with_random_creases(meshes.suzanne(), seed=4)
    stencil = schemes.Refiner(mesh, "catmull_clark", 2, limit=True).stencil()
    assert np.allclose(stencil.row_sums(), 1.0)


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_the_walk_evaluated_directly_equals_its_stencil(scheme):
    """A first evaluation carries the positions down the local limit walk
    (``LimitWalk.apply_columns``) and never multiplies its stencil out; the
    re-evaluations use that stencil.  Both are the same limit, to round-off."""
    mesh = meshes.with_random_creases(meshes.suzanne(), 5)
    refiner = schemes.Refiner(mesh, scheme, 2, limit=True)
    result = refiner.result()
    walk = refiner.limit_operator
    assert not walk.stencil_made, "the first evaluation made no stencil"
    assert sum(f is not None for f in walk.finishing) >= 2, "the walk finishes rows"
    again = refiner.evaluate(mesh.positions)
    assert walk.stencil_made
    assert np.abs(result.positions - again).max() < 1e-13
    level = refiner.evaluate(mesh.positions, limit=False)
    walked = np.unique(np.concatenate([f[0] for f in walk.finishing if f is not None]))
    assert np.abs(again[walked] - level[walked]).max() > 1e-3, "the walk moved them"
    eager = schemes.Refiner(mesh, scheme, 2, limit=True, evaluate_cage=True).result()
    assert np.array_equal(eager.positions, result.positions)
