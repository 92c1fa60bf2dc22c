# SPDX-License-Identifier: GPL-3.0-or-later
"""Writing a PolyMesh into a helper object's mesh: everything (topology,
attributes, vertex groups, the cage's materials) or positions only."""

import numpy as np

from ..mesh_io import copy_materials, polymesh_to_mesh, vertex_groups_of, write_vertex_groups

__all__ = ["write_full", "write_positions"]


def write_positions(mesh, positions):
    mesh.attributes["position"].data.foreach_set(
        "vector", np.ascontiguousarray(positions, dtype=np.float32).ravel())
    mesh.update()


def write_full(target, pm, cage_mesh):
    mesh = target.data
    polymesh_to_mesh(pm, mesh)
    groups = vertex_groups_of(pm)
    if groups or len(target.vertex_groups):
        # No operators inside depsgraph handlers: the per-group ``add`` path.
        write_vertex_groups(target, mesh, groups, use_operator=False)
    mesh.materials.clear()
    copy_materials(cage_mesh, mesh)
