# SPDX-License-Identifier: GPL-3.0-or-later
"""The batch run's workers: processes that each take a fixed share of the
assets in order, restarted with the rest when one crashes or an asset runs
over the timeout (that asset alone fails).

A worker is ``tools/batch.py --worker PLAN`` in this interpreter (Python with
the bpy module, or the Blender binary in background mode); it calls
``worker_main(PLAN, operators.batch_io.process_file)``. The plan is a JSON
file: the job, the tasks (source, relative path, destination, summary path),
whether inputs may be replaced, and the progress file the worker appends each
finished summary to (one JSON line), which is how this process follows it.
Both files are temporary, in the output folder, and removed with the worker.

Each summary records what resuming (``batch_plan.is_up_to_date``) compares:
the job, the SHA-256 of the input and of the output. A failed summary never
replaces an ``ok`` one whose output is still there unless the job overwrites
(``write_summary``).
"""

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .batch_job import format_of, new_summary
from .batch_plan import job_record, sha256
from .files import read_json, write_json

__all__ = ["worker_command", "estimated_seconds", "free_cores", "auto_jobs", "run_workers",
           "Worker", "worker_main", "failed_summary", "write_summary", "POLL_S", "START_S",
           "ASSET_S", "BYTE_S"]

POLL_S = 0.1
# --jobs auto (measured with bpy 5.0.1 on 2 cores, README "Batch processing"):
START_S = 1.5         # CPU seconds a worker takes to start (Python, bpy, the add-on)
ASSET_S = 0.015       # per asset (factory reset, import, export set-up)
BYTE_S = 1.2e-7       # per input byte per 4**levels (OBJ, Loop)


def failed_summary(task, error):
    """The summary of a task that failed before or outside ``process_file``."""
    return {"relative": task["relative"],
            **new_summary(task["source"], format_of(task["destination"]), error)}


def write_summary(task, summary, job):
    """Write a task's summary, unless it failed and would replace an ``ok``
    summary whose output still exists while ``job`` does not overwrite (the
    refusal of an output that appeared meanwhile). Returns True if written."""
    if summary["status"] != "ok" and not job.get("overwrite"):
        old = read_json(task["summary"])
        if isinstance(old, dict) and old.get("status") == "ok" \
                and Path(task["destination"]).is_file():
            return False
    write_json(task["summary"], summary)
    return True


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


def estimated_seconds(tasks, levels):
    """CPU seconds the assets of ``tasks`` should take in a worker at
    ``levels``: ``ASSET_S`` each plus ``BYTE_S`` per input byte per 4**levels
    (what the output's size grows with), measured on OBJ assets (README)."""
    size = sum(_size(task["source"]) for task in tasks)
    return len(tasks) * ASSET_S + BYTE_S * size * 4 ** max(int(levels), 0)


def free_cores():
    """Cores this process may use that other processes do not keep busy
    (the 1-minute load average), at least 1."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:                 # not on Linux
        cores = os.cpu_count() or 1
    try:
        busy = os.getloadavg()[0]
    except (AttributeError, OSError):
        busy = 0.0
    return max(1, min(cores, int(cores - busy + 0.5)))


def auto_jobs(tasks, levels, cores=None):
    """``--jobs auto``: a worker per free core, but only as many as have at
    least ``START_S`` seconds of work each (a worker costs that much to start,
    which is a loss when the work is small or the cores are busy)."""
    cores = free_cores() if cores is None else cores
    per_start = int(estimated_seconds(tasks, levels) // START_S)
    return max(1, min(cores, len(tasks), per_start))


def _size(path):
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


def run_workers(tasks, job, args, jobs):
    """Yield each task's summary as its worker finishes it (order of completion)."""
    shares = [tasks[k::jobs] for k in range(jobs)]
    workers = [Worker(share, job, args) for share in shares if share]
    try:
        while workers:
            for worker in list(workers):
                yield from worker.poll()
                if worker.finished:
                    workers.remove(worker)
            time.sleep(POLL_S)
    finally:                  # finished, or interrupted: no worker or plan file left
        for worker in workers:
            worker.kill()
            if not worker.finished:
                worker.cleanup()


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
        self.plan = Path(plan)
        self.progress = self.plan.with_suffix(".progress")
        self.progress.write_bytes(b"")
        self.read_up_to = 0
        with os.fdopen(handle, "w") as stream:
            json.dump({"job": self.job, "tasks": self.remaining, "progress": str(self.progress),
                       "in_place": self.args.overwrite_inputs}, stream)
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
            write_summary(task, summary, self.job)
            done.append(summary)
        self.cleanup()
        self._start()                     # the rest, in a new worker
        return done

    def _collect(self):
        """The summaries the worker appended to its progress file since the
        last call (whole lines only), in the order of its tasks."""
        with open(self.progress, "rb") as stream:
            stream.seek(self.read_up_to)
            data = stream.read()
        lines = data.split(b"\n")[:-1]            # the last piece is not finished yet
        done = []
        for line in lines:
            self.read_up_to += len(line) + 1
            summary = json.loads(line)
            if not self.remaining or summary.get("relative") != self.remaining[0]["relative"]:
                continue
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

    def cleanup(self):
        """Remove this worker's plan and progress files."""
        self.plan.unlink(missing_ok=True)
        self.progress.unlink(missing_ok=True)
        self.log.close()


def worker_main(plan_path, process_file):
    """Process the tasks of one plan with ``process_file(src, dst, job)``
    (``operators.batch_io.process_file``, in Blender); each summary is written
    as soon as it is done."""
    plan = json.loads(Path(plan_path).read_text())
    job = plan["job"]
    with open(plan["progress"], "a", encoding="utf-8") as progress:
        for task in plan["tasks"]:
            source, destination = Path(task["source"]), Path(task["destination"])
            digest = sha256(source)
            try:
                if plan.get("in_place") and destination.resolve() == source.resolve():
                    summary = _process_in_place(process_file, source, job)
                else:
                    summary = process_file(source, destination, job)
            except Exception as err:   # process_file never raises; this is the last guard
                summary = failed_summary(task, f"{source}: {type(err).__name__}: {err}")
            summary.update(relative=task["relative"], job=job_record(job),
                           input_sha256=digest, output_sha256=None)
            if summary["status"] == "ok":
                summary["output_sha256"] = sha256(summary["output"])
            write_summary(task, summary, job)
            progress.write(json.dumps(summary) + "\n")
            progress.flush()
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
