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
- **Checks first.** The scheme, levels and every option and override are
  checked against ``schemes.SCHEMES`` and each scheme's options
  (``batch_job.check_settings``), and existing outputs against ``--overwrite``
  / ``--skip-existing`` (``batch_plan``), before any worker starts: a bad
  command line, or outputs that would be replaced unasked, exit with 2 and
  write nothing.
- **Workers.** This process never imports ``bpy``'s scene state itself: it
  starts ``--jobs`` worker processes (the same interpreter: this Python, or
  the Blender binary in background mode), each given a fixed share of the
  assets in order (``batch_workers``; ``--jobs auto`` picks the count). A
  worker calls ``operators.batch_io.process_file`` per asset and writes that
  asset's JSON summary atomically. If a worker dies (a crash in an importer)
  or an asset exceeds ``--timeout``, the asset it was on is marked failed and
  a new worker continues with the rest: one bad file never stops the run.
- **Outputs** go to ``OUT/<relative path>`` with the chosen format's suffix,
  written atomically by ``process_file``; an output that would replace an
  input needs ``--overwrite-inputs``; two inputs that would write one output
  (car.obj and car.ply with ``--format glb``): the first keeps it, the others
  fail. Each asset gets ``OUT/<relative input path>.json``; the run gets
  ``OUT/batch-summary[-shard-i-of-n].json``, both with the mode new files
  get (as the outputs).
- **Resuming.** ``--skip-existing`` reports an asset whose output is up to
  date (``batch_plan.is_up_to_date``) as skipped and leaves its files alone.
- **Exit code**: 0 when every asset succeeded or was up to date (or there was
  none), 1 when any failed (the others are still processed), 2 for a bad
  command line.
"""

import argparse
import sys
import time
from pathlib import Path

from ..schemes.core.errors import OptionError
from ..schemes.rules.options import BOUNDARY_MODES, UV_SMOOTH_MODES
from .batch_job import INPUT_FORMATS, SETTING_KEYS, check_settings, format_of
from .batch_log import Reporter
from .batch_plan import collision, is_up_to_date, make_tasks
from .batch_workers import auto_jobs, failed_summary, run_workers, write_summary
from .files import write_json

__all__ = ["build_parser", "script_arguments", "parse_value", "parse_pairs", "parse_override",
           "parse_shard", "parse_jobs", "make_job", "check_command_line", "run", "main",
           "EXIT_OK", "EXIT_FAILED", "EXIT_USAGE"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
_SHOWN = 5                # existing outputs named in the refusal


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
    parser.add_argument("--scheme", default="catmull_clark",
                        help="a name of schemes.SCHEMES (default catmull_clark)")
    parser.add_argument("--levels", type=int, default=1)
    parser.add_argument("--format", choices=INPUT_FORMATS, default=None,
                        help="output format (default: each input's own)")
    parser.add_argument("--boundary", default="edge_only", choices=BOUNDARY_MODES)
    parser.add_argument("--uv-smooth", default="preserve_boundaries", choices=UV_SMOOTH_MODES)
    parser.add_argument("--limit", action="store_true", help="vertices on the limit surface")
    parser.add_argument("--no-creases", action="store_true", help="ignore edge/vertex creases")
    parser.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                        help="a scheme option, e.g. tension=0.05 (repeatable)")
    parser.add_argument("--override", action="append", default=[],
                        metavar="PATTERN:KEY=VALUE[,KEY=VALUE]",
                        help="per-object settings for objects whose name matches the "
                             "fnmatch PATTERN, e.g. 'Wheel*:levels=3,scheme=loop' or "
                             "'Proxy*:skip' (repeatable; later ones win; each must be valid "
                             "on its own over the job's settings)")
    parser.add_argument("--compare", action="store_true",
                        help="also compare each object with Blender's Catmull-Clark")
    parser.add_argument("--jobs", "-j", type=parse_jobs, default="auto",
                        help="worker processes, or 'auto' (default): one per free core, "
                             "but only as many as the assets' size pays the start of")
    parser.add_argument("--shard", default="1/1", metavar="I/N",
                        help="process only shard I of N (1-based)")
    parser.add_argument("--timeout", type=float, default=600.0,
                        help="seconds one asset may take before it is failed")
    parser.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    parser.add_argument("--skip-existing", action="store_true",
                        help="resume: keep outputs that are up to date (same input and "
                             "settings) and report them as skipped")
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


def parse_jobs(text):
    """'auto' or a whole number of worker processes, 1 or more."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        jobs = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number or 'auto', got {text!r}") from None
    if jobs < 1:
        raise argparse.ArgumentTypeError(f"must be 1 or more, got {jobs}")
    return jobs


def make_job(args):
    options = {"boundary": args.boundary, "limit": args.limit,
               "use_creases": not args.no_creases, "uv_smooth": args.uv_smooth}
    for text in args.option:
        options.update(parse_pairs(text, f"--option {text!r}"))
    return {"scheme": args.scheme, "levels": args.levels, "options": options,
            "overrides": [parse_override(text) for text in args.override],
            "compare": args.compare, "overwrite": args.overwrite}


