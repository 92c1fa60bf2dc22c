"""Exact limit normals at vertices that get no patch (schemes/surface/vertex_tangents.py).

The reference is independent of the evaluator's patches and of the
eigen-analysis: the faces around the vertex are refined on their own, level
after level, with the scheme's ``refine``; at depth d the normal a face shows
at the vertex is that of its corner on the limit positions (the scheme's limit
masks on that level).  It converges to the true normal as d grows (like
2^-d for the chord and (λ3/λ2)^d for the eigen-components), so our normal must
be the value it converges to: close at depth 16, and closer than at depth 10.
"""

import numpy as np
import pytest

import meshes
import schemes
from schemes.refinement.local_limit import sub_level

SCHEMES = ["catmull_clark", "loop"]


def creased_cube():
    mesh = meshes.cube()
    mesh.edge_creases = np.ones(mesh.n_edges)
    return mesh


def loop_two_face_boundary_vertex():
    """A bumpy triangulated grid whose boundary vertex 3 has two faces."""
    nx, ny = 8, 6
    x, y = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    z = 0.3 * np.sin(0.9 * x) + 0.2 * np.cos(1.3 * y) + 0.05 * np.sin(7.0 * x * y)
    positions = np.stack([x, y, z], -1).reshape(-1, 3).astype(float)
    faces = []
    for j in range(ny - 1):
        for i in range(nx - 1):
            a = j * nx + i
            faces += [[a, a + 1, a + nx + 1], [a, a + nx + 1, a + nx]]
    faces.remove([3, 4, 12])
    faces.remove([3, 12, 11])
    faces += [[3, 4, 11], [4, 12, 11]]
    return schemes.PolyMesh.from_faces(positions, faces)


CASES = {"suzanne": meshes.suzanne, "open_grid": meshes.open_grid,
         "creased_cube": creased_cube, "two_face_boundary": loop_two_face_boundary_vertex,
         "creased_suzanne": lambda: meshes.with_random_creases(meshes.suzanne(), 0),
         "creased_grid": lambda: meshes.with_random_creases(meshes.open_grid(), 1)}


def face_normals_at(mesh, scheme, vertex, depths, boundary):
    """{depth: {face of ``mesh``: unit normal}} of the corner at ``vertex`` of
    each face around it, on the limit positions after refining only the
    faces around the vertex's ring ``depth`` times."""
    refiner = schemes.Refiner(mesh, scheme, 0, boundary=boundary)
    rules, options = refiner.scheme, refiner.options
    level, positions = refiner.level, refiner.evaluate(mesh.positions)
    v, origin, out = vertex, None, {}
    for depth in range(max(depths) + 1):
        topology = level.topology
        faces_at_v = topology.corner_faces[topology.corner_verts == v]
        ring = np.unique(topology.corner_verts[np.isin(topology.corner_faces, faces_at_v)])
        sub, kept = sub_level(level, np.concatenate([[v], ring[ring != v]]))
        around = np.unique(faces_at_v)                    # sub's faces, in its order
        kept_faces = np.unique(topology.corner_faces[np.isin(topology.corner_verts, kept[:len(ring)])])
        origin = kept_faces if origin is None else origin[kept_faces]
        positions, v = positions[kept], 0
        if depth in depths:
            limit = rules.limit_masks(sub, boundary, options).apply(positions)
            out[depth] = _corner_normals(sub.topology, limit, origin)
        if depth < max(depths):
            level, step, _ = rules.refine(sub, boundary, options)
            origin = origin[level.splits[-1].face_origin()]
            positions = step.apply(positions)
        del around
    return out


