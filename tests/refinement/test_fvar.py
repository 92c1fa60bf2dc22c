"""schemes/refinement/fvar.py: UV grouping and face-varying refinement.

- ``uv_groups`` against a line-by-line transcription of Blender's
  ``BKE_mesh_uv_vert_map_create`` (mesh_mapping.cc, use_winding=true) run on
  random UVs that sit around the 1e-4 limit: per vertex a linked list of
  corners with the highest index first, its head leads a group, every
  remaining corner within the limit on both axes (float32) and of the same
  winding (``cross_poly_v2 > 0``, float32, the trapezium rule) joins it, not
  transitively (bpy 4.2, 5.0 and 5.3 behave so, zero-area UV faces included).
- ``FVarMesh``: values and FVar edges counted by brute force.
- ``FVarRefinement`` through facts that hold for OpenSubdiv's face-varying
  rules (subdivision-rules.md §10): with no FVar boundary other than the
  mesh's, "smooth_all" (FVAR_LINEAR_NONE) follows the vertex masks, so UVs
  equal to the positions' (x, y) come out as the refined positions' (x, y);
  a seam splits values and keeps each side's constant coordinate; the
  corner and junction modes pin exactly what they name.
"""

import numpy as np
import pytest

import meshes
import schemes
from schemes.core.topology import Topology
from schemes.refinement.fvar import UV_CONNECT_LIMIT, FVarMesh, FVarRefinement, uv_groups
from schemes.refinement.triangulate import triangulate

MODES = schemes.UV_SMOOTH_MODES


# ------------------------------------------------------------ brute force
def blender_winding(face_uvs):
    """cross_poly_v2 (math_geom.cc) in float32, as Blender computes it, > 0."""
    uv = np.asarray(face_uvs, np.float32)
    cross = np.float32(0.0)
    prev = uv[-1]
    for cur in uv:
        cross = np.float32(cross + np.float32((cur[0] - prev[0]) * (cur[1] + prev[1])))
        prev = cur
    return bool(cross > 0)


def blender_groups(mesh, uv, limit=UV_CONNECT_LIMIT):
    """(C,) lead corner of each corner's UV group, by BKE_mesh_uv_vert_map_create."""
    uv32 = np.asarray(uv, np.float32)
    lim = np.float32(limit)
    faces = mesh.faces()
    offsets = mesh.face_offsets.tolist()
    winding = [blender_winding(uv32[offsets[f]:offsets[f + 1]]) for f in range(len(faces))]
    face_of = np.repeat(np.arange(len(faces)), mesh.face_sizes)
    lists = {}
    for f in range(len(faces)):                       # buf->next = vert[v]; vert[v] = buf
        for c in range(offsets[f], offsets[f + 1]):
            lists.setdefault(int(mesh.corner_verts[c]), []).insert(0, c)
    lead = np.full(mesh.n_corners, -1)
    for vlist in lists.values():
        vlist = list(vlist)
        while vlist:
            v = vlist.pop(0)
            lead[v] = v
            rest = []
            for it in vlist:
                close = (abs(np.float32(uv32[v, 0] - uv32[it, 0])) < lim and
                         abs(np.float32(uv32[v, 1] - uv32[it, 1])) < lim)
                if close and winding[face_of[it]] == winding[face_of[v]]:
                    lead[it] = v
                else:
                    rest.append(it)
            vlist = rest
    return lead


def near_threshold_uvs(mesh, seed):
    """Per vertex 1-3 candidate UVs; each corner takes one plus a jitter of 0,
    ±4e-5, ±8e-5 or ±1.3e-4 on each axis, so chains of corners straddle the limit."""
    rng = np.random.default_rng(seed)
    candidates = rng.random((mesh.n_vertices, 3, 2))
    pick = rng.integers(0, rng.integers(1, 4, mesh.n_vertices)[mesh.corner_verts])
    base = candidates[mesh.corner_verts, pick]
    jitter = rng.choice([0.0, 0.0, 4e-5, -4e-5, 8e-5, -8e-5, 1.3e-4, -1.3e-4],
                        size=(mesh.n_corners, 2))
    return base + jitter


