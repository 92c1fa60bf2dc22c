"""pipeline/batch_job.py, stitch.py, files.py, numbering.py: a batch job's
checks and settings, seam stitching, safe file placement and where a refused
mesh's problem is in its file, without Blender (the command line:
tests/pipeline/test_batch.py)."""

import json
import os

import numpy as np
import pytest

from subdivision_schemes import schemes
from subdivision_schemes.pipeline import batch_job, files, numbering
from subdivision_schemes.pipeline.stitch import stitch_map


def test_stitch_map_glues_split_edges_but_not_touching_points():
    # two triangles sharing edge (p1, p2), stored with split vertices, plus a
    # third triangle touching p0 at a point only
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0],      # face 0: 0 1 2
                  [1, 0, 0], [1, 1, 0], [0, 1, 0],      # face 1: 3 4 5 (3 = 1, 5 = 2)
                  [0, 0, 0], [-1, 0, 0], [0, -1, 0]],   # face 2: 6 7 8 (6 = 0)
                 np.float32)
    cv = np.array([0, 1, 2, 3, 4, 5, 6, 7, 8])
    off = np.array([0, 3, 6, 9])
    # face 1 goes 3 -> 4 -> 5, i.e. (1,0)->(1,1)->(0,1): its edge 5 -> 3 runs
    # (0,1)->(1,0), the reverse of face 0's edge 1 -> 2
    pairs = stitch_map(p, cv, off)
    assert sorted(map(tuple, pairs.tolist())) == [(3, 1), (5, 2)]
    assert stitch_map(p[:0], cv[:0], off[:1]).shape == (0, 2)


