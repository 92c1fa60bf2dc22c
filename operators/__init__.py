# SPDX-License-Identifier: GPL-3.0-or-later
"""Operators (the only layer besides ``ui/`` that touches ``bpy``).

The operator modules are imported in ``register()``, not here, so that
``operators.mesh_io`` can also be imported on its own from the repository
root (tests, bench scripts), where ``..schemes`` does not exist.
"""


def _classes():
    from .object_subdivide import OBJECT_OT_subdivision_schemes_subdivide
    from .curve_subdivide import OBJECT_OT_subdivision_schemes_subdivide_curve
    from .edit_subdivide import MESH_OT_subdivision_schemes_subdivide_selected
    from .compare import OBJECT_OT_subdivision_schemes_compare
    from .report import OBJECT_OT_subdivision_schemes_write_report
    from .adaptive import OBJECT_OT_subdivision_schemes_adaptive
    return (OBJECT_OT_subdivision_schemes_subdivide,
            OBJECT_OT_subdivision_schemes_subdivide_curve,
            MESH_OT_subdivision_schemes_subdivide_selected,
            OBJECT_OT_subdivision_schemes_compare,
            OBJECT_OT_subdivision_schemes_write_report,
            OBJECT_OT_subdivision_schemes_adaptive)


def register() -> None:
    import bpy
    from . import live_modifier
    for cls in _classes():
        bpy.utils.register_class(cls)
    live_modifier.register()


def unregister() -> None:
    import bpy
    from . import live_modifier
    live_modifier.unregister()
    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
