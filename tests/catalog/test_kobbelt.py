"""Kobbelt's interpolatory quad scheme (schemes/catalog/kobbelt.py), no bpy.

- Analytic facts (subdivision-rules.md §7, §8.3, §9.2): at w = 1/16 the scheme
  is the tensor product of the cubic 4-point rule, so on a regular grid it
  reproduces bicubics away from the boundary, and the 4-point curve reproduces
  cubics along straight boundaries.  At other w the 4-point rule reproduces
  only linear data (on t², -1..2 sampled, it gives 1/2 - 4w instead of 1/4), so
  the surface reproduces bilinear functions, and misses x² by exactly
  (1/4 - 4w) h².
- The quad-scheme invariants: original vertices exact, a fully creased cube
  stays that cube, closed stays closed, Euler characteristic, faces x 4 per
  level (after the quadrangulation), flat stays flat, a shared boundary
  polyline stays shared, non-quads refused without quadrangulation,
  re-evaluation from the cage, one level twice equals two levels.
- A plain per-element port of the rules (dictionary half-edges, flood-filled
  crease sectors, one Python loop per edge and face), which checks the
  vectorised gathering of the module on meshes with extraordinary vertices,
  boundaries, creases and semi-sharp creases.
"""

import math
from collections import defaultdict

import numpy as np
import pytest

import meshes
import schemes
from schemes.rules import sharpness as sh
from schemes.catalog.kobbelt import virtual_point_weights
from schemes.refiner.refiner import quadrangulate

W0 = 1.0 / 16.0


# ------------------------------------------------------------------ helpers
def grid(nx=10, ny=10, hx=0.3, hy=0.45, origin=(-1.4, -2.0)):
    """Open axis-aligned planar grid of nx x ny quads (spacing hx, hy)."""
    i, j = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="ij")
    positions = np.stack([origin[0] + hx * i, origin[1] + hy * j, 0.0 * i], -1)
    qi, qj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    a = qi * (ny + 1) + qj
    faces = np.stack([a, a + ny + 1, a + ny + 2, a + 1], -1).reshape(-1, 4)
    return schemes.PolyMesh.from_faces(positions.reshape(-1, 3), faces)


def random_bicubic(seed):
    c = np.random.default_rng(seed).uniform(-1, 1, (4, 4))
    return lambda x, y: sum(c[i, j] * x ** i * y ** j for i in range(4) for j in range(4))


def inside(points, mesh, margin_x, margin_y):
    """Points at least margin away from the grid's bounding box."""
    low = mesh.positions.min(axis=0)[:2] + [margin_x, margin_y] - 1e-9
    high = mesh.positions.max(axis=0)[:2] - [margin_x, margin_y] + 1e-9
    return ((points[:, :2] >= low) & (points[:, :2] <= high)).all(axis=1)


def nearest(reference, points):
    spatial = pytest.importorskip("scipy.spatial")
    return spatial.cKDTree(reference).query(points)


def assert_same_points(a, b, tol=1e-12):
    assert len(a) == len(b) > 0
    distance, index = nearest(a, b)
    assert distance.max() < tol
    assert len(np.unique(index)) == len(a)


def euler(mesh):
    return mesh.n_vertices - mesh.n_edges + mesh.n_faces


def boundary_vertices(mesh):
    topology = schemes.Topology.of_mesh(mesh)
    on = np.zeros(mesh.n_vertices, dtype=bool)
    on[topology.edges[topology.boundary_edges].reshape(-1)] = True
    return on


def quads_of(mesh):
    """What Kobbelt refines: the mesh itself if all quads, else its quad split."""
    return mesh if (mesh.face_sizes == 4).all() else quadrangulate(mesh)[0]


def creased(name, seed=3):
    return meshes.with_random_creases(meshes.ALL[name](), seed=seed)


