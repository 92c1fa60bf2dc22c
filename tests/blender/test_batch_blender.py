"""The batch command end to end: real workers (bpy in subprocesses), real
importers and exporters, a folder of good and broken assets.

Checked: the outputs, the per-file and run summaries, the exit code; two shards
cover every asset exactly once; results are identical across runs and across
--jobs; the face counts equal the core's.
"""

import hashlib
import json
import shutil
import stat
from pathlib import Path

import pytest

import schemes

bpy = pytest.importorskip("bpy")

ROOT = Path(__file__).resolve().parents[2]
from subdivision_schemes.pipeline import batch_cli as batch  # noqa: E402
from schemes.core.obj_io import read_obj  # noqa: E402

pytestmark = pytest.mark.blender

SAMPLE = ROOT / "samples" / "suzanne.obj"
NON_MANIFOLD_OBJ = """v 0 0 0
v 1 0 0
v 0 1 0
v 0 -1 0
v 0 0 1
f 1 2 3
f 2 1 4
f 1 2 5
"""


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    """good/: Suzanne as .obj, .ply, .glb and .blend; broken/: four bad files."""
    root = tmp_path_factory.mktemp("library")
    good, broken = root / "good", root / "broken"
    good.mkdir()
    broken.mkdir()
    shutil.copy(SAMPLE, good / "suzanne.obj")
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    bpy.ops.wm.obj_import(filepath=str(SAMPLE))
    bpy.ops.wm.ply_export(filepath=str(good / "suzanne.ply"))
    (good / "nested").mkdir()     # Blender 4.2's glTF exporter does not create it
    bpy.ops.export_scene.gltf(filepath=str(good / "nested" / "suzanne.glb"),
                              export_format='GLB')
    bpy.ops.wm.save_as_mainfile(filepath=str(good / "suzanne.blend"), copy=True)
    (broken / "garbage.glb").write_bytes(b"glTF\x02\x00\x00\x00 not really")
    (broken / "truncated.blend").write_bytes((good / "suzanne.blend").read_bytes()[:200])
    (broken / "non_manifold.obj").write_text(NON_MANIFOLD_OBJ)
    (broken / "empty.stl").write_bytes(b"")
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    return root


def run_batch(library, out, *extra):
    return batch.run([str(library), "--out", str(out), "--scheme", "loop", "--levels", "1",
                      "--quiet", *extra])


def digests(out):
    """{relative path: sha1} of every output asset (not the summaries)."""
    return {p.relative_to(out).as_posix(): hashlib.sha1(p.read_bytes()).hexdigest()
            for p in sorted(out.rglob("*"))
            if p.is_file() and not p.name.endswith(".json")}


def test_good_and_broken_assets(library, tmp_path):
    out = tmp_path / "out"
    assert run_batch(library, out) == batch.EXIT_FAILED
    summary = json.loads((out / "batch-summary.json").read_text())
    status = {Path(f["input"]).relative_to(library).as_posix(): f["status"]
              for f in summary["files"]}
    assert status == {
        "broken/empty.stl": "failed", "broken/garbage.glb": "failed",
        "broken/non_manifold.obj": "failed", "broken/truncated.blend": "failed",
        "good/nested/suzanne.glb": "ok", "good/suzanne.blend": "ok",
        "good/suzanne.obj": "ok", "good/suzanne.ply": "ok"}
    errors = {Path(f["input"]).name: f["error"] for f in summary["files"] if f["error"]}
    assert errors["non_manifold.obj"].startswith(str(library / "broken" / "non_manifold.obj"))
    assert "edge (1, 2) has 3 faces" in errors["non_manifold.obj"]          # the OBJ's numbers
    assert "the OBJ file's, from 1: 1 at (0, 0, 0), 2 at (1, 0, 0)" in errors["non_manifold.obj"]
    assert all(errors.values())
    # no output for a failed asset, a summary for every asset, no temporary files
    for name in ("empty.stl", "garbage.glb", "non_manifold.obj", "truncated.blend"):
        assert not (out / "broken" / name).exists()
        assert json.loads((out / "broken" / f"{name}.json").read_text())["status"] == "failed"
    leftovers = [p for p in out.rglob("*") if p.name.startswith(".")]
    assert leftovers == []
    # summaries are as readable as the outputs (the mode new files get)
    modes = {p.suffix: stat.S_IMODE(p.stat().st_mode) for p in out.rglob("*") if p.is_file()}
    assert len(set(modes.values())) == 1 and set(modes) >= {".json", ".obj", ".glb", ".blend"}
    # face counts equal the core's
    expected = schemes.subdivide(read_obj(SAMPLE), "loop", 1).n_faces
    per_file = json.loads((out / "good" / "suzanne.obj.json").read_text())
    assert [o["faces_out"] for o in per_file["objects"]] == [expected]
    assert per_file["objects"][0]["faces_in"] == 500


def test_two_shards_cover_every_asset_once(library, tmp_path):
    out = tmp_path / "out"
    inputs = []
    for index in (1, 2):
        run_batch(library, out, "--shard", f"{index}/2")
        summary = json.loads((out / f"batch-summary-shard-{index}-of-2.json").read_text())
        inputs += [f["input"] for f in summary["files"]]
    assert len(inputs) == len(set(inputs)) == 8


def test_results_are_identical_across_runs_and_jobs(library, tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    assert run_batch(library / "good", first) == batch.EXIT_OK
    assert run_batch(library / "good", second, "--jobs", "2") == batch.EXIT_OK
    # .blend files hold memory addresses, so their bytes differ between runs
    # (their mesh data does not: tests/blender/test_batch_io_blender.py)
    same_bytes = {k: v for k, v in digests(first).items() if not k.endswith(".blend")}
    assert same_bytes == {k: v for k, v in digests(second).items()
                          if not k.endswith(".blend")}
    assert {"suzanne.obj", "suzanne.ply", "nested/suzanne.glb"} <= set(same_bytes)


def test_two_inputs_with_one_output_fail_clearly(library, tmp_path):
    """suzanne.obj, .ply and .blend all become suzanne.obj with --format obj:
    the first in order writes it, the others fail and say why."""
    out = tmp_path / "out"
    assert run_batch(library / "good", out, "--format", "obj") == batch.EXIT_FAILED
    summary = json.loads((out / "batch-summary.json").read_text())
    status = {Path(f["input"]).name: (f["status"], f["error"]) for f in summary["files"]}
    assert status["suzanne.blend"][0] == "ok"            # "suzanne.blend" sorts first
    for name in ("suzanne.obj", "suzanne.ply"):
        assert status[name][0] == "failed" and "writes this output too" in status[name][1]
    assert status["suzanne.glb"][0] == "ok"              # nested/: its own output


def test_inputs_are_untouched(library, tmp_path):
    before = digests(library)
    run_batch(library, tmp_path / "out")
    assert digests(library) == before