# ----------------------------------------------------------------- grouping
@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("name", ["torus", "mixed_closed", "mixed_open", "suzanne"])
def test_uv_groups_match_blenders_algorithm(name, seed):
    mesh = meshes.ALL[name]()
    uv = near_threshold_uvs(mesh, seed)
    expected = blender_groups(mesh, uv)
    assert np.array_equal(uv_groups(Topology.of_mesh(mesh), uv), expected)


def test_uv_groups_with_continuous_uvs_and_mixed_winding():
    """UVs from a fixed per-vertex map (no seams by value): the grouping then
    only splits where faces' UV winding differs, as Blender's does."""
    mesh = meshes.suzanne()
    rng = np.random.default_rng(7)
    per_vertex = rng.random((mesh.n_vertices, 2))
    uv = per_vertex[mesh.corner_verts]
    group = uv_groups(Topology.of_mesh(mesh), uv)
    assert np.array_equal(group, blender_groups(mesh, uv))
    assert len(np.unique(group)) > mesh.n_vertices, "some windings differ"
    # with the limit as a parameter: a huge limit joins everything of one winding
    loose = uv_groups(Topology.of_mesh(mesh), uv, limit=10.0)
    assert np.array_equal(loose, blender_groups(mesh, uv, limit=10.0))


def test_grouping_is_not_transitive_and_the_newest_corner_leads():
    """Four faces around the centre of a 2 x 2 grid with centre UVs u = 0, 7e-5,
    1.4e-4, 2.1e-4 in corner order: the newest (highest index) corner leads and
    takes its neighbour within 1e-4, then the next remaining one leads."""
    grid = meshes.open_grid(2, 2, bump=0.0)
    uv = grid.positions[grid.corner_verts, :2] / 2
    centre = np.flatnonzero(grid.corner_verts == 4)
    assert len(centre) == 4
    uv[centre, 0] = 0.5 + np.array([0.0, 7e-5, 1.4e-4, 2.1e-4])
    group = uv_groups(Topology.of_mesh(grid), uv)
    c0, c1, c2, c3 = centre
    assert group[c3] == c3 and group[c2] == c3
    assert group[c1] == c1 and group[c0] == c1
    assert np.array_equal(group, blender_groups(grid, uv))


def test_a_zero_area_uv_face_joins_its_counter_clockwise_neighbours():
    """cross_poly_v2 of a zero-area UV face is 0, so its winding flag (> 0) is that
    of a counter-clockwise face and equal UVs join across.  Checked against the
    modifier in bpy 4.2, 5.0 and 5.3 (their results agree to float32 with the
    values joined and differ by 0.1 with them split).  Blender's current main
    source writes the flag as cross < 0, which would split them."""
    grid = meshes.open_grid(3, 2, bump=0.0)        # face 2 = (3, 6, 7, 4), beside face 0
    uv = grid.positions[grid.corner_verts, :2] / 4
    start = grid.face_offsets[2]
    assert grid.faces()[2] == (3, 6, 7, 4)
    uv[start:start + 4] = [[0.25, 0.0], [0.25, 0.6], [0.25, 0.8], [0.25, 0.25]]  # a line
    assert not blender_winding(uv[start:start + 4])
    group = uv_groups(Topology.of_mesh(grid), uv)
    assert np.array_equal(group, blender_groups(grid, uv))
    at_3 = np.flatnonzero(grid.corner_verts == 3)
    assert len(np.unique(group[at_3])) == 1, "vertex 3: one value for both faces"


def test_grouping_compares_in_float32():
    """Two corners 1e-4 apart in float64 can be under the limit in float32."""
    grid = meshes.open_grid(1, 2, bump=0.0)         # two quads sharing vertices 1 and 3
    uv = grid.positions[grid.corner_verts, :2].astype(np.float64) / 2
    shared = np.flatnonzero(grid.corner_verts == 1)
    base = np.float64(0.3)
    for delta in (0.99e-4, 1.0e-4, 1.01e-4):
        uv[shared[0], 0] = base
        uv[shared[1], 0] = base + delta
        diff32 = abs(np.float32(np.float32(base) - np.float32(base + delta)))
        joined = bool(diff32 < np.float32(1e-4))
        group = uv_groups(Topology.of_mesh(grid), uv)
        assert (group[shared[0]] == group[shared[1]]) == joined, delta