# ------------------------------------------------------- analytic facts
@pytest.mark.parametrize("levels, margin", [(1, 2), (2, 3)])
@pytest.mark.parametrize("seed", [0, 1])
def test_bicubics_are_reproduced_on_a_regular_grid(levels, margin, seed):
    """w = 1/16: every new point whose stencils stay off the boundary rules lies
    on the bicubic (margin 2 spacings at one level, 3 at two)."""
    p = random_bicubic(seed)
    mesh = grid()
    mesh.positions[:, 2] = p(mesh.positions[:, 0], mesh.positions[:, 1])
    out = schemes.subdivide(mesh, "kobbelt", levels).positions
    far = inside(out, mesh, margin * 0.3, margin * 0.45)
    assert far.sum() > (4 * 2 ** levels) ** 2 / 2
    assert np.abs(out[far, 2] - p(out[far, 0], out[far, 1])).max() < 1e-12
    # x and y are linear: reproduced everywhere, boundary rules included, once
    # the grid's corners are pinned (edge_only lets the boundary curve turn
    # round a corner, §1.4, so its neighbours there leave the straight line)
    out = schemes.subdivide(mesh, "kobbelt", levels, boundary="edge_and_corner").positions
    assert np.abs(out[far, 2] - p(out[far, 0], out[far, 1])).max() < 1e-12
    n = 10 * 2 ** levels + 1
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    expected = np.stack([-1.4 + 0.3 * i / 2 ** levels, -2.0 + 0.45 * j / 2 ** levels], -1)
    distance, _ = nearest(expected.reshape(-1, 2), out[:, :2])
    assert distance.max() < 1e-13


@pytest.mark.parametrize("levels, margin", [(1, 1.0), (2, 1.5)])
def test_4_point_curve_reproduces_cubics_along_straight_boundaries(levels, margin):
    """Boundary points whose 4-point stencils stay on one straight side of the
    grid lie on the bicubic restricted to that side (a cubic).  Near a grid
    corner the edge_only boundary curve turns round the corner (§1.4), so the
    points within 1 (one level) or 1.5 (two levels) spacings of it are left out."""
    p = random_bicubic(5)
    mesh = grid()
    mesh.positions[:, 2] = p(mesh.positions[:, 0], mesh.positions[:, 1])
    out = schemes.subdivide(mesh, "kobbelt", levels)
    on = boundary_vertices(out)
    low, high = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    x, y = out.positions[:, 0], out.positions[:, 1]
    mx, my = margin * 0.3 - 1e-9, margin * 0.45 - 1e-9
    straight = on & (((x > low[0] + mx) & (x < high[0] - mx))
                     | ((y > low[1] + my) & (y < high[1] - my)))
    assert straight.sum() == 4 * (10 * 2 ** levels + 1 - 2 * int(margin * 2 ** levels))
    z = out.positions[straight, 2]
    assert np.abs(z - p(x[straight], y[straight])).max() < 1e-12


@pytest.mark.parametrize("tension", [0.0, 0.03, W0, 0.1, 0.15])
def test_bilinear_functions_are_reproduced_for_any_tension(tension):
    """The 4-point rule reproduces linear data for any w (and its extrapolations
    are linear), so the tensor product reproduces a + bx + cy + dxy everywhere
    (the grid corners pinned, as above)."""
    mesh = grid()
    x, y = mesh.positions[:, 0], mesh.positions[:, 1]
    mesh.positions[:, 2] = 0.3 - 0.7 * x + 1.1 * y + 0.9 * x * y
    out = schemes.subdivide(mesh, "kobbelt", 2, tension=tension,
                            boundary="edge_and_corner").positions
    x, y = out[:, 0], out[:, 1]
    assert np.abs(out[:, 2] - (0.3 - 0.7 * x + 1.1 * y + 0.9 * x * y)).max() < 1e-13


