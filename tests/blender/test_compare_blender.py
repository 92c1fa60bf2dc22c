"""operators/compare.py through the installed extension: distances, the
comparison with Blender's Catmull-Clark, the operator and the panel button.

Known answers: identical meshes are 0 apart; a flat grid moved along its
normal by d is d away everywhere; spheres of radii r and r + d are d apart
(vertex-sampled, both ways); our catmull_clark with limit=True is Blender's
limit surface to 1e-5 (tests/catalog/test_catmull_clark_blender.py compares the
vertices themselves to 1e-6); the BVH search agrees with a brute-force
search over every triangle and with Blender's own float32 distances.
"""

import importlib
import json
import math

import numpy as np
import pytest

import meshes
import schemes
from meshes import uv_sphere

bpy = pytest.importorskip("bpy")
from blender_reference import RecordingLayout  # noqa: E402
from subdivision_schemes.pipeline.distances import point_triangle_distance  # noqa: E402

pytestmark = pytest.mark.blender

TOLERANCE = 1e-5


@pytest.fixture
def compare(installed_extension, empty_scene):
    return importlib.import_module(f"{installed_extension}.operators.compare")


def counts():
    return len(bpy.data.objects), len(bpy.data.meshes)


# ================================================================ distances
def test_identical_meshes_are_zero_apart(compare):
    mesh = meshes.suzanne()
    stats, per_vertex = compare.distance_stats(mesh, mesh)
    assert per_vertex.shape == (mesh.n_vertices,)
    assert not per_vertex.any()
    assert stats["mean"] == stats["rms"] == stats["max"] == stats["hausdorff"] == 0.0


def test_known_offset_along_a_flat_grids_normal(compare):
    grid = meshes.open_grid(6, 5, bump=0.0)
    offset = 0.3
    moved = grid.copy()
    moved.positions = grid.positions + [0.0, 0.0, offset]
    stats, per_vertex = compare.distance_stats(moved, grid)
    assert np.allclose(per_vertex, offset, rtol=0, atol=1e-14)
    for key in ("mean", "rms", "max", "hausdorff"):
        assert stats[key] == pytest.approx(offset, abs=1e-14)


def test_spheres_of_radius_r_and_r_plus_d(compare):
    """The inner polyhedron lies in the ball of radius r and has the vertex
    r/(r+d) of each outer vertex: every outer vertex is exactly d away.  Each
    inner vertex is within d of the outer surface (its outer twin) and no
    closer than d minus the outer mesh's sag: the Hausdorff distance is d."""
    r, d = 1.0, 0.05
    inner = uv_sphere(r)
    outer = inner.copy()
    outer.positions = inner.positions * (r + d) / r
    stats, per_vertex = compare.distance_stats(outer, inner)
    assert np.allclose(per_vertex, d, rtol=0, atol=1e-12)
    assert stats["hausdorff"] == pytest.approx(d, abs=1e-12)
    sag = (r + d) * (1 - math.cos(math.pi / 16))       # the widest face's sagitta bound
    reverse = stats["reverse"]
    assert d - sag <= reverse["mean"] <= reverse["max"] <= d + 1e-12


def test_nearest_points_agree_with_brute_force_and_blender(compare):
    """Random points near Suzanne: the BVH's triangle gives the same distance
    as the minimum over every triangle (float64), and agrees with Blender's
    own (float32) distance."""
    from mathutils.bvhtree import BVHTree
    from schemes import metrics
    mesh = meshes.suzanne()
    rng = np.random.default_rng(1)
    points = rng.uniform(-1.5, 1.5, (300, 3))
    ours = compare.point_surface_distances(points, mesh)
    vertices, triangles, _ = metrics.triangulation(mesh)
    a, b, c = (np.repeat(vertices[triangles[:, k]][None], len(points), 0).reshape(-1, 3)
               for k in range(3))
    p = np.repeat(points, len(triangles), 0)
    brute = point_triangle_distance(p, a, b, c).reshape(len(points), -1).min(1)
    assert np.abs(ours - brute).max() < 1e-6
    tree = BVHTree.FromPolygons(vertices.tolist(), triangles.tolist(), all_triangles=True)
    theirs = np.array([tree.find_nearest(q)[3] for q in points.tolist()])
    assert np.abs(ours - theirs).max() < 1e-5


