"""The batch runner's own logic, without Blender: discovery, shards, the command
line, and what happens when a worker crashes or hangs (a stand-in worker).

The real per-file work (Blender's importers and exporters) is tested in
tests/blender/test_batch_io_blender.py, the whole command in tests/blender/test_batch_blender.py.
"""

import json
import os
import stat
import sys
import textwrap
from pathlib import Path

import pytest

from subdivision_schemes.pipeline import batch_cli as batch
from subdivision_schemes.pipeline import batch_plan, batch_workers


def make_tree(root, names):
    for name in names:
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("x")
    return root


def test_discovery_is_sorted_recursive_and_filtered(tmp_path):
    make_tree(tmp_path, ["b/car.OBJ", "a/tree.glb", "a/deep/rock.ply", "readme.txt",
                         "z.blend", "b/notes.md", "c.stl", "d.gltf"])
    found = batch_plan.discover([tmp_path])
    assert [rel for _, rel in found] == ["a/deep/rock.ply", "a/tree.glb", "b/car.OBJ",
                                         "c.stl", "d.gltf", "z.blend"]
    # a file given directly, and the same file twice: once
    again = batch_plan.discover([tmp_path / "c.stl", tmp_path / "c.stl", tmp_path / "a"])
    assert [rel for _, rel in again] == ["c.stl", "deep/rock.ply", "tree.glb"]


@pytest.mark.parametrize("count", [1, 2, 3, 7])
def test_shards_cover_every_asset_exactly_once(count):
    names = [f"set{k % 5}/asset_{k:03d}.obj" for k in range(200)]
    shards = [[n for n in names if batch_plan.shard_of(n, count) == i] for i in range(1, count + 1)]
    assert sorted(sum(shards, [])) == sorted(names)
    assert sum(len(s) for s in shards) == len(names)
    if count > 1:
        assert all(shards)                         # a hash spreads them
    # an asset keeps its shard when others are added
    assert [batch_plan.shard_of(n, count) for n in names] == \
        [batch_plan.shard_of(n, count) for n in names + ["new.obj"]][:len(names)]