@pytest.mark.parametrize("tension", [0.0, 0.03, W0, 0.1])
def test_quadratics_are_missed_by_exactly_the_4_point_defect(tension):
    """On x² the 4-point rule gives (1/2 - 4w) h² at a midpoint instead of
    h²/4: the error of every interior x-edge point is (1/4 - 4w) h², zero only
    at w = 1/16 (so cubic precision holds only there)."""
    mesh = grid()
    mesh.positions[:, 2] = mesh.positions[:, 0] ** 2
    out = schemes.subdivide(mesh, "kobbelt", 1, tension=tension).positions
    topology = schemes.Topology.of_mesh(mesh)
    e = topology.edges
    along_x = np.abs(mesh.positions[e[:, 0], 1] - mesh.positions[e[:, 1], 1]) < 1e-12
    new = out[mesh.n_vertices:mesh.n_vertices + mesh.n_edges]
    rows = along_x & inside(new, mesh, 2 * 0.3, 0.0)
    assert rows.sum() > 50
    error = new[rows, 2] - new[rows, 0] ** 2
    assert np.abs(error - (0.25 - 4 * tension) * 0.3 ** 2).max() < 1e-13


def test_virtual_point_is_the_opposite_neighbour_at_valence_4_and_affine():
    for w in (0.0, 0.03, W0, 0.1):
        on_q, on_r = virtual_point_weights(4, w)
        assert np.array_equal(on_q, [0.0, 0.0, 1.0, 0.0]) and not on_r.any()
        for n in range(2, 12):
            on_q, on_r = virtual_point_weights(n, w)
            assert abs(on_q.sum() + on_r.sum() - 1.0) < 1e-14


# -------------------------------------------------------------- invariants
@pytest.mark.parametrize("name", list(meshes.ALL))
def test_original_vertices_never_move(name):
    mesh = creased(name)
    for tension in (W0, 0.1):
        for levels in (1, 2):
            out = schemes.subdivide(mesh, "kobbelt", levels, tension=tension)
            assert np.array_equal(out.positions[:mesh.n_vertices], mesh.positions)


@pytest.mark.parametrize("name", list(meshes.ALL))
def test_topology_invariants_and_face_counts(name):
    """Closed stays closed, Euler characteristic kept, the quadrangulation (if
    any) makes one quad per corner, then faces x 4 per level, as predicted."""
    mesh = meshes.ALL[name]()
    closed = not schemes.Topology.of_mesh(mesh).boundary_edges.any()
    quads = mesh.n_faces if (mesh.face_sizes == 4).all() else mesh.n_corners
    for levels in (1, 2, 3):
        refiner = schemes.Refiner(mesh, "kobbelt", levels)
        out = refiner.result()
        topology = schemes.Topology.of_mesh(out)           # full manifold checks
        assert out.n_faces == quads * 4 ** levels
        assert refiner.scheme.predict_faces(schemes.Topology.of_mesh(refiner.mesh),
                                            levels, refiner.options) == out.n_faces
        assert (out.face_sizes == 4).all()
        assert euler(out) == euler(mesh)
        assert (not topology.boundary_edges.any()) == closed
    with pytest.raises(schemes.BudgetError, match="kobbelt at 2 levels"):
        schemes.subdivide(mesh, "kobbelt", 2, max_faces=quads * 16 - 1)


@pytest.mark.parametrize("tension", [0.0, W0, 0.1])
@pytest.mark.parametrize("levels", [1, 2, 3])
def test_fully_creased_cube_stays_that_cube(levels, tension):
    """Every edge at crease 1: each face is a crease sector whose rules reproduce
    its linear parametrisation, so the result is Simple subdivision's."""
    cube = meshes.cube()
    cube.edge_creases[:] = 1.0
    out = schemes.subdivide(cube, "kobbelt", levels, tension=tension)
    simple = schemes.subdivide(cube, "simple", levels)
    assert np.abs(out.positions - simple.positions).max() < 1e-14
    assert np.array_equal(out.corner_verts, simple.corner_verts)
    assert np.abs(np.abs(out.positions).max(axis=1) - 1.0).max() < 1e-14


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("name", ["mixed_open", "open_grid"])
def test_flat_mesh_stays_flat(name, boundary):
    """Any plane, in-plane jitter, creases, quadrangulation: affine weights keep it."""
    rng = np.random.default_rng(2)
    mesh = creased(name, seed=1)
    normal = np.array([0.3, -0.5, 0.8])
    xy = mesh.positions[:, :2] + 0.05 * rng.standard_normal((mesh.n_vertices, 2))
    mesh.positions = np.column_stack([xy, (1.0 - xy @ normal[:2]) / normal[2]])
    for tension in (0.0, W0, 0.12):
        out = schemes.subdivide(mesh, "kobbelt", 3, boundary=boundary, tension=tension)
        assert np.abs(out.positions @ normal - 1.0).max() < 1e-12