# ============================================================ the comparison
@pytest.mark.parametrize("levels", [1, 2, 3])
@pytest.mark.parametrize("name", ["suzanne", "torus"])
def test_our_catmull_clark_is_blenders_limit_surface(compare, name, levels):
    """Default quality 3: Blender's patches are exact on these (the torus is
    closed and regular; Suzanne's boundary has no one-face corner)."""
    cage = meshes.ALL[name]()
    before = counts()
    result = compare.compare_with_catmull_clark(cage, "catmull_clark", levels, limit=True)
    assert counts() == before                     # the temporary object is gone
    assert result.counts["scheme"] == result.counts["catmull_clark"]
    assert result.counts["cage"] == (cage.n_vertices, cage.n_faces)
    assert result.distance["hausdorff"] <= TOLERANCE, result.distance
    assert result.per_vertex_distance.shape == (result.counts["scheme"][0],)
    assert result.per_vertex_distance.max() <= TOLERANCE
    assert result.area["scheme_change"] == pytest.approx(result.area["catmull_clark_change"],
                                                         abs=1e-5)


@pytest.mark.parametrize("limit", [False, True])
def test_catmull_clark_is_compared_like_with_like(compare, limit):
    """Blender's side has the scheme's limit-surface setting: our Catmull-Clark
    is then Blender's to 1e-6 either way (with the limit surface off the
    reference is Blender's level-2 mesh, not the limit surface), and both
    area changes agree."""
    result = compare.compare_with_catmull_clark(meshes.suzanne(), "catmull_clark", 2,
                                                limit=limit)
    assert result.settings["limit"] is limit
    assert result.distance["hausdorff"] <= TOLERANCE
    assert result.area["scheme_change"] == pytest.approx(result.area["catmull_clark_change"],
                                                         abs=1e-6)
    loop = compare.compare_with_catmull_clark(meshes.suzanne(), "loop", 2, limit=limit)
    assert loop.distance["hausdorff"] > 1e-3


def test_vertices_on_no_face_are_left_out_and_counted(compare):
    """A stray vertex is no point of the surface: the cube's figures do not
    change when one is added far away; it is counted, and its per-vertex
    distance is NaN."""
    cube = meshes.cube()
    stray = schemes.PolyMesh.from_faces(np.vstack([cube.positions, [[7.0, 5.0, 3.0]]]),
                                        [cube.corner_verts[a:b] for a, b in
                                         zip(cube.face_offsets[:-1], cube.face_offsets[1:])])
    plain = compare.compare_with_catmull_clark(cube, "loop", 2)
    loose = compare.compare_with_catmull_clark(stray, "loop", 2)
    assert plain.distance["hausdorff"] < 0.2
    for key in ("mean", "rms", "max", "hausdorff", "diagonal"):
        assert loose.distance[key] == pytest.approx(plain.distance[key], abs=1e-12), key
    assert (plain.distance["points_on_no_face"], loose.distance["points_on_no_face"]) == (0, 1)
    assert loose.distance["reverse"]["points_on_no_face"] == 1       # Blender keeps it too
    assert loose.distance["samples"] == plain.distance["samples"]
    assert np.isnan(loose.per_vertex_distance).sum() == 1
    assert loose.area["scheme"] == pytest.approx(plain.area["scheme"])
    assert loose.summary().endswith("; vertices on no face left out: 1")


def test_a_shared_reference_gives_the_same_figures(compare):
    cage = meshes.suzanne()
    reference = compare.blender_reference(cage, 1)
    alone = compare.compare_with_catmull_clark(cage, "doo_sabin", 1)
    shared = compare.compare_with_catmull_clark(cage, "doo_sabin", 1, reference=reference)
    assert shared.distance == alone.distance and shared.area == alone.area
    with pytest.raises(ValueError, match="the reference is level 1"):
        compare.compare_with_catmull_clark(cage, "doo_sabin", 1, limit=True,
                                           reference=reference)


