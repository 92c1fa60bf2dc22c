# SPDX-License-Identifier: GPL-3.0-or-later
"""A batch job and its assets' formats, checked without Blender: the job's
keys and defaults, the settings each object gets (overrides by name), the
formats, the per-asset summary and the error every file-level problem raises.

A job is a dict: ``scheme`` (str), ``levels`` (int), ``options`` (core
options: boundary, limit, use_creases, uv_smooth, scheme options such as
tension), ``overrides`` (list of (fnmatch pattern, dict) applied in order to
objects whose name matches; keys: scheme, levels, any option, or ``{"skip":
True}``), ``compare`` (bool) and ``overwrite`` (bool).
"""

import fnmatch
import traceback
from pathlib import Path

from ..schemes.catalog import get_scheme
from ..schemes.core.errors import OptionError
from ..schemes.rules.options import (DEFAULT_UV_SMOOTH, check_boundary, check_levels,
                                     check_uv_smooth)

__all__ = ["BatchError", "INPUT_FORMATS", "OUTPUT_FORMATS", "WELDED_FORMATS", "SETTING_KEYS",
           "CORE_OPTIONS", "format_of", "file_format", "checked_job", "check_settings",
           "resolve_settings", "new_summary", "error_location"]

INPUT_FORMATS = ("blend", "obj", "ply", "stl", "glb", "gltf")
OUTPUT_FORMATS = INPUT_FORMATS

# Formats whose files store one vertex per distinct (position, normal, UV):
# their faces are stitched back together along split edges (stitch.py).
WELDED_FORMATS = ("ply", "stl", "glb", "gltf")

# Keys of a job (or an override) that are not core options.
SETTING_KEYS = ("scheme", "levels", "skip")
# Options of schemes.subdivide() itself; every other option is the scheme's own.
CORE_OPTIONS = ("boundary", "limit", "use_creases", "uv_smooth", "limit_normals", "max_faces")
_SWITCHES = ("limit", "use_creases", "limit_normals")


class BatchError(Exception):
    """A file-level problem (import, export, paths, job); its text is the
    summary's ``error``."""


def format_of(path):
    """The lower-case extension of ``path``, without the dot."""
    return Path(path).suffix.lower().lstrip(".")


def file_format(path, formats=INPUT_FORMATS, what="input"):
    """The format name of ``path`` from its extension, or BatchError."""
    fmt = format_of(path)
    if fmt not in formats:
        raise BatchError(f"{path}: unsupported {what} format {Path(path).suffix or '(none)'!r}; "
                         f"expected one of {', '.join('.' + f for f in formats)}")
    return fmt


def checked_job(job):
    """The job with its defaults filled in, or BatchError naming what is wrong."""
    if not isinstance(job, dict):
        raise BatchError(f"job must be a dict, got {type(job).__name__}")
    unknown = set(job) - {"scheme", "levels", "options", "overrides", "compare", "overwrite"}
    if unknown:
        raise BatchError(f"job has unknown keys: {', '.join(sorted(map(str, unknown)))}")
    if not isinstance(job.get("scheme"), str):
        raise BatchError(f"job needs a scheme name (str), got {job.get('scheme')!r}")
    options = job.get("options") or {}
    if not isinstance(options, dict) or any(k in options for k in SETTING_KEYS):
        raise BatchError(f"job options must be a dict of core options, got {options!r}")
    overrides = []
    for item in job.get("overrides") or ():
        try:
            pattern, override = item
        except (TypeError, ValueError):
            raise BatchError(f"an override must be (pattern, dict), got {item!r}") from None
        if not isinstance(pattern, str) or not isinstance(override, dict):
            raise BatchError(f"an override must be (pattern, dict), got {item!r}")
        overrides.append((pattern, dict(override)))
    return {"scheme": job["scheme"], "levels": job.get("levels", 1), "options": dict(options),
            "overrides": overrides, "compare": bool(job.get("compare", False)),
            "overwrite": bool(job.get("overwrite", False))}


def check_settings(scheme, levels, options):
    """Raise OptionError (the core's own message) unless ``schemes.subdivide``
    would accept ``scheme``, ``levels`` and ``options`` (core options and the
    scheme's own), before any mesh is read."""
    found = get_scheme(scheme)
    check_levels(levels)
    check_boundary(options.get("boundary", "edge_only"))
    check_uv_smooth(options.get("uv_smooth", DEFAULT_UV_SMOOTH))
    for name in _SWITCHES:
        if not isinstance(options.get(name, False), bool):
            raise OptionError(f"{name} must be true or false, got {options[name]!r}")
    found.check_options({k: v for k, v in options.items() if k not in CORE_OPTIONS})


def resolve_settings(job, name):
    """(scheme, levels, options, skip) for object ``name``: the job's, then
    every override whose pattern matches, in order."""
    settings = {"scheme": job["scheme"], "levels": job["levels"], "skip": False,
                **job["options"]}
    for pattern, override in job["overrides"]:
        if fnmatch.fnmatchcase(name, pattern):
            settings.update(override)
    options = {k: v for k, v in settings.items() if k not in SETTING_KEYS}
    return settings["scheme"], settings["levels"], options, bool(settings["skip"])


def new_summary(source, output_format=None, error=None):
    """A failed asset summary for ``source``: the keys every summary has."""
    return {"input": str(source), "output": None, "format": output_format,
            "status": "failed", "error": error, "warnings": [], "seconds": 0.0,
            "objects": []}


def error_location(err):
    """Where an exception was raised: "file:line in function" of the innermost
    frame of its traceback."""
    frames = traceback.extract_tb(err.__traceback__)
    if not frames:
        return "no traceback"
    last = frames[-1]
    return f"{Path(last.filename).name}:{last.lineno} in {last.name}"