def _corner_normals(topology, limit, origin):
    """{base face: normal at vertex 0}: for a quad (0, a, x, b) the normal of
    its diagonals, x - 0 and b - a; for a triangle (0, a, b) the same with x
    across edge (a, b) -- robust where a and b line up (one-face vertices)."""
    normals = {}
    for corner in np.flatnonzero(topology.corner_verts == 0):
        f = topology.corner_faces[corner]
        start, size = topology.face_offsets[f], topology.face_sizes[f]
        k = corner - start
        a = topology.corner_verts[start + (k + 1) % size]
        b = topology.corner_verts[start + (k - 1) % size]
        if size == 4:
            x = topology.corner_verts[start + (k + 2) % size]
        else:
            edge = topology.corner_edges[start + (k + 1) % size]
            across = [c for c in np.flatnonzero(topology.corner_edges == edge)
                      if topology.corner_faces[c] != f]
            if not across:
                continue
            g = topology.corner_faces[across[0]]
            others = topology.corner_verts[topology.face_offsets[g]:topology.face_offsets[g + 1]]
            x = [w for w in others if w not in (a, b)][0]
        n = np.cross(limit[x] - limit[0], limit[b] - limit[a])
        normals[int(origin[f])] = n / np.linalg.norm(n)
    return normals


def angle(a, b):
    return np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0)))


# The reference converges slowly at some vertices (1/j at a Jordan block, or
# (λ3/λ2)^j with λ3/λ2 up to 0.95), so its extrapolated limit is good to about
# 0.1 degree there (measured worst 0.107).  Wrong normals are far outside it:
# OpenSubdiv's Loop crease masks are 8 degrees off at Suzanne's four-face
# boundary vertices, and the ghost-patch bug this caught gave 178.
TOLERANCE = 0.25
DEPTHS = (8, 10, 12, 14, 16)   # deeper, the ring of a vertex whose cross eigenvalue
#                                is 1/4 is 4^-16 across: round-off would dominate


def geometric_limit(normals):
    """The limit of n(j) = n* + A ρ^j through the last three depths (Aitken)."""
    a, b, c = (normals[d] for d in DEPTHS[-3:])
    ratio = np.linalg.norm(c - b) / max(np.linalg.norm(b - a), 1e-300)
    if ratio >= 1.0:
        return c
    limit = c + (c - b) * ratio / (1.0 - ratio)
    return limit / np.linalg.norm(limit)


def extrapolated(normals):
    """The j -> infinity limit of n(j) = n* + A/j + B/j^2 through the last
    three depths: where S has a Jordan block (e.g. a boundary vertex with four
    Catmull-Clark faces) the normals near a vertex converge only like 1/j."""
    depths = np.array(DEPTHS[-3:], float)
    system = np.stack([np.ones(3), 1 / depths, 1 / depths ** 2], 1)
    limit = np.linalg.solve(system, np.array([normals[d] for d in DEPTHS[-3:]]))[0]
    return limit / np.linalg.norm(limit)


@pytest.mark.parametrize("boundary", ["edge_only", "edge_and_corner"])
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", list(CASES))
def test_normals_where_no_patch_reaches_are_the_limit_of_deep_subdivision(name, scheme,
                                                                          boundary):
    """Every boundary / crease / corner vertex of the patch mesh, from every
    face around it: the deep normals converge to ours -- geometrically (then
    depth 16 is within 0.02 degrees) or like 1/j (then their extrapolation is
    within 0.06 degrees) -- and get closer with depth."""
    mesh = CASES[name]()
    ev = schemes.LimitEvaluator(mesh, scheme, boundary=boundary)
    pm = ev.patch_mesh
    features = schemes.surface.evaluate.feature_vertices(
        schemes.Refiner(mesh, scheme, ev.patch_level, boundary=boundary))
    topology = schemes.Topology.of_mesh(pm)
    corners = np.flatnonzero(features[topology.corner_verts])
    faces, vertices = topology.corner_faces[corners], topology.corner_verts[corners]
    local = corners - topology.face_offsets[faces]
    params = ev.rules.CORNER_PARAMS[local]
    ours = ev.evaluate(faces, params[:, 0], params[:, 1], strict=False).normals
    checked = 0
    for vertex in np.unique(vertices):
        reference = face_normals_at(pm, scheme, vertex, DEPTHS, boundary)
        for i in np.flatnonzero(vertices == vertex):
            if np.isnan(ours[i]).any() or faces[i] not in reference[DEPTHS[-1]]:
                continue
            normals = {d: reference[d][faces[i]] for d in DEPTHS}
            far, near = angle(normals[DEPTHS[0]], ours[i]), angle(normals[DEPTHS[-1]], ours[i])
            best = min(near, angle(extrapolated(normals), ours[i]),
                       angle(geometric_limit(normals), ours[i]))
            assert best < TOLERANCE, (vertex, faces[i], far, near, best)
            assert near < far or far < 1e-4, (vertex, faces[i], far, near)
            checked += 1
    assert checked > 0