@pytest.mark.parametrize("levels", [1, 2])
def test_at_boundary_corners_and_darts_blender_needs_quality_10(compare, levels):
    """At a one-face boundary corner ("All") and at darts Blender's quality-3
    patches approximate the limit (3.8e-3 and 3e-4 off, README "Correctness
    notes"); at quality 10 they converge to it, and so to ours."""
    grid = meshes.open_grid()
    coarse = compare.compare_with_catmull_clark(grid, "catmull_clark", levels, limit=True)
    assert coarse.distance["hausdorff"] > 1e-4
    fine = compare.compare_with_catmull_clark(grid, "catmull_clark", levels, limit=True,
                                              quality=10)
    assert fine.distance["hausdorff"] <= TOLERANCE
    torus = meshes.torus_grid()
    rng = np.random.default_rng(levels)
    torus.edge_creases = np.where(rng.random(torus.n_edges) < 0.3, 1.0, 0.0)
    darts = compare.compare_with_catmull_clark(torus, "catmull_clark", levels, limit=True,
                                               quality=10)
    assert darts.distance["hausdorff"] <= TOLERANCE
    ignored = compare.compare_with_catmull_clark(torus, "catmull_clark", levels, limit=True,
                                                 quality=10, use_creases=False)
    smooth = compare.compare_with_catmull_clark(meshes.torus_grid(), "catmull_clark", levels,
                                                limit=True)
    assert ignored.counts == smooth.counts
    assert ignored.distance["hausdorff"] <= TOLERANCE


def test_other_schemes_are_measurably_different(compare):
    cube = meshes.cube()
    loop = compare.compare_with_catmull_clark(cube, "loop", 2)
    assert loop.counts["scheme"] == (98, 192) and loop.counts["catmull_clark"] == (98, 96)
    assert 1e-3 < loop.distance["mean"] <= loop.distance["max"] <= loop.distance["hausdorff"] < 1
    assert loop.volume["cage"] == pytest.approx(8.0)
    assert loop.volume["scheme_change"] < 0 and loop.volume["catmull_clark_change"] < 0
    torus = meshes.torus_grid()
    for scheme in schemes.SCHEMES:
        result = compare.compare_with_catmull_clark(torus, scheme, 2)
        assert np.isfinite(result.per_vertex_distance).all()
        if scheme == "catmull_clark":       # like with like: Blender's own, to 1e-6
            assert result.distance["hausdorff"] <= TOLERANCE
            continue
        assert 1e-4 < result.distance["hausdorff"] < 0.35, scheme      # < the tube radius
    # an interpolating scheme keeps the cage's vertices: they are on the
    # cage, so their distance to the (shrunken) limit surface is positive
    butterfly = compare.compare_with_catmull_clark(cube, "butterfly", 1, tension=0.05)
    assert butterfly.settings["options"] == {"tension": 0.05}
    assert butterfly.per_vertex_distance[:8].min() > 0.1


def test_open_mesh_volume_is_none_and_figures_serialise(compare):
    result = compare.compare_with_catmull_clark(meshes.suzanne(), "sqrt3", 1)
    assert set(result.volume) == {"cage", "scheme", "catmull_clark", "scheme_change",
                                  "catmull_clark_change"}
    assert all(value is None for value in result.volume.values())
    assert set(result.area) == set(result.volume)
    assert result.area["cage"] > 0
    assert set(result.distance) >= {"mean", "rms", "max", "hausdorff"}
    assert set(result.times) == {"scheme", "catmull_clark"}
    assert all(t > 0 for t in result.times.values())
    assert set(result.smoothness) == {"scheme", "catmull_clark"}
    data = json.loads(json.dumps(result.as_dict(), allow_nan=False))
    assert data["scheme"] == "sqrt3" and data["levels"] == 1
    assert data["counts"]["cage"] == [507, 500]
    assert data["volume"]["scheme"] is None


def test_chordal_error_estimate_is_second_order(compare):
    """The level-L polygon through limit points is a chordal approximation:
    its distance to the limit points of level L+1 falls about 4x per level
    (h^2) on a smooth closed surface."""
    torus = meshes.torus_grid()
    errors = [compare.compare_with_catmull_clark(torus, "catmull_clark", level, limit=True,
                                                 chordal_error=True).chordal_error["max"]
              for level in (1, 2, 3)]
    assert errors[0] > errors[1] > errors[2] > 0
    for coarse, fine in zip(errors, errors[1:]):
        assert 3.0 < coarse / fine < 5.0


