"""Rough schemes in the bounds (schemes/surface/bounds.py, docs/bounds.md
"Rough schemes"): the deviations of each level's interpolant, the ratio that
says sampling cannot settle L, and the bound used then."""

import numpy as np
import pytest

import schemes
from schemes.catalog import get_scheme, loop, simple
from schemes.core.errors import OptionError
from schemes.core.topology import Topology
from schemes.refinement.triangulate import triangulate
from schemes.refiner.refiner import Refiner
from schemes.surface import bounds, bounds_configurations
from tests import meshes
from tests.hostile import within

BUTTERFLY = {"triangulate": True, "variant": "modified"}


# -------------------------------------- an independent regular-lattice reference
def lattice_step(data, w):
    """One step of the regular ten-point rule (subdivision-rules.md §5.1) on a
    periodic triangular lattice in axial coordinates (neighbours ±(1,0), ±(0,1),
    ±(1,-1)); returns (child data, child data minus the linear interpolant)."""
    n = data.shape[0]
    child, linear = np.zeros((2 * n, 2 * n)), np.zeros((2 * n, 2 * n))
    child[0::2, 0::2] = linear[0::2, 0::2] = data

    def at(di, dj):
        return np.roll(data, (-di, -dj), axis=(0, 1))

    # per edge direction d: the two opposite vertices a1 + u, a1 + v, and the
    # child index of the edge from (i, j) to (i, j) + d
    for d, u, v, rows, cols in (((1, 0), (0, 1), (1, -1), np.arange(1, 2 * n, 2), np.arange(0, 2 * n, 2)),
                                ((0, 1), (1, 0), (-1, 1), np.arange(0, 2 * n, 2), np.arange(1, 2 * n, 2)),
                                ((-1, 1), (0, 1), (-1, 0), np.arange(-1, 2 * n - 1, 2) % (2 * n),
                                 np.arange(1, 2 * n, 2))):
        a = data + at(*d)
        b = at(*u) + at(*v)
        c = sum(at(p[0] + s * d[0], p[1] + s * d[1]) for p in (u, v) for s in (-1, 1))
        beyond = at(-d[0], -d[1]) + at(2 * d[0], 2 * d[1])
        edge = (0.5 - w) * a + (0.125 + 2 * w) * b - (0.0625 + w) * c + w * beyond
        child[rows[:, None], cols[None, :]] = edge
        linear[rows[:, None], cols[None, :]] = a / 2
    return child, child - linear


def lattice_lebesgue(w, levels, n=12):
    """[(max Σ|N_i| at the level's points, max Σ|deviation|)] per level, from the
    basis function of one lattice point (Σ over its translates by the period)."""
    data = np.zeros((n, n))
    data[0, 0] = 1.0
    out = []
    for k in range(1, levels + 1):
        data, deviation = lattice_step(data, w)
        m = 2 ** k

        def per_point(values):
            return np.abs(values).reshape(n, m, n, m).sum(axis=(0, 2)).max()

        out.append((per_point(data), per_point(deviation)))
    return out


@pytest.mark.parametrize("w", [-1 / 16, 0.0, 1 / 16, 0.1])
def test_the_sampling_and_its_deviations_match_a_regular_lattice(w):
    """A regular fan sampled by ``_run`` gives the lattice's Σ|N_i| and deviations
    at levels 1-4; the first deviation is the mask's distance from the midpoint,
    2|w| + 2(1/8 + 2w) + 4(1/16 + w) + 2|w|."""
    mesh = bounds_configurations.fan(6, True, False, rings=6, seed=1)
    region = Topology.of_mesh(mesh).faces_around(np.array([0]))
    result = bounds._run(get_scheme("butterfly"), {**BUTTERFLY, "tension": w}, "edge_only",
                         mesh, region, levels=4, prune=False, deviation_levels=4)
    reference = lattice_lebesgue(w, 4)
    assert np.allclose(result["sampled"], [m for m, _ in reference], atol=1e-12)
    assert np.allclose(result["deviations"], [d for _, d in reference], atol=1e-12)
    assert result["deviations"][0] == pytest.approx(4 * abs(w) + 0.5 + 8 * w, abs=1e-12)


# ----------------------------------------------------- the linear interpolant
def test_linear_rows_are_simples_and_sharp_loops_new_points():
    """Edge midpoints and face centroids: Simple's step on quads (Catmull-Clark
    with every edge infinitely sharp) and Loop's crease rule on triangles."""
    cases = ((meshes.mixed_closed(), simple.SimpleScheme().refine_level, True),
             (meshes.suzanne(), lambda t, e, v, o: loop.refine_level(t, e, v), False))
    for mesh, refine_level, quads in cases:
        mesh = Refiner(mesh, "catmull_clark", 1).result() if quads else triangulate(mesh)
        topology = Topology.of_mesh(mesh)
        infinite = np.full(topology.n_edges, 10.0)
        _, step = refine_level(topology, infinite, np.full(topology.n_vertices, 10.0), {})
        table = step.to_stencil()
        new = np.arange(topology.n_vertices, table.n_rows)
        expected = table.take_rows(new).to_dense()
        mine = bounds._linear_rows(topology, new).to_dense()
        assert np.allclose(mine, expected, atol=1e-15), quads


