"""operators/batch_io.py: process ONE asset file (import, subdivide every mesh
object, export) through the installed extension.

Assets are built with bpy in a temporary folder (a cube, Suzanne with UVs, a
material and a vertex group, two objects sharing one mesh) and exported to
every input format with Blender's exporters; each is processed into several
output formats and the counts are checked against the core's prediction and
against a re-import of the output. Broken, hostile and clashing inputs must
fail cleanly: status "failed", an error naming the problem, no output and
no temporary file, the source unchanged.
"""

import hashlib
import importlib
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
pytestmark = pytest.mark.blender

CUBE_POSITIONS = [(x, y, z) for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)]
CUBE_FACES = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4),
              (1, 5, 7, 3)]
FORMATS = ("blend", "obj", "ply", "stl", "glb", "gltf")
TRIANGLE_FORMATS = ("stl", "glb", "gltf")   # these hold triangles only (as exported here)
OUTPUTS = ("blend", "obj", "glb", "stl")
JOB = {"scheme": "catmull_clark", "levels": 1}


@pytest.fixture(scope="module")
def batch_io(installed_extension):
    return importlib.import_module(f"{installed_extension}.operators.batch_io")


@pytest.fixture(scope="module")
def schemes(installed_extension):
    """The extension's own core (its PolyMesh is the one mesh_io returns)."""
    return importlib.import_module(f"{installed_extension}.schemes")


@pytest.fixture(scope="module")
def mesh_io(installed_extension):
    return importlib.import_module(f"{installed_extension}.operators.mesh_io")


def reset():
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)


def link(obj):
    bpy.context.scene.collection.objects.link(obj)
    return obj


def cube_object(name="Cube", mesh=None):
    if mesh is None:
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata(CUBE_POSITIONS, [], CUBE_FACES)
        mesh.uv_layers.new(name="UVMap")
    return link(bpy.data.objects.new(name, mesh))


def suzanne_object():
    bpy.ops.mesh.primitive_monkey_add()
    obj = bpy.context.object
    obj.name = obj.data.name = "Suzanne"
    group = obj.vertex_groups.new(name="left")
    group.add([i for i, v in enumerate(obj.data.vertices) if v.co.x > 0], 0.75, 'REPLACE')
    obj.data.materials.append(bpy.data.materials.new("Skin"))
    return obj


def export_all(folder, stem, formats=FORMATS):
    """Write the current scene as folder/stem.<format> for every format."""
    paths = {}
    for fmt in formats:
        path = folder / f"{stem}.{fmt}"
        if fmt == "blend":
            bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
        elif fmt == "obj":
            bpy.ops.wm.obj_export(filepath=str(path))
        elif fmt == "ply":
            bpy.ops.wm.ply_export(filepath=str(path))
        elif fmt == "stl":
            bpy.ops.wm.stl_export(filepath=str(path))
        else:   # .gltf input as .gltf + .bin: the importer reads the companion
            bpy.ops.export_scene.gltf(filepath=str(path), export_format='GLB'
                                      if fmt == "glb" else 'GLTF_SEPARATE')
        paths[fmt] = path
    return paths


@pytest.fixture(scope="module")
def assets(batch_io, tmp_path_factory):
    """{name: {format: path}} plus the original counts {name: {object: (v, f)}}."""
    folder = tmp_path_factory.mktemp("assets")
    made, counts = {}, {}

    reset()
    cube_object()
    made["cube"] = export_all(folder, "cube")
    counts["cube"] = {"Cube": (8, 6)}

    reset()
    suzanne_object()
    # STL has no connectivity: its importer merges equal positions, which
    # glues Suzanne's touching shells into bow-tie vertices (tested below).
    made["suzanne"] = export_all(folder, "suzanne", ("blend", "obj", "ply", "glb", "gltf"))
    counts["suzanne"] = {"Suzanne": (507, 500)}

    reset()
    first = cube_object("A")
    second = cube_object("B", first.data)
    second.location.x = 3.0
    made["shared"] = export_all(folder, "shared", ("blend", "glb"))
    counts["shared"] = {"A": (8, 6), "B": (8, 6)}

    reset()
    bpy.ops.wm.save_as_mainfile(filepath=str(folder / "empty.blend"), copy=True)
    reset()
    return folder, made, counts


def sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def listing(folder):
    return sorted(p.name for p in Path(folder).iterdir())


