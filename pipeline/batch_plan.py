# SPDX-License-Identifier: GPL-3.0-or-later
"""The batch run's plan, made before any worker starts: which assets (found,
sorted, sharded), where each one's output and summary go, which outputs are
already there, and which of those are up to date (``--skip-existing``).

An asset is *up to date* when its summary says ``ok``, records the same job
(scheme, levels, options, overrides, comparison), the SHA-256 of the input it
was made from equals the input's now (in-place runs: the input is the output
it recorded), and the output's SHA-256 equals the one the summary recorded.
"""

import hashlib
import os
from pathlib import Path

from .batch_job import INPUT_FORMATS, format_of
from .files import read_json
from .jsonable import jsonable

__all__ = ["discover", "shard_of", "output_path", "summary_path", "make_tasks", "sha256",
           "job_record", "is_up_to_date", "collision"]


def discover(inputs):
    """[(source path, relative path)] sorted by relative path, each file once."""
    found = {}
    for given in inputs:
        given = Path(given)
        if given.is_dir():
            for path in given.rglob("*"):
                if path.is_file() and format_of(path) in INPUT_FORMATS:
                    found.setdefault(path.resolve(), path.relative_to(given).as_posix())
        else:            # a file (or a missing path: it fails as an asset, with its name)
            found.setdefault(given.resolve() if given.exists() else given, given.name)
    return sorted(((source, relative) for source, relative in found.items()),
                  key=lambda item: (item[1], str(item[0])))


def shard_of(relative, count):
    """1-based shard of an asset: a hash of its relative path, stable everywhere."""
    digest = hashlib.sha1(relative.encode("utf-8")).hexdigest()
    return int(digest, 16) % count + 1


def output_path(out_dir, relative, fmt):
    relative = Path(relative)
    return Path(out_dir) / relative.with_suffix("." + (fmt or format_of(relative)))


def summary_path(out_dir, relative):
    """Each asset's summary is named after its input (inputs are unique;
    outputs of different formats might not be): OUT/<relative input>.json."""
    return Path(out_dir) / (relative + ".json")


def make_tasks(inputs, out_dir, fmt, shard):
    """The tasks of shard ``(index, count)``: dicts of source, relative,
    destination and summary paths (str), in order."""
    index, count = shard
    return [{"source": str(source), "relative": relative,
             "destination": str(output_path(out_dir, relative, fmt)),
             "summary": str(summary_path(out_dir, relative))}
            for source, relative in discover(inputs) if shard_of(relative, count) == index]


def sha256(path):
    """Hex SHA-256 of a file's bytes, read in blocks; None if it cannot be read."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as stream:
            for block in iter(lambda: stream.read(1 << 20), b""):
                digest.update(block)
    except OSError:
        return None
    return digest.hexdigest()


def job_record(job):
    """What a summary records of the job: everything that shapes the output
    (not ``overwrite``), as plain JSON."""
    return jsonable({k: v for k, v in job.items() if k != "overwrite"})


def is_up_to_date(task, job):
    """True when the task's output and summary exist and match its input and
    ``job`` (module docstring)."""
    summary = read_json(task["summary"])
    if not isinstance(summary, dict) or summary.get("status") != "ok":
        return False
    if summary.get("job") != job_record(job) or not summary.get("output_sha256"):
        return False
    output = sha256(task["destination"])
    if output != summary["output_sha256"]:
        return False
    if _same_path(task["source"], task["destination"]):
        return True                    # in place: the input is the recorded output
    return sha256(task["source"]) == summary.get("input_sha256")


def collision(task, claimed):
    """Two inputs that would write the same output (car.obj and car.ply with
    --format glb): the first in order keeps it, the others get this error."""
    first = claimed.setdefault(_path_key(task["destination"]), task["relative"])
    if first != task["relative"]:
        return (f"{task['destination']}: {first} writes this output too; "
                f"put them in separate folders or keep their formats")
    return None


def _path_key(path):
    return os.path.normcase(os.path.abspath(path))


def _same_path(a, b):
    return Path(a).resolve() == Path(b).resolve()