def test_stitch_map_joins_a_cube_split_at_every_edge():
    corners = [(x, y, z) for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    positions = np.array([corners[v] for face in faces for v in face], np.float32)
    corner_verts = np.arange(24)
    pairs = stitch_map(positions, corner_verts, np.arange(0, 25, 4))
    merged = np.arange(24)
    merged[pairs[:, 0]] = pairs[:, 1]
    assert len(np.unique(merged)) == 8                    # one vertex per corner again
    assert (positions[pairs[:, 0]] == positions[pairs[:, 1]]).all()


def test_checked_job_fills_defaults_and_names_problems():
    job = batch_job.checked_job({"scheme": "loop", "overrides": [("A*", {"levels": 2})]})
    assert job == {"scheme": "loop", "levels": 1, "options": {},
                   "overrides": [("A*", {"levels": 2})], "compare": False, "overwrite": False}
    for bad, words in (([], "must be a dict"), ({"scheme": "loop", "speed": 1}, "unknown keys"),
                       ({"levels": 1}, "scheme name"),
                       ({"scheme": "loop", "options": {"levels": 2}}, "core options"),
                       ({"scheme": "loop", "overrides": [("A*",)]}, "(pattern, dict)")):
        with pytest.raises(batch_job.BatchError, match=words):
            batch_job.checked_job(bad)


def test_resolve_settings_applies_matching_overrides_in_order():
    job = batch_job.checked_job({"scheme": "loop", "levels": 1, "options": {"tension": 0.1},
                                 "overrides": [("Wheel*", {"levels": 3, "scheme": "butterfly"}),
                                               ("Wheel_R", {"levels": 2}),
                                               ("Proxy*", {"skip": True})]})
    assert batch_job.resolve_settings(job, "Body") == ("loop", 1, {"tension": 0.1}, False)
    assert batch_job.resolve_settings(job, "Wheel_R") == ("butterfly", 2, {"tension": 0.1},
                                                          False)
    assert batch_job.resolve_settings(job, "Proxy1")[3] is True


def test_formats_and_summaries():
    assert batch_job.file_format("a/B.GLB") == "glb"
    with pytest.raises(batch_job.BatchError, match="unsupported input format '.fbx'"):
        batch_job.file_format("x.fbx")
    summary = batch_job.new_summary("in.obj", "ply", "broken")
    assert summary == {"input": "in.obj", "output": None, "format": "ply", "status": "failed",
                       "error": "broken", "warnings": [], "seconds": 0.0, "objects": []}
    try:
        raise ValueError("x")
    except ValueError as err:
        assert batch_job.error_location(err).startswith("test_pipeline_batch.py:")


def test_place_refuses_to_replace_unless_asked(tmp_path):
    target = tmp_path / "out.obj"
    target.write_text("precious")
    new = tmp_path / "new.obj"
    new.write_text("result")
    with pytest.raises(batch_job.BatchError, match="exists"):
        files.place(new, target, overwrite=False)
    assert target.read_text() == "precious" and new.exists()
    files.place(new, target, overwrite=True)
    assert target.read_text() == "result" and not new.exists()
    other = tmp_path / "other.obj"
    other.write_text("second")
    files.place(other, tmp_path / "fresh.obj", overwrite=False)
    assert (tmp_path / "fresh.obj").read_text() == "second" and not other.exists()
    assert files.same_file(target, tmp_path / "." / "out.obj")


def test_json_is_written_atomically(tmp_path):
    path = tmp_path / "deep" / "a.json"
    files.write_json(path, {"b": 1, "a": [1, 2]})
    assert json.loads(path.read_text()) == {"a": [1, 2], "b": 1}
    assert files.read_json(tmp_path / "missing.json") is None
    assert [p.name for p in path.parent.iterdir()] == ["a.json"]


def test_obj_mtllib_is_rewritten_for_the_output_name(tmp_path):
    tmp = tmp_path / ".car.abc.tmp.obj"
    tmp.write_text("# Blender\nmtllib .car.abc.tmp.mtl\no Car\nv 0 0 0\n")
    tmp.with_suffix(".mtl").write_text("newmtl red\n")
    fixed, companions = files.rewrite_obj_mtllib(tmp, tmp_path / "car.obj", tmp_path / "fix.obj")
    assert fixed.read_text() == "# Blender\nmtllib car.mtl\no Car\nv 0 0 0\n"
    assert companions == [(tmp.with_suffix(".mtl"), tmp_path / "car.mtl")]
    os.unlink(tmp.with_suffix(".mtl"))
    assert files.rewrite_obj_mtllib(tmp, tmp_path / "car.obj", tmp_path / "f2.obj") == (tmp, [])


def test_obj_vertex_numbers_match_the_files_v_lines_in_order():
    lines = ["v 9 9 9", "v 0 0 0", "o A", "v 1 0 0", "v 0 1 0", "f 4 3 2",
             "o B", "v 5 0 0", "v 0 0 0", "vt 0 0", "v 5 1 0", "f 5 6 7"]
    # what Blender's importer makes of A and B: the vertices their faces use, in file order
    assert numbering.obj_vertex_numbers(lines, [(0, 0, 0), (1, 0, 0), (0, 1, 0)]).tolist() \
        == [2, 3, 4]
    assert numbering.obj_vertex_numbers([line.encode() for line in lines],
                                        [(5, 0, 0), (0, 0, 0), (5, 1, 0)]).tolist() == [5, 6, 7]
    for unmatched in ([(7, 7, 7)], [(1, 0, 0), (9, 9, 9)], [(0, 0, 0)] * 3):
        assert numbering.obj_vertex_numbers(lines, unmatched) is None


def test_locate_rewrites_the_cores_own_messages():
    """The core's messages (as the subdivision of a bad cage raises them) with
    the file's numbers and the named vertices' positions."""
    positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]]
    fin = schemes.PolyMesh.from_faces(positions, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(schemes.TopologyError) as err:
        schemes.subdivide(fin, "catmull_clark", 1)
    numbers = np.array([11, 12, 13, 14, 15])
    faces = [[0, 1, 2], [1, 0, 3], [0, 1, 4]]
    assert numbering.locate(str(err.value), positions, faces.__getitem__, numbers,
                            file_kind="the OBJ file's, from 1") == (
        "edge (11, 12) has 3 faces; non-manifold edges cannot be subdivided (vertex numbers "
        "are the OBJ file's, from 1: 11 at (0, 0, 0), 12 at (1, 0, 0))")
    flipped = schemes.PolyMesh.from_faces(positions[:4], [[0, 1, 2], [0, 1, 3]])
    with pytest.raises(schemes.TopologyError) as err:
        schemes.subdivide(flipped, "catmull_clark", 1)
    text = numbering.locate(str(err.value), positions[:4], [[0, 1, 2], [0, 1, 3]].__getitem__,
                            numbers[:4], file_kind="the OBJ file's, from 1")
    assert text.startswith("faces (f 11 12 14) and (f 11 12 13) are oriented inconsistently "
                           "across edge (11, 12)")
    bow_tie = schemes.PolyMesh.from_faces(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], [[0, 1, 2], [0, 3, 4]])
    with pytest.raises(schemes.TopologyError) as err:
        schemes.subdivide(bow_tie, "loop", 1)
    assert numbering.locate(str(err.value), bow_tie.positions) == (
        "vertex 0 joins 2 separate fans of faces (a non-manifold 'bow-tie' vertex) (vertex "
        "numbers are Blender's, from 0: 0 at (0, 0, 0))")
    assert numbering.locate("no index here", positions) == "no index here"