def test_shard_is_the_same_in_every_process():
    # SHA-1 of the relative path: not Python's salted hash()
    assert batch_plan.shard_of("cars/red.glb", 4) == int(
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


@pytest.mark.parametrize("extra, words", [
    (["--scheme", "nosuch"],
     "--scheme: unknown scheme 'nosuch'; choose one of simple, catmull_clark, loop"),
    (["--option", "speed=2"], "--option speed=2: catmull_clark has no option 'speed'"),
    (["--scheme", "butterfly", "--option", "tension=abc"],
     "--option tension=abc: tension must be a number, got 'abc'"),
    (["--scheme", "butterfly", "--option", "tension=5"], "--option tension=5: tension must be in"),
    (["--scheme", "loop", "--option", "beta=nosuch"], "--option beta=nosuch: beta must be one of"),
    (["--override", "Wheel*:scheme=nosuch"],
     "--override 'Wheel*:scheme=nosuch': unknown scheme 'nosuch'"),
    (["--scheme", "butterfly", "--option", "tension=0.05", "--override", "Hair*:scheme=loop"],
     "--override 'Hair*:scheme=loop': loop has no option 'tension'"),
    (["--override", "A*:levels=-2"], "--override 'A*:levels=-2': levels must be 0 or more, got -2"),
    (["--override", "A*:limit=maybe"], "limit must be true or false, got 'maybe'"),
    (["--levels", "-1"], "--levels: levels must be 0 or more, got -1"),
    (["--jobs", "0"], "argument --jobs/-j: must be 1 or more, got 0"),
    (["--jobs", "many"], "argument --jobs/-j: expected a number or 'auto', got 'many'"),
    (["--uv-smooth", "wrong"], "argument --uv-smooth: invalid choice: 'wrong'"),
    (["--timeout", "0"], "--timeout 0: must be more than 0 seconds"),
    (["--overwrite", "--skip-existing"], "--overwrite and --skip-existing: choose one"),
])
def test_bad_command_line_exits_2_before_any_worker(tmp_path, capsys, monkeypatch, extra,
                                                    words):
    assets = make_tree(tmp_path / "in", ["a.obj"])
    monkeypatch.setattr(batch_workers, "worker_command", lambda: pytest.fail("a worker started"))
    with pytest.raises(SystemExit) as exit_:
        batch.run([str(assets), "--out", str(tmp_path / "out"), *extra])
    assert exit_.value.code == batch.EXIT_USAGE
    assert words in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_valid_overrides_and_options_pass_the_checks(tmp_path, stand_in):
    assets = make_tree(tmp_path / "in", ["a.obj"])
    assert batch.run([str(assets), "--out", str(tmp_path / "out"), "--scheme", "butterfly",
                      "--option", "tension=0.05", "--override", "Proxy*:skip",
                      "--override", "Wheel*:levels=3,tension=0.1,triangulate=false",
                      "--override", "Body*:scheme=kobbelt,limit=true"]) == batch.EXIT_OK


def test_arguments_after_double_dash_under_blender():
    assert batch.script_arguments(["blender", "-b", "--python", "x.py", "--", "a", "--out", "o"]) \
        == ["a", "--out", "o"]
    assert batch.script_arguments(["a", "--out", "o"]) == ["a", "--out", "o"]


def test_output_paths_keep_the_tree_and_take_the_format(tmp_path):
    assert batch_plan.output_path(tmp_path, "a/b/car.obj", "glb") == tmp_path / "a/b/car.glb"
    assert batch_plan.output_path(tmp_path, "a/car.ply", None) == tmp_path / "a/car.ply"
    assert batch_plan.summary_path(tmp_path, "a/car.obj") == tmp_path / "a/car.obj.json"


# ----------------------------------------------- workers, with a stand-in
# What a worker does, without Blender: batch_workers.worker_main with a
# process_file that writes a text file ("crash" and "hang" in a name crash or
# hang the worker; "warn" adds an asset and an object warning).
STAND_IN = textwrap.dedent('''
    import os, sys, time
    from pathlib import Path
    sys.path.insert(0, {tools!r})
    from addon_package import load_addon
    load_addon()
    from subdivision_schemes.pipeline.batch_workers import worker_main

    def process_file(source, destination, job):
        name = source.name
        if "crash" in name:
            os._exit(139)
        if "hang" in name:
            time.sleep(60)
        destination.parent.mkdir(parents=True, exist_ok=True)
        destination.write_text("subdivided " + name)
        warn = "warn" in name
        return {{"input": str(source), "output": str(destination), "format": "obj",
                 "status": "ok", "error": None, "seconds": 0.0,
                 "warnings": ["stitched 15 vertices"] if warn else [],
                 "objects": [{{"name": "Body", "faces_out": 24,
                              "warnings": ["custom normals not carried"] if warn else []}}]}}

    sys.exit(worker_main(Path(sys.argv[sys.argv.index("--worker") + 1]), process_file))
''').format(tools=str(Path(__file__).resolve().parents[2] / "tools"))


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


def files_of(folder):
    """{relative path: bytes} of every file under ``folder``."""
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_existing_outputs_and_inputs_are_never_overwritten_unasked(tmp_path, stand_in, capsys):
    """Outputs that exist, or would replace their input, refuse the whole run
    before any worker starts (exit 2), and nothing is written."""
    assets = make_tree(tmp_path / "in", ["a.obj", "b.obj"])
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.obj").write_text("precious")
    before = files_of(out)
    assert batch.run([str(assets), "--out", str(out)]) == batch.EXIT_USAGE
    err = capsys.readouterr().err
    assert f"1 output(s) ({out / 'a.obj'}) exist already (nothing was written)" in err
    assert "--skip-existing" in err and "--overwrite" in err
    assert files_of(out) == before
    assert batch.run([str(assets), "--out", str(out), "--overwrite"]) == batch.EXIT_OK
    assert (out / "a.obj").read_text() == "subdivided a.obj"
    # out == in: the inputs themselves are refused without --overwrite-inputs
    inputs = files_of(assets)
    assert batch.run([str(assets), "--out", str(assets), "--overwrite"]) == batch.EXIT_USAGE
    assert "would replace their input" in capsys.readouterr().err
    assert files_of(assets) == inputs


def test_a_rerun_never_turns_a_good_artifact_red(tmp_path, stand_in, capsys):
    """Re-running without --overwrite leaves every summary as it was; with
    --skip-existing the up-to-date assets are skipped and the run is green."""
    assets = make_tree(tmp_path / "in", ["a.obj", "x/b.obj", "c_warn.obj"])
    out = tmp_path / "out"
    assert batch.run([str(assets), "--out", str(out)]) == batch.EXIT_OK
    first = files_of(out)
    assert batch.run([str(assets), "--out", str(out)]) == batch.EXIT_USAGE
    assert files_of(out) == first
    capsys.readouterr()
    assert batch.run([str(assets), "--out", str(out), "--skip-existing"]) == batch.EXIT_OK
    assert "3/3 assets ok (3 up to date, skipped), 0 failed" in capsys.readouterr().err
    again = files_of(out)
    assert {k: v for k, v in again.items() if k != "batch-summary.json"} == \
        {k: v for k, v in first.items() if k != "batch-summary.json"}
    run_summary = json.loads(again["batch-summary.json"])
    assert run_summary["failed"] == 0 and run_summary["skipped"] == 3
    assert {f["status"] for f in run_summary["files"]} == {"skipped"}
    # a changed input, a new input, a changed output: only those are not up to date
    (assets / "a.obj").write_text("changed")
    (assets / "d.obj").write_text("new")
    assert batch.run([str(assets), "--out", str(out), "--skip-existing"]) == batch.EXIT_USAGE
    err = capsys.readouterr().err
    assert f"1 output(s) ({out / 'a.obj'}) exist but are not up to date" in err
    (out / "a.obj").unlink()
    (out / "x" / "b.obj").write_text("edited by hand")
    assert batch.run([str(assets), "--out", str(out), "--skip-existing"]) == batch.EXIT_USAGE
    assert str(out / "x" / "b.obj") in capsys.readouterr().err
    (out / "x" / "b.obj").unlink()
    assert batch.run([str(assets), "--out", str(out), "--skip-existing"]) == batch.EXIT_OK
    statuses = {f["input"]: f["status"]
                for f in json.loads((out / "batch-summary.json").read_text())["files"]}
    assert statuses == {str(assets / "a.obj"): "ok", str(assets / "c_warn.obj"): "skipped",
                        str(assets / "d.obj"): "ok", str(assets / "x" / "b.obj"): "ok"}
    # other settings are not up to date either
    assert batch.run([str(assets), "--out", str(out), "--skip-existing", "--levels", "2"]) \
        == batch.EXIT_USAGE


def test_summaries_record_what_resuming_compares_and_no_temporary_file(tmp_path, stand_in):
    assets = make_tree(tmp_path / "in", ["a.obj"])
    out = tmp_path / "out"
    assert batch.run([str(assets), "--out", str(out), "--scheme", "loop"]) == batch.EXIT_OK
    summary = json.loads((out / "a.obj.json").read_text())
    assert "run" not in summary
    assert summary["input_sha256"] == batch_plan.sha256(assets / "a.obj")
    assert summary["output_sha256"] == batch_plan.sha256(out / "a.obj")
    assert summary["job"]["scheme"] == "loop" and "overwrite" not in summary["job"]
    assert sorted(p.name for p in out.iterdir()) == ["a.obj", "a.obj.json",
                                                      "batch-summary.json"]


@pytest.mark.parametrize("umask", [0o022, 0o027])
def test_summaries_have_the_outputs_mode(tmp_path, stand_in, umask):
    assets = make_tree(tmp_path / "in", ["a.obj", "b_crash.obj"])
    out = tmp_path / "out"
    old = os.umask(umask)
    try:
        batch.run([str(assets), "--out", str(out), "--quiet"])
    finally:
        os.umask(old)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in out.iterdir()}
    assert modes == dict.fromkeys(["a.obj", "a.obj.json", "b_crash.obj.json",
                                   "batch-summary.json"], 0o666 & ~umask)


