"""UV smoothing modes (schemes/refinement/fvar.py) without Blender: options, analytic facts.

Facts checked:
- every mode reproduces affine UVs: with one seamless island that is an affine
  image of the positions, the masks (which sum to 1) give the same affine
  image of the refined positions (closed meshes: any mode; a flat grid with
  Keep Corners: any mode, since its straight boundaries stay straight);
- ``"none"`` is the old linear per-corner result, bit for bit;
- re-evaluating through a Refiner equals a fresh ``subdivide``, reusing the
  cached FVar stencils while the seams stay where they are;
- shared FVar values stay shared (closed islands stay closed), seams stay seams;
- grouping as Blender's converter: UVs within 1e-4 and of the same winding.
"""

import numpy as np
import pytest

import meshes
import schemes
from schemes.refinement.fvar import FVarRefinement, uv_groups

MODES = schemes.UV_SMOOTH_MODES
FVAR_SCHEMES = ["catmull_clark", "loop", "butterfly", "kobbelt"]
LINEAR_SCHEMES = ["simple", "sqrt3", "sqrt3_interpolating", "doo_sabin", "mid_edge"]
A = np.array([[0.3, 0.1], [-0.05, 0.2], [0.07, -0.11]])
B = np.array([0.1, 0.05])


def affine_uv(mesh):
    return mesh.positions[mesh.corner_verts] @ A + B


def with_uv(mesh, uv=None):
    mesh = mesh.copy()
    mesh.uv_maps["UVMap"] = affine_uv(mesh) if uv is None else uv
    return mesh


def seamed_torus():
    """A torus grid whose UV (u, v) in [0, 1]^2 is cut along u = 0 and v = 0."""
    nu, nv = 8, 6
    mesh = meshes.torus_grid(nu, nv)
    i, j = np.divmod(mesh.corner_verts, nv)
    face_i = i[mesh.face_offsets[:-1]].repeat(4)
    face_j = j[mesh.face_offsets[:-1]].repeat(4)
    u = np.where((i == 0) & (face_i == nu - 1), nu, i) / nu     # wrap: the seam
    v = np.where((j == 0) & (face_j == nv - 1), nv, j) / nv
    return with_uv(mesh, np.stack([u, v], axis=1))


# ------------------------------------------------------------------ options
def test_modes_and_default():
    assert MODES == ("none", "preserve_corners", "preserve_corners_and_junctions",
                     "preserve_corners_junctions_and_concave", "preserve_boundaries",
                     "smooth_all")
    mesh = seamed_torus()
    default = schemes.subdivide(mesh, "catmull_clark", 1)
    assert default.metadata["uv_smooth"] == "preserve_boundaries"     # Blender's default
    explicit = schemes.subdivide(mesh, "catmull_clark", 1, uv_smooth="preserve_boundaries")
    assert np.array_equal(default.uv_maps["UVMap"], explicit.uv_maps["UVMap"])
    assert schemes.Refiner(mesh, "catmull_clark", 1).uv_smooth == "preserve_boundaries"


@pytest.mark.parametrize("bad", ["NONE", "keep_boundaries", None, 3, ""])
def test_bad_modes_are_refused_with_the_allowed_values(bad):
    mesh = seamed_torus()
    with pytest.raises(schemes.OptionError, match="preserve_corners_and_junctions"):
        schemes.subdivide(mesh, "catmull_clark", 1, uv_smooth=bad)
    with pytest.raises(schemes.OptionError, match="smooth_all"):
        schemes.Refiner(mesh, "loop", 1, uv_smooth=bad)


@pytest.mark.parametrize("scheme", FVAR_SCHEMES + LINEAR_SCHEMES)
def test_the_mode_used_is_in_the_metadata(scheme):
    mesh = with_uv(meshes.open_grid(4, 4) if scheme != "doo_sabin" else meshes.cube())
    for mode in MODES:
        result = schemes.subdivide(mesh, scheme, 1, uv_smooth=mode)
        used = mode if scheme in FVAR_SCHEMES else "none"
        assert result.metadata["uv_smooth"] == used
    assert schemes.subdivide(mesh, scheme, 0).metadata["uv_smooth"] == "none"


# ------------------------------------------------------------ linear = old
@pytest.mark.parametrize("scheme", FVAR_SCHEMES + LINEAR_SCHEMES)
def test_none_is_the_linear_per_corner_result_bit_for_bit(scheme):
    mesh = seamed_torus()
    mesh.uv_maps["UVMap"] = mesh.uv_maps["UVMap"] + \
        np.random.default_rng(0).normal(0, 0.01, (mesh.n_corners, 2))
    refiner = schemes.Refiner(mesh, scheme, 2, uv_smooth="none")
    linear = refiner.evaluate_corners(refiner.mesh.uv_maps["UVMap"])
    result = schemes.subdivide(mesh, scheme, 2, uv_smooth="none")
    assert np.array_equal(result.uv_maps["UVMap"], linear)