# ------------------------------------------------------------------ FVarMesh
def brute_values(mesh, group):
    """(C,) a label per corner: corners of one group joined across every edge at
    their vertex whose two sides agree at both ends (the group's fans)."""
    parent = list(range(mesh.n_corners))

    def find(c):
        while parent[c] != c:
            c = parent[c]
        return c
    faces = mesh.faces()
    offsets = mesh.face_offsets.tolist()
    along = {}                                  # directed edge (a, b) -> (corner a, corner b)
    for f, face in enumerate(faces):
        m = len(face)
        for i in range(m):
            along[(face[i], face[(i + 1) % m])] = (offsets[f] + i, offsets[f] + (i + 1) % m)
    for (a, b), (ca, cb) in along.items():
        if (b, a) in along:
            ob, oa = along[(b, a)]                # the other face runs b -> a
            if group[ca] == group[oa] and group[cb] == group[ob]:
                parent[find(ca)] = find(oa)
                parent[find(cb)] = find(ob)
    roots = [find(c) for c in range(mesh.n_corners)]
    first = {}
    return np.array([first.setdefault(r, c) for c, r in enumerate(roots)])


def canonical(labels):
    first = {}
    return np.array([first.setdefault(int(x), c) for c, x in enumerate(labels)])


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("name", ["mixed_closed", "torus", "mixed_open"])
def test_fvar_mesh_values_and_edges_by_brute_force(name, seed):
    mesh = meshes.ALL[name]()
    rng = np.random.default_rng(seed)
    uv = near_threshold_uvs(mesh, seed)
    if seed % 2:                                # whole islands of faces instead
        uv = rng.random((mesh.n_vertices, 2))[mesh.corner_verts] * 0.1
        uv[np.repeat(rng.random(mesh.n_faces) < 0.4, mesh.face_sizes)] += 2.0
    topology = Topology.of_mesh(mesh)
    group = uv_groups(topology, uv)
    fvar, value_group, nonmanifold = FVarMesh.from_groups(topology, group)
    value_of = fvar.topology.corner_verts
    expected = brute_values(mesh, group)
    assert np.array_equal(canonical(value_of), canonical(expected))
    assert fvar.topology.n_vertices == len(value_group) == len(np.unique(expected))
    assert np.array_equal(value_group[value_of], group), "each value lies in its group"
    assert np.array_equal(fvar.vertex_of_value[value_of], mesh.corner_verts)
    # a group split into several fans is "non-manifold" (pinned later)
    fans = {}
    for c in range(mesh.n_corners):
        fans.setdefault(group[c], set()).add(expected[c])
    assert np.array_equal(nonmanifold, [len(fans[g]) > 1 for g in value_group])
    # FVar edges: every mesh edge once, plus one more where its two sides disagree
    nxt = topology.next_corners()
    split = []
    for e in range(mesh.n_edges):
        c0, c1 = topology.edge_corners[e]
        if c1 >= 0 and not (expected[c0] == expected[nxt[c1]] and
                            expected[nxt[c0]] == expected[c1]):
            split.append(e)
    assert fvar.topology.n_edges == mesh.n_edges + len(split)
    assert np.array_equal(np.sort(fvar.edge_of_edge[mesh.n_edges:]), split)
    n_boundary = int(topology.boundary_edges.sum())
    assert fvar.topology.boundary_edges.sum() == n_boundary + 2 * len(split)
    on = set(fvar.topology.edges[fvar.topology.boundary_edges].reshape(-1).tolist())
    assert np.array_equal(fvar.boundary_values(), [v in on for v in range(len(value_group))])