def piece(mesh, faces):
    faces = np.asarray(faces)
    used, local = np.unique(faces, return_inverse=True)
    return schemes.PolyMesh.from_faces(mesh.positions[used], local.reshape(faces.shape))


@pytest.mark.parametrize("levels", [1, 2])
def test_shared_open_polyline_stays_shared_when_its_ends_are_pinned(levels):
    """Boundary edge points depend only on boundary vertices: two halves of a
    bumpy grid share the line x = 4.  At its ends each half would continue the
    curve around its own corner, so both ends carry vertex crease 1, which
    makes the rule extrapolate there; then the shared points coincide."""
    mesh = meshes.open_grid(8, 6, bump=0.4, seed=7)
    faces = np.array(mesh.faces())
    left = mesh.positions[faces].mean(axis=1)[:, 0] < 4
    results = []
    for half in (left, ~left):
        part = piece(mesh, faces[half])
        line = np.abs(part.positions[:, 0] - 4) < 1e-9
        part.vertex_creases = np.where(line & np.isin(part.positions[:, 1], (0, 6)), 1.0, 0.0)
        out = schemes.subdivide(part, "kobbelt", levels).positions
        results.append(out[np.abs(out[:, 0] - 4) < 1e-9])
    assert len(results[0]) == 6 * 2 ** levels + 1
    assert_same_points(*results)
    # without the pins the end edge points differ (x = 4 + w on the left,
    # 4 - w on the right): each half continues the curve round its own corner
    ends = []
    for half in (left, ~left):
        out = schemes.subdivide(piece(mesh, faces[half]), "kobbelt", 1)
        ends.append(out.positions[boundary_vertices(out)
                                  & (np.abs(out.positions[:, 0] - 4) < 0.2)])
    assert len(ends[0]) == len(ends[1]) == 13
    assert np.sort(nearest(ends[0], ends[1])[0])[-2] > 2 * W0 - 1e-9


@pytest.mark.parametrize("levels", [1, 2])
def test_shared_closed_boundary_loop_stays_shared(levels):
    mesh = meshes.open_grid(8, 8, bump=0.4, seed=4)
    faces = np.array(mesh.faces())
    centre = mesh.positions[faces].mean(axis=1)
    inner = (np.abs(centre[:, 0] - 4) < 2) & (np.abs(centre[:, 1] - 4) < 2)
    block, ring = (schemes.subdivide(piece(mesh, faces[f]), "kobbelt", levels)
                   for f in (inner, ~inner))
    loop = block.positions[boundary_vertices(block)]
    assert len(loop) == 16 * 2 ** levels
    distance, _ = nearest(ring.positions[boundary_vertices(ring)], loop)
    assert distance.max() < 1e-12


