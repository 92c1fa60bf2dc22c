"""The Blender layer's imports, read with ``ast`` (no bpy needed):

- nothing under ``pipeline/`` imports ``bpy``, ``bmesh`` or ``mathutils``, or
  ``operators/`` or ``ui/`` (only ``..schemes`` and each other);
- ``operators/`` never imports ``ui/``;
- no module imports another module's private (``_x``) name;
- each module that defines Blender classes lists them in ``classes``.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LAYERS = ("operators", "ui", "pipeline")
BLENDER_MODULES = {"bpy", "bmesh", "mathutils", "addon_utils", "bl_ui", "bpy_extras"}


def modules():
    return sorted(p for layer in LAYERS for p in (ROOT / layer).rglob("*.py"))


def imports(path):
    """(module, name) of every import in the file: ``module`` is absolute
    ("bpy", "schemes", "operators.common"), relative imports resolved against
    the checkout root; ``name`` is the name imported from it (None for
    ``import module``). ``from .. import schemes`` at the root gives
    ("schemes", None)."""
    package = list(path.relative_to(ROOT).parts[:-1])
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, None
        elif isinstance(node, ast.ImportFrom):
            parts = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join(parts + ([node.module] if node.module else []))
            for alias in node.names:
                yield (module, alias.name) if module else (alias.name, None)


def top(module):
    return module.split(".")[0]


@pytest.mark.parametrize("path", modules(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_imports_run_down_the_layers(path):
    layer = path.relative_to(ROOT).parts[0]
    for module, name in imports(path):
        if layer == "pipeline":
            assert top(module) not in BLENDER_MODULES | {"operators", "ui"}, \
                f"{path.name} imports {module}"
        if layer == "operators":
            assert top(module) != "ui", f"{path.name} imports {module}"
        if name is not None:
            assert not (name.startswith("_") and not name.startswith("__")), \
                f"{path.name} imports the private name {name} from {module}"


def test_relative_imports_are_resolved():
    got = set(imports(ROOT / "operators" / "live_modifier" / "update.py"))
    assert ("schemes", None) in got and ("bpy", None) in got
    assert ("operators", "core") in got and ("operators.live_modifier.cache", "state") in got
    assert set(imports(ROOT / "pipeline" / "comparison.py")) >= {
        ("schemes", None), ("pipeline.distances", "two_sided")}


BLENDER_BASES = {"Operator", "Panel", "Menu", "PropertyGroup", "UIList", "AddonPreferences"}


@pytest.mark.parametrize("path", modules(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_blender_classes_are_listed_in_classes(path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    defined = {node.name for node in tree.body if isinstance(node, ast.ClassDef)
               and any(isinstance(b, ast.Attribute) and b.attr in BLENDER_BASES
                       for b in node.bases)}
    if not defined:
        return
    listed = set()
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "classes"
                                                for t in node.targets):
            listed = {n.id for n in ast.walk(node.value) if isinstance(n, ast.Name)}
    assert defined <= listed, f"{path.name}: {sorted(defined - listed)} not in classes"
