# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender Mesh / BMesh <-> PolyMesh transfer (operators/mesh_io.py)."""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
import bmesh  # noqa: E402

from subdivision_schemes.schemes.core.errors import GeometryError, TopologyError  # noqa: E402
from subdivision_schemes.schemes.core.mesh import PolyMesh  # noqa: E402
from subdivision_schemes.operators import mesh_io  # noqa: E402
from blender_reference import ATTRIBUTE_PROPS, read_attribute  # noqa: E402
mesh_to_polymesh = mesh_io.mesh_to_polymesh
bmesh_to_polymesh = mesh_io.bmesh_to_polymesh
polymesh_to_mesh = mesh_io.polymesh_to_mesh

pytestmark = pytest.mark.blender


# ------------------------------------------------------------------ helpers
@pytest.fixture
def scene():
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    return bpy.context.scene


read_attr = read_attribute


def snapshot(me):
    """Every attribute Blender has (internal ones included) plus the face offsets."""
    snap = {}
    for attr in me.attributes:
        if attr.data_type in ATTRIBUTE_PROPS:
            snap[attr.name] = (attr.data_type, attr.domain, read_attr(me, attr.name))
        else:
            snap[attr.name] = (attr.data_type, attr.domain, None)
    starts = np.empty(len(me.polygons), np.int32)
    me.polygons.foreach_get("loop_start", starts)
    snap["<loop_start>"] = ("", "", starts)
    snap["<uv_layers>"] = ("", "", tuple(me.uv_layers.keys()))
    return snap


def assert_snapshots_equal(a, b):
    assert a.keys() == b.keys()
    for name in a:
        ta, da, va = a[name]
        tb, db, vb = b[name]
        assert (ta, da) == (tb, db), name
        if isinstance(va, np.ndarray):
            np.testing.assert_array_equal(va, vb, err_msg=name)
        else:
            assert va == vb, name


def edge_set(me):
    return {frozenset(e.vertices) for e in me.edges}


def edge_value_map(me, name):
    """{frozenset(v0, v1): value} for an EDGE attribute."""
    values = read_attr(me, name) if me.attributes.get(name) else np.zeros(len(me.edges))
    return {frozenset(e.vertices): values[i].item() for i, e in enumerate(me.edges)}


def assert_valid(me):
    before = snapshot(me)
    assert me.validate(verbose=True) is False, "validate() had something to fix"
    assert_snapshots_equal(before, snapshot(me))


def assert_polymesh_equal(a, b, edges_in_order=True):
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.face_offsets, b.face_offsets)
    np.testing.assert_array_equal(a.corner_verts, b.corner_verts)
    if edges_in_order:
        np.testing.assert_array_equal(a.edges, b.edges)
        np.testing.assert_array_equal(a.corner_edges, b.corner_edges)
        np.testing.assert_array_equal(a.edge_creases, b.edge_creases)
    else:
        assert {frozenset(e) for e in a.edges.tolist()} == {frozenset(e) for e in b.edges.tolist()}
        assert a.edge_crease_dict() == b.edge_crease_dict()
        np.testing.assert_array_equal(np.sort(a.edges[a.corner_edges], axis=1),
                                      np.sort(b.edges[b.corner_edges], axis=1))
    np.testing.assert_array_equal(a.vertex_creases, b.vertex_creases)
    for field in ("uv_maps", "point_attributes", "corner_attributes", "face_attributes"):
        da, db = getattr(a, field), getattr(b, field)
        if field == "uv_maps":
            assert list(da) == list(db)       # the order decides the active map
        assert sorted(da) == sorted(db), field
        for k in da:
            assert da[k].dtype == db[k].dtype, (field, k)
            np.testing.assert_array_equal(da[k], db[k], err_msg=f"{field}[{k}]")
    assert sorted(a.edge_attributes) == sorted(b.edge_attributes)
    for k in a.edge_attributes:
        if edges_in_order:
            np.testing.assert_array_equal(a.edge_attributes[k], b.edge_attributes[k])