def test_rotated_and_mirrored_faces_give_the_same_surface():
    """Cyclic shifts of each face's corners and reversing every face (the mirror
    orientation) renumber the stencils but must not change the points: the
    ring walks and the virtual point are orientation independent.  Level 1
    point by point (edge points matched by their edge), level 2 as point sets
    (Suzanne has coincident vertices, so no one-to-one test there)."""
    rng = np.random.default_rng(11)
    for name in ("suzanne", "mixed_closed", "mixed_open"):
        mesh = creased(name, seed=2)
        faces = mesh.faces()
        shifted = [tuple(np.roll(f, rng.integers(len(f)))) for f in faces]
        mirrored = [tuple(reversed(f)) for f in faces]
        quads = quads_of(mesh)
        reference = [schemes.subdivide(quads, "kobbelt", levels).positions
                     for levels in (1, 2)]
        for new_faces in (shifted, mirrored):
            other = schemes.PolyMesh.from_faces(mesh.positions, new_faces)
            same_edge = mesh.edge_index(other.edges)
            other.edge_creases = mesh.edge_creases[same_edge]
            other.vertex_creases = mesh.vertex_creases.copy()
            other_quads = quads_of(other)
            one = schemes.subdivide(other_quads, "kobbelt", 1).positions
            n, n_edges = quads.n_vertices, quads.n_edges
            assert np.abs(one[:n] - reference[0][:n]).max() < 1e-14
            edge_rows = quads.edge_index(other_quads.edges)
            assert np.abs(one[n:n + n_edges] - reference[0][n + edge_rows]).max() < 1e-13
            # face points matched by their face's vertices (the numbering of the
            # points of quads_of is [vertices | edges | faces], the same for both)
            key = {tuple(sorted(f)): i for i, f in enumerate(quads.faces())}
            face_rows = [key[tuple(sorted(f))] for f in other_quads.faces()]
            assert np.abs(one[n + n_edges:] - reference[0][n + n_edges + np.array(face_rows)]
                          ).max() < 1e-13
            two = schemes.subdivide(other, "kobbelt", 2).positions
            assert nearest(reference[1], two)[0].max() < 1e-12
            assert nearest(two, reference[1])[0].max() < 1e-12


# ----------------------------------------------------------------- creases
@pytest.mark.parametrize("tension", [W0, 0.1])
def test_fractional_crease_blends_and_sharp_crease_is_the_4_point_curve(tension):
    """Crease 1 on the loop of a jittered cube's top face (four valence-3
    vertices, where the smooth rule uses the virtual point): its edge points are
    the 4-point curve of the loop's own vertices; sharpness 0.5 lies exactly
    halfway between that and the smooth points and leaves every other edge
    point as it is (§1.6)."""
    rng = np.random.default_rng(3)
    mesh = meshes.cube()
    mesh.positions += 0.1 * rng.standard_normal(mesh.positions.shape)
    top = meshes.CUBE_FACES[0]
    loop = mesh.edge_index([(top[i], top[(i + 1) % 4]) for i in range(4)])
    out = {}
    for crease in (0.0, math.sqrt(0.05), 1.0):
        m = mesh.copy()
        m.edge_creases[loop] = crease
        out[crease] = schemes.subdivide(m, "kobbelt", 1, tension=tension).positions
    rows = mesh.n_vertices + loop
    smooth, half, sharp = (out[c][rows] for c in (0.0, math.sqrt(0.05), 1.0))
    assert np.abs(half - 0.5 * (smooth + sharp)).max() < 1e-14
    assert np.abs(sharp - smooth).max() > 1e-2
    ring = defaultdict(list)
    for a, b in mesh.edges[loop]:
        ring[a].append(b)
        ring[b].append(a)
    p, w = mesh.positions, tension
    expected = [(0.5 + w) * (p[a] + p[b])
                - w * (p[[x for x in ring[a] if x != b][0]] + p[[x for x in ring[b] if x != a][0]])
                for a, b in mesh.edges[loop]]
    assert np.abs(sharp - np.array(expected)).max() < 1e-14
    edge_rows = mesh.n_vertices + np.setdiff1d(np.arange(mesh.n_edges), loop)
    assert np.array_equal(out[math.sqrt(0.05)][edge_rows], out[0.0][edge_rows])