# ------------------------------------------------------------- the rough path
def test_each_level_moves_by_at_most_its_deviation():
    """sup |g_k+1| <= sup |g_k| + δ_k+1 (the chain behind the rough bound), on
    configurations with an extraordinary vertex, creases and a boundary."""
    for scheme, quads, options in (("butterfly", False, {**BUTTERFLY, "tension": 0.1}),
                                   ("kobbelt", True, {"tension": 0.14})):
        for name, mesh, region, modes in bounds.configurations(quads, full=False):
            if name not in ("valence 5", "crease 1|n-1 valence 5 crease 0.3",
                            "boundary 2 sectors"):
                continue
            result = bounds._run(get_scheme(scheme), options, modes[0], mesh, region,
                                 levels=4, prune=False, deviation_levels=4)
            m, d = result["sampled"], result["deviations"]
            assert all(d[k] > 0 for k in range(4)), name
            assert all(m[k + 1] <= m[k] + d[k + 1] + 1e-12 for k in range(3)), (scheme, name)


def test_a_rough_tension_is_bounded_quickly_above_every_sample():
    """Butterfly at tension 0.1: the deviations shrink by about 0.85 a level, so
    the sampling stops at level 2 and the bound comes from three unpruned levels.
    It stays above the deepest value the old sampling reached (2.373 at level 6)
    and above five untrimmed levels of the cube."""
    with within(20):
        samples = bounds.lebesgue_samples("butterfly", tension=0.1)
    assert all(samples["rough"].values())
    for history in samples["history"].values():
        assert len(history) == bounds.ROUGH_LEVELS
    L = samples["L"]
    assert L > 2.373
    stencil = Refiner(meshes.cube(), "butterfly", 5, tension=0.1).stencil()
    sums = np.bincount(stencil.rows, np.abs(stencil.weights), minlength=stencil.n_rows)
    assert sums.max() <= L


@pytest.mark.parametrize("scheme, options", [("butterfly", {}), ("butterfly", {"tension": 1 / 16}),
                                             ("butterfly", {"tension": -1 / 16}),
                                             ("kobbelt", {}), ("kobbelt", {"tension": 0.15})])
def test_smooth_options_are_not_rough(scheme, options):
    result = bounds._run(get_scheme(scheme), get_scheme(scheme).check_options(options),
                         "edge_only", *_union_of(scheme), levels=2)
    assert not result["rough"] and len(result["deviations"]) == 2
    assert result["deviations"][1] / result["deviations"][0] < bounds.ROUGH_RATIO


def _union_of(scheme):
    quads = scheme == "kobbelt"
    items = [(m, r) for _, m, r, modes in bounds.configurations(quads, full=False)
             if "edge_only" in modes]
    mesh, vertex_offsets, face_offsets = bounds.union([m for m, _ in items])
    return mesh, np.concatenate([r + f for (_, r), f in zip(items, face_offsets)])


def test_a_tension_whose_limit_diverges_is_refused():
    """At tension 1/8 the deviations do not shrink (the lattice's ratio tends to
    1): no bound of the limit exists, and limit_bounds says so."""
    ratios = [b[1] / a[1] for a, b in zip(lattice_lebesgue(0.125, 6), lattice_lebesgue(0.125, 6)[1:])]
    assert ratios[-1] > 0.99
    with within(20), pytest.raises(OptionError, match=r"tension=0\.125.*does not converge|"
                                                       r"does not converge with tension=0\.125"):
        schemes.limit_bounds(meshes.cube(), "butterfly", tension=0.125)


def test_a_rough_run_stopped_at_the_row_cap_still_gets_a_bound(monkeypatch):
    """On a large mesh the unpruned levels may pass MAX_SAMPLED_ROWS after one
    level: the ratio that found the scheme rough then sets the tail."""
    mesh = triangulate(meshes.torus_grid(12, 10))
    options = get_scheme("butterfly").check_options({"tension": 0.1})
    free, _ = bounds._sampled_bound(get_scheme("butterfly"), options, "edge_only", mesh, None)
    pruned = bounds._run(get_scheme("butterfly"), options, "edge_only", mesh, None,
                         levels=bounds.MAX_LEVELS)
    assert pruned["rough"]
    monkeypatch.setattr(bounds, "MAX_SAMPLED_ROWS", pruned["rows"] // 2)
    capped, run = bounds._sampled_bound(get_scheme("butterfly"), options, "edge_only",
                                        mesh, None)
    assert run["capped"] and len(run["deviations"]) == 1
    assert np.isfinite(capped) and capped > max(pruned["sampled"])
    assert capped > free > 2.3            # one level's δ with the same ratio: looser
