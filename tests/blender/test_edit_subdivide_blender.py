# SPDX-License-Identifier: GPL-3.0-or-later
"""Edit mode > Face > Subdivide Selected Faces (Subdivision Schemes), end to end.

The installed extension's operator runs in (headless) Edit mode on a grid, a
cube and Suzanne with part of the faces selected.  Checked against the
object's mesh before the call: the unselected faces keep their corners,
positions, UVs and materials; the region equals ``schemes.subdivide`` of the
selected faces as their own mesh with the border vertices pinned (the core
is checked against Blender elsewhere); the result is watertight; bad input
leaves the mesh exactly as it was; selecting every face of a closed mesh
equals Object > Subdivide.
"""

import numpy as np
import pytest

import schemes

bpy = pytest.importorskip("bpy")
import bmesh  # noqa: E402

pytestmark = pytest.mark.blender

SCHEMES = ["catmull_clark", "loop", "butterfly", "simple", "doo_sabin"]
ALL_SCHEMES = list(schemes.SCHEMES)
OP = "subdivision_schemes_subdivide_selected"


# ------------------------------------------------------------------ helpers
def add_object(kind):
    if kind == "grid":
        bpy.ops.mesh.primitive_grid_add(x_subdivisions=7, y_subdivisions=7, size=2)
    elif kind == "cube":
        bpy.ops.mesh.primitive_cube_add()
    elif kind == "suzanne":
        bpy.ops.mesh.primitive_monkey_add()
    obj = bpy.context.object
    me = obj.data
    # wobble the grid so nothing is accidentally flat or symmetric
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    if kind == "grid":
        co[:, 2] = 0.2 * np.sin(3 * co[:, 0]) * np.cos(2 * co[:, 1])
    me.vertices.foreach_set("co", co.reshape(-1))
    if not me.uv_layers:
        me.uv_layers.new(name="UVMap")
    uv = np.random.default_rng(1).random(len(me.loops) * 2).astype(np.float32)
    me.attributes[me.uv_layers[0].name].data.foreach_set("vector", uv)
    mat = np.arange(len(me.polygons), dtype=np.int32) % 3
    me.attributes.new("material_index", "INT", "FACE").data.foreach_set("value", mat)
    me.update()
    return obj


def select_faces(obj, mask):
    me = obj.data
    me.polygons.foreach_set("select", np.asarray(mask, bool))
    corner_face = np.repeat(np.arange(len(me.polygons)), [p.loop_total for p in me.polygons])
    cv = np.empty(len(me.loops), np.int32)
    me.loops.foreach_get("vertex_index", cv)
    verts = np.zeros(len(me.vertices), bool)
    verts[cv[np.asarray(mask, bool)[corner_face]]] = True
    me.vertices.foreach_set("select", verts)
    ev = np.empty(len(me.edges) * 2, np.int32)
    me.edges.foreach_get("vertices", ev)
    me.edges.foreach_set("select", verts[ev.reshape(-1, 2)].all(axis=1))
    me.update()


def read(obj):
    """(positions, faces, uv per face, material per face, selection) in object mode."""
    me = obj.data
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    uv = np.empty(len(me.loops) * 2, np.float32)
    me.attributes[me.uv_layers[0].name].data.foreach_get("vector", uv)
    uv = uv.reshape(-1, 2)
    faces = [tuple(p.vertices) for p in me.polygons]
    uvs = [tuple(map(tuple, uv[p.loop_start:p.loop_start + p.loop_total]))
           for p in me.polygons]
    mat = [p.material_index for p in me.polygons]
    sel = np.array([p.select for p in me.polygons])
    return co.reshape(-1, 3), faces, uvs, mat, sel


def polymesh(obj):
    from subdivision_schemes.operators.mesh_io import mesh_to_polymesh   # the repository copy
    return mesh_to_polymesh(obj.data)