def assert_same_mesh(src, dst):
    """``dst`` holds the same geometry and attributes as ``src`` (Blender side)."""
    assert len(dst.vertices) == len(src.vertices)
    assert len(dst.polygons) == len(src.polygons)
    assert len(dst.loops) == len(src.loops)
    np.testing.assert_array_equal(read_attr(dst, "position"), read_attr(src, "position"))
    assert [tuple(p.vertices) for p in dst.polygons] == [tuple(p.vertices) for p in src.polygons]
    assert edge_set(dst) == edge_set(src)
    for name in ("crease_edge", "sharp_edge"):
        assert edge_value_map(dst, name) == edge_value_map(src, name), name
    assert ({frozenset(e.vertices): e.use_seam for e in dst.edges}
            == {frozenset(e.vertices): e.use_seam for e in src.edges})
    assert list(dst.uv_layers.keys()) == list(src.uv_layers.keys())
    for layer in src.uv_layers:
        np.testing.assert_array_equal(read_attr(dst, layer.name), read_attr(src, layer.name))
    skip = {"position", "crease_edge", "sharp_edge", "uv_seam", *src.uv_layers.keys()}
    for attr in src.attributes:
        if attr.name.startswith(".") or attr.name in skip:
            continue
        got = dst.attributes.get(attr.name)
        if attr.name in ("crease_vert", "material_index", "sharp_face") and got is None:
            assert not read_attr(src, attr.name).any(), attr.name   # default value
            continue
        assert got is not None, attr.name
        assert (got.data_type, got.domain) == (attr.data_type, attr.domain), attr.name
        if attr.domain == "EDGE":   # compare by vertex pair: the edge order may differ
            want, got = edge_rows(src, attr.name), edge_rows(dst, attr.name)
            assert want == got, attr.name
            continue
        np.testing.assert_array_equal(read_attr(dst, attr.name), read_attr(src, attr.name),
                                      err_msg=attr.name)


def edge_rows(me, name):
    values = read_attr(me, name).tolist()
    return {frozenset(e.vertices): values[i] for i, e in enumerate(me.edges)}


def round_trip(me, **kwargs):
    before = snapshot(me)
    pm = mesh_to_polymesh(me)
    assert_snapshots_equal(before, snapshot(me))
    out = polymesh_to_mesh(pm, **kwargs)
    assert_valid(out)
    assert_same_mesh(me, out)
    assert pm.faces() == [tuple(p.vertices) for p in out.polygons]
    np.testing.assert_array_equal(pm.positions.astype(np.float32), read_attr(out, "position"))
    assert_polymesh_equal(pm, mesh_to_polymesh(out))
    return pm, out


# Triangles, quads and a pentagon, with some z relief so nothing is planar.
HAND_VERTS = [(0, 0, 0), (1, 0, 0.1), (2, 0, 0), (3, 0, 0.2),
              (0, 1, 0.3), (1, 0.9, 0), (2, 1, 0.1), (3, 1, 0),
              (0, 2, 0.4), (2, 2, 0.125)]
HAND_FACES = [(0, 1, 5, 4), (1, 2, 5), (2, 6, 5), (2, 3, 7, 6), (4, 5, 6, 9, 8)]