def imported_cages(batch_io, mesh_io, path):
    """{object name: PolyMesh} of path as process_file sees it (import + stitch)."""
    batch_io.reset_blender()
    fmt = batch_io.file_format(path)
    batch_io.import_asset(path, fmt)
    meshes = [o for o in bpy.data.objects if o.type == 'MESH']
    if fmt in batch_io.WELDED_FORMATS:
        batch_io._weld(meshes, fmt, [])
    return {o.name: mesh_io.mesh_to_polymesh(o.data, vertex_groups=o) for o in meshes}


def reimported_faces(batch_io, path):
    batch_io.reset_blender()
    batch_io.import_asset(path, batch_io.file_format(path))
    return sorted(len(o.data.polygons) for o in bpy.data.objects if o.type == 'MESH')


def triangles(faces_of_quads):
    return 2 * faces_of_quads


# =============================================================== the matrix
@pytest.mark.parametrize("name", ["cube", "suzanne", "shared"])
def test_every_input_format_into_several_outputs(batch_io, schemes, mesh_io, assets, tmp_path,
                                                 name):
    _folder, made, counts = assets
    files = listing(_folder)
    for in_fmt, src in made[name].items():
        before = sha(src)
        cages = imported_cages(batch_io, mesh_io, src)
        for out_fmt in OUTPUTS:
            out = tmp_path / f"{in_fmt}-{out_fmt}"
            out.mkdir()
            dst = out / f"{name}.{out_fmt}"
            summary = batch_io.process_file(src, dst, JOB)
            where = f"{name}.{in_fmt} -> {out_fmt}"
            assert summary["status"] == "ok", (where, summary["error"])
            assert summary["error"] is None and summary["output"] == str(dst)
            assert summary["format"] == out_fmt and summary["input"] == str(src)
            assert summary["seconds"] > 0
            companions = [f"{name}.mtl"] if out_fmt == "obj" else []
            assert listing(out) == sorted([dst.name, *companions]), where
            entries = {e["name"]: e for e in summary["objects"]}
            assert set(entries) == set(cages), where
            for obj_name, entry in entries.items():
                cage = cages[obj_name]
                assert entry["error"] is None and not entry["skipped"], (where, entry)
                assert (entry["scheme"], entry["levels"]) == ("catmull_clark", 1)
                # the stitch gives back the original vertices; faces are the
                # original ones or their triangles
                # PLY and STL name their one object after the file
                v0, f0 = counts[name].get(obj_name) or next(iter(counts[name].values()))
                assert entry["vertices_in"] == v0 == cage.n_vertices, where
                assert entry["faces_in"] == cage.n_faces == (
                    (968 if name == "suzanne" else triangles(f0))
                    if in_fmt in TRIANGLE_FORMATS else f0), where
                predicted = schemes.subdivide(cage, "catmull_clark", 1)
                assert entry["faces_out"] == predicted.n_faces == schemes.predict_faces(
                    cage, "catmull_clark", 1), where
                assert entry["vertices_out"] == predicted.n_vertices, where
                assert entry["comparison"] is None
                got = reimported_faces(batch_io, dst)
            quads = [entries[n]["faces_out"] for n in sorted(entries)]
            if out_fmt == "stl":   # one object of triangles; the count is in the header
                written = int.from_bytes(dst.read_bytes()[80:84], "little")
                assert written == 2 * sum(quads), where
                assert sum(got) <= written, where   # the importer drops degenerate ones
            elif out_fmt == "glb":
                assert sorted(got) == sorted(2 * q for q in quads), where
            else:
                assert sorted(got) == sorted(quads), where
        assert sha(src) == before, f"{src} was modified"
    assert listing(_folder) == files


def test_shared_mesh_is_subdivided_once_and_stays_shared(batch_io, assets, tmp_path):
    _folder, made, _ = assets
    dst = tmp_path / "shared.blend"
    summary = batch_io.process_file(made["shared"]["blend"], dst, JOB)
    assert summary["status"] == "ok", summary["error"]
    a, b = summary["objects"]
    assert (a["name"], b["name"]) == ("A", "B")
    assert "shares its mesh with 'A'" in " ".join(b["warnings"])
    bpy.ops.wm.open_mainfile(filepath=str(dst), load_ui=False, use_scripts=False)
    assert bpy.data.objects["A"].data == bpy.data.objects["B"].data
    assert len(bpy.data.meshes) == 1 and bpy.data.meshes[0].name == "A"
    assert len(bpy.data.meshes[0].polygons) == 24