@pytest.mark.parametrize("scheme", LINEAR_SCHEMES)
def test_schemes_without_face_varying_rules_carry_uvs_linearly(scheme):
    mesh = seamed_torus()
    smooth = schemes.subdivide(mesh, scheme, 1, uv_smooth="smooth_all")
    linear = schemes.subdivide(mesh, scheme, 1, uv_smooth="none")
    assert np.array_equal(smooth.uv_maps["UVMap"], linear.uv_maps["UVMap"])


# ------------------------------------------------------------ affine facts
@pytest.mark.parametrize("levels", [1, 2, 3])
@pytest.mark.parametrize("mode", MODES[1:])
@pytest.mark.parametrize("scheme", FVAR_SCHEMES)
@pytest.mark.parametrize("name", ["torus", "cube", "mixed_closed"])
def test_without_fvar_boundaries_every_mode_follows_the_vertex_masks(name, scheme, mode,
                                                                       levels):
    """One value per vertex on a closed mesh: no FVar boundary, so the FVar mesh
    is the vertex mesh and every smoothing mode gives the UVs the vertex masks
    give, the affine image of the refined positions.  (An affine projection of
    a closed surface folds over, and Blender's grouping rightly cuts seams at
    the folds, so the grouping is given here rather than found.)"""
    levels = min(levels, 2) if scheme == "kobbelt" else levels
    mesh = with_uv(meshes.with_random_creases(meshes.ALL[name](), seed=levels))
    refiner = schemes.Refiner(mesh, scheme, levels, uv_smooth=mode)
    topology = refiner.parent_levels[0].topology
    lead = np.zeros(topology.n_vertices, dtype=np.int64)
    lead[topology.corner_verts] = np.arange(topology.n_corners)
    fvar = FVarRefinement(topology, lead[topology.corner_verts], refiner.parent_levels,
                          refiner.level, refiner.scheme, refiner.boundary, refiner.options,
                          mode)
    uv = fvar.apply(affine_uv(refiner.mesh))
    result = refiner.result()
    assert np.allclose(uv, affine_uv(result), atol=1e-12, rtol=0)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("scheme", ["catmull_clark", "kobbelt"])
def test_a_flat_grid_island_keeps_affine_uvs_with_keep_corners(scheme, mode):
    """Boundary "edge_and_corner" pins the grid's corners in the vertex mesh as
    the UV modes pin its one-face UV corners, and the straight, evenly spaced
    boundaries stay so: every mode gives the affine image everywhere.  (Not
    for a triangulated grid: its two-triangle corners are crease vertices of
    the mesh, which bend, but Keep Boundaries pins their UVs.)"""
    grid = meshes.open_grid(6, 5, bump=0.0)
    mesh = with_uv(grid)
    result = schemes.subdivide(mesh, scheme, 2, boundary="edge_and_corner", uv_smooth=mode)
    assert np.allclose(result.uv_maps["UVMap"], affine_uv(result), atol=1e-12, rtol=0)


@pytest.mark.parametrize("scheme", FVAR_SCHEMES)
def test_smooth_all_follows_the_vertex_rules_on_an_open_island(scheme):
    """"All" (FVAR_LINEAR_NONE) smooths the UV boundary like the mesh boundary."""
    mesh = with_uv(meshes.open_grid(5, 4))
    result = schemes.subdivide(mesh, scheme, 2, uv_smooth="smooth_all")
    assert np.allclose(result.uv_maps["UVMap"], affine_uv(result), atol=1e-12, rtol=0)


def test_preserve_boundaries_keeps_a_uv_boundary_linear():
    """Keep Boundaries: every value on a seam or mesh boundary is pinned at every
    level, so the refined boundary UVs lie on the cage's boundary segments."""
    mesh = with_uv(meshes.open_grid(4, 3))
    refiner = schemes.Refiner(mesh, "catmull_clark", 3)
    uv = refiner.result().uv_maps["UVMap"]
    linear = refiner.evaluate_corners(mesh.uv_maps["UVMap"])
    boundary = np.isin(refiner.level.topology.corner_verts,
                       refiner.level.topology.edges[refiner.level.topology.boundary_edges])
    assert np.allclose(uv[boundary], linear[boundary], atol=1e-14, rtol=0)
    assert np.abs(uv[~boundary] - linear[~boundary]).max() > 1e-3     # inside: smooth