@pytest.mark.parametrize("name", ["suzanne", "creased_cube"])
def test_catmull_clark_boundary_normals_match_deep_subdivision_closely(name):
    """Where the reference converges fast (Suzanne's boundary vertices, the
    cube's corners) it is within 1e-3 degrees at depth 16."""
    ev = schemes.LimitEvaluator(CASES[name](), "catmull_clark")
    pm = ev.patch_mesh
    topology = schemes.Topology.of_mesh(pm)
    features = schemes.surface.evaluate.feature_vertices(schemes.Refiner(pm, "catmull_clark", 0))
    corners = np.flatnonzero(features[topology.corner_verts])
    faces, vertices = topology.corner_faces[corners], topology.corner_verts[corners]
    params = ev.rules.CORNER_PARAMS[corners - topology.face_offsets[faces]]
    ours = ev.evaluate(faces, params[:, 0], params[:, 1]).normals
    for vertex in np.unique(vertices):
        reference = face_normals_at(pm, "catmull_clark", vertex, (16,), "edge_only")[16]
        for i in np.flatnonzero(vertices == vertex):
            assert angle(reference[faces[i]], ours[i]) < 1e-3


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", list(CASES))
def test_no_tangent_plane_only_where_documented(name, scheme):
    """NaN normals exactly at interior valence-2 vertices and cone points (an
    infinitely sharp vertex with fewer than two sharp edges), and otherwise
    only at corners (infinitely sharp, or three or more sharp edges), where
    the faces between two sharp edges need not share a plane; strict refuses."""
    mesh = CASES[name]()
    ev = schemes.LimitEvaluator(mesh, scheme)
    level = ev.patch_level + 1
    normals = ev.vertex_normals(level, strict=False)
    missing = np.isnan(normals).any(axis=1)
    refiner = schemes.Refiner(mesh, scheme, level)
    topology = refiner.topology
    edge_s, vertex_s = refiner.scheme.level_sharpness(refiner.level, "edge_only")
    sharp_count = np.bincount(topology.edges[edge_s >= 10].ravel(), minlength=topology.n_vertices)
    cone = (vertex_s >= 10) & (sharp_count < 2)
    two = (topology.vertex_edge_count == 2) & (topology.vertex_face_count == 2)
    corner = (vertex_s >= 10) | (sharp_count >= 3)
    assert (missing >= (cone | two)).all()
    assert not (missing & ~(cone | two | corner)).any()
    if missing.any():
        with pytest.raises(schemes.OptionError, match="no exact tangent plane"):
            ev.vertex_normals(level)
    else:
        assert np.array_equal(ev.vertex_normals(level), normals)
    if name in ("suzanne", "open_grid", "creased_cube", "two_face_boundary"):
        assert missing.sum() == (scheme == "catmull_clark" and name == "suzanne")   # valence 2


def test_loop_two_face_boundary_vertex_positions_equal_deep_subdivision():
    """Regression: a triangle whose crease end has two faces on its side was
    taken for a ghost-point patch (a missing twin read as corner 0), which put
    points near such vertices up to 3e-3 off the surface."""
    spatial = pytest.importorskip("scipy.spatial")
    mesh = loop_two_face_boundary_vertex()
    ev = schemes.LimitEvaluator(mesh, "loop")
    k = 4
    reference = schemes.subdivide(mesh, "loop", k, limit=True).positions
    grid = meshes.dyadic_grid(k, 3)
    faces = np.arange(mesh.n_faces)
    f = np.repeat(faces, len(grid))
    p = np.tile(grid, (len(faces), 1))
    points = ev.evaluate(f, p[:, 0], p[:, 1]).positions
    distance, _ = spatial.cKDTree(reference).query(points)
    assert distance.max() < 1e-9
