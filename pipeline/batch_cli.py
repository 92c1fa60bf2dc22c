# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch processing for pipelines and CI: subdivide many asset files headless
(the command line; ``batch_workers.py`` runs the workers, and
``operators/batch_io.py`` processes each asset inside Blender).

    .venv/bin/python tools/batch.py ASSET_OR_FOLDER... --out OUT [--scheme loop] [--levels 2]
    blender --background --factory-startup --python tools/batch.py -- ASSET_OR_FOLDER... --out OUT

How a run goes:

- **Discovery.** Files and folders (searched recursively) with the extensions
  of ``batch_job.INPUT_FORMATS``, sorted by their path relative to the folder
  given, so every run and every machine sees the same list.
- **Sharding.** ``--shard i/n`` keeps the assets whose relative path hashes
  (SHA-1) to ``i`` of ``n``: deterministic across machines, and an asset
  keeps its shard when others are added. Shards 1..n together cover every
  asset exactly once.
- **Workers.** This process never imports ``bpy``'s scene state itself: it
  starts ``--jobs`` worker processes (the same interpreter: this Python, or
  the Blender binary in background mode), each given a fixed share of the
  assets in order. A worker calls ``operators.batch_io.process_file`` per asset and
  writes that asset's JSON summary atomically. If a worker dies (a crash in
  an importer) or an asset exceeds ``--timeout``, the asset it was on is
  marked failed and a new worker continues with the rest: one bad file never
  stops the run.
- **Outputs** go to ``OUT/<relative path>`` with the chosen format's suffix,
  written atomically by ``process_file``; existing outputs are refused unless
  ``--overwrite``; an output that would replace an input is refused unless
  ``--overwrite-inputs``; two inputs that would write one output (car.obj and
  car.ply with ``--format glb``): the first keeps it, the others fail. Each
  asset gets ``OUT/<relative input path>.json``; the
  run gets ``OUT/batch-summary[-shard-i-of-n].json``.
- **Exit code**: 0 when every asset succeeded (or there was none), 1 when any
  failed (the others are still processed), 2 for a bad command line.
