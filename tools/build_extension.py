#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Build and validate the extension zip with the validator inside the bpy
wheel, and write the repository index that makes the folder an extension
repository.

    python tools/build_extension.py [--output-dir DIR] [--no-index]

Builds ``dist/subdivision_schemes-<version>.zip`` from the repository root,
exactly as ``blender --command extension build`` would (same code, same list
of valid tags), validates the zip, checks that no development folders were
packed, then runs ``blender --command extension server-generate --html`` on
the folder: ``index.json`` (what Blender's *Add Remote Repository* syncs
from) and ``index.html`` (a page listing it). Serve the folder as static
files (or use its ``file://`` path) and add ``<url>/index.json`` as a remote
repository. Prints the zip and index paths; exits non-zero on any failure.

Importable: ``build_extension(output_dir)`` returns the zip path and raises
``BuildError``; ``write_index(output_dir)`` the index's; ``run_extension_cli(argv)``
returns the CLI's exit code. Needs the ``bpy`` module (the validator's
package imports it); no Blender binary.
"""

import argparse
import atexit
import glob
import hashlib
import json
import os
import shutil
import signal
import sys
import tempfile
import threading
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DIST = ROOT / "dist"

# Top-level entries that must never be packed.
FORBIDDEN_TOP_LEVEL = ("tests/", "bench/", "tools/", "docs/", ".ci/", ".venv", "dist/",
                       "build/", "samples/", ".git", "Makefile")


class BuildError(RuntimeError):
    """The extension could not be built or did not validate."""


def manifest(root: Path = ROOT) -> dict:
    with open(root / "blender_manifest.toml", "rb") as fh:
        return tomllib.load(fh)


def zip_name(root: Path = ROOT) -> str:
    data = manifest(root)
    return f"{data['id']}-{data['version']}.zip"


def _import_bpy():
    # ``import bpy`` reads and may write the user resource folders: never let a
    # stand-alone build touch the real ones.
    if "bpy" not in sys.modules and "BLENDER_USER_RESOURCES" not in os.environ:
        scratch = tempfile.mkdtemp(prefix="bpy_user_build_")
        atexit.register(shutil.rmtree, scratch, ignore_errors=True)
        os.environ["BLENDER_USER_RESOURCES"] = scratch
    try:
        import bpy
    except ImportError as ex:
        raise BuildError(f"the bpy module is needed ({ex}); run with .venv/bin/python "
                         "(make build)") from ex
    return bpy


def bpy_scripts_dir() -> Path:
    """``<site-packages>/bpy/<X.Y>/scripts`` of the installed bpy module.

    Once imported, ``bpy.__file__`` is ``.../bpy/<X.Y>/scripts/modules/bpy/
    __init__.py`` (the wheel's top-level ``bpy`` is replaced), so walk up from
    it to the folder that holds ``<X.Y>/scripts/addons_core``.
    """
    bpy = _import_bpy()
    here = Path(os.path.dirname(bpy.__file__)).resolve()
    for folder in (here, *here.parents):
        hits = sorted(glob.glob(os.path.join(glob.escape(str(folder)),
                                             "[0-9]*.[0-9]*", "scripts", "addons_core")))
        if hits:
            return Path(hits[-1]).parent
    raise BuildError(f"no <version>/scripts/addons_core above {here}")


def run_extension_cli(argv: list) -> int:
    """``blender --command extension <argv>`` in this process; returns its exit code."""
    scripts = bpy_scripts_dir()
    addons_core = str(scripts / "addons_core")
    if addons_core not in sys.path:
        sys.path.append(addons_core)
    from bl_pkg import bl_extension_cli  # sets the valid-tags file to Blender's tags.py

    in_main_thread = threading.current_thread() is threading.main_thread()
    old_sigint = signal.getsignal(signal.SIGINT) if in_main_thread else None
    try:
        return int(bl_extension_cli.cli_extension_handler([str(a) for a in argv]))
    except SystemExit as ex:  # argparse errors
        return ex.code if isinstance(ex.code, int) else 1
    finally:
        if in_main_thread:  # the CLI installs its own SIGINT handler
            signal.signal(signal.SIGINT, old_sigint)


def check_zip_contents(zip_path: Path) -> list:
    """Return the zip's names; raise BuildError if development files were packed."""
    with zipfile.ZipFile(zip_path) as zf:
        names = zf.namelist()
    bad = [n for n in names
           if n.startswith(FORBIDDEN_TOP_LEVEL) or "__pycache__/" in n or n.endswith(".pyc")]
    if bad:
        raise BuildError(f"{zip_path.name} contains development files: {bad[:10]}")
    for needed in ("blender_manifest.toml", "__init__.py"):
        if needed not in names:
            raise BuildError(f"{zip_path.name} lacks {needed}")
    return names


def build_extension(output_dir: Path = DIST, root: Path = ROOT, index: bool = True) -> Path:
    """Build, validate and check the zip (and, with ``index``, write the
    repository index beside it); return the zip's path."""
    output_dir = Path(output_dir).resolve()
    output_dir.mkdir(parents=True, exist_ok=True)
    zip_path = output_dir / zip_name(root)
    others = sorted(p.name for p in output_dir.glob(f"{manifest(root)['id']}-*.zip")
                    if p != zip_path)
    if index and others:
        raise BuildError(f"{output_dir} holds other versions ({', '.join(others)}); a repository "
                         f"lists one version per extension: remove them (make clean) or "
                         f"build into another --output-dir")
    if zip_path.exists():
        zip_path.unlink()
    rc = run_extension_cli(["build", "--source-dir", str(root), "--output-dir", str(output_dir)])
    if rc != 0 or not zip_path.is_file():
        raise BuildError(f"extension build failed (exit code {rc}, expected {zip_path})")
    rc = run_extension_cli(["validate", str(zip_path)])
    if rc != 0:
        raise BuildError(f"extension validate failed for {zip_path} (exit code {rc})")
    check_zip_contents(zip_path)
    if index:
        write_index(output_dir, zip_path)
    return zip_path


def write_index(output_dir: Path, zip_path: Path) -> Path:
    """``server-generate --html`` on ``output_dir``; checks that ``index.json``
    lists ``zip_path`` (by name, size and SHA-256) and returns its path."""
    output_dir = Path(output_dir).resolve()
    rc = run_extension_cli(["server-generate", "--repo-dir", str(output_dir), "--html"])
    index = output_dir / "index.json"
    if rc != 0 or not index.is_file():
        raise BuildError(f"server-generate failed for {output_dir} (exit code {rc})")
    listed = json.loads(index.read_text(encoding="utf-8")).get("data", [])
    digest = "sha256:" + hashlib.sha256(zip_path.read_bytes()).hexdigest()
    ours = [entry for entry in listed if entry.get("archive_url") == f"./{zip_path.name}"]
    if len(ours) != 1 or ours[0].get("archive_hash") != digest \
            or ours[0].get("archive_size") != zip_path.stat().st_size:
        raise BuildError(f"{index} does not list {zip_path.name} as built")
    return index


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", type=Path, default=DIST)
    parser.add_argument("--no-index", dest="index", action="store_false",
                        help="only the zip, no repository index")
    args = parser.parse_args(argv)
    try:
        zip_path = build_extension(args.output_dir, index=args.index)
    except BuildError as ex:
        print(f"error: {ex}", file=sys.stderr)
        return 1
    print(zip_path)
    if args.index:
        print(zip_path.parent / "index.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