def test_fvar_mesh_of_a_seamless_map_is_the_vertex_mesh():
    mesh = meshes.open_grid(4, 3)
    uv = mesh.positions[mesh.corner_verts, :2]
    topology = Topology.of_mesh(mesh)
    fvar, _, nonmanifold = FVarMesh.from_groups(topology, uv_groups(topology, uv))
    assert fvar.topology.n_vertices == mesh.n_vertices and not nonmanifold.any()
    assert fvar.topology.n_edges == mesh.n_edges
    assert np.array_equal(fvar.vertex_of_value[fvar.topology.corner_verts], mesh.corner_verts)
    assert np.array_equal(fvar.boundary_values(),
                          np.isin(np.arange(mesh.n_vertices)[fvar.vertex_of_value],
                                  mesh.edges[topology.boundary_edges]))


# ---------------------------------------------------------- FVarRefinement
def jittered_grid(nx=5, ny=4, seed=0):
    """An open bumpy grid whose (x, y) are jittered but every face stays
    counter-clockwise in the xy plane (one UV winding, no seams)."""
    grid = meshes.open_grid(nx, ny, bump=0.3, seed=seed)
    rng = np.random.default_rng(seed + 100)
    positions = grid.positions + np.concatenate(
        [rng.uniform(-0.2, 0.2, (grid.n_vertices, 2)), np.zeros((grid.n_vertices, 1))], 1)
    out = grid.copy()
    out.positions = positions
    return out


def fvar_refine(mesh, scheme, levels, mode, uv, boundary="edge_only", limit=False):
    """FVarRefinement built directly on a Refiner's levels; returns (uv, refiner)."""
    refiner = schemes.Refiner(mesh, scheme, levels, boundary=boundary, limit=limit,
                              uv_smooth=mode)
    topology = refiner.parent_levels[0].topology
    group = uv_groups(topology, uv)
    fvar = FVarRefinement(topology, group, refiner.parent_levels, refiner.level,
                          refiner.scheme, refiner.boundary, refiner.options, mode,
                          limit=limit)
    return fvar.apply(uv), refiner