def test_quadrangulation_carries_creases_without_decay():
    """The linear quad split is not a smoothing level: each half of a creased edge
    keeps the crease, vertex creases stay, and a weak crease (sharpness 0.9)
    still acts on the first Kobbelt level."""
    mesh = meshes.mixed_closed()
    mesh.edge_creases[:4] = [0.3, 0.5, 1.0, 0.7]
    mesh.vertex_creases[[0, 7]] = [0.6, 1.0]
    quads, step = quadrangulate(mesh)
    halves = np.repeat(np.arange(mesh.n_edges), 2)
    assert np.array_equal(quads.edge_creases[:2 * mesh.n_edges], mesh.edge_creases[halves])
    assert not quads.edge_creases[2 * mesh.n_edges:].any()
    assert np.array_equal(quads.vertex_creases[:mesh.n_vertices], mesh.vertex_creases)
    assert np.array_equal(step.apply(mesh.positions), quads.positions)
    assert np.array_equal(schemes.subdivide(mesh, "kobbelt", 1).positions,
                          schemes.subdivide(quads, "kobbelt", 1).positions)
    weak = mesh.copy()
    weak.edge_creases[:] = 0.0
    weak.edge_creases[0] = 0.3
    plain = weak.copy()
    plain.edge_creases[:] = 0.0
    assert np.abs(schemes.subdivide(weak, "kobbelt", 1).positions
                  - schemes.subdivide(plain, "kobbelt", 1).positions).max() > 1e-4


@pytest.mark.parametrize("name", ["suzanne", "mixed_closed", "mixed_open", "open_grid",
                                  "torus"])
def test_one_level_twice_equals_two_levels(name):
    """The result carries its (decayed) creases, so stepping equals one call;
    crease 0.5 is sharpness 2.5: sharp, sharp, halfway, smooth."""
    mesh = creased(name, seed=4)
    once = schemes.subdivide(mesh, "kobbelt", 3, tension=0.05)
    stepped = mesh
    for _ in range(3):
        stepped = schemes.subdivide(stepped, "kobbelt", 1, tension=0.05)
    assert np.array_equal(once.corner_verts, stepped.corner_verts)
    assert np.abs(once.positions - stepped.positions).max() < 1e-12
    assert np.abs(once.edge_creases - stepped.edge_creases).max() < 1e-12


@pytest.mark.parametrize("name", ["open_grid", "suzanne", "mixed_closed"])
def test_re_evaluation_equals_a_fresh_subdivision_of_the_moved_cage(name):
    """Refiner.evaluate takes the cage's positions, also when the cage has
    non-quads (the quadrangulation is the prepare step's stencil)."""
    mesh = creased(name, seed=6)
    moved = mesh.positions + 0.1 * np.random.default_rng(1).standard_normal(
        mesh.positions.shape)
    refiner = schemes.Refiner(mesh, "kobbelt", 2)
    again = mesh.copy()
    again.positions = moved
    fresh = schemes.subdivide(again, "kobbelt", 2)
    assert np.array_equal(refiner.evaluate(moved), fresh.positions)
    assert np.abs(refiner.stencil().apply(moved) - fresh.positions).max() < 1e-12
    assert np.allclose(refiner.stencil().row_sums(), 1.0, atol=1e-13)
    with pytest.raises(schemes.OptionError, match=f"expected {mesh.n_vertices} values"):
        refiner.evaluate(refiner.mesh.positions if refiner.mesh is not mesh
                         else moved[:-1])


def test_attributes_are_carried_through_the_quadrangulation():
    mesh = meshes.mixed_open()
    mesh.uv_maps["uv"] = mesh.positions[mesh.corner_verts, :2].copy()
    mesh.point_attributes["height"] = mesh.positions[:, 2].copy()
    mesh.point_attributes["label"] = np.arange(mesh.n_vertices)
    mesh.face_attributes["material"] = np.arange(mesh.n_faces)
    out = schemes.subdivide(mesh, "kobbelt", 2)
    assert out.uv_maps["uv"].shape == (out.n_corners, 2)
    assert np.abs(out.point_attributes["height"] - out.positions[:, 2]).max() < 1e-14
    assert np.array_equal(out.point_attributes["label"][:mesh.n_vertices],
                          np.arange(mesh.n_vertices))
    counts = np.bincount(out.face_attributes["material"], minlength=mesh.n_faces)
    assert np.array_equal(counts, mesh.face_sizes * 16)