def test_a_failed_summary_never_replaces_a_good_one_unless_overwriting(tmp_path):
    task = {"relative": "a.obj", "source": str(tmp_path / "a.obj"),
            "destination": str(tmp_path / "out.obj"), "summary": str(tmp_path / "a.obj.json")}
    good = {"status": "ok", "output": task["destination"]}
    failed = batch_workers.failed_summary(task, "out.obj: exists (overwrite is off)")
    batch_workers.write_summary(task, good, {})
    Path(task["destination"]).write_text("result")
    assert not batch_workers.write_summary(task, failed, {"overwrite": False})
    assert json.loads(Path(task["summary"]).read_text()) == good
    assert batch_workers.write_summary(task, failed, {"overwrite": True})
    assert json.loads(Path(task["summary"]).read_text())["status"] == "failed"
    batch_workers.write_summary(task, good, {})
    Path(task["destination"]).unlink()              # the good summary's output is gone
    assert batch_workers.write_summary(task, failed, {"overwrite": False})


def test_warnings_are_printed_unless_quiet(tmp_path, stand_in, capsys):
    assets = make_tree(tmp_path / "in", ["a_warn.obj", "b.obj"])
    assert batch.run([str(assets), "--out", str(tmp_path / "out")]) == batch.EXIT_OK
    err = capsys.readouterr().err.splitlines()
    at = next(i for i, line in enumerate(err) if line.startswith("ok a_warn.obj"))
    assert err[at + 1:at + 3] == ["  warning: stitched 15 vertices",
                                  "  warning: object 'Body': custom normals not carried"]
    assert len([line for line in err if "warning:" in line]) == 2
    assert batch.run([str(assets), "--out", str(tmp_path / "q"), "--quiet"]) == batch.EXIT_OK
    assert "warning:" not in capsys.readouterr().err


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