@pytest.mark.parametrize("limit", [False, True], ids=["levels", "limit"])
@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_smooth_all_uvs_are_the_refined_positions(scheme, boundary, limit):
    """UV = (x, y) of the positions, one island with only the mesh boundary:
    "smooth_all" refines UVs with the vertex masks and sharpness (creases
    included), so the UV of each result corner is its vertex's (x, y)."""
    mesh = meshes.with_random_creases(jittered_grid(), seed=3)
    if limit:                                    # closed-form limits need settled creases
        mesh.edge_creases = np.where(mesh.edge_creases > 0.5, 1.0, 0.0)
        mesh.vertex_creases = np.where(mesh.vertex_creases > 0.5, 1.0, 0.0)
    if scheme == "loop":
        mesh = triangulate(mesh)
    uv = mesh.positions[mesh.corner_verts, :2]
    assert len(np.unique(uv_groups(Topology.of_mesh(mesh), uv))) == mesh.n_vertices
    out, refiner = fvar_refine(mesh, scheme, 2, "smooth_all", uv, boundary, limit)
    positions = refiner.evaluate(mesh.positions)
    expected = positions[refiner.level.topology.corner_verts, :2]
    assert np.allclose(out, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_uv_modes_that_pin_boundaries_differ_from_the_vertex_masks(scheme):
    """The same island with "preserve_boundaries": boundary UVs follow the linear
    (Simple-like) boundary, so they no longer equal the refined (x, y) there,
    while "none" is the linear per-corner interpolation."""
    mesh = jittered_grid(seed=4)
    if scheme == "loop":
        mesh = triangulate(mesh)
    uv = mesh.positions[mesh.corner_verts, :2]
    out, refiner = fvar_refine(mesh, scheme, 2, "preserve_boundaries", uv)
    positions = refiner.evaluate(mesh.positions)
    topo = refiner.level.topology
    on_boundary = np.isin(topo.corner_verts, topo.edges[topo.boundary_edges])
    xy = positions[topo.corner_verts, :2]
    linear = refiner.evaluate_corners(uv)
    assert np.allclose(out[on_boundary], linear[on_boundary], rtol=0, atol=1e-12)
    assert np.abs(out[on_boundary] - xy[on_boundary]).max() > 1e-3


def tube(nu=8, nv=3, triangles=False):
    """An open cylinder of nu x nv quads with UV (u, v) in [0, 1]², cut by a seam
    along u = 0 (= 1) at angle 0."""
    angles = 2 * np.pi * np.arange(nu) / nu
    positions = np.array([[np.cos(a), np.sin(a), z / nv] for a in angles
                          for z in range(nv + 1)])
    faces, uvs = [], []
    for i in range(nu):
        for j in range(nv):
            a = lambda ii, jj: (ii % nu) * (nv + 1) + jj          # noqa: E731
            faces.append([a(i, j), a(i + 1, j), a(i + 1, j + 1), a(i, j + 1)])
            uvs += [(i / nu, j / nv), ((i + 1) / nu, j / nv), ((i + 1) / nu, (j + 1) / nv),
                    (i / nu, (j + 1) / nv)]
    mesh = schemes.PolyMesh.from_faces(positions, faces)
    mesh.uv_maps["UVMap"] = np.array(uvs)
    return triangulate(mesh) if triangles else mesh


@pytest.mark.parametrize("mode", MODES[1:])
@pytest.mark.parametrize("scheme", ["catmull_clark", "loop"])
def test_a_seam_splits_values_and_each_side_keeps_its_u(scheme, mode):
    levels = 2
    mesh = tube(triangles=scheme == "loop")
    uv = mesh.uv_maps["UVMap"]
    out, refiner = fvar_refine(mesh, scheme, levels, mode, uv)
    topo = refiner.level.topology
    values = {}
    for v, key in zip(topo.corner_verts.tolist(), map(tuple, out)):
        values.setdefault(v, set()).add(key)
    seam = [v for v, s in values.items() if len(s) > 1]
    assert all(len(values[v]) == 1 for v in values if v not in seam), "no tear off the seam"
    assert len(seam) == 3 * 2 ** levels + 1, "every child vertex along the seam"
    checked = 0
    for v in seam:
        pair = sorted(values[v])
        assert len(pair) == 2
        (u0, v0), (u1, v1) = pair
        # the seam's sides keep u = 0 and u = 1 and agree on v: along the seam
        # every value is a crease (or pinned) between seam neighbours of the same
        # u.  At the seam's ends the values also touch the mesh boundary (u != 0
        # there), and unless the mode pins them (Keep Boundaries) they pull the
        # nearest ones, differently on the two sides of a triangulated tube; the
        # middle third of the seam is out of their reach after two levels.
        if mode == "preserve_boundaries" or 1 / 3 <= v0 <= 2 / 3:
            assert abs(u0) < 1e-12 and abs(u1 - 1) < 1e-12, (v0, u0, u1)
            assert abs(v0 - v1) < 1e-12
            checked += 1
    assert checked >= 5


def corner_uv_after(mesh, scheme, mode, boundary="edge_only"):
    """(result UV at the grid's four corner vertices, original UV there)."""
    uv = mesh.positions[mesh.corner_verts, :2]
    out, refiner = fvar_refine(mesh, scheme, 2, mode, uv, boundary)
    corners = np.flatnonzero(Topology.of_mesh(mesh).vertex_face_count == 1)
    cv = refiner.level.topology.corner_verts
    got = np.array([out[cv == v][0] for v in corners])  # vertex points keep their index
    return got, mesh.positions[corners, :2]


@pytest.mark.parametrize("mode", MODES[1:])
def test_uv_corners_are_pinned_by_every_mode_but_smooth_all(mode):
    """fvarLevel.cpp: face-varying corners (one face) are sharpened unless the mode
    is FVAR_LINEAR_NONE; the mesh's own boundary rule ("edge_only") moves them."""
    mesh = jittered_grid(seed=5)
    got, original = corner_uv_after(mesh, "catmull_clark", mode)
    if mode == "smooth_all":
        assert np.abs(got - original).max() > 1e-3
    else:
        assert np.allclose(got, original, rtol=0, atol=1e-12)
    # "edge_and_corner" pins the mesh corners, and with them every mode's UV corners
    pinned, _ = corner_uv_after(mesh, "catmull_clark", mode, "edge_and_corner")
    assert np.allclose(pinned, original, rtol=0, atol=1e-12)


def three_region_grid():
    """A 2 x 2 grid whose centre (vertex 4) meets three UV regions: faces 0 and 1
    share one island, faces 2 and 3 are islands of their own."""
    grid = jittered_grid(2, 2, seed=6)
    uv = grid.positions[grid.corner_verts, :2].copy()
    face = np.repeat(np.arange(grid.n_faces), 4)
    uv[face == 2] += [5.0, 0.0]
    uv[face == 3] += [0.0, 5.0]
    return grid, uv, face


@pytest.mark.parametrize("mode", MODES[1:])
def test_a_junction_of_three_regions_is_pinned_from_corners_and_junctions_on(mode):
    """OpenSubdiv's CORNERS_PLUS1 and beyond sharpen junctions of three or more
    regions; CORNERS_ONLY and BOUNDARIES pin only the one-face values there
    (BOUNDARIES pins every value on a seam, so all of them)."""
    grid, uv, face = three_region_grid()
    topology = Topology.of_mesh(grid)
    group = uv_groups(topology, uv)
    centre = grid.corner_verts == 4
    assert len(np.unique(group[centre])) == 3
    out, refiner = fvar_refine(grid, "catmull_clark", 1, mode, uv)
    result_corner = (refiner.level.topology.corner_verts == 4)     # vertex point keeps 4
    result_face = np.repeat(np.arange(refiner.level.topology.n_faces), 4)
    parent_face = refiner.level.origin("face")[result_face]
    shared = out[result_corner & (parent_face == 0)][0]           # the two-face value
    original = uv[centre & (face == 0)][0]
    pinned = mode in ("preserve_corners_and_junctions", "preserve_corners_junctions_and_concave",
                      "preserve_boundaries")
    assert np.allclose(shared, original, atol=1e-12) == pinned, mode
    single = out[result_corner & (parent_face == 2)][0]           # one-face values: corners
    assert np.allclose(single, uv[centre & (face == 2)][0], atol=1e-12) == (mode != "smooth_all")


def test_fvar_stencils_are_reused_for_moved_uvs_with_the_same_grouping():
    mesh = tube()
    uv = mesh.uv_maps["UVMap"]
    refiner = schemes.Refiner(mesh, "catmull_clark", 2, uv_smooth="preserve_corners")
    topology = refiner.parent_levels[0].topology
    group = uv_groups(topology, uv)
    fvar = FVarRefinement(topology, group, refiner.parent_levels, refiner.level,
                          refiner.scheme, refiner.boundary, refiner.options,
                          "preserve_corners")
    moved = uv * [3.0, 0.5] + [0.1, 0.2]
    assert np.array_equal(uv_groups(topology, moved), group)
    fresh = schemes.subdivide(mesh_with_uv(mesh, moved), "catmull_clark", 2,
                              uv_smooth="preserve_corners").uv_maps["UVMap"]
    assert np.allclose(fvar.apply(moved), fresh, rtol=0, atol=1e-12)
    # the stencils are linear in the UVs (affine: they sum to one)
    assert np.allclose(fvar.apply(moved), fvar.apply(uv) * [3.0, 0.5] + [0.1, 0.2],
                       atol=1e-12)
    five = np.random.default_rng(8).random((mesh.n_corners, 5))
    stacked = fvar.apply(five)
    assert stacked.shape == (refiner.level.topology.n_corners, 5)
    assert np.allclose(stacked[:, 2:4], fvar.apply(five[:, 2:4]), atol=1e-12)


def mesh_with_uv(mesh, uv):
    out = mesh.copy()
    out.uv_maps["UVMap"] = uv
    return out