# ------------------------------------------------- a plain per-element port
def port_level(mesh, edge_s, vertex_s, w):
    """One Kobbelt level, element by element, from the module docstring's rules.

    ``edge_s``/``vertex_s`` are the effective sharpness (boundaries included).
    Returns the child points [vertices | edge points | face points]."""
    p = mesh.positions
    faces = [list(f) for f in mesh.faces()]
    edge_id = {frozenset(e): i for i, e in enumerate(mesh.edges.tolist())}
    half = {}
    for fi, f in enumerate(faces):
        for i in range(4):
            half[(f[i], f[(i + 1) % 4])] = (fi, i)
    around = defaultdict(list)
    for a, b in mesh.edges.tolist():
        around[a].append(b)
        around[b].append(a)

    def eid(a, b):
        return edge_id[frozenset((a, b))]

    def is_boundary(a, b):
        return ((a, b) in half) != ((b, a) in half)

    def sharp(a, b):
        return is_boundary(a, b) or edge_s[eid(a, b)] >= 1.0

    def share(a, b):
        return 1.0 if is_boundary(a, b) else min(max(edge_s[eid(a, b)], 0.0), 1.0)

    def ring(a, b):
        """[(q_i, r_i)] counter-clockwise from q_0 = b around interior vertex a."""
        out, q = [], b
        while True:
            fi, i = half[(a, q)]
            f = faces[fi]
            out.append((q, f[(i + 2) % 4]))
            q = f[(i + 3) % 4]
            if q == b:
                return out

    def sector_members(a, b):
        """Neighbours of a across smooth edges reachable from (a, b) without
        crossing a sharp edge (flood fill over a's faces)."""
        members, todo, seen = {b}, [b], set()
        while todo:
            q = todo.pop()
            for key in ((a, q), (q, a)):
                if key not in half or key in seen:
                    continue
                seen.add(key)
                fi, i = half[key]
                f = faces[fi]
                k = f.index(a)
                for x in (f[(k + 1) % 4], f[(k + 3) % 4]):
                    if not sharp(a, x) and x not in members:
                        members.add(x)
                        todo.append(x)
        return members

    def beyond(a, b):
        sharp_count = sum(sharp(a, x) for x in around[a])
        if sharp_count >= 2:
            members = sector_members(a, b)
            return 2 * p[a] - np.mean([p[x] for x in members], axis=0)
        r = ring(a, b)
        n = len(r)
        if n == 4:
            return p[r[2][0]]
        c = 4 * w / (1 + 4 * w)
        q = [p[x] for x, _ in r]
        d = [p[x] for _, x in r]
        return (4 / n * sum(q) - (q[-1] + q[0] + q[1 % n])
                + c * (d[-2 % n] + d[-1] + d[0] + d[1 % n]) - 4 * c / n * sum(d))

    def curve_beyond(a, b, follow):
        chain = [x for x in around[a] if follow(a, x)]
        if len(chain) == 2:
            far = p[[x for x in chain if x != b][0]]
            tau = min(max(vertex_s[a], 0.0), 1.0)
            return (1 - tau) * far + tau * (2 * p[a] - p[b])
        return 2 * p[a] - p[b]

    def edge_point(a, b):
        s = share(a, b)
        value = 0.0
        if s > 0:
            follow = sharp if sharp(a, b) else (lambda u, v: share(u, v) > 0)
            value = value + s * ((0.5 + w) * (p[a] + p[b])
                                 - w * (curve_beyond(a, b, follow) + curve_beyond(b, a, follow)))
        if s < 1:
            value = value + (1 - s) * ((0.5 + w) * (p[a] + p[b])
                                       - w * (beyond(a, b) + beyond(b, a)))
        return value

    edge_points = np.array([edge_point(a, b) for a, b in mesh.edges.tolist()])

    def face_point(f):
        e = [edge_points[eid(f[i], f[(i + 1) % 4])] for i in range(4)]

        def outer(i):
            a, b = f[i], f[(i + 1) % 4]
            if sharp(a, b):
                return 2 * e[i] - e[(i + 2) % 4]
            gi, j = half[(b, a)]
            g = faces[gi]
            return edge_points[eid(g[(j + 2) % 4], g[(j + 3) % 4])]
        directions = [(0.5 + w) * (e[i] + e[i + 2]) - w * (outer(i) + outer(i + 2))
                      for i in (0, 1)]
        return 0.5 * (directions[0] + directions[1])

    face_points = np.array([face_point(f) for f in faces])
    return np.concatenate([p, edge_points, face_points])