def test_refused_cage_raises_before_blender_runs(compare):
    positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]]
    fin = schemes.PolyMesh.from_faces(positions, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    before = counts()
    with pytest.raises(Exception, match="non-manifold"):
        compare.compare_with_catmull_clark(fin, "loop", 1)
    assert counts() == before


# ============================================================ Blender helpers
def test_write_distance_and_heat_colours(compare):
    mesh = bpy.data.meshes.new("heat")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)], [], [(0, 1, 3, 2)])
    compare.write_distance(mesh, [0.0, 1.0, 2.0, 3.0], maximum=3.0)
    values = np.empty(4, np.float32)
    mesh.attributes["cc_distance"].data.foreach_get("value", values)
    assert values.tolist() == [0.0, 1.0, 2.0, 3.0]
    colours = np.empty(16, np.float32)
    mesh.attributes["cc_distance_color"].data.foreach_get("color", colours)
    assert np.allclose(colours.reshape(4, 4), [[0, 0, 1, 1], [0, 1, 0, 1], [1, 1, 0, 1],
                                               [1, 0, 0, 1]])
    assert mesh.color_attributes.active_color.name == "cc_distance_color"
    assert mesh.attributes["cc_distance_color"].data_type == 'FLOAT_COLOR'
    compare.write_distance(mesh, [0.0, 0.0, 0.0, 0.0])       # replaces, all blue
    assert len([a for a in mesh.attributes if a.name.startswith("cc_distance")]) == 2
    material = compare.heat_material()
    assert compare.heat_material() == material
    node = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeAttribute")
    assert node.attribute_name == "cc_distance_color"
    assert node.outputs["Color"].is_linked


# ============================================================== the operator
def monkey():
    bpy.ops.mesh.primitive_monkey_add()
    return bpy.context.object


def mesh_state(mesh):
    positions = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.attributes["position"].data.foreach_get("vector", positions)
    return len(mesh.vertices), len(mesh.polygons), positions


def test_operator_builds_two_objects_and_leaves_the_cage(compare):
    cage = monkey()
    state = mesh_state(cage.data)
    names = set(bpy.data.objects.keys())
    assert bpy.ops.object.subdivision_schemes_compare(scheme="loop", levels=2) == {'FINISHED'}
    new = set(bpy.data.objects.keys()) - names
    assert new == {"Suzanne Loop L2", "Suzanne Catmull-Clark L2 (Blender)"}
    result, reference = bpy.data.objects["Suzanne Loop L2"], \
        bpy.data.objects["Suzanne Catmull-Clark L2 (Blender)"]
    n, state_after = len(result.data.vertices), mesh_state(cage.data)
    assert state_after[:2] == state[:2] and np.array_equal(state_after[2], state[2])
    assert not cage.data.attributes.get("cc_distance")
    for obj in (result, reference):
        assert obj.name in bpy.context.scene.objects
        attr = obj.data.attributes["cc_distance"]
        assert (attr.data_type, attr.domain) == ('FLOAT', 'POINT')
        assert len(attr.data) == len(obj.data.vertices)
        assert obj.data.color_attributes.active_color.name == "cc_distance_color"
    assert result.matrix_world.translation.x == pytest.approx(cage.dimensions.x)
    assert reference.matrix_world.translation.x == pytest.approx(2 * cage.dimensions.x)
    assert result.data.materials[0].name == compare.MATERIAL_NAME
    data = json.loads(result[compare.PROPERTY])
    assert data["scheme"] == "loop" and data["levels"] == 2
    assert data["counts"]["scheme"] == [n, len(result.data.polygons)]
    assert data["counts"]["catmull_clark"][1] == len(reference.data.polygons)
    distances = np.empty(n, np.float32)
    result.data.attributes["cc_distance"].data.foreach_get("value", distances)
    assert distances.max() == pytest.approx(data["distance"]["max"], rel=1e-6)
    screen = bpy.context.screen
    if screen is not None:
        shading = [s.shading for a in screen.areas for s in a.spaces if s.type == 'VIEW_3D']
        assert all(s.type == 'SOLID' and s.color_type in ('VERTEX', 'ATTRIBUTE')
                   for s in shading)