def hand_mesh(name="hand"):
    """A mesh with triangles, quads, a pentagon and one of every carried attribute."""
    me = bpy.data.meshes.new(name)
    me.from_pydata(HAND_VERTS, [], HAND_FACES)
    me.update()
    ne, nv, nf, nc = len(me.edges), len(me.vertices), len(me.polygons), len(me.loops)
    rng = np.random.default_rng(7)

    ec = np.zeros(ne, np.float32)
    ec[[0, 3, 5]] = [1.0, 0.25, 0.5]
    me.edge_creases_ensure().data.foreach_set("value", ec)
    vc = np.zeros(nv, np.float32)
    vc[[2, 8]] = [0.75, 1.0]
    me.vertex_creases_ensure().data.foreach_set("value", vc)

    for uv_name, offset in (("UVMap", 0.0), ("Second", 10.0)):
        me.uv_layers.new(name=uv_name)
        me.attributes[uv_name].data.foreach_set(
            "vector", (rng.random(nc * 2) + offset).astype(np.float32))

    def ensure(name, data_type, domain):
        attr = me.attributes.get(name)   # from_pydata may have made it (sharp_face)
        return attr if attr is not None else me.attributes.new(name, data_type, domain)

    ensure("material_index", "INT", "FACE").data.foreach_set(
        "value", np.array([0, 1, 2, 1, 3], np.int32))
    ensure("sharp_face", "BOOLEAN", "FACE").data.foreach_set(
        "value", np.array([True, False, True, False, False]))
    me.edges[1].use_seam = True
    me.edges[4].use_seam = True
    me.edges[2].use_edge_sharp = True

    def add(name, data_type, domain, values):
        assert me.attributes.get(name) is None, name
        prop = ATTRIBUTE_PROPS[data_type][0]
        me.attributes.new(name, data_type, domain).data.foreach_set(prop, values)

    add("weight", "FLOAT", "POINT", rng.random(nv).astype(np.float32))
    add("group", "INT", "FACE", np.array([5, -3, 7, 100000, 0], np.int32))
    add("tangent", "FLOAT_VECTOR", "CORNER", rng.random(nc * 3).astype(np.float32))
    add("tint", "FLOAT_COLOR", "POINT", rng.random(nv * 4).astype(np.float32))
    add("flag", "BOOLEAN", "EDGE", (np.arange(ne) % 3 == 0))
    add("level", "INT8", "FACE", np.array([-5, 0, 3, 127, -128], np.int8))
    add("uv_like", "FLOAT2", "POINT", rng.random(nv * 2).astype(np.float32))
    add("pair", "INT32_2D", "EDGE", np.arange(ne * 2, dtype=np.int32))
    add("corner_w", "FLOAT", "CORNER", rng.random(nc).astype(np.float32))
    add("face_w", "FLOAT", "FACE", rng.random(nf).astype(np.float32))
    return me


def grid_polymesh(n):
    """(n-1)^2 quads on an n x n grid of vertices."""
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    v0 = (i * n + j).ravel()
    quads = np.stack([v0, v0 + 1, v0 + n + 1, v0 + n], axis=1)
    x, y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n), indexing="ij")
    positions = np.stack([y.ravel(), x.ravel(), np.zeros(n * n)], axis=1)
    return PolyMesh(positions, np.arange(len(quads) + 1) * 4, quads.ravel())


# -------------------------------------------------------------------- tests
def test_cube_round_trip(scene):
    bpy.ops.mesh.primitive_cube_add()
    me = bpy.context.object.data
    pm, out = round_trip(me)
    assert (pm.n_vertices, pm.n_edges, pm.n_faces) == (8, 12, 6)
    assert list(pm.uv_maps) == ["UVMap"]
    assert pm.face_attributes["sharp_face"].all()          # the cube is flat shaded
    assert out.attributes["sharp_face"].data_type == "BOOLEAN"
    assert out.attributes["sharp_face"].domain == "FACE"


def test_suzanne_round_trip(scene):
    bpy.ops.mesh.primitive_monkey_add()
    me = bpy.context.object.data
    pm, _ = round_trip(me)
    sizes = set(np.diff(pm.face_offsets).tolist())
    assert sizes == {3, 4}
    assert (pm.n_vertices, pm.n_faces) == (507, 500)