def effective(mesh, boundary):
    topology = schemes.Topology.of_mesh(mesh)
    edge_s, vertex_s = sh.blender_base_sharpness(topology, mesh.edge_creases,
                                                 mesh.vertex_creases)
    return sh.effective_sharpness(topology, edge_s, vertex_s, boundary)


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("tension", [W0, 0.11])
@pytest.mark.parametrize("name", ["suzanne", "mixed_closed", "mixed_open", "open_grid",
                                  "cube"])
def test_vectorised_masks_equal_a_plain_per_element_port(name, tension, boundary):
    """Level 1 and level 2 (the port run again on the level-1 result, which
    carries its creases) against the vectorised stencils."""
    mesh = creased(name, seed=9)
    if name == "cube":
        mesh.edge_creases[[0, 3]] = [1.0, 0.4]     # a crease ending at a dart
    level = quads_of(mesh)
    for levels in (1, 2):
        ours = schemes.subdivide(mesh, "kobbelt", levels, tension=tension,
                                 boundary=boundary)
        theirs = port_level(level, *effective(level, boundary), tension)
        assert np.abs(ours.positions - theirs).max() < 1e-12
        level = ours


# ------------------------------------------------------- options and input
def test_non_quads_are_refused_without_quadrangulation():
    mesh = schemes.PolyMesh.from_faces(
        [[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0], [1, 2, 0]],
        [[0, 1, 4, 3], [1, 2, 5, 4], [3, 4, 6]])
    with pytest.raises(schemes.TopologyError, match=r"face 2 has 3 corners; kobbelt needs quads"):
        schemes.subdivide(mesh, "kobbelt", 1, quadrangulate=False)
    assert schemes.subdivide(mesh, "kobbelt", 1).n_faces == 11 * 4
    plain = schemes.subdivide(meshes.cube(), "kobbelt", 1, quadrangulate=False)
    assert plain.n_faces == 24


@pytest.mark.parametrize("options, message", [
    ({"tension": 0.2}, "tension must be in"),
    ({"tension": -0.01}, "tension must be in"),
    ({"tension": "high"}, "tension must be a number"),
    ({"tension": float("nan")}, "tension must be a number"),
    ({"tension": True}, "tension must be a number"),
    ({"quadrangulate": "yes"}, "quadrangulate must be True or False"),
    ({"triangulate": True}, "kobbelt has no option 'triangulate'"),
])
def test_bad_options_are_refused(options, message):
    with pytest.raises(schemes.OptionError, match=message):
        schemes.subdivide(meshes.cube(), "kobbelt", 1, **options)


def test_registered_limit_is_identity_and_no_tangent_masks():
    assert "kobbelt" in schemes.SCHEMES
    mesh = creased("suzanne", seed=5)
    limit = schemes.subdivide(mesh, "kobbelt", 2, limit=True)
    assert np.array_equal(limit.positions, schemes.subdivide(mesh, "kobbelt", 2).positions)
    with pytest.raises(schemes.OptionError, match="no limit tangent masks"):
        schemes.Refiner(mesh, "kobbelt", 1).limit_normals()
