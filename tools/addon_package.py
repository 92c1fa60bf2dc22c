"""Load this checkout as the package ``subdivision_schemes`` for tools/ scripts.

The add-on's operators import ``..schemes`` relatively, so ``operators`` cannot
be imported as a top-level package; the scripts load the checkout under the
name the add-on has in a zip. Nothing is registered with Blender.
"""

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "subdivision_schemes"


def load_addon():
    if PACKAGE in sys.modules:
        return sys.modules[PACKAGE]
    spec = importlib.util.spec_from_file_location(
        PACKAGE, ROOT / "__init__.py", submodule_search_locations=[str(ROOT)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[PACKAGE] = module
    spec.loader.exec_module(module)
    return module