def test_hand_mesh_round_trip_keeps_everything(scene):
    me = hand_mesh()
    pm, out = round_trip(me)
    assert sorted(set(np.diff(pm.face_offsets).tolist())) == [3, 4, 5]
    assert pm.faces() == HAND_FACES
    assert pm.edge_creases.dtype == np.float64 and pm.positions.dtype == np.float64
    assert pm.corner_verts.dtype == np.int64 and pm.edges.dtype == np.int64
    assert sorted(pm.edge_crease_dict().values()) == [0.25, 0.5, 1.0]
    assert pm.vertex_creases[2] == 0.75 and pm.vertex_creases[8] == 1.0
    assert list(pm.uv_maps) == ["UVMap", "Second"]
    assert pm.uv_maps["Second"].min() >= 10 > pm.uv_maps["UVMap"].max()
    assert pm.face_attributes["material_index"].tolist() == [0, 1, 2, 1, 3]
    assert pm.face_attributes["sharp_face"].tolist() == [True, False, True, False, False]
    assert pm.edge_attributes["uv_seam"].sum() == 2
    assert pm.edge_attributes["sharp_edge"].sum() == 1
    assert pm.face_attributes["group"].tolist() == [5, -3, 7, 100000, 0]
    assert pm.face_attributes["level"].dtype == np.int8
    assert pm.point_attributes["weight"].shape == (10,)
    assert pm.point_attributes["tint"].shape == (10, 4)
    assert pm.point_attributes["uv_like"].shape == (10, 2)
    assert pm.corner_attributes["tangent"].shape == (pm.n_corners, 3)
    assert pm.edge_attributes["pair"].shape == (pm.n_edges, 2)
    assert pm.edge_attributes["flag"].dtype == np.bool_
    types = {a.name: (a.data_type, a.domain) for a in out.attributes}
    assert types["crease_edge"] == ("FLOAT", "EDGE")
    assert types["crease_vert"] == ("FLOAT", "POINT")
    assert types["material_index"] == ("INT", "FACE")
    assert types["sharp_edge"] == ("BOOLEAN", "EDGE")
    assert types["weight"] == ("FLOAT", "POINT")
    assert types["group"] == ("INT", "FACE")
    assert types["level"] == ("INT8", "FACE")
    assert types["tint"] == ("FLOAT_COLOR", "POINT")
    assert types["pair"] == ("INT32_2D", "EDGE")
    assert types["Second"] == ("FLOAT2", "CORNER")
    assert sum(e.use_seam for e in out.edges) == 2


def test_calc_edges_path_gives_the_same_mesh(scene):
    me = hand_mesh()
    pm = mesh_to_polymesh(me)
    # Reverse the edge order so Blender's own order certainly differs.
    order = np.arange(pm.n_edges)[::-1]
    inverse = np.argsort(order)
    shuffled = PolyMesh(pm.positions, pm.face_offsets, pm.corner_verts,
                        edges=pm.edges[order], corner_edges=inverse[pm.corner_edges],
                        edge_creases=pm.edge_creases[order],
                        vertex_creases=pm.vertex_creases, uv_maps=pm.uv_maps,
                        point_attributes=pm.point_attributes,
                        corner_attributes=pm.corner_attributes,
                        face_attributes=pm.face_attributes,
                        edge_attributes={k: v[order] for k, v in pm.edge_attributes.items()})
    for calc_edges in (False, True):
        out = polymesh_to_mesh(shuffled, calc_edges=calc_edges)
        assert_valid(out)
        assert_same_mesh(me, out)
        assert edge_value_map(out, "flag") == edge_value_map(me, "flag")


def test_mesh_to_polymesh_leaves_the_mesh_unchanged(scene):
    me = hand_mesh()
    me.edges.add(1)                    # a loose edge and a loose vertex
    me.vertices.add(1)
    me.vertices[-1].co = (5, 5, 5)
    me.edges[-1].vertices = (3, 10)
    me.update()
    before = snapshot(me)
    counts = (len(me.vertices), len(me.edges), len(me.polygons), len(me.loops))
    pm = mesh_to_polymesh(me)
    mesh_to_polymesh(me, uv=False, attributes=False)
    assert_snapshots_equal(before, snapshot(me))
    assert counts == (len(me.vertices), len(me.edges), len(me.polygons), len(me.loops))
    # The loose edge is dropped (with its creases and attributes); the loose vertex stays.
    assert pm.n_edges == len(me.edges) - 1
    assert frozenset((3, 10)) not in {frozenset(e) for e in pm.edges.tolist()}
    assert pm.n_vertices == len(me.vertices)
    assert len(pm.edge_attributes["flag"]) == pm.n_edges
    out = polymesh_to_mesh(pm)
    assert_valid(out)
    assert edge_set(out) == edge_set(me) - {frozenset((3, 10))}


def test_uv_and_attribute_switches(scene):
    pm = mesh_to_polymesh(hand_mesh(), uv=False, attributes=False)
    assert pm.uv_maps == {} and pm.point_attributes == {} and pm.corner_attributes == {}
    assert set(pm.face_attributes) == {"material_index", "sharp_face"}
    assert set(pm.edge_attributes) == {"sharp_edge", "uv_seam"}
    assert pm.edge_creases.any() and pm.vertex_creases.any()


