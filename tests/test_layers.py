"""The layers, read from the source with ``ast`` (no module is imported).

- ``schemes/`` is layered like OpenSubdiv (sdc -> vtr -> far -> osd): a module
  imports only from its own folder or the folders below it, never ``bpy``, and
  only relatively (it is both the top-level package ``schemes`` and a
  subpackage of the add-on).
- The add-on is layered ``schemes`` -> ``pipeline`` (bpy-free) -> ``operators``
  -> ``ui``; ``pipeline`` never imports Blender's modules.
- No module imports another module's private name, and there is no import
  circle (imports inside functions count: a circle hidden in a function is
  still a circle).
- Modules stay under about 600 lines; Blender classes are registered
  through each module's ``classes`` tuple.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCHEME_LAYERS = ("core", "rules", "refinement", "catalog", "refiner", "surface", "api",
                 "__init__")
ADDON_LAYERS = ("schemes", "pipeline", "operators", "ui", "__init__")
BLENDER_MODULES = {"bpy", "bmesh", "mathutils", "gpu", "bgl", "blf", "addon_utils", "bpy_extras",
                   "bl_ui"}
MAX_LINES = 600
LONGER = {}          # path -> why it may be longer (none today)


def package_modules():
    """{dotted name relative to the add-on root: path} for every module shipped."""
    out = {}
    for folder in ADDON_LAYERS[:-1]:
        for path in sorted((ROOT / folder).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    out[""] = ROOT / "__init__.py"
    return out


MODULES = package_modules()


def imports_of(name, path):
    """[(line, imported module (dotted, relative to the add-on root, or absolute
    with a leading '!'), imported names, inside a function)] of one module."""
    tree = ast.parse(path.read_text(), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        nested = id(node) not in top
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.append((node.lineno, "!" + alias.name, [], nested))
        elif isinstance(node, ast.ImportFrom):
            names = [alias.name for alias in node.names]
            if node.level == 0:
                found.append((node.lineno, "!" + node.module, names, nested))
                continue
            base = package.split(".") if package else []
            base = base[:len(base) - (node.level - 1)] if node.level > 1 else base
            target = ".".join(base + ([node.module] if node.module else []))
            if node.module is None:      # from . import a, b: each a module
                for alias in names:
                    found.append((node.lineno, f"{target}.{alias}".strip("."), [], nested))
            else:
                found.append((node.lineno, target, names, nested))
    return found


IMPORTS = {name: imports_of(name, path) for name, path in MODULES.items()}


def scheme_layer(name):
    """Index in SCHEME_LAYERS of a module under schemes/ (``schemes.core.mesh`` -> 0)."""
    parts = name.split(".")
    if parts == ["schemes"]:
        return SCHEME_LAYERS.index("__init__")
    return SCHEME_LAYERS.index(parts[1])


def addon_layer(name):
    return ADDON_LAYERS.index(name.split(".")[0] if name else "__init__")


def resolve(target):
    """The module a relative import names: itself, or its package when it
    names an attribute (``from ..core import metrics`` names module
    ``schemes.core.metrics``; ``from .mesh import INDEX`` module ``...mesh``)."""
    while target and target not in MODULES:
        target = target.rpartition(".")[0]
    return target


def test_every_module_is_read():
    assert len(MODULES) > 50
    for folder in ("core", "rules", "refinement", "catalog", "refiner", "surface"):
        assert f"schemes.{folder}" in MODULES, folder


@pytest.mark.parametrize("name", [n for n in MODULES if n.startswith("schemes")])
def test_schemes_import_only_their_layer_and_below(name):
    own = scheme_layer(name)
    for line, target, _names, _nested in IMPORTS[name]:
        where = f"{MODULES[name].relative_to(ROOT)}:{line}"
        if target.startswith("!"):
            root = target[1:].split(".")[0]
            assert root not in BLENDER_MODULES, f"{where} imports {root}"
            assert root not in ("schemes", "operators", "ui", "pipeline"), \
                f"{where}: schemes/ uses relative imports only, not {target[1:]}"
            continue
        assert target.startswith("schemes"), f"{where} reaches out of schemes/ to {target}"
        layer = scheme_layer(resolve(target))
        assert layer <= own, (f"{where}: {SCHEME_LAYERS[own]} imports "
                              f"{target} from the higher layer {SCHEME_LAYERS[layer]}")


@pytest.mark.parametrize("name", [n for n in MODULES if not n.startswith("schemes")])
def test_addon_layers_import_downwards(name):
    own = addon_layer(name)
    for line, target, _names, _nested in IMPORTS[name]:
        where = f"{MODULES[name].relative_to(ROOT)}:{line}"
        if target.startswith("!"):
            root = target[1:].split(".")[0]
            if name.startswith("pipeline"):
                assert root not in BLENDER_MODULES, f"{where}: pipeline/ imports {root}"
            assert root not in ("schemes", "operators", "ui", "pipeline"), \
                f"{where}: the add-on imports itself relatively, not {target[1:]}"
            continue
        layer = addon_layer(resolve(target))
        assert layer <= own, \
            f"{where}: {ADDON_LAYERS[own]} imports {target} from the higher layer"


@pytest.mark.parametrize("name", list(MODULES))
def test_no_private_names_of_other_modules(name):
    for line, target, names, _nested in IMPORTS[name]:
        if target.startswith("!"):
            continue
        private = [n for n in names if n.startswith("_") and not n.startswith("__")]
        assert not private, (f"{MODULES[name].relative_to(ROOT)}:{line} imports "
                             f"{', '.join(private)} from {target}")
    tree = ast.parse(MODULES[name].read_text())
    modules = {alias.asname or alias.name for node in ast.walk(tree)
               if isinstance(node, ast.ImportFrom) and node.level and node.module is None
               for alias in node.names}
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in modules and node.attr.startswith("_")
                and not node.attr.startswith("__")):
            raise AssertionError(f"{MODULES[name].relative_to(ROOT)}:{node.lineno} uses "
                                 f"{node.value.id}.{node.attr}, another module's private name")


def test_no_import_circles():
    graph = {name: set() for name in MODULES}
    for name, found in IMPORTS.items():
        for _line, target, names, _nested in found:
            if target.startswith("!"):
                continue
            # ``from ..core import metrics`` imports the package and its submodule
            graph[name] |= {resolve(target)} | {f"{target}.{n}" for n in names
                                                 if f"{target}.{n}" in MODULES}
        graph[name].discard(name)
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                cycle = stack[stack.index(nxt):] + [nxt]
                raise AssertionError("import circle: " + " -> ".join(n or "<root>"
                                                                     for n in cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name)


@pytest.mark.parametrize("name", list(MODULES))
def test_modules_stay_small(name):
    path = MODULES[name]
    lines = len(path.read_text().splitlines())
    relative = str(path.relative_to(ROOT))
    assert lines <= MAX_LINES or relative in LONGER, \
        f"{relative} has {lines} lines; split it by responsibility"


def test_no_comment_refers_to_an_issue_number():
    for path in MODULES.values():
        for number, line in enumerate(path.read_text().splitlines(), 1):
            lowered = line.lower()
            assert "issue " not in lowered or not any(
                f"issue {k}" in lowered for k in range(1, 100)), f"{path}:{number}: {line}"


BLENDER_BASES = {"Operator", "Panel", "Menu", "PropertyGroup", "UIList", "AddonPreferences"}


@pytest.mark.parametrize("name", [n for n in MODULES if n.startswith(("operators", "ui"))])
def test_blender_classes_are_registered_through_classes(name):
    """Registration is one ``classes`` tuple per module (mirrored in unregister)."""
    tree = ast.parse(MODULES[name].read_text())
    defined = {node.name for node in tree.body if isinstance(node, ast.ClassDef)
               and any(isinstance(b, ast.Attribute) and b.attr in BLENDER_BASES
                       for b in node.bases)}
    listed = set()
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "classes"
                                                for t in node.targets):
            listed = {n.id for n in ast.walk(node.value) if isinstance(n, ast.Name)}
    assert defined <= listed, f"{MODULES[name].relative_to(ROOT)}: {sorted(defined - listed)} " \
                              f"not in classes"