def run_edit(obj, **props):
    """Enter edit mode with the object active, run the operator, back to object mode."""
    bpy.context.view_layer.update()      # bases for newly linked objects
    for other in bpy.context.view_layer.objects:
        other.select_set(other is obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        result = getattr(bpy.ops.mesh, OP)(**props)
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')
    return result


def face_key(positions, face, digits=4):
    """A face as rounded float32 positions, rotated to start at its smallest corner."""
    rounded = np.round(np.asarray(positions, np.float32).astype(np.float64), digits) + 0.0
    pts = [tuple(rounded[v].tolist()) for v in face]
    k = pts.index(min(pts))
    return tuple(pts[k:] + pts[:k])


def components(faces, ids):
    """The faces ``ids`` split into edge-connected components."""
    owner = {}
    for i in ids:
        f = faces[i]
        for a, b in zip(f, f[1:] + f[:1]):
            owner.setdefault((min(a, b), max(a, b)), []).append(i)
    parent = {i: i for i in ids}

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for group in owner.values():
        for j in group[1:]:
            parent[find(j)] = find(group[0])
    out = {}
    for i in ids:
        out.setdefault(find(i), []).append(i)
    return list(out.values())


def pinned_regions(pm, mask):
    """The region as its own meshes (one per edge-connected component), every
    vertex that another face also uses pinned with vertex crease 1: what the
    operator is specified to compute, rebuilt here independently."""
    faces = pm.faces()
    materials = pm.face_attributes["material_index"]
    subs = []
    for part in components(faces, np.flatnonzero(mask)):
        others = {v for i in range(len(faces)) if i not in set(part) for v in faces[i]}
        used = sorted({v for i in part for v in faces[i]})
        index = {v: k for k, v in enumerate(used)}
        sub = schemes.PolyMesh.from_faces(
            pm.positions[used], [[index[v] for v in faces[i]] for i in part],
            face_attributes={"material_index": materials[part]})
        sub.vertex_creases = np.array([1.0 if v in others else 0.0 for v in used])
        subs.append(sub)
    return subs


def edge_faces(faces):
    count = {}
    for i, f in enumerate(faces):
        for a, b in zip(f, f[1:] + f[:1]):
            count.setdefault((min(a, b), max(a, b)), []).append(i)
    assert max(map(len, count.values())) <= 2       # manifold: no fins
    return count


def boundary_edge_count(faces, among=None):
    """Edges with one face (that face in ``among``, when given)."""
    return sum(1 for fs in edge_faces(faces).values()
               if len(fs) == 1 and (among is None or among[fs[0]]))


def grid_mask(obj):
    """An interior 3 x 3 block of the 7 x 7 grid plus one face touching it at a corner."""
    centers = np.array([p.center[:] for p in obj.data.polygons])
    block = (np.abs(centers[:, 0] + 0.1) < 0.45) & (np.abs(centers[:, 1]) < 0.3)
    corner = (np.abs(centers[:, 0] - 0.571) < 0.05) & (np.abs(centers[:, 1] - 0.571) < 0.05)
    assert block.sum() == 9 and corner.sum() == 1
    return block | corner


MASKS = {
    "grid": grid_mask,
    "cube": lambda obj: np.array([True, True, False, False, True, False]),
    "suzanne": lambda obj: np.array([p.center.z > 0.1 and p.center.x > 0
                                     for p in obj.data.polygons]),
}


# -------------------------------------------------------------------- tests
def test_registered_with_menu_and_redo(installed_extension, empty_scene):
    op = getattr(bpy.types, "MESH_OT_subdivision_schemes_subdivide_selected", None)
    assert op is not None
    assert {"REGISTER", "UNDO"} <= set(op.bl_options)
    props = getattr(bpy.ops.mesh, OP).get_rna_type().properties
    for name in ("scheme", "levels", "use_creases", "use_limit_surface", "boundary"):
        assert name in props
    assert [i.identifier for i in props["scheme"].enum_items] == ALL_SCHEMES
    # poll: object mode refuses, edit mode without selected faces refuses
    add_object("cube")
    assert not getattr(bpy.ops.mesh, OP).poll()
    select_faces(bpy.context.object, np.zeros(6, bool))
    bpy.ops.object.mode_set(mode='EDIT')
    assert not getattr(bpy.ops.mesh, OP).poll()
    bpy.ops.mesh.select_all(action='SELECT')
    assert getattr(bpy.ops.mesh, OP).poll()
    bpy.ops.object.mode_set(mode='OBJECT')


@pytest.mark.parametrize("kind", ["grid", "cube", "suzanne"])
@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("levels", [1, 2])
def test_region_is_subdivided_and_the_rest_untouched(installed_extension, empty_scene,
                                                     kind, scheme, levels):
    obj = add_object(kind)
    mask = MASKS[kind](obj)
    assert 0 < mask.sum() < len(mask)
    select_faces(obj, mask)
    before = polymesh(obj)
    co0, faces0, uvs0, mat0, _ = read(obj)
    rest_vertices = {v for i in np.flatnonzero(~mask) for v in faces0[i]}

    assert run_edit(obj, scheme=scheme, levels=levels) == {'FINISHED'}
    assert obj.mode == 'OBJECT'
    me = obj.data
    assert me.validate() is False
    co1, faces1, uvs1, mat1, sel1 = read(obj)

    # the region equals the core's pinned-border subdivision of the region alone
    expected = [schemes.subdivide(sub, scheme, levels) for sub in pinned_regions(before, mask)]
    n_expected = sum(e.n_faces for e in expected)
    assert sel1.sum() == n_expected
    got = sorted((face_key(co1, faces1[i]), mat1[i]) for i in np.flatnonzero(sel1))
    want = sorted((face_key(e.positions, f), int(m)) for e in expected
                  for f, m in zip(e.faces(), e.face_attributes["material_index"]))
    assert got == want

    # unselected faces: same count, same corners (in order), same positions/UVs/materials
    rest_old = [i for i in range(len(faces0)) if not mask[i]]
    rest_new = [i for i in range(len(faces1)) if not sel1[i]]
    assert len(rest_old) == len(rest_new) == len(faces1) - n_expected
    old_positions = {v: tuple(co0[v]) for v in rest_vertices}
    for i, j in zip(rest_old, rest_new):
        assert mat1[j] == mat0[i]
        old = [tuple(co0[v]) for v in faces0[i]]
        new = [tuple(co1[v]) for v in faces1[j]]
        kept = [k for k, p in enumerate(new) if p in old]
        assert [new[k] for k in kept] == old            # original corners, in order
        assert [uvs1[j][k] for k in kept] == list(uvs0[i])
        if len(new) == len(old):
            assert uvs1[j] == uvs0[i]
        else:   # inserted corners: UVs interpolated on the neighbour's own edge
            for k in range(len(new)):
                if k in kept:
                    continue
                a = max(x for x in kept if x < k) if any(x < k for x in kept) else kept[-1]
                b = min(x for x in kept if x > k) if any(x > k for x in kept) else kept[0]
                pa, pb, pk = (np.array(new[x]) for x in (a, b, k))
                t = np.dot(pk - pa, pb - pa) / np.dot(pb - pa, pb - pa)
                uv = (1 - t) * np.array(uvs1[j][a]) + t * np.array(uvs1[j][b])
                assert np.allclose(uvs1[j][k], uv, atol=1e-5)
                # the inserted point lies on the old straight edge (no crack)
                assert np.linalg.norm(pa + t * (pb - pa) - pk) < 1e-5
    assert all(p in set(map(tuple, co1)) for p in old_positions.values())

    # watertight: no edge with more than two faces; the unselected faces have
    # exactly their old open edges; the new faces only along the mesh's own
    # open boundary (a crack would add boundary edges on both sides)
    assert boundary_edge_count(faces1, ~sel1) == boundary_edge_count(faces0, ~mask)
    shared = sum(1 for fs in edge_faces(faces1).values()
                 if len(fs) == 2 and sel1[fs[0]] != sel1[fs[1]])
    region_open = sum(boundary_edge_count(e.faces()) for e in expected)
    assert shared > 0
    assert boundary_edge_count(faces1, sel1) == region_open - shared
    if kind != "suzanne":    # the grid's block and the cube's faces are inside
        assert boundary_edge_count(faces1) == boundary_edge_count(faces0)


@pytest.mark.parametrize("scheme", ALL_SCHEMES)
def test_every_scheme_closes_the_seam(installed_extension, empty_scene, scheme):
    obj = add_object("suzanne")
    mask = MASKS["suzanne"](obj)
    select_faces(obj, mask)
    _co0, faces0, _uvs0, _mat0, _ = read(obj)
    assert run_edit(obj, scheme=scheme, levels=2) == {'FINISHED'}
    _co1, faces1, _uvs1, _mat1, sel1 = read(obj)
    assert obj.data.validate() is False
    assert boundary_edge_count(faces1, ~sel1) == boundary_edge_count(faces0, ~mask)
    assert (~sel1).sum() == (~mask).sum()


@pytest.mark.parametrize("scheme", SCHEMES + ["sqrt3", "kobbelt", "mid_edge"])
def test_all_selected_on_a_closed_mesh_equals_object_mode(installed_extension,
                                                          empty_scene, scheme):
    obj = add_object("cube")
    me = obj.data
    creases = np.zeros(len(me.edges), np.float32)
    creases[:3] = (0.4, 1.0, 0.7)
    me.attributes.new("crease_edge", "FLOAT", "EDGE").data.foreach_set("value", creases)
    other = obj.copy()
    other.data = me.copy()
    bpy.context.scene.collection.objects.link(other)

    select_faces(obj, np.ones(len(me.polygons), bool))
    assert run_edit(obj, scheme=scheme, levels=2) == {'FINISHED'}
    for o in bpy.context.view_layer.objects:
        o.select_set(o is other)
    bpy.context.view_layer.objects.active = other
    assert bpy.ops.object.subdivision_schemes_subdivide(scheme=scheme, levels=2) == {'FINISHED'}

    co1, faces1, _, _, sel1 = read(obj)
    co2, faces2, _, _, _ = read(other)
    assert sel1.all()
    assert faces1 == faces2
    assert np.allclose(co1, co2, atol=1e-6)
    c1, c2 = (np.empty(len(o.data.edges), np.float32) for o in (obj, other))
    e1, e2 = (np.empty(len(o.data.edges) * 2, np.int32) for o in (obj, other))
    for o, c, e in ((obj, c1, e1), (other, c2, e2)):
        o.data.attributes["crease_edge"].data.foreach_get("value", c)
        o.data.edges.foreach_get("vertices", e)
    k1 = {tuple(sorted(p)): v for p, v in zip(e1.reshape(-1, 2).tolist(), c1)}
    k2 = {tuple(sorted(p)): v for p, v in zip(e2.reshape(-1, 2).tolist(), c2)}
    assert k1 == k2


def test_creases_are_carried_and_pins_not_written(installed_extension, empty_scene):
    obj = add_object("grid")
    me = obj.data
    mask = grid_mask(obj)
    creases = np.full(len(me.edges), 0.5, np.float32)
    me.attributes.new("crease_edge", "FLOAT", "EDGE").data.foreach_set("value", creases)
    select_faces(obj, mask)
    assert run_edit(obj, scheme="catmull_clark", levels=1) == {'FINISHED'}
    vc = obj.data.attributes.get("crease_vert")
    if vc is not None:    # the border pins are not left behind as vertex creases
        values = np.empty(len(obj.data.vertices), np.float32)
        vc.data.foreach_get("value", values)
        assert not values.any()
    values = np.empty(len(obj.data.edges), np.float32)
    obj.data.attributes["crease_edge"].data.foreach_get("value", values)
    # 0.5 -> sharpness 2.5 -> 1.5 after one level -> crease sqrt(0.15); the rest keeps 0.5
    assert np.isclose(values, 0.5).sum() > 0
    assert np.isclose(values, np.sqrt(0.15), atol=1e-6).sum() > 0


def test_non_manifold_selection_is_refused_and_the_mesh_kept(installed_extension,
                                                             empty_scene):
    obj = add_object("grid")
    me = obj.data
    # a fin: a third face on an interior edge of the selection
    e = next(e for e in me.edges if abs(e.vertices[0] - e.vertices[1]) == 1
             and 10 < e.vertices[0] < 30)
    a, b = e.vertices
    n = len(me.vertices)
    me.vertices.add(1)
    me.vertices[n].co = (me.vertices[a].co + me.vertices[b].co) / 2 + type(me.vertices[a].co)((0, 0, 1))
    me.loops.add(3)
    me.polygons.add(1)
    for k, v in enumerate((a, b, n)):
        me.loops[len(me.loops) - 3 + k].vertex_index = v
    me.polygons[-1].loop_start = len(me.loops) - 3
    me.update(calc_edges=True)
    mask = np.zeros(len(me.polygons), bool)
    for p in me.polygons:
        if a in p.vertices and b in p.vertices:
            mask[p.index] = True
    assert mask.sum() == 3
    select_faces(obj, mask)
    before = read(obj)
    with pytest.raises(RuntimeError, match=r"Grid: the selected faces: edge .* has 3 "
                                           r"faces; non-manifold"):
        run_edit(obj, scheme="catmull_clark", levels=1)
    after = read(obj)
    assert np.array_equal(before[0], after[0])
    assert before[1:4] == after[1:4]
    assert np.array_equal(before[4], after[4])


def test_over_the_face_budget_is_refused(installed_extension, empty_scene):
    obj = add_object("suzanne")
    select_faces(obj, np.ones(len(obj.data.polygons), bool))
    before = read(obj)
    budget = schemes.get_face_budget()
    # the installed add-on has its own copy of schemes
    import importlib
    core = importlib.import_module(installed_extension + ".schemes")
    old = core.get_face_budget()
    core.set_face_budget(1000)
    try:
        with pytest.raises(RuntimeError, match="over the budget of 1,000"):
            run_edit(obj, scheme="catmull_clark", levels=3)
    finally:
        core.set_face_budget(old)
    assert schemes.get_face_budget() == budget
    after = read(obj)
    assert np.array_equal(before[0], after[0]) and before[1] == after[1]


def test_multi_object_edit_mode(installed_extension, empty_scene):
    a = add_object("cube")
    select_faces(a, np.array([True] + [False] * 5))
    b = add_object("cube")
    b.location.x = 3
    select_faces(b, np.array([False] * 5 + [True]))
    c = add_object("cube")          # in edit mode too, but nothing selected
    c.location.x = 6
    select_faces(c, np.zeros(6, bool))
    for o in (a, b, c):
        o.select_set(True)
    bpy.context.view_layer.objects.active = a
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        assert getattr(bpy.ops.mesh, OP)(scheme="catmull_clark", levels=1) == {'FINISHED'}
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')
    assert len(a.data.polygons) == 5 + 4
    assert len(b.data.polygons) == 5 + 4
    assert len(c.data.polygons) == 6


def test_edit_mode_stays_and_new_faces_are_selected(installed_extension, empty_scene):
    obj = add_object("grid")
    mask = grid_mask(obj)
    select_faces(obj, mask)
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        assert getattr(bpy.ops.mesh, OP)(scheme="loop", levels=1) == {'FINISHED'}
        assert obj.mode == 'EDIT'
        bm = bmesh.from_edit_mesh(obj.data)
        selected = [f for f in bm.faces if f.select]
        assert len(selected) == 4 * 2 * int(mask.sum())
        assert all(len(f.verts) == 3 for f in selected)
        assert not any(v.select for f in bm.faces if not f.select for v in f.verts
                       if not any(g.select for g in v.link_faces))
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')
    assert len(bpy.data.meshes) == 1      # the temporary meshes are gone



def test_vertex_groups_survive_and_follow_the_region(installed_extension, empty_scene):
    """Vertex groups are kept on the whole mesh: untouched vertices keep their
    weights and membership; region vertices carry them like the core does."""
    obj = add_object("grid")
    me = obj.data
    group = obj.vertex_groups.new(name="Weights")
    obj.vertex_groups.new(name="Unused")
    group.add(list(range(0, len(me.vertices), 2)), 0.5, 'REPLACE')
    old_positions = np.array([v.co[:] for v in me.vertices])
    old_weights = np.where(np.arange(len(me.vertices)) % 2 == 0, 0.5, np.nan)
    mask = grid_mask(obj)
    select_faces(obj, mask)
    assert run_edit(obj, scheme="catmull_clark", levels=1) == {'FINISHED'}
    assert [g.name for g in obj.vertex_groups] == ["Weights", "Unused"]
    from subdivision_schemes.operators.mesh_io import mesh_to_polymesh, read_vertex_groups
    weights = read_vertex_groups(obj)["Weights"]
    assert np.isnan(read_vertex_groups(obj)["Unused"]).all()
    # vertices that stayed where they were (outside the region and on its
    # pinned border) keep weight and membership exactly
    new_positions = mesh_to_polymesh(me).positions
    kept = 0
    for old, position in enumerate(old_positions):
        same = np.flatnonzero((new_positions == position.astype(np.float32)).all(axis=1))
        if len(same):
            kept += 1
            assert np.array_equal(weights[same[0]], old_weights[old], equal_nan=True)
    assert kept > len(old_positions) // 2
    assert len(weights) == len(new_positions) > len(old_positions)
    new_members = ~np.isnan(weights)
    assert new_members.sum() > np.sum(~np.isnan(old_weights))   # the region carries them