def test_defaults_when_attributes_are_absent(scene):
    me = bpy.data.meshes.new("plain")
    me.from_pydata(HAND_VERTS, [], HAND_FACES)
    if me.attributes.get("sharp_face") is not None:    # from_pydata makes it, all True
        me.attributes.remove(me.attributes["sharp_face"])
    assert {a.name for a in me.attributes if not a.name.startswith(".")} == {"position"}
    pm = mesh_to_polymesh(me)
    assert not pm.edge_creases.any() and not pm.vertex_creases.any()
    assert pm.face_attributes["material_index"].tolist() == [0] * 5
    assert pm.face_attributes["sharp_face"].dtype == np.bool_
    assert not pm.face_attributes["sharp_face"].any()
    out = polymesh_to_mesh(pm)
    assert_valid(out)
    # Nothing non-default to write: no crease, material or sharpness attributes.
    names = {a.name for a in out.attributes if not a.name.startswith(".")}
    assert names == {"position"}


def test_write_into_existing_mesh_replaces_everything(scene):
    target = hand_mesh("target")
    target.materials.append(bpy.data.materials.new("Keep"))
    bpy.ops.mesh.primitive_cube_add()
    cube = bpy.context.object.data
    pm = mesh_to_polymesh(cube)
    out = polymesh_to_mesh(pm, target)
    assert out is target
    assert_valid(out)
    assert_same_mesh(cube, out)
    assert out.attributes.get("weight") is None and out.attributes.get("crease_edge") is None
    assert list(out.uv_layers.keys()) == ["UVMap"]
    assert [m.name for m in out.materials] == ["Keep"]


def test_empty_mesh(scene):
    me = bpy.data.meshes.new("empty")
    pm = mesh_to_polymesh(me)
    assert (pm.n_vertices, pm.n_edges, pm.n_faces) == (0, 0, 0)
    out = polymesh_to_mesh(pm)
    assert len(out.vertices) == 0 and len(out.polygons) == 0
    assert_valid(out)


def test_polymesh_to_mesh_refuses_bad_data_before_touching_the_mesh(scene):
    target = hand_mesh("target")
    before = snapshot(target)
    pm = grid_polymesh(3)
    bad = PolyMesh(pm.positions, pm.face_offsets, pm.corner_verts, edges=pm.edges,
                   corner_edges=np.roll(pm.corner_edges, 1), validate=False)
    with pytest.raises(TopologyError, match="corner"):
        polymesh_to_mesh(bad, target)
    odd = pm.copy()
    odd.point_attributes["odd"] = np.zeros((pm.n_vertices, 5))
    with pytest.raises(GeometryError, match="odd"):
        polymesh_to_mesh(odd, target)
    clash = pm.copy()
    clash.point_attributes["crease_vert"] = np.zeros(pm.n_vertices)
    with pytest.raises(GeometryError, match="crease_vert"):
        polymesh_to_mesh(clash, target)
    assert_snapshots_equal(before, snapshot(target))


def test_attribute_types_inferred_from_dtype_and_shape(scene):
    pm = grid_polymesh(4)
    nv, nf, nc, ne = pm.n_vertices, pm.n_faces, pm.n_corners, pm.n_edges
    pm.point_attributes.update(f=np.linspace(0, 1, nv), f2=np.ones((nv, 2)),
                               f3=np.ones((nv, 3)), f4=np.ones((nv, 4)),
                               i=np.arange(nv), b=np.arange(nv) % 2 == 0,
                               i8=np.arange(nv, dtype=np.int8), i2=np.ones((nv, 2), int),
                               col=np.ones((nv, 1)))
    pm.corner_attributes["c"] = np.arange(nc, dtype=np.int32)
    pm.face_attributes["fa"] = np.arange(nf, dtype=np.float32)
    pm.edge_attributes["ea"] = np.arange(ne) % 2 == 1
    out = polymesh_to_mesh(pm)
    assert_valid(out)
    types = {a.name: (a.data_type, a.domain) for a in out.attributes}
    assert types["f"] == ("FLOAT", "POINT")
    assert types["f2"] == ("FLOAT2", "POINT")
    assert types["f3"] == ("FLOAT_VECTOR", "POINT")
    assert types["f4"] == ("FLOAT_COLOR", "POINT")
    assert types["i"] == ("INT", "POINT")
    assert types["b"] == ("BOOLEAN", "POINT")
    assert types["i8"] == ("INT8", "POINT")
    assert types["i2"] == ("INT32_2D", "POINT")
    assert types["col"] == ("FLOAT", "POINT")
    assert types["c"] == ("INT", "CORNER")
    assert types["fa"] == ("FLOAT", "FACE")
    assert types["ea"] == ("BOOLEAN", "EDGE")
    back = mesh_to_polymesh(out)
    np.testing.assert_array_equal(back.point_attributes["f"],
                                  pm.point_attributes["f"].astype(np.float32))
    np.testing.assert_array_equal(back.point_attributes["i"], pm.point_attributes["i"])
    np.testing.assert_array_equal(back.edge_attributes["ea"], pm.edge_attributes["ea"])