def test_operator_catmull_clark_with_limit_is_zero_apart(compare):
    monkey()
    assert bpy.ops.object.subdivision_schemes_compare(
        scheme="catmull_clark", levels=1, use_limit_surface=True) == {'FINISHED'}
    data = json.loads(bpy.data.objects["Suzanne Catmull-Clark L1"][compare.PROPERTY])
    assert data["distance"]["hausdorff"] <= TOLERANCE
    assert data["settings"]["quality"] == 3


def test_operator_reports_a_refused_cage_and_creates_nothing(compare):
    mesh = bpy.data.meshes.new("fin")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1)], [],
                     [(0, 1, 2), (1, 0, 3), (0, 1, 4)])
    obj = bpy.data.objects.new("fin", mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    before = counts()
    with pytest.raises(RuntimeError, match="non-manifold"):
        bpy.ops.object.subdivision_schemes_compare(scheme="catmull_clark", levels=1)
    assert counts() == before


def test_context_menu_entry(compare, installed_extension):
    ui = importlib.import_module(f"{installed_extension}.ui")
    draw = bpy.types.VIEW3D_MT_object_context_menu._dyn_ui_initialize()
    assert ui.menus.menu_object_compare in draw


def test_modifier_panel_button_runs_with_the_modifiers_settings(compare, installed_extension):
    """draw_carrier with a recording layout: one Compare button per live
    modifier carrying its settings; running it uses the modifier's scheme
    options."""
    ui = importlib.import_module(f"{installed_extension}.ui")
    live = importlib.import_module(f"{installed_extension}.operators.live_modifier")
    cage = monkey()
    mod = live.add_modifier(cage, "butterfly")
    settings = live.settings_of(mod)
    settings.levels, settings.butterfly_tension, settings.boundary = 1, 0.05, "edge_and_corner"
    layout = RecordingLayout()
    ui.modifier_panel.draw_carrier(layout, bpy.context, cage, mod)
    ops = [vars(op) for idname, op in layout.operators if idname == compare.OBJECT_OT_subdivision_schemes_compare.bl_idname]
    assert len(ops) == 1
    props = ops[0]
    assert props["scheme"] == "butterfly" and props["levels"] == 1
    assert props["modifier"] == mod.name and props["boundary"] == "edge_and_corner"
    assert bpy.ops.object.subdivision_schemes_compare(**props) == {'FINISHED'}
    data = json.loads(bpy.data.objects["Suzanne Butterfly L1"][compare.PROPERTY])
    assert data["settings"]["options"]["tension"] == pytest.approx(0.05)
    assert data["settings"]["boundary"] == "edge_and_corner"
    # the cage still carries its live modifier, unchanged
    assert live.settings_of(mod).scheme == "butterfly"


def test_compare_from_a_live_modifier_sees_the_modifiers_above_it(compare, installed_extension):
    """The panel's Compare under a Mirror subdivides what reaches the carrier
    (the mirrored model), as the live modifier does, not the half cage."""
    live = importlib.import_module(f"{installed_extension}.operators.live_modifier")
    cage = monkey()
    from mathutils import Matrix
    cage.data.transform(Matrix.Translation((2.0, 0.0, 0.0)))   # off the mirror plane: two heads
    cage.modifiers.new("Mirror", 'MIRROR')
    mod = live.add_modifier(cage, "loop")
    live.settings_of(mod).levels = 1
    cage_faces = len(cage.data.polygons)
    assert bpy.ops.object.subdivision_schemes_compare(scheme="loop", levels=1,
                                                      modifier=mod.name) == {'FINISHED'}
    data = json.loads(bpy.data.objects["Suzanne Loop L1"][compare.PROPERTY])
    assert data["counts"]["cage"][1] == 2 * cage_faces
    addon_schemes = importlib.import_module(f"{installed_extension}.schemes")
    mirrored = addon_schemes.subdivide(live.read_input(cage, mod, False), "loop", 1)
    assert data["counts"]["scheme"] == [mirrored.n_vertices, mirrored.n_faces]
    assert bpy.ops.object.subdivision_schemes_compare(scheme="loop", levels=1) == {'FINISHED'}
    plain = json.loads(bpy.data.objects["Suzanne Loop L1.001"][compare.PROPERTY])
    assert plain["counts"]["cage"][1] == cage_faces