# -------------------------------------------------------- refiner / caching
@pytest.mark.parametrize("scheme", FVAR_SCHEMES)
def test_re_evaluation_equals_a_fresh_subdivide_and_reuses_the_stencils(scheme):
    mesh = seamed_torus()
    refiner = schemes.Refiner(mesh, scheme, 2, uv_smooth="preserve_corners")
    first = refiner.result()
    assert len(refiner._uv_refinements) == 1
    moved = mesh.uv_maps["UVMap"] * [2.0, 0.5] + [0.25, -1.0]      # same seams
    again = refiner.evaluate_uv(refiner.mesh.uv_maps["UVMap"] * [2.0, 0.5] + [0.25, -1.0])
    assert len(refiner._uv_refinements) == 1                          # cached stencils
    fresh = schemes.subdivide(with_uv(mesh, moved), scheme, 2, uv_smooth="preserve_corners")
    assert np.array_equal(again, fresh.uv_maps["UVMap"])
    assert np.allclose(first.uv_maps["UVMap"] * [2.0, 0.5] + [0.25, -1.0], again,
                       atol=1e-12, rtol=0)
    refiner.evaluate_uv(affine_uv(refiner.mesh))                      # no seams: new grouping
    assert len(refiner._uv_refinements) == 2


# ----------------------------------------------------- islands stay closed
@pytest.mark.parametrize("mode", MODES[1:])
@pytest.mark.parametrize("scheme", FVAR_SCHEMES)
def test_shared_values_stay_shared_and_seams_stay_seams(scheme, mode):
    mesh = seamed_torus()
    refiner = schemes.Refiner(mesh, scheme, 2, uv_smooth=mode)
    uv = refiner.result().uv_maps["UVMap"]
    values = refiner._uv_refinements[0].corner_values
    # one UV per FVar value, bit for bit: the corners of a value never tear apart
    first = np.full(values.max() + 1, -1)
    first[values[::-1]] = np.arange(len(values))[::-1]
    assert np.array_equal(uv, uv[first[values]])
    # per result vertex: one UV off the seams, two on a seam line, four at the crossing
    cv = refiner.level.topology.corner_verts
    distinct = {}
    for v, key in zip(cv, map(tuple, uv)):
        distinct.setdefault(v, set()).add(key)
    counts = np.bincount([len(s) for s in distinct.values()], minlength=5)
    assert counts[3] == 0 and counts[4] == 1 and counts[2] > 0 and counts[1] > counts[2]


def test_a_bow_tie_value_is_pinned_in_every_mode():
    """A UV value shared by two faces whose common edge is a seam (its other end
    differs) is one value in two fans (OpenSubdiv's "disjoint" span): a corner
    that never moves, even with "All"."""
    grid = meshes.open_grid(2, 2, bump=0.0)                    # centre vertex 4
    uv = affine_uv(grid)
    face = np.repeat(np.arange(4), 4)
    island = np.where(np.isin(face, [1, 2]), 5.0, 0.0)         # faces 1, 2: another island
    uv = uv + island[:, None]
    at_centre = grid.corner_verts == 4
    uv[at_centre & (face == 1)] = uv[at_centre & (face == 0)]  # bow-tie: faces 0 and 1 share it
    mesh = with_uv(grid, uv)
    for mode in MODES[1:]:
        out = schemes.subdivide(mesh, "catmull_clark", 2, uv_smooth=mode)
        centre = out.corner_verts == 4
        assert np.array_equal(out.uv_maps["UVMap"][centre & (np.repeat(
            np.arange(out.n_faces) // 16, 4) == 0)][:1], uv[at_centre & (face == 0)])


# ----------------------------------------------------------------- grouping
def test_grouping_follows_blenders_limit_and_winding():
    mesh = meshes.open_grid(2, 1, bump=0.0)                    # faces (0 2 3 1), (2 4 5 3)
    uv = mesh.positions[mesh.corner_verts, :2].copy()          # u = x, v = y
    topology = schemes.Topology.of_mesh(mesh)
    shared = np.flatnonzero(np.isin(mesh.corner_verts, [2, 3]))
    groups = uv_groups(topology, uv)
    assert len(set(groups[shared])) == 2                       # one value per shared vertex
    nudged = uv.copy()
    nudged[shared[0]] += 5e-5                                  # within 1e-4: still shared
    assert np.array_equal(uv_groups(topology, nudged), groups)
    nudged[shared[0]] += 1e-4                                  # beyond: a seam
    assert len(set(uv_groups(topology, nudged)[shared])) == 3
    folded = uv.copy()                                         # face 1 mirrored onto face 0:
    folded[4:, 0] = 2.0 - folded[4:, 0]                        # same UVs on the shared edge,
    assert len(set(uv_groups(topology, folded)[shared])) == 4  # other winding: a seam
    refined = schemes.subdivide(with_uv(mesh, folded), "catmull_clark", 1)
    assert refined.metadata["uv_smooth"] == "preserve_boundaries"