def test_polymesh_to_mesh_writes_creases_onto_the_right_edges(scene):
    pm = PolyMesh.from_faces(HAND_VERTS, HAND_FACES,
                             edge_creases={(0, 1): 1.0, (5, 6): 0.5, (8, 9): 0.25},
                             vertex_creases={3: 0.5})
    for calc_edges in (False, True):
        out = polymesh_to_mesh(pm, calc_edges=calc_edges)
        assert_valid(out)
        creases = {k: v for k, v in edge_value_map(out, "crease_edge").items() if v}
        assert creases == {frozenset((0, 1)): 1.0, frozenset((5, 6)): 0.5,
                           frozenset((8, 9)): 0.25}
        assert read_attr(out, "crease_vert").tolist() == [0, 0, 0, 0.5] + [0] * 6


def bmesh_state(bm):
    kinds = ("float", "int", "bool", "float_vector", "float_color")   # no "bool" in 4.2
    layers = {dom: {kind: sorted(getattr(getattr(bm, dom).layers, kind).keys())
                    for kind in kinds if hasattr(getattr(bm, dom).layers, kind)}
              for dom in ("verts", "edges", "faces", "loops")}
    return (len(bm.verts), len(bm.edges), len(bm.faces), layers,
            list(bm.loops.layers.uv.keys()),
            [v.co[:] for v in bm.verts], [tuple(v.index for v in e.verts) for e in bm.edges],
            [(tuple(v.index for v in f.verts), f.select, f.smooth, f.material_index)
             for f in bm.faces],
            [(e.seam, e.smooth, e.select) for e in bm.edges])


def test_bmesh_matches_mesh(scene):
    me = hand_mesh()
    before = snapshot(me)
    bm = bmesh.new()
    bm.from_mesh(me)
    state = bmesh_state(bm)
    pm_bm = bmesh_to_polymesh(bm)
    assert bmesh_state(bm) == state
    bm.free()
    pm = mesh_to_polymesh(me)
    assert_polymesh_equal(pm, pm_bm)
    assert ".select" not in pm_bm.face_attributes
    assert_snapshots_equal(before, snapshot(me))
    assert not [m.name for m in bpy.data.meshes if m.name.startswith(".")]  # temp removed
    out = polymesh_to_mesh(pm_bm)
    assert_valid(out)
    assert_same_mesh(me, out)


