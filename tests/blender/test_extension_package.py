# SPDX-License-Identifier: GPL-3.0-or-later
"""The extension as Blender sees it: build, validate, the permissions it
declares, the repository index, install (from the zip, and from the index as
a remote repository), enable, run.

Everything here goes through the bpy module (no Blender binary) and the
isolated user folder that tests/conftest.py sets up.
"""

import ast
import hashlib
import json
import os
import subprocess
import sys
import textwrap
import tomllib
import zipfile

import pytest

pytestmark = pytest.mark.blender

OPERATOR_CLASS = "OBJECT_OT_subdivision_schemes_subdivide"
OPERATOR_NAME = "subdivision_schemes_subdivide"


def _operator_registered():
    import bpy

    return hasattr(bpy.types, OPERATOR_CLASS)


# ---------------------------------------------------------------- packaging
def test_zip_builds_and_validates(build_tool, extension_zip):
    manifest = build_tool.manifest()
    assert extension_zip.name == f"subdivision_schemes-{manifest['version']}.zip"
    # The validator of `blender --command extension validate`, valid-tags check on.
    assert build_tool.run_extension_cli(["validate", str(extension_zip)]) == 0


def test_zip_excludes_development_files(extension_zip):
    with zipfile.ZipFile(extension_zip) as zf:
        names = zf.namelist()
    assert "blender_manifest.toml" in names
    assert "__init__.py" in names
    assert "operators/__init__.py" in names and "ui/__init__.py" in names
    for prefix in ("tests/", "bench/", "tools/", ".ci/", ".venv", "dist/", "samples/", ".git"):
        assert not [n for n in names if n.startswith(prefix)], prefix
    assert not [n for n in names if "__pycache__" in n or n.endswith((".pyc", ".zip"))]
    assert "Makefile" not in names


def test_validator_rejects_unknown_tag(build_tool, tmp_path, capsys):
    """Proves the tag check is really on: "Subdivision" is not a Blender tag."""
    text = (build_tool.ROOT / "blender_manifest.toml").read_text(encoding="utf-8")
    tags = tomllib.loads(text)["tags"]
    assert tags, "the manifest should have tags"

    good = tmp_path / "good"
    good.mkdir()
    (good / "blender_manifest.toml").write_text(text, encoding="utf-8")
    (good / "__init__.py").write_text("", encoding="utf-8")
    assert build_tool.run_extension_cli(["validate", str(good)]) == 0

    bad = tmp_path / "bad"
    bad.mkdir()
    lines = [('tags = ["Subdivision"]' if line.startswith("tags =") else line)
             for line in text.splitlines()]
    bad_text = "\n".join(lines) + "\n"
    assert tomllib.loads(bad_text)["tags"] == ["Subdivision"]
    (bad / "blender_manifest.toml").write_text(bad_text, encoding="utf-8")
    (bad / "__init__.py").write_text("", encoding="utf-8")
    capsys.readouterr()
    assert build_tool.run_extension_cli(["validate", str(bad)]) != 0
    out = capsys.readouterr()
    assert "Subdivision" in out.out + out.err


# ------------------------------------------------------------ permissions
NETWORK_MODULES = {"socket", "ssl", "urllib", "http", "ftplib", "smtplib", "requests",
                   "asyncio", "xmlrpc", "webbrowser"}


def shipped_sources(extension_zip):
    with zipfile.ZipFile(extension_zip) as zf:
        return {n: zf.read(n).decode("utf-8") for n in zf.namelist() if n.endswith(".py")}


def test_manifest_declares_what_the_addon_uses_and_nothing_more(build_tool, extension_zip):
    """Blender's extension platform asks an add-on that touches the file system
    to say so: the report operator writes its pages and pictures into a
    folder. Nothing in the zip uses the network or the clipboard."""
    permissions = build_tool.manifest()["permissions"]
    assert set(permissions) == {"files"}
    assert 0 < len(permissions["files"]) <= 64 and permissions["files"][-1].isalnum()
    sources = shipped_sources(extension_zip)
    imported = set()
    for name, text in sources.items():
        for node in ast.walk(ast.parse(text, name)):
            if isinstance(node, ast.Import):
                imported |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                imported.add(node.module.split(".")[0])
        assert "clipboard" not in text, name
    assert not imported & NETWORK_MODULES
    report = sources["operators/report.py"]                  # what needs "files"
    assert "OBJECT_OT_subdivision_schemes_write_report" in report and "write_png" in report


