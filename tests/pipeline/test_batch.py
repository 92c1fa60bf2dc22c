"""The batch runner's own logic, without Blender: discovery, shards, the command
line, and what happens when a worker crashes or hangs (a stand-in worker).

The real per-file work (Blender's importers and exporters) is tested in
tests/blender/test_batch_io_blender.py, the whole command in tests/blender/test_batch_blender.py.
"""

import json
import sys
import textwrap
from pathlib import Path

import pytest

from subdivision_schemes.pipeline import batch_cli as batch
from subdivision_schemes.pipeline import batch_workers


def make_tree(root, names):
    for name in names:
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("x")
    return root


def test_discovery_is_sorted_recursive_and_filtered(tmp_path):
    make_tree(tmp_path, ["b/car.OBJ", "a/tree.glb", "a/deep/rock.ply", "readme.txt",
                         "z.blend", "b/notes.md", "c.stl", "d.gltf"])
    found = batch.discover([tmp_path])
    assert [rel for _, rel in found] == ["a/deep/rock.ply", "a/tree.glb", "b/car.OBJ",
                                         "c.stl", "d.gltf", "z.blend"]
    # a file given directly, and the same file twice: once
    again = batch.discover([tmp_path / "c.stl", tmp_path / "c.stl", tmp_path / "a"])
    assert [rel for _, rel in again] == ["c.stl", "deep/rock.ply", "tree.glb"]


@pytest.mark.parametrize("count", [1, 2, 3, 7])
def test_shards_cover_every_asset_exactly_once(count):
    names = [f"set{k % 5}/asset_{k:03d}.obj" for k in range(200)]
    shards = [[n for n in names if batch.shard_of(n, count) == i] for i in range(1, count + 1)]
    assert sorted(sum(shards, [])) == sorted(names)
    assert sum(len(s) for s in shards) == len(names)
    if count > 1:
        assert all(shards)                         # a hash spreads them
    # an asset keeps its shard when others are added
    assert [batch.shard_of(n, count) for n in names] == \
        [batch.shard_of(n, count) for n in names + ["new.obj"]][:len(names)]


def test_shard_is_the_same_in_every_process():
    # SHA-1 of the relative path: not Python's salted hash()
    assert batch.shard_of("cars/red.glb", 4) == int(
        __import__("hashlib").sha1(b"cars/red.glb").hexdigest(), 16) % 4 + 1


def test_command_line_values_and_overrides():
    args = batch.build_parser().parse_args(
        ["in", "--out", "o", "--scheme", "butterfly", "--levels", "2", "--option", "tension=0.05",
         "--override", "Wheel*:levels=3,scheme=loop", "--override", "Proxy*:skip",
         "--no-creases"])
    job = batch.make_job(args)
    assert job["scheme"] == "butterfly" and job["levels"] == 2
    assert job["options"]["tension"] == 0.05 and job["options"]["use_creases"] is False
    assert job["overrides"] == [("Wheel*", {"levels": 3, "scheme": "loop"}),
                                ("Proxy*", {"skip": True})]
    assert batch.parse_shard("2/4") == (2, 4)
    for bad in ("0/4", "5/4", "x", "1"):
        with pytest.raises(ValueError):
            batch.parse_shard(bad)
    with pytest.raises(ValueError):
        batch.parse_override("no-colon")


def test_bad_command_line_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        batch.run([str(tmp_path), "--out", str(tmp_path / "o"), "--shard", "3/2"])
    assert exit_.value.code == batch.EXIT_USAGE
    assert "--shard" in capsys.readouterr().err


def test_arguments_after_double_dash_under_blender():
    assert batch.script_arguments(["blender", "-b", "--python", "x.py", "--", "a", "--out", "o"]) \
        == ["a", "--out", "o"]
    assert batch.script_arguments(["a", "--out", "o"]) == ["a", "--out", "o"]


def test_output_paths_keep_the_tree_and_take_the_format(tmp_path):
    assert batch.output_path(tmp_path, "a/b/car.obj", "glb") == tmp_path / "a/b/car.glb"
    assert batch.output_path(tmp_path, "a/car.ply", None) == tmp_path / "a/car.ply"
    assert batch.summary_path(tmp_path, "a/car.obj") == tmp_path / "a/car.obj.json"


# ----------------------------------------------- workers, with a stand-in
STAND_IN = textwrap.dedent('''
    import json, os, sys, time
    from pathlib import Path
    plan_path = sys.argv[sys.argv.index("--worker") + 1]
    plan = json.loads(Path(plan_path).read_text())
    for task in plan["tasks"]:
        name = Path(task["source"]).name
        if "crash" in name:
            os._exit(139)
        if "hang" in name:
            time.sleep(60)
        dst = Path(task["destination"])
        dst.parent.mkdir(parents=True, exist_ok=True)
        dst.write_text("subdivided " + name)
        summary = {"relative": task["relative"], "run": plan_path, "input": task["source"],
                   "output": str(dst), "format": "obj", "status": "ok", "error": None,
                   "warnings": [], "seconds": 0.0, "objects": []}
        tmp = Path(task["summary"] + ".tmp")
        tmp.write_text(json.dumps(summary))
        os.replace(tmp, task["summary"])
''')