def test_bmesh_with_loose_edge(scene):
    bm = bmesh.new()
    vs = [bm.verts.new(co) for co in ((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (3, 3, 3))]
    bm.faces.new(vs[:4])
    bm.edges.new((vs[2], vs[4]))
    crease = bm.edges.layers.float.new("crease_edge")
    for e in bm.edges:
        e[crease] = 0.5 if vs[4] in e.verts else 0.25
    pm = bmesh_to_polymesh(bm)
    bm.free()
    assert (pm.n_vertices, pm.n_edges, pm.n_faces) == (5, 4, 1)
    np.testing.assert_array_equal(pm.edge_creases, [0.25] * 4)


def test_bmesh_from_edit_mode_with_selection(scene):
    me = hand_mesh()
    ob = bpy.data.objects.new("hand", me)
    scene.collection.objects.link(ob)
    bpy.context.view_layer.objects.active = ob
    ob.select_set(True)
    bpy.ops.object.mode_set(mode='EDIT')
    try:
        bm = bmesh.from_edit_mesh(me)
        for i, f in enumerate(bm.faces):
            f.select_set(i in (1, 4))
        bm.faces.ensure_lookup_table()
        bm.faces[0].verts[0].co.z = 9.0
        with pytest.raises(RuntimeError, match="edit mode"):
            mesh_to_polymesh(me)
        state = bmesh_state(bm)
        pm = bmesh_to_polymesh(bm, selected=True)
        assert ".select" not in bmesh_to_polymesh(bm).face_attributes
        assert bmesh_state(bm) == state
        assert bmesh.from_edit_mesh(me) is bm and bm.is_valid
    finally:
        bpy.ops.object.mode_set(mode='OBJECT')
    assert pm.face_attributes[".select"].tolist() == [False, True, False, False, True]
    assert pm.positions[HAND_FACES[0][0], 2] == 9.0
    out = polymesh_to_mesh(pm)
    assert_valid(out)
    assert out.attributes.get(".select") is None
    pm.face_attributes.pop(".select")
    assert_polymesh_equal(mesh_to_polymesh(me), pm)


def test_one_million_quads(scene):
    pm = grid_polymesh(1001)
    assert pm.n_faces == 1_000_000
    pm.edge_creases[::7] = 1.0
    pm.face_attributes["material_index"] = np.arange(pm.n_faces) % 3
    out = polymesh_to_mesh(pm)
    assert (len(out.vertices), len(out.edges), len(out.polygons), len(out.loops)) == (
        1001 * 1001, pm.n_edges, 1_000_000, 4_000_000)
    assert out.validate(verbose=True) is False
    back = mesh_to_polymesh(out)
    np.testing.assert_array_equal(back.edges, pm.edges)
    np.testing.assert_array_equal(back.corner_edges, pm.corner_edges)
    np.testing.assert_array_equal(back.corner_verts, pm.corner_verts)
    np.testing.assert_array_equal(back.face_offsets, pm.face_offsets)
    np.testing.assert_array_equal(back.edge_creases, pm.edge_creases)
    np.testing.assert_array_equal(back.face_attributes["material_index"],
                                  pm.face_attributes["material_index"])
    bpy.data.meshes.remove(out)


# ------------------------------------------------------------ vertex groups
def grouped_object(scene, name="grouped"):
    """The hand mesh on an object with three vertex groups: partial membership,
    members of weight 0, an empty group."""
    me = hand_mesh(name)
    ob = bpy.data.objects.new(name, me)
    scene.collection.objects.link(ob)
    a = ob.vertex_groups.new(name="Arm")
    a.add([0, 1, 2], 0.25, 'REPLACE')
    a.add([3], 0.0, 'REPLACE')
    a.add([9], 1.0, 'REPLACE')
    b = ob.vertex_groups.new(name="Body.L")
    b.add([2, 3, 4, 5], 0.5, 'REPLACE')
    b.add([6], 0.125, 'REPLACE')
    ob.vertex_groups.new(name="Empty")
    return ob


def deform_weights(ob, me):
    names = [g.name for g in ob.vertex_groups]
    return {(v.index, names[g.group]): g.weight for v in me.vertices for g in v.groups}


def test_read_vertex_groups_keeps_membership(scene):
    ob = grouped_object(scene)
    groups = mesh_io.read_vertex_groups(ob)
    assert list(groups) == ["Arm", "Body.L", "Empty"]
    arm = groups["Arm"]
    assert arm.dtype == np.float64 and arm.shape == (10,)
    np.testing.assert_array_equal(arm[:4], [0.25, 0.25, 0.25, 0.0])   # 3: member, weight 0
    assert np.isnan(arm[4:9]).all() and arm[9] == 1.0
    assert np.isnan(groups["Empty"]).all()
    pm = mesh_to_polymesh(ob.data, vertex_groups=ob)
    assert mesh_io.vertex_groups_of(pm).keys() == groups.keys()
    assert [k for k in pm.point_attributes if k.startswith(mesh_io.VERTEX_GROUP_PREFIX)] == [
        mesh_io.VERTEX_GROUP_PREFIX + n for n in groups]
    assert not mesh_io.vertex_groups_of(mesh_to_polymesh(ob.data))   # only when asked


@pytest.mark.parametrize("use_operator", [True, False])
def test_write_vertex_groups_round_trip(scene, use_operator):
    ob = grouped_object(scene)
    want = deform_weights(ob, ob.data)
    groups = mesh_io.read_vertex_groups(ob)
    target = polymesh_to_mesh(mesh_to_polymesh(ob.data))
    assert target.attributes.get("Arm") is None
    mesh_io.write_vertex_groups(None, target, groups, use_operator=use_operator)
    holder = bpy.data.objects.new("holder", target)     # the names live on the mesh
    assert [g.name for g in holder.vertex_groups] == ["Arm", "Body.L", "Empty"]
    assert deform_weights(holder, target) == want
    assert not [o for o in bpy.data.objects if o.name.startswith(".subdivision")]
    assert {a.name for a in target.attributes} == {a.name for a in
                                                   polymesh_to_mesh(mesh_to_polymesh(ob.data)).attributes}
    assert_valid(target)


def test_write_vertex_groups_replaces_clamps_and_checks(scene):
    ob = grouped_object(scene)
    nv = len(ob.data.vertices)
    weights = np.full(nv, np.nan)
    weights[[0, 1, 2]] = [-0.5, 0.5, 7.0]
    mesh_io.write_vertex_groups(ob, ob.data, {"New": weights})
    assert [g.name for g in ob.vertex_groups] == ["New"]
    assert deform_weights(ob, ob.data) == {(0, "New"): 0.0, (1, "New"): 0.5, (2, "New"): 1.0}
    with pytest.raises(GeometryError, match="3 weights"):
        mesh_io.write_vertex_groups(ob, ob.data, {"Bad": np.zeros(3)})
    assert [g.name for g in ob.vertex_groups] == ["New"]     # checked before any change


def test_polymesh_to_mesh_writes_vertex_groups_only_when_asked(scene):
    ob = grouped_object(scene)
    pm = mesh_to_polymesh(ob.data, vertex_groups=ob)
    plain = polymesh_to_mesh(pm)
    assert not any(a.name.startswith(".vertex_group") for a in plain.attributes)
    assert len(bpy.data.objects.new("p", plain).vertex_groups) == 0
    grouped = polymesh_to_mesh(pm, vertex_groups=True)
    holder = bpy.data.objects.new("g", grouped)
    assert deform_weights(holder, grouped) == deform_weights(ob, ob.data)
    assert_valid(grouped)


def test_bmesh_reads_vertex_groups(scene):
    ob = grouped_object(scene)
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    pm = bmesh_to_polymesh(bm, vertex_groups=ob)
    bm.free()
    groups = mesh_io.vertex_groups_of(pm)
    want = mesh_io.read_vertex_groups(ob)
    assert list(groups) == list(want)
    for name in want:
        np.testing.assert_array_equal(groups[name], want[name])


def test_subdivided_vertex_groups_follow_blender_rules(scene):
    """Linear weights; base vertices keep membership, new ones need weight != 0."""
    from subdivision_schemes import schemes
    ob = grouped_object(scene)
    pm = mesh_to_polymesh(ob.data, vertex_groups=ob)
    out = schemes.subdivide(pm, "catmull_clark", 1)
    arm = mesh_io.vertex_groups_of(out)["Arm"]
    n = pm.n_vertices
    np.testing.assert_array_equal(arm[:n], mesh_io.vertex_groups_of(pm)["Arm"])
    e01 = pm.edge_index(np.array([[0, 1]]))[0]
    assert arm[n + e01] == 0.25                                  # midpoint of two members
    assert np.isnan(mesh_io.vertex_groups_of(out)["Empty"]).all()
    # a scheme Blender does not have: weights through its own stencils, same membership rule
    loop = mesh_io.vertex_groups_of(schemes.subdivide(pm, "loop", 1))["Arm"]
    assert np.isfinite(loop).sum() > 0 and np.isnan(loop).sum() > 0