def check_command_line(args, job):
    """ValueError naming the option and its value unless the core accepts the
    scheme, the levels, every --option and every --override (each over the
    job's own settings), and the timeout is positive."""
    if not args.timeout > 0:
        raise ValueError(f"--timeout {args.timeout:g}: must be more than 0 seconds")
    scheme, levels = job["scheme"], job["levels"]
    defaults = {k: job["options"][k] for k in ("boundary", "limit", "use_creases", "uv_smooth")}
    checks = [("--scheme", scheme, 0, {}), ("--levels", scheme, levels, {})]
    checks += [(f"--option {text}", scheme, levels, {**defaults, **parse_pairs(text, text)})
               for text in args.option]
    for text, (_pattern, override) in zip(args.override, job["overrides"]):
        if override.get("skip") is True:
            continue
        options = {**job["options"], **{k: v for k, v in override.items()
                                        if k not in SETTING_KEYS}}
        checks.append((f"--override {text!r}", override.get("scheme", scheme),
                       override.get("levels", levels), options))
    for where, name, count, options in checks:
        try:
            check_settings(name, count, options)
        except OptionError as err:
            raise ValueError(f"{where}: {err}") from None
    if args.overwrite and args.skip_existing:
        raise ValueError("--overwrite and --skip-existing: choose one (replace existing "
                         "outputs, or keep those that are up to date)")


# ================================================================= the run
def run(argv=None):
    arguments = script_arguments(argv)
    parser = build_parser()
    args = parser.parse_args(arguments)
    try:
        shard = parse_shard(args.shard)
        job = make_job(args)
        check_command_line(args, job)
    except ValueError as err:
        parser.error(str(err))   # exits with 2
    tasks = make_tasks(args.inputs, args.out, args.format, shard)
    if args.dry_run:
        for task in tasks:
            print(f"{task['source']} -> {task['destination']}")
        return EXIT_OK
    claimed = {}
    problems = {t["relative"]: _input_problem(t) or collision(t, claimed) for t in tasks}
    skipped, refusal = _existing_outputs([t for t in tasks if not problems[t["relative"]]],
                                         job, args)
    if refusal:
        print(f"{parser.prog}: error: {refusal}", file=sys.stderr)
        return EXIT_USAGE
    started = time.perf_counter()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    report = Reporter(len(tasks), quiet=args.quiet)
    results, pending = {}, []
    for task in tasks:
        relative = task["relative"]
        if relative in skipped:
            results[relative] = skipped[relative]
            report.done(results[relative])
        elif problems[relative]:
            results[relative] = failed_summary(task, problems[relative])
            write_summary(task, results[relative], job)
            report.done(results[relative])
        else:
            pending.append(task)
    jobs = auto_jobs(pending, args.levels) if args.jobs == "auto" else args.jobs
    for summary in run_workers(pending, job, args, jobs):
        results[summary["relative"]] = summary
        report.done(summary)
    ordered = [results[task["relative"]] for task in tasks]
    failed = [s for s in ordered if s["status"] == "failed"]
    index, count = shard
    run_summary = {"shard": f"{index}/{count}", "scheme": args.scheme, "levels": args.levels,
                   "assets": len(ordered), "failed": len(failed), "skipped": len(skipped),
                   "jobs": jobs, "seconds": round(time.perf_counter() - started, 3),
                   "files": [{"input": s["input"], "output": s["output"], "status": s["status"],
                              "error": s["error"]} for s in ordered]}
    name = "batch-summary.json" if count == 1 else f"batch-summary-shard-{index}-of-{count}.json"
    write_json(Path(args.out) / name, run_summary)
    report.finish(len(ordered), len(failed), run_summary["seconds"], Path(args.out) / name,
                  skipped=len(skipped))
    return EXIT_FAILED if failed else EXIT_OK


def _existing_outputs(tasks, job, args):
    """({relative: skipped summary} of up-to-date outputs with --skip-existing,
    the refusal text or None): outputs that exist, or would replace their
    input, are refused as a whole unless the flags allow them."""
    skipped, exist, inputs = {}, [], []
    for task in tasks:
        source, destination = Path(task["source"]), Path(task["destination"])
        in_place = destination.resolve() == source.resolve()
        if in_place and not args.overwrite_inputs:
            inputs.append(task)
        elif args.skip_existing and destination.exists() and is_up_to_date(task, job):
            skipped[task["relative"]] = _skipped_summary(task)
        elif destination.exists() and not in_place and not args.overwrite:
            exist.append(task)
    if inputs:
        return skipped, (f"{_listed(inputs)} would replace {'its' if len(inputs) == 1 else 'their'}"
                         f" input; use another --out, or --overwrite-inputs to subdivide in "
                         f"place")
    if exist:
        what = "exist but are not up to date" if args.skip_existing else "exist already"
        advice = ("use --overwrite to replace them" if args.skip_existing else
                  "use --skip-existing to keep those that are up to date, or --overwrite "
                  "to replace them")
        return skipped, f"{_listed(exist)} {what} (nothing was written); {advice}"
    return skipped, None


def _listed(tasks):
    names = ", ".join(t["destination"] for t in tasks[:_SHOWN])
    more = f" and {len(tasks) - _SHOWN} more" if len(tasks) > _SHOWN else ""
    return f"{len(tasks)} output(s) ({names}{more})"


def _skipped_summary(task):
    return {"relative": task["relative"], "input": task["source"],
            "output": task["destination"], "status": "skipped", "error": None,
            "warnings": [], "objects": [], "seconds": 0.0}


def _input_problem(task):
    source = Path(task["source"])
    if not source.is_file():
        return f"{source}: no such file"
    if format_of(source) not in INPUT_FORMATS:
        return f"{source}: not an asset file (expected {', '.join(INPUT_FORMATS)})"
    return None


def main(argv=None):
    return run(argv)
