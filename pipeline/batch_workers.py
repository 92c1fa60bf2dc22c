# SPDX-License-Identifier: GPL-3.0-or-later
"""The batch run's workers: processes that each take a fixed share of the
assets in order, restarted with the rest when one crashes or an asset runs
over the timeout (that asset alone fails).

A worker is ``tools/batch.py --worker PLAN`` in this interpreter (Python with
the bpy module, or the Blender binary in background mode); it calls
``worker_main(PLAN, operators.batch_io.process_file)``. The plan is a JSON
file: the job, the tasks (source, relative path, destination, summary path)
and whether inputs may be replaced.
"""

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .batch_job import format_of, new_summary
from .files import read_json, write_json

__all__ = ["worker_command", "run_workers", "Worker", "worker_main", "failed_summary",
           "POLL_S"]

POLL_S = 0.1


def failed_summary(task, error):
    """The summary of a task that failed before or outside ``process_file``."""
    return {"relative": task["relative"],
            **new_summary(task["source"], format_of(task["destination"]), error)}


def worker_command():
    """How to start this script again: the same Python, or the Blender binary."""
    script = str(Path(__file__).resolve().parent.parent / "tools" / "batch.py")
    binary = _blender_binary()
    if binary:
        return [binary, "--background", "--factory-startup", "--python", script, "--"]
    return [sys.executable, script]


def _blender_binary():
    """The Blender executable when this runs inside one (not the bpy module)."""
    bpy = sys.modules.get("bpy")
    path = getattr(getattr(bpy, "app", None), "binary_path", "") if bpy else ""
    if path and Path(path).resolve() == Path(sys.executable).resolve():
        return path
    return ""


def run_workers(tasks, job, args):
    """Yield each task's summary as its worker finishes it (order of completion)."""
    shares = [tasks[k::args.jobs] for k in range(args.jobs)]
    workers = [Worker(share, job, args) for share in shares if share]
    try:
        while workers:
            for worker in list(workers):
                yield from worker.poll()
                if worker.finished:
                    workers.remove(worker)
            time.sleep(POLL_S)
    finally:
        for worker in workers:
            worker.kill()


class Worker:
    """One worker process over a fixed list of tasks, restarted after a crash or
    a timeout with the tasks that remain."""

    def __init__(self, tasks, job, args):
        self.remaining = list(tasks)
        self.job, self.args = job, args
        self.process = None
        self.finished = False
        self.task_started = None
        self._start()

    def _start(self):
        if not self.remaining:
            self.finished = True
            return
        handle, plan = tempfile.mkstemp(prefix=".batch-worker-", suffix=".json",
                                        dir=self.args.out)
        with os.fdopen(handle, "w") as stream:
            json.dump({"job": self.job, "tasks": self.remaining,
                       "in_place": self.args.overwrite_inputs}, stream)
        self.plan = Path(plan)
        self.log = tempfile.TemporaryFile()
        self.process = subprocess.Popen(worker_command() + ["--worker", plan],
                                        stdout=self.log, stderr=subprocess.STDOUT)
        self.task_started = time.perf_counter()

    def poll(self):
        """Summaries that appeared since the last poll."""
        code = self.process.poll()        # first: a worker that exited has written all it will
        done = self._collect()
        timed_out = (code is None and self.remaining
                     and time.perf_counter() - self.task_started > self.args.timeout)
        if code is None and not timed_out:
            return done
        if timed_out:
            self.kill()
        if self.remaining:
            # The worker died (crash, kill) or stopped on the first remaining task.
            task = self.remaining.pop(0)
            if timed_out:
                reason = f"timed out after {self.args.timeout:g} s"
            elif code != 0:
                reason = f"Blender stopped while processing it (exit code {code})"
            else:
                reason = "the worker ended without writing its summary"
            reason += "" if timed_out else self._log_tail()
            summary = failed_summary(task, f"{task['source']}: {reason}")
            write_json(task["summary"], summary)
            done.append(summary)
        self._cleanup()
        self._start()                     # the rest, in a new worker
        return done

    def _collect(self):
        done = []
        while self.remaining:
            task = self.remaining[0]
            summary = read_json(task["summary"])
            if summary is None or summary.get("relative") != task["relative"] \
                    or summary.get("run") != str(self.plan):
                break
            done.append(summary)
            self.remaining.pop(0)
            self.task_started = time.perf_counter()
        return done

    def _log_tail(self):
        self.log.seek(0)
        lines = self.log.read().decode("utf-8", "replace").strip().splitlines()
        return f"; last output: {lines[-1][:300]}" if lines else ""

    def kill(self):
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait()

    def _cleanup(self):
        self.plan.unlink(missing_ok=True)
        self.log.close()


def worker_main(plan_path, process_file):
    """Process the tasks of one plan with ``process_file(src, dst, job)``
    (``operators.batch_io.process_file``, in Blender); each summary is written
    as soon as it is done."""
    plan = json.loads(Path(plan_path).read_text())
    for task in plan["tasks"]:
        source, destination = Path(task["source"]), Path(task["destination"])
        try:
            if plan.get("in_place") and destination.resolve() == source.resolve():
                summary = _process_in_place(process_file, source, plan["job"])
            else:
                summary = process_file(source, destination, plan["job"])
        except Exception as err:   # process_file never raises; this is the last guard
            summary = failed_summary(task, f"{source}: {type(err).__name__}: {err}")
        summary["relative"] = task["relative"]
        summary["run"] = str(plan_path)
        write_json(task["summary"], summary)
    return 0


def _process_in_place(process_file, source, job):
    """--overwrite-inputs: write next to the input, then replace it."""
    handle, temp = tempfile.mkstemp(prefix=".batch-", suffix=source.suffix, dir=source.parent)
    os.close(handle)
    os.unlink(temp)
    summary = process_file(source, Path(temp), dict(job, overwrite=False))
    if summary["status"] == "ok":
        os.replace(temp, source)
        summary["output"] = str(source)
    return summary