# ----------------------------------------------------- extension repository
def test_the_repository_index_lists_the_built_zip(build_tool, extension_zip):
    index = json.loads((extension_zip.parent / "index.json").read_text(encoding="utf-8"))
    manifest = build_tool.manifest()
    (entry,) = index["data"]
    assert (entry["id"], entry["version"]) == (manifest["id"], manifest["version"])
    assert entry["archive_url"] == f"./{extension_zip.name}"
    assert entry["archive_size"] == extension_zip.stat().st_size
    assert entry["archive_hash"] == "sha256:" + hashlib.sha256(extension_zip.read_bytes()
                                                               ).hexdigest()
    assert entry["permissions"] == manifest["permissions"]
    assert (extension_zip.parent / "index.html").is_file()


def test_a_folder_with_another_version_is_refused(build_tool, tmp_path):
    (tmp_path / "subdivision_schemes-0.0.1.zip").write_bytes(b"old")
    with pytest.raises(build_tool.BuildError, match="holds other versions"):
        build_tool.build_extension(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["subdivision_schemes-0.0.1.zip"]


# A fresh Blender (own user folder) adds the built folder, served over HTTP on
# localhost, as a remote repository the way Edit > Preferences > Get
# Extensions > Add Remote Repository does, syncs it, installs and enables
# the extension from it, and runs its operator.
REMOTE_CHILD = textwrap.dedent('''
    import functools, http.server, json, os, sys, tempfile, threading
    os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="remote_repo_user_")
    import bpy, addon_utils

    folder = sys.argv[1]
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=folder)
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    url = f"http://127.0.0.1:{server.server_port}/index.json"
    prefs = bpy.context.preferences
    prefs.system.use_online_access = True        # what the user allows when asked
    out = {"add": sorted(bpy.ops.preferences.extension_repo_add(
        name="Studio", remote_url=url, type='REMOTE', use_sync_on_startup=False))}
    repos = prefs.extensions.repos
    index = next(i for i, r in enumerate(repos) if r.remote_url == url)
    out["sync"] = sorted(bpy.ops.extensions.repo_sync(repo_index=index))
    out["install"] = sorted(bpy.ops.extensions.package_install(
        repo_index=index, pkg_id="subdivision_schemes", enable_on_install=True))
    repo = repos[index]
    module = f"bl_ext.{repo.module}.subdivision_schemes"
    out["enabled"] = addon_utils.check(module)[1]
    out["file"] = sys.modules[module].__file__
    out["directory"] = repo.directory
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    bpy.ops.mesh.primitive_cube_add()
    out["run"] = sorted(bpy.ops.object.subdivision_schemes_subdivide(scheme="loop", levels=1))
    out["faces"] = len(bpy.context.active_object.data.polygons)
    server.shutdown()
    print("RESULT " + json.dumps(out))
    sys.stdout.flush()
    os._exit(0)
''')


def test_installs_from_the_index_as_a_remote_repository(extension_zip, tmp_path):
    child = tmp_path / "remote_child.py"
    child.write_text(REMOTE_CHILD)
    done = subprocess.run([sys.executable, str(child), str(extension_zip.parent)],
                          capture_output=True, text=True, timeout=180, env=dict(os.environ))
    lines = [line for line in done.stdout.splitlines() if line.startswith("RESULT ")]
    assert done.returncode == 0 and lines, done.stdout[-2000:] + done.stderr[-2000:]
    out = json.loads(lines[-1][len("RESULT "):])
    assert out["add"] == out["sync"] == out["install"] == out["run"] == ["FINISHED"]
    assert out["enabled"] is True
    assert out["file"].startswith(out["directory"])
    assert out["faces"] == 48                                 # a cube's 12 triangles x 4


# ------------------------------------------------------- install and enable
def test_installed_into_isolated_user_folder(installed_extension):
    import os

    import addon_utils
    import bpy

    user_resources = os.environ["BLENDER_USER_RESOURCES"]
    assert installed_extension == "bl_ext.user_default.subdivision_schemes"
    assert addon_utils.check(installed_extension)[1], "add-on not enabled"
    module = sys.modules[installed_extension]
    assert module.__file__.startswith(user_resources), module.__file__
    assert bpy.utils.user_resource('EXTENSIONS').startswith(user_resources)


def test_operator_and_menu_registered(installed_extension):
    import bpy

    assert _operator_registered()
    assert OPERATOR_NAME in dir(bpy.ops.object)
    rna = bpy.ops.object.subdivision_schemes_subdivide.get_rna_type()
    assert rna.name == "Subdivide (Subdivision Schemes)"
    props = rna.properties
    assert "catmull_clark" in props["scheme"].enum_items.keys()
    assert (props["levels"].hard_min, props["levels"].hard_max, props["levels"].default) == (1, 6, 1)
    boundary = props["boundary"].enum_items
    assert boundary.keys() == ["edge_only", "edge_and_corner"]
    assert [item.name for item in boundary] == ["All", "Keep Corners"]
    draw_funcs = bpy.types.VIEW3D_MT_object._dyn_ui_initialize()
    assert any(getattr(f, "__name__", "") == "menu_object_subdivide" for f in draw_funcs)


def test_disable_and_reenable(installed_extension):
    import addon_utils
    import bpy

    try:
        assert bpy.ops.preferences.addon_disable(module=installed_extension) == {'FINISHED'}
        assert not addon_utils.check(installed_extension)[1]
        assert not _operator_registered()
        draw_funcs = bpy.types.VIEW3D_MT_object._dyn_ui_initialize()
        assert not any(getattr(f, "__name__", "") == "menu_object_subdivide" for f in draw_funcs)

        assert bpy.ops.preferences.addon_enable(module=installed_extension) == {'FINISHED'}
        assert addon_utils.check(installed_extension)[1]
        assert _operator_registered()
    finally:
        if not addon_utils.check(installed_extension)[1]:
            addon_utils.enable(installed_extension, default_set=True)


def test_empty_scene_keeps_extension_enabled(installed_extension, empty_scene):
    import addon_utils
    import bpy

    assert len(bpy.data.objects) == 0
    _add_cube()
    # What the empty_scene fixture does, without its re-enable safety net.
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    assert len(bpy.data.objects) == 0
    assert addon_utils.check(installed_extension)[1]
    assert _operator_registered()


# ----------------------------------------------------------------- operator
def _add_cube():
    import bpy

    assert bpy.ops.mesh.primitive_cube_add() == {'FINISHED'}
    cube = bpy.context.active_object
    assert cube.select_get()
    assert (len(cube.data.vertices), len(cube.data.polygons)) == (8, 6)
    return cube


def test_operator_catmull_clark_on_cube(installed_extension, empty_scene):
    import bpy

    cube = _add_cube()
    old_name = cube.data.name
    result = bpy.ops.object.subdivision_schemes_subdivide(scheme="catmull_clark", levels=1)
    assert result == {'FINISHED'}
    mesh = cube.data
    assert len(mesh.polygons) == 24
    assert len(mesh.vertices) == 26
    assert len(mesh.edges) == 48
    assert mesh.name == old_name  # the orphaned original was removed, its name reused
    assert len(bpy.data.meshes) == 1


def test_operator_error_keeps_old_mesh(installed_extension, empty_scene, monkeypatch):
    import bpy

    operator_module = sys.modules[installed_extension + ".operators.object_subdivide"]
    schemes = operator_module.schemes

    def failing_subdivide(*args, **kwargs):
        raise schemes.SubdivisionError("edge (0, 1) has 3 faces")

    monkeypatch.setattr(schemes, "subdivide", failing_subdivide)
    cube = _add_cube()
    old_mesh = cube.data
    n_meshes = len(bpy.data.meshes)
    # In background mode an ERROR report makes the bpy.ops call raise.
    with pytest.raises(RuntimeError, match="has 3 faces"):
        bpy.ops.object.subdivision_schemes_subdivide(scheme="catmull_clark", levels=1)
    assert cube.data == old_mesh
    assert (len(old_mesh.vertices), len(old_mesh.polygons)) == (8, 6)
    assert len(bpy.data.meshes) == n_meshes  # the half-built mesh was discarded
