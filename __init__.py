# SPDX-License-Identifier: GPL-3.0-or-later
"""Subdivision Schemes: a Blender extension.

Blender imports this file as ``bl_ext.<repo>.subdivision_schemes`` and calls
register()/unregister(). The NumPy core, ``schemes/``, is a self-contained
package with relative imports only: it never imports this file or ``bpy``, so
``import schemes`` from the repository root works in plain Python.
``pipeline/`` holds the Blender layer's pure parts (no ``bpy`` either);
``operators/`` and ``ui/`` are the Blender layers.

The Blender layers are imported inside register()/unregister(), not at module
level, so that importing this file outside Blender is harmless: pytest, run
from the repository root, imports it (as a package named after the checkout
folder) before every test, because the root is a package.
"""


def register() -> None:
    from . import operators, ui

    operators.register()
    ui.register()


def unregister() -> None:
    from . import operators, ui

    ui.unregister()
    operators.unregister()