@pytest.fixture
def stand_in(tmp_path, monkeypatch):
    script = tmp_path / "stand_in_worker.py"
    script.write_text(STAND_IN)
    monkeypatch.setattr(batch_workers, "worker_command", lambda: [sys.executable, str(script)])
    return script


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_crashing_or_hanging_asset_fails_alone(tmp_path, stand_in, jobs, capsys):
    assets = make_tree(tmp_path / "in", ["a.obj", "b_crash.obj", "c.obj", "d_hang.obj", "e.obj"])
    out = tmp_path / "out"
    code = batch.run([str(assets), "--out", str(out), "--jobs", str(jobs), "--timeout", "2"])
    assert code == batch.EXIT_FAILED
    summary = json.loads((out / "batch-summary.json").read_text())
    status = {Path(f["input"]).name: f["status"] for f in summary["files"]}
    assert status == {"a.obj": "ok", "b_crash.obj": "failed", "c.obj": "ok",
                      "d_hang.obj": "failed", "e.obj": "ok"}
    errors = {Path(f["input"]).name: f["error"] for f in summary["files"] if f["error"]}
    assert "exit code 139" in errors["b_crash.obj"]
    assert "timed out" in errors["d_hang.obj"]
    for name in ("a", "c", "e"):
        assert (out / f"{name}.obj").read_text() == f"subdivided {name}.obj"
        assert json.loads((out / f"{name}.obj.json").read_text())["status"] == "ok"
    assert json.loads((out / "b_crash.obj.json").read_text())["status"] == "failed"
    assert not list(out.glob(".batch-worker-*")) and not list(out.glob(".tmp-*"))
    assert "FAILED b_crash.obj" in capsys.readouterr().err


def test_all_good_exits_0_and_quiet_prints_one_line(tmp_path, stand_in, capsys):
    assets = make_tree(tmp_path / "in", ["x/a.obj", "b.obj"])
    out = tmp_path / "out"
    assert batch.run([str(assets), "--out", str(out), "--quiet"]) == batch.EXIT_OK
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("2/2 assets ok, 0 failed")
    assert (out / "x/a.obj").exists()


def test_existing_outputs_and_inputs_are_never_overwritten_unasked(tmp_path, stand_in):
    assets = make_tree(tmp_path / "in", ["a.obj", "b.obj"])
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.obj").write_text("precious")
    assert batch.run([str(assets), "--out", str(out)]) == batch.EXIT_FAILED
    assert (out / "a.obj").read_text() == "precious"
    assert "exists" in json.loads((out / "a.obj.json").read_text())["error"]
    assert (out / "b.obj").read_text() == "subdivided b.obj"
    assert batch.run([str(assets), "--out", str(out), "--overwrite"]) == batch.EXIT_OK
    assert (out / "a.obj").read_text() == "subdivided a.obj"
    # out == in: the inputs themselves are refused without --overwrite-inputs
    assert batch.run([str(assets), "--out", str(assets), "--overwrite"]) == batch.EXIT_FAILED
    assert (assets / "a.obj").read_text() == "x"


def test_shards_of_a_run_together_process_everything_once(tmp_path, stand_in):
    names = [f"dir{k % 3}/asset{k}.obj" for k in range(12)]
    assets = make_tree(tmp_path / "in", names)
    out = tmp_path / "out"
    seen = []
    for index in (1, 2, 3):
        batch.run([str(assets), "--out", str(out), "--shard", f"{index}/3", "--quiet"])
        summary = json.loads((out / f"batch-summary-shard-{index}-of-3.json").read_text())
        seen += [Path(f["input"]).relative_to(assets).as_posix() for f in summary["files"]]
    assert sorted(seen) == sorted(names)


def test_colliding_outputs_fail_all_but_the_first(tmp_path, stand_in):
    assets = make_tree(tmp_path / "in", ["car.obj", "car.ply", "car.stl"])
    out = tmp_path / "out"
    assert batch.run([str(assets), "--out", str(out), "--format", "obj"]) == batch.EXIT_FAILED
    summary = json.loads((out / "batch-summary.json").read_text())
    assert [f["status"] for f in summary["files"]] == ["ok", "failed", "failed"]
    assert (out / "car.obj").read_text() == "subdivided car.obj"
    for name, status in (("car.obj", "ok"), ("car.ply", "failed"), ("car.stl", "failed")):
        assert json.loads((out / f"{name}.json").read_text())["status"] == status


def test_a_missing_input_fails_with_its_name(tmp_path, stand_in):
    out = tmp_path / "out"
    code = batch.run([str(tmp_path / "nope.obj"), "--out", str(out)])
    assert code == batch.EXIT_FAILED
    summary = json.loads((out / "batch-summary.json").read_text())
    assert "no such file" in summary["files"][0]["error"]