"""

import argparse
import hashlib
import os
import sys
import time
from pathlib import Path

from .batch_job import INPUT_FORMATS, format_of
from .batch_workers import failed_summary, run_workers
from .files import write_json

__all__ = ["build_parser", "script_arguments", "parse_value", "parse_pairs", "parse_override",
           "parse_shard", "make_job", "discover", "shard_of", "output_path", "summary_path",
           "run", "main", "Reporter", "EXIT_OK", "EXIT_FAILED", "EXIT_USAGE"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


# ============================================================ command line
def build_parser():
    parser = argparse.ArgumentParser(
        prog="batch.py", description="Subdivide many asset files with a subdivision scheme.",
        epilog="Under Blender: blender --background --factory-startup --python "
               "tools/batch.py -- <these arguments>")
    parser.add_argument("inputs", nargs="+", type=Path,
                        help="asset files or folders (searched recursively) of "
                             + ", ".join(f".{f}" for f in INPUT_FORMATS))
    parser.add_argument("--out", required=True, type=Path, help="output folder")
    parser.add_argument("--scheme", default="catmull_clark")
    parser.add_argument("--levels", type=int, default=1)
    parser.add_argument("--format", choices=INPUT_FORMATS, default=None,
                        help="output format (default: each input's own)")
    parser.add_argument("--boundary", default="edge_only",
                        choices=("edge_only", "edge_and_corner"))
    parser.add_argument("--uv-smooth", default="preserve_boundaries")
    parser.add_argument("--limit", action="store_true", help="vertices on the limit surface")
    parser.add_argument("--no-creases", action="store_true", help="ignore edge/vertex creases")
    parser.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                        help="a scheme option, e.g. tension=0.05 (repeatable)")
    parser.add_argument("--override", action="append", default=[],
                        metavar="PATTERN:KEY=VALUE[,KEY=VALUE]",
                        help="per-object settings for objects whose name matches the "
                             "fnmatch PATTERN, e.g. 'Wheel*:levels=3,scheme=loop' or "
                             "'Proxy*:skip' (repeatable; later ones win)")
    parser.add_argument("--compare", action="store_true",
                        help="also compare each object with Blender's Catmull-Clark")
    parser.add_argument("--jobs", "-j", type=int, default=1, help="worker processes")
    parser.add_argument("--shard", default="1/1", metavar="I/N",
                        help="process only shard I of N (1-based)")
    parser.add_argument("--timeout", type=float, default=600.0,
                        help="seconds one asset may take before it is failed")
    parser.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    parser.add_argument("--overwrite-inputs", action="store_true",
                        help="allow an output to replace its input (in-place runs)")
    parser.add_argument("--quiet", "-q", action="store_true",
                        help="print only failures and the final line")
    parser.add_argument("--dry-run", action="store_true",
                        help="list what would be processed, and where it would go")
    return parser


def script_arguments(argv):
    """The arguments meant for this script: after "--" under Blender."""
    argv = list(sys.argv[1:] if argv is None else argv)
    return argv[argv.index("--") + 1:] if "--" in argv else argv


def parse_value(text):
    """'3' -> 3, '0.5' -> 0.5, 'true' -> True, other text stays text."""
    lowered = text.strip().lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text.strip()


def parse_pairs(text, what):
    pairs = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        if item == "skip":
            pairs["skip"] = True
            continue
        if "=" not in item:
            raise ValueError(f"{what}: expected KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        pairs[key.strip().replace("-", "_")] = parse_value(value)
    return pairs


def parse_override(text):
    if ":" not in text:
        raise ValueError(f"--override {text!r}: expected PATTERN:KEY=VALUE[,...] or PATTERN:skip")
    pattern, rest = text.split(":", 1)
    return pattern, parse_pairs(rest, f"--override {text!r}")


def parse_shard(text):
    try:
        index, count = (int(part) for part in text.split("/"))
    except ValueError:
        raise ValueError(f"--shard {text!r}: expected I/N, e.g. 2/4") from None
    if not 1 <= index <= count:
        raise ValueError(f"--shard {text!r}: I must be between 1 and N")
    return index, count


def make_job(args):
    options = {"boundary": args.boundary, "limit": args.limit,
               "use_creases": not args.no_creases, "uv_smooth": args.uv_smooth}
    for text in args.option:
        options.update(parse_pairs(text, f"--option {text!r}"))
    return {"scheme": args.scheme, "levels": args.levels, "options": options,
            "overrides": [parse_override(text) for text in args.override],
            "compare": args.compare, "overwrite": args.overwrite}


# =============================================================== the assets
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


# ================================================================= the run
def run(argv=None):
    arguments = script_arguments(argv)
    parser = build_parser()
    args = parser.parse_args(arguments)
    try:
        index, count = parse_shard(args.shard)
        job = make_job(args)
        if args.levels < 0 or args.jobs < 1:
            raise ValueError("--levels must be 0 or more and --jobs 1 or more")
    except ValueError as err:
        parser.error(str(err))   # exits with 2
    assets = [(src, rel) for src, rel in discover(args.inputs) if shard_of(rel, count) == index]
    tasks = []
    for source, relative in assets:
        destination = output_path(args.out, relative, args.format)
        tasks.append({"source": str(source), "relative": relative,
                      "destination": str(destination),
                      "summary": str(summary_path(args.out, relative))})
    report = Reporter(len(tasks), quiet=args.quiet)
    if args.dry_run:
        for task in tasks:
            print(f"{task['source']} -> {task['destination']}")
        return EXIT_OK
    started = time.perf_counter()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    results = {}
    pending = []
    claimed = {}                      # output path -> the first asset that writes it
    for task in tasks:
        refusal = _refusal(task, args) or _collision(task, claimed)
        if refusal:
            results[task["relative"]] = failed_summary(task, refusal)
            write_json(task["summary"], results[task["relative"]])
            report.done(results[task["relative"]])
        else:
            pending.append(task)
    for summary in run_workers(pending, job, args):
        results[summary["relative"]] = summary
        report.done(summary)
    ordered = [results[task["relative"]] for task in tasks]
    failed = [s for s in ordered if s["status"] != "ok"]
    run_summary = {"shard": f"{index}/{count}", "scheme": args.scheme, "levels": args.levels,
                   "assets": len(ordered), "failed": len(failed),
                   "seconds": round(time.perf_counter() - started, 3),
                   "files": [{"input": s["input"], "output": s["output"], "status": s["status"],
                              "error": s["error"]} for s in ordered]}
    name = "batch-summary.json" if count == 1 else f"batch-summary-shard-{index}-of-{count}.json"
    write_json(Path(args.out) / name, run_summary)
    report.finish(len(ordered), len(failed), run_summary["seconds"], Path(args.out) / name)
    return EXIT_FAILED if failed else EXIT_OK


def _refusal(task, args):
    source, destination = Path(task["source"]), Path(task["destination"])
    if not source.is_file():
        return f"{source}: no such file"
    if format_of(source) not in INPUT_FORMATS:
        return f"{source}: not an asset file (expected {', '.join(INPUT_FORMATS)})"
    if destination.resolve() == source.resolve() and not args.overwrite_inputs:
        return (f"{destination}: the output would replace its input; "
                f"use another --out or --overwrite-inputs")
    if destination.exists() and not (args.overwrite or args.overwrite_inputs):
        return f"{destination}: exists; use --overwrite to replace it"
    return None


def _collision(task, claimed):
    """Two inputs that would write the same output (car.obj and car.ply with
    --format glb): the first in order keeps it, the others fail."""
    key = os.path.normcase(os.path.abspath(task["destination"]))
    first = claimed.setdefault(key, task["relative"])
    if first != task["relative"]:
        return (f"{task['destination']}: {first} writes this output too; "
                f"put them in separate folders or keep their formats")
    return None


def _failed(task, error):
    return {"relative": task["relative"], "input": task["source"], "output": None,
            "format": format_of(task["destination"]), "status": "failed", "error": error,
            "warnings": [], "seconds": 0.0, "objects": []}


class Reporter:
    """A progress bar on a terminal, a line per asset otherwise, or (quiet)
    only failures and the last line."""

    def __init__(self, total, quiet=False, stream=None):
        self.total, self.quiet = total, quiet
        self.stream = stream or sys.stderr
        self.bar = self.stream.isatty() and not quiet
        self.count = self.failures = 0

    def done(self, summary):
        self.count += 1
        failed = summary["status"] != "ok"
        self.failures += failed
        name = summary.get("relative") or summary["input"]
        if self.bar:
            width = 30
            filled = width * self.count // max(self.total, 1)
            self.stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] "
                              f"{self.count}/{self.total} {self.failures} failed  {name[:40]:<40}")
            if failed:
                self.stream.write(f"\nFAILED {name}: {summary['error']}\n")
        elif failed:
            self.stream.write(f"FAILED {name}: {summary['error']}\n")
        elif not self.quiet:
            objects = summary.get("objects") or []
            faces = sum(o.get("faces_out") or 0 for o in objects)
            self.stream.write(f"ok {name} -> {summary['output']} ({len(objects)} object(s), "
                              f"{faces} faces, {summary['seconds']:.2f} s)\n")
        self.stream.flush()

    def finish(self, total, failed, seconds, summary_file):
        if self.bar:
            self.stream.write("\n")
        self.stream.write(f"{total - failed}/{total} assets ok, {failed} failed in "
                          f"{seconds:.1f} s; summary: {summary_file}\n")
        self.stream.flush()


def main(argv=None):
    return run(argv)