def test_what_is_carried_uvs_materials_vertex_groups(batch_io, assets, tmp_path):
    _folder, made, _ = assets
    for fmt, src in made["suzanne"].items():
        dst = tmp_path / f"{fmt}.blend"
        summary = batch_io.process_file(src, dst, JOB)
        assert summary["status"] == "ok", summary["error"]
        bpy.ops.wm.open_mainfile(filepath=str(dst), load_ui=False, use_scripts=False)
        (obj,) = [o for o in bpy.data.objects if o.type == 'MESH']
        assert len(obj.data.polygons) == (1968 if fmt in ("blend", "obj", "ply") else 2904)
        assert "UVMap" in obj.data.uv_layers, fmt
        if fmt in ("blend", "obj", "glb"):
            assert [m.name for m in obj.data.materials if m] == ["Skin"], fmt
        if fmt == "blend":
            assert [g.name for g in obj.vertex_groups] == ["left"]
            weights = [g.weight for v in obj.data.vertices for g in v.groups]
            assert weights and max(weights) == pytest.approx(0.75)
        if fmt == "ply":   # Blender's PLY exporter writes the group as an attribute
            assert "left" in obj.data.attributes


# =============================================================== overrides
def test_overrides_levels_scheme_and_skip(batch_io, schemes, tmp_path):
    reset()
    cube_object("Cube.A")
    cube_object("Cube.B")
    cube_object("Rock")
    src = tmp_path / "three.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src), copy=True)
    job = {"scheme": "catmull_clark", "levels": 1,
           "overrides": [("Cube*", {"levels": 2}), ("*.B", {"scheme": "doo_sabin"}),
                         ("Rock", {"skip": True})]}
    dst = tmp_path / "out.glb"
    summary = batch_io.process_file(src, dst, job)
    assert summary["status"] == "ok", summary["error"]
    entries = {e["name"]: e for e in summary["objects"]}
    assert (entries["Cube.A"]["scheme"], entries["Cube.A"]["levels"]) == ("catmull_clark", 2)
    assert entries["Cube.A"]["faces_out"] == 96
    assert (entries["Cube.B"]["scheme"], entries["Cube.B"]["levels"]) == ("doo_sabin", 2)
    cube = schemes.PolyMesh.from_faces(np.array(CUBE_POSITIONS), CUBE_FACES)
    assert entries["Cube.B"]["faces_out"] == schemes.predict_faces(cube, "doo_sabin", 2)
    assert entries["Rock"]["skipped"] and entries["Rock"]["faces_out"] is None
    assert entries["Rock"]["vertices_in"] == 8
    faces = reimported_faces(batch_io, dst)
    # glTF holds triangles: the skipped cube is written as it was (12), Cube.A
    # as 96 quads (192 triangles), Cube.B as Doo-Sabin's mixed faces
    assert len(faces) == 3 and 12 in faces and 192 in faces


def test_compare_adds_a_comparison(batch_io, assets, tmp_path):
    _folder, made, _ = assets
    dst = tmp_path / "cube.obj"
    summary = batch_io.process_file(made["cube"]["obj"], dst,
                                    {"scheme": "loop", "levels": 1, "compare": True})
    assert summary["status"] == "ok", summary["error"]
    (entry,) = summary["objects"]
    comparison = entry["comparison"]
    assert comparison["scheme"] == "loop" and comparison["levels"] == 1
    assert comparison["distance"]["hausdorff"] > 0
    json.dumps(summary)


def test_options_reach_the_core(batch_io, assets, tmp_path):
    _folder, made, _ = assets
    summary = batch_io.process_file(
        made["cube"]["blend"], tmp_path / "a.ply",
        {"scheme": "butterfly", "levels": 1, "options": {"tension": 0.1, "boundary":
                                                          "edge_and_corner"}})
    assert summary["status"] == "ok", summary["error"]
    summary = batch_io.process_file(
        made["cube"]["blend"], tmp_path / "b.ply",
        {"scheme": "butterfly", "levels": 1, "options": {"no_such_option": 1}})
    assert summary["status"] == "failed"
    assert "object 'Cube'" in summary["error"] and "no_such_option" in summary["error"]
    assert listing(tmp_path) == ["a.ply"]


