# SPDX-License-Identifier: GPL-3.0-or-later
"""Shared test set-up.

- Blender's user folders point at a throwaway directory BEFORE anything
  imports ``bpy``, so tests never read or write the real Blender config.
- The repository root is importable, so ``import schemes`` works (plain
  Python, no bpy), and so is ``tests/``, whose helpers (``meshes``,
  ``blender_reference``, ``ray_helpers``) the test folders share.  The
  folders mirror the layers: ``core/``, ``rules/``, ``refinement/``,
  ``catalog/``, ``refiner/``, ``surface/``, ``api/`` (the ``schemes``
  package), ``pipeline/`` and ``blender/`` (the add-on); ``test_layers.py``
  checks the layering itself. The root is itself a package (the add-on's
  ``__init__.py``): pytest imports that file, as ``<checkout folder name>``,
  before any test, so it must stay free of module-level imports of bpy or of
  its subpackages. Keep ``tests/`` without an ``__init__.py``, or pytest
  imports the tests as ``<checkout>.tests.*``.
- The checkout is loaded as the package ``subdivision_schemes`` by
  ``tools/addon_package.load_addon()`` (nothing is registered with Blender),
  so tests import the Blender layer's repository copy as
  ``from subdivision_schemes.operators import mesh_io`` and its pure parts
  as ``from subdivision_schemes.pipeline import png`` (no bpy needed). A
  ``PolyMesh`` exchanged with that copy comes from
  ``subdivision_schemes.schemes``, not from the top-level ``schemes``.
- Marker ``blender``: tests that import bpy. They are skipped when bpy is not
  installed. Run only them with ``pytest -m blender``.
- ``installed_extension``: builds the zip and installs it into the
  throwaway user folder; ``empty_scene``: a fresh empty scene per test.

Only one bpy per process: never ``importlib.reload(bpy)``.
"""

import atexit
import importlib.util
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXTENSION_ID = "subdivision_schemes"
REPO = "user_default"
ADDON_MODULE = f"bl_ext.{REPO}.{EXTENSION_ID}"

# --- must run before bpy is imported anywhere -------------------------------
if "bpy" in sys.modules:  # pragma: no cover - a plugin imported bpy first
    raise RuntimeError("bpy was imported before tests/conftest.py could isolate "
                       "BLENDER_USER_RESOURCES")
_USER_RESOURCES = tempfile.mkdtemp(prefix="subdivision_schemes_blender_user_")
os.environ["BLENDER_USER_RESOURCES"] = _USER_RESOURCES
atexit.register(shutil.rmtree, _USER_RESOURCES, ignore_errors=True)

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
# the shared helpers (meshes, blender_reference, ray_helpers) for the test folders
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "tools"))
from addon_package import load_addon  # noqa: E402

load_addon()

HAVE_BPY = importlib.util.find_spec("bpy") is not None
if HAVE_BPY:
    # bpy must be loaded before pymeshlab: both bring Embree, and once
    # pymeshlab's older copy is loaded bpy fails with "undefined symbol:
    # rtcGetSceneTraversable".  Test files that import pymeshlab can sort
    # before the Blender ones.
    import bpy  # noqa: F401

# Set once the extension is installed in this process (see installed_extension).
_installed_module = None


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "blender: needs the bpy module (select with -m blender)")
    config.addinivalue_line(
        "markers", "slow: numerical checks against deep subdivisions (tens of seconds); "
                   "`make test` runs them, the compatibility legs skip them")


def pytest_collection_modifyitems(config, items):
    if HAVE_BPY:
        return
    skip = pytest.mark.skip(reason="bpy is not installed")
    for item in items:
        if "blender" in item.keywords:
            item.add_marker(skip)


def _load_build_tool():
    spec = importlib.util.spec_from_file_location(
        "subdivision_schemes_build_extension", ROOT / "tools" / "build_extension.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def build_tool():
    """The module tools/build_extension.py (build_extension, run_extension_cli...)."""
    return _load_build_tool()


@pytest.fixture(scope="session")
def extension_zip(build_tool, tmp_path_factory):
    """The built and validated extension zip (in a temporary folder, not dist/)."""
    return build_tool.build_extension(tmp_path_factory.mktemp("dist"))


def enable_extension(module=ADDON_MODULE):
    """Enable the installed add-on if it is not enabled (idempotent)."""
    import addon_utils

    if not addon_utils.check(module)[1]:
        addon_utils.enable(module, default_set=True, handle_error=_raise)
    if not addon_utils.check(module)[1]:
        raise RuntimeError(f"add-on {module} could not be enabled")


def _raise(ex):
    raise ex


@pytest.fixture(scope="session")
def installed_extension(extension_zip):
    """Install the zip into the isolated user folder and enable it.

    Returns the add-on module name, ``bl_ext.user_default.subdivision_schemes``.
    """
    global _installed_module
    missing = [p for p in ("schemes/__init__.py", "operators/mesh_io/__init__.py")
               if not (ROOT / p).is_file()]
    if missing:
        pytest.skip(f"the add-on needs {', '.join(missing)}, which does not exist yet")

    import bpy

    result = bpy.ops.extensions.package_install_files(
        filepath=str(extension_zip), repo=REPO, enable_on_install=True)
    assert result == {'FINISHED'}, result
    installed = Path(bpy.utils.user_resource('EXTENSIONS')) / REPO / EXTENSION_ID
    assert installed.is_dir(), f"not installed to {installed}"
    assert str(installed).startswith(_USER_RESOURCES), installed
    enable_extension(ADDON_MODULE)
    _installed_module = ADDON_MODULE
    return ADDON_MODULE


@pytest.fixture
def empty_scene():
    """Reset Blender to an empty factory scene; returns ``bpy.context.scene``.

    ``read_homefile(use_factory_startup=True)`` keeps extension add-ons
    enabled (``read_factory_settings`` would disable them); re-enable the
    extension anyway if it was installed and the reset dropped it.
    """
    import bpy

    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    if _installed_module is not None:
        enable_extension(_installed_module)
    return bpy.context.scene


_EXIT_STATUS = None


def pytest_sessionfinish(session, exitstatus):
    global _EXIT_STATUS
    _EXIT_STATUS = int(exitstatus)


def pytest_unconfigure(config):
    """bpy 4.2 segfaults while the interpreter shuts down (exit code 139) in a
    process where its glTF exporter and ``open_mainfile`` ran (the batch tests);
    every test has passed or failed and been reported by then. Skip that
    teardown there, keeping pytest's own exit status. Newer bpy exits cleanly."""
    if _EXIT_STATUS is None or "bpy" not in sys.modules:
        return
    import bpy
    if bpy.app.version < (4, 3, 0):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT_STATUS)