def test_auto_jobs_starts_a_worker_per_core_only_for_enough_work(tmp_path):
    """A worker costs START_S seconds to start: --jobs auto starts another only
    when each has at least that much (estimated) work, and never more than
    the free cores."""
    def tasks(count, size):
        made = make_tree(tmp_path / f"{count}x{size}", [f"a{k}.obj" for k in range(count)])
        for path in made.iterdir():
            path.write_bytes(b"v" * size)
        return [{"source": str(p)} for p in sorted(made.iterdir())]

    small = tasks(12, 24_000)            # 12 Suzannes: well under a second of work
    assert batch_workers.estimated_seconds(small, 2) < batch_workers.START_S
    assert batch_workers.auto_jobs(small, 2, cores=2) == 1
    big = tasks(4, 480_000)              # 4 Suzannes at level 2: about 1 s each
    assert batch_workers.auto_jobs(big, 2, cores=2) == 2
    assert batch_workers.auto_jobs(big, 2, cores=1) == 1
    assert batch_workers.auto_jobs(big, 0, cores=8) == 1
    assert batch_workers.auto_jobs(big, 4, cores=8) == 4        # no more than the assets
    assert batch_workers.auto_jobs([], 2, cores=4) == 1
    assert 1 <= batch_workers.free_cores() <= (os.cpu_count() or 1)