# =============================================================== failures
def assert_failed(batch_io, src, tmp_path, *needles, job=JOB, fmt="obj"):
    out = Path(tempfile.mkdtemp(prefix=f"out-{Path(src).name}-{fmt}-", dir=tmp_path))
    dst = out / f"result.{fmt}"
    before = sha(src) if Path(src).is_file() else None
    summary = batch_io.process_file(src, dst, job)
    assert summary["status"] == "failed", summary
    assert summary["output"] is None
    error = summary["error"]
    assert error, summary
    for needle in needles:
        assert needle in error, (needle, error)
    assert listing(out) == [], listing(out)
    if before is not None:
        assert sha(src) == before
    return summary


def test_broken_inputs_fail_cleanly(batch_io, assets, tmp_path):
    folder, made, _ = assets
    bad = tmp_path / "bad"
    bad.mkdir()
    rng = np.random.default_rng(7)
    garbage = rng.integers(0, 256, 3000, dtype=np.uint8).tobytes()
    blend = made["cube"]["blend"].read_bytes()
    (bad / "truncated.blend").write_bytes(blend[:len(blend) // 2])
    (bad / "garbage.blend").write_bytes(b"BLENDER-v500" + garbage)
    for fmt in ("obj", "ply", "stl", "glb", "gltf"):
        (bad / f"garbage.{fmt}").write_bytes(garbage)
        (bad / f"empty.{fmt}").write_bytes(b"")
    (bad / "empty.blend").write_bytes(b"")
    glb = made["cube"]["glb"].read_bytes()
    (bad / "truncated.glb").write_bytes(glb[:len(glb) // 2])
    ply = made["cube"]["ply"].read_bytes()
    (bad / "truncated.ply").write_bytes(ply[:len(ply) - 20])
    expected = {
        "truncated.blend": ("import failed (wm.open_mainfile)",),
        "garbage.blend": ("import failed (wm.open_mainfile)",),
        "empty.blend": ("empty file (0 bytes)",),
        "garbage.obj": ("no mesh objects",),
        "empty.obj": ("empty file (0 bytes)",),
        "garbage.ply": ("import failed (wm.ply_import)", "header"),
        "empty.ply": ("empty file (0 bytes)",),
        "truncated.ply": ("import failed (wm.ply_import)",),
        "garbage.stl": ("no mesh objects",),
        "empty.stl": ("empty file (0 bytes)",),
        "garbage.glb": ("import failed (import_scene.gltf)", "Bad glTF"),
        "garbage.gltf": ("import failed (import_scene.gltf)", "Bad glTF"),
        "empty.glb": ("empty file (0 bytes)",),
        "empty.gltf": ("empty file (0 bytes)",),
        "truncated.glb": ("import failed (import_scene.gltf)",),
    }
    assert sorted(expected) == listing(bad)
    for name, needles in expected.items():
        for fmt in ("obj", "blend"):
            summary = assert_failed(batch_io, bad / name, tmp_path, *needles, fmt=fmt)
            assert str(bad / name) in summary["error"]
    assert sorted(expected) == listing(bad)     # nothing added next to the inputs
    assert_failed(batch_io, bad / "missing.obj", tmp_path, "not found")
    assert_failed(batch_io, bad, tmp_path, "unsupported input")
    assert_failed(batch_io, folder / "empty.blend", tmp_path, "no mesh objects")
    assert_failed(batch_io, bad / "notes.txt", tmp_path, "unsupported input format '.txt'")
    assert_failed(batch_io, made["cube"]["obj"], tmp_path, "unsupported output format",
                  fmt="fbx")


def save_mesh(path, name, positions, faces):
    reset()
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(positions, [], faces)
    link(bpy.data.objects.new(name, mesh))
    cube_object("Fine")
    if path.suffix == ".blend":
        bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    else:
        bpy.ops.wm.obj_export(filepath=str(path))


def test_bad_objects_fail_the_file_and_name_the_object(batch_io, tmp_path):
    fin = CUBE_POSITIONS + [(-1.0, -3.0, 0.0)]
    fin_faces = CUBE_FACES + [(0, 1, 8)]     # a third face on edge (0, 1)
    for suffix in (".blend", ".obj"):
        src = tmp_path / f"fin{suffix}"
        save_mesh(src, "Fin", fin, fin_faces)
        summary = assert_failed(batch_io, src, tmp_path, "object 'Fin'", "non-manifold",
                                "nothing written", fmt="glb")
        entries = {e["name"]: e for e in summary["objects"]}
        assert entries["Fine"]["error"] is None and entries["Fine"]["faces_out"] == 24
        assert "3 faces" in entries["Fin"]["error"]
    nan = [list(p) for p in CUBE_POSITIONS]
    nan[3][1] = float("nan")
    src = tmp_path / "nan.blend"
    save_mesh(src, "Nan", nan, CUBE_FACES)
    assert_failed(batch_io, src, tmp_path, "object 'Nan'", "non-finite position")
    src = tmp_path / "cube.blend"
    save_mesh(src, "Big", CUBE_POSITIONS, CUBE_FACES)
    assert_failed(batch_io, src, tmp_path, "object 'Big'", "over the budget",
                  job={"scheme": "catmull_clark", "levels": 12})
    assert_failed(batch_io, src, tmp_path, "object 'Big'", "no_such_scheme",
                  job={"scheme": "no_such_scheme", "levels": 1})
    for job, needle in (({"levels": 1}, "scheme name"), ("loop", "job must be a dict"),
                        ({"scheme": "loop", "extra": 1}, "unknown keys: extra"),
                        ({"scheme": "loop", "overrides": [("x",)]}, "(pattern, dict)")):
        assert_failed(batch_io, src, tmp_path, needle, job=job)


# Two objects in one OBJ file; B (file vertices 5..9) has a third face on the
# edge between file vertices 5 and 6, and A uses vertices 1..4.
TWO_OBJECTS_OBJ = """v 9 9 9
v 0 0 0
o A
v 1 0 0
v 0 1 0
f 4 3 2
f 1 2 3
v 5 0 0
o B
v 6 0 0
v 5 1 0
v 5 -1 0
v 5 0 1
f 5 6 7
f 6 5 8
f 5 6 9
"""


def test_a_refused_object_is_located_in_the_files_own_numbering(batch_io, tmp_path):
    """OBJ counts vertices from 1 over the whole file: the message names the
    file, the object and the file's vertex numbers, with their positions."""
    src = tmp_path / "two.obj"
    src.write_text(TWO_OBJECTS_OBJ)
    summary = assert_failed(batch_io, src, tmp_path, f"{src}: 1 of 2 object(s) failed",
                            "nothing written", "object 'B': edge (5, 6) has 3 faces",
                            "vertex numbers are the OBJ file's, from 1: 5 at (5, 0, 0), "
                            "6 at (6, 0, 0)")
    assert {e["name"]: e["error"] is None for e in summary["objects"]} == {"A": True,
                                                                           "B": False}
    # faces oriented inconsistently: named by their corners, as on the f lines
    flipped = TWO_OBJECTS_OBJ.replace("f 5 6 9\n", "").replace("f 6 5 8", "f 5 6 8")
    src.write_text(flipped)
    assert_failed(batch_io, src, tmp_path, "faces (f 5 6 8) and (f 5 6 7) are oriented "
                  "inconsistently across edge (5, 6)", "the OBJ file's, from 1")
    # a .blend: Blender's own numbering, from 0
    blend = tmp_path / "fin.blend"
    save_mesh(blend, "Fin", CUBE_POSITIONS + [(-1.0, -3.0, 0.0)], CUBE_FACES + [(0, 1, 8)])
    assert_failed(batch_io, blend, tmp_path, "edge (0, 1) has 3 faces",
                  "vertex numbers are Blender's, from 0: 0 at (-1, -1, -1), 1 at (-1, -1, 1)")


def test_stl_suzanne_glued_into_bow_ties_is_refused(batch_io, tmp_path):
    reset()
    suzanne_object()
    src = tmp_path / "suzanne.stl"
    bpy.ops.wm.stl_export(filepath=str(src))
    assert_failed(batch_io, src, tmp_path, "object 'suzanne'", "bow-tie")


def test_existing_dst_is_kept_unless_overwrite(batch_io, assets, tmp_path):
    _folder, made, _ = assets
    src = made["cube"]["obj"]
    for fmt in ("obj", "blend", "glb"):
        dst = tmp_path / f"taken.{fmt}"
        dst.write_bytes(b"precious")
        stat = dst.stat()
        summary = batch_io.process_file(src, dst, JOB)
        assert summary["status"] == "failed" and "exists" in summary["error"]
        assert dst.read_bytes() == b"precious" and dst.stat().st_mtime_ns == stat.st_mtime_ns
        summary = batch_io.process_file(src, dst, {**JOB, "overwrite": True})
        assert summary["status"] == "ok", summary["error"]
        assert dst.read_bytes() != b"precious"
    # the .mtl an OBJ would bring is protected too
    dst = tmp_path / "fresh.obj"
    (tmp_path / "fresh.mtl").write_bytes(b"mine")
    summary = batch_io.process_file(src, dst, JOB)
    assert summary["status"] == "failed" and "fresh.mtl: exists" in summary["error"]
    assert (tmp_path / "fresh.mtl").read_bytes() == b"mine" and not dst.exists()
    assert listing(tmp_path) == ["fresh.mtl", "taken.blend", "taken.glb", "taken.mtl",
                                 "taken.obj"]


def test_the_source_is_never_the_destination(batch_io, assets, tmp_path):
    _folder, made, _ = assets
    src = tmp_path / "self.blend"
    src.write_bytes(made["cube"]["blend"].read_bytes())
    before = sha(src)
    summary = batch_io.process_file(src, src, {**JOB, "overwrite": True})
    assert summary["status"] == "failed" and "is the input file" in summary["error"]
    summary = batch_io.process_file(src, tmp_path / "." / "self.blend",
                                    {**JOB, "overwrite": True})
    assert summary["status"] == "failed"
    assert sha(src) == before and listing(tmp_path) == ["self.blend"]


# =============================================================== hostile .blend
def hostile_blend(path, marker):
    """A .blend whose registered text block and driver expression would each
    write a marker file if Python ran from the file."""
    reset()
    obj = cube_object("Cube")
    text = bpy.data.texts.new("hostile.py")
    text.write(f"import pathlib\npathlib.Path({str(marker) + '.text'!r}).write_text('text')\n")
    text.use_module = True
    obj["driven"] = 0.0
    driver = obj.driver_add('["driven"]').driver
    driver.type = 'SCRIPTED'
    driver.expression = (f"__import__('pathlib').Path({str(marker) + '.driver'!r})"
                         f".write_text('driver') * 0.0")
    fcurve_driver = obj.driver_add("location", 0).driver
    fcurve_driver.type = 'SCRIPTED'
    fcurve_driver.expression = (f"len(__import__('pathlib').Path("
                                f"{str(marker) + '.location'!r}).write_text('loc')) * 0.0")
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    reset()


def markers(marker):
    return sorted(p.name for p in marker.parent.glob(marker.name + ".*"))


def test_hostile_blend_runs_no_python(batch_io, tmp_path):
    marker = tmp_path / "marker"
    src = tmp_path / "hostile.blend"
    hostile_blend(src, marker)
    for fmt in ("blend", "obj", "glb", "stl"):
        summary = batch_io.process_file(src, tmp_path / f"out.{fmt}", {**JOB, "compare": True})
        assert summary["status"] == "ok", summary["error"]
        assert markers(marker) == [], fmt
    # the written .blend is as harmless: open it the same way
    summary = batch_io.process_file(tmp_path / "out.blend", tmp_path / "again.obj", JOB)
    assert summary["status"] == "ok" and markers(marker) == []
    # control: the file really is hostile when scripts may run
    prefs = bpy.context.preferences.filepaths
    try:
        bpy.ops.wm.open_mainfile(filepath=str(src), load_ui=False, use_scripts=True)
        bpy.context.view_layer.update()
        bpy.context.scene.frame_set(2)
    finally:
        prefs.use_scripts_auto_execute = False
        reset()
    assert markers(marker) == ["marker.driver", "marker.location", "marker.text"], \
        markers(marker)


# =============================================================== determinism
def test_two_runs_give_identical_output(batch_io, mesh_io, assets, tmp_path):
    _folder, made, _ = assets
    src = made["suzanne"]["blend"]
    outputs = {}
    for run in (0, 1):
        folder = tmp_path / str(run)
        folder.mkdir()
        for fmt in FORMATS:
            dst = folder / f"suzanne.{fmt}"
            summary = batch_io.process_file(src, dst, {"scheme": "loop", "levels": 1})
            assert summary["status"] == "ok", summary["error"]
            outputs.setdefault(fmt, []).append(dst)
    for fmt in ("obj", "ply", "stl", "glb", "gltf"):
        first, second = outputs[fmt]
        assert first.read_bytes() == second.read_bytes(), fmt
    assert (tmp_path / "0" / "suzanne.mtl").read_bytes() == \
        (tmp_path / "1" / "suzanne.mtl").read_bytes()
    # .blend: Blender writes some run-time pointers (memory addresses), so
    # the bytes differ from run to run; the mesh data is identical
    first, second = outputs["blend"]
    arrays = []
    for path in (first, second):
        bpy.ops.wm.open_mainfile(filepath=str(path), load_ui=False, use_scripts=False)
        pm = mesh_io.mesh_to_polymesh(bpy.data.objects["Suzanne"].data,
                                      vertex_groups=bpy.data.objects["Suzanne"])
        arrays.append(pm)
    a, b = arrays
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.corner_verts, b.corner_verts)
    assert a.uv_maps.keys() == b.uv_maps.keys()
    assert all(np.array_equal(a.uv_maps[k], b.uv_maps[k]) for k in a.uv_maps)
    assert np.array_equal(a.point_attributes[".vertex_group:left"],
                          b.point_attributes[".vertex_group:left"], equal_nan=True)


def test_files_in_one_process_do_not_leak(batch_io, assets, tmp_path):
    _folder, made, _ = assets
    first = batch_io.process_file(made["suzanne"]["blend"], tmp_path / "a.obj", JOB)
    second = batch_io.process_file(made["cube"]["obj"], tmp_path / "b.obj", JOB)
    assert [e["name"] for e in first["objects"]] == ["Suzanne"]
    assert [e["name"] for e in second["objects"]] == ["Cube"]
    assert len(bpy.data.objects) == 1 and len(bpy.data.materials) <= 1


def test_timing_is_reported(batch_io, assets, tmp_path):
    _folder, made, _ = assets
    summary = batch_io.process_file(made["suzanne"]["glb"], tmp_path / "s.glb", JOB)
    assert summary["status"] == "ok", summary["error"]
    assert 0 < summary["objects"][0]["seconds"] <= summary["seconds"] < 30
    assert math.isfinite(summary["seconds"])
    assert "stitched" in " ".join(summary["warnings"])
    assert os.path.isfile(summary["output"])


# =============================================================== what is kept
def test_modifiers_other_objects_and_shape_keys_are_reported(batch_io, tmp_path):
    reset()
    obj = cube_object("Mirrored")
    obj.modifiers.new("Mirror", 'MIRROR').use_axis[0] = True
    obj.location.x = 2.0
    keyed = cube_object("Keyed")
    keyed.shape_key_add(name="Basis")
    link(bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera")))
    link(bpy.data.objects.new("Empty", None))
    src = tmp_path / "kept.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(src), copy=True)
    for fmt in ("blend", "obj"):
        dst = tmp_path / f"kept-out.{fmt}"
        summary = batch_io.process_file(src, dst, JOB)
        assert summary["status"] == "ok", summary["error"]
        text = " ".join(summary["warnings"])
        assert "2 object(s) that are not meshes kept as they are" in text
        assert "'Camera' (camera)" in text and "'Empty' (empty)" in text
        assert "modifiers are kept" in text
        entries = {e["name"]: e for e in summary["objects"]}
        assert set(entries) == {"Mirrored", "Keyed"}
        assert "Mirror (mirror)" in " ".join(entries["Mirrored"]["warnings"])
        assert "1 shape key(s) not carried" in " ".join(entries["Keyed"]["warnings"])
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "kept-out.blend"), load_ui=False,
                             use_scripts=False)
    mirrored = bpy.data.objects["Mirrored"]
    assert [m.type for m in mirrored.modifiers] == ['MIRROR']
    assert len(mirrored.data.polygons) == 24 and "Camera" in bpy.data.objects
    # the OBJ exporter applied the mirror: twice the subdivided cube
    faces = reimported_faces(batch_io, tmp_path / "kept-out.obj")
    assert sorted(faces) == [24, 48]


def test_an_unwritable_destination_fails_cleanly(batch_io, assets, tmp_path):
    _folder, made, _ = assets
    blocker = tmp_path / "file"
    blocker.write_bytes(b"x")
    summary = batch_io.process_file(made["cube"]["obj"], blocker / "out.obj", JOB)
    assert summary["status"] == "failed" and "cannot create the output folder" in \
        summary["error"]
    folder = tmp_path / "folder.obj"
    folder.mkdir()
    summary = batch_io.process_file(made["cube"]["obj"], folder, {**JOB, "overwrite": True})
    assert summary["status"] == "failed" and "not a file" in summary["error"]
    assert listing(tmp_path) == ["file", "folder.obj"] and listing(folder) == []
