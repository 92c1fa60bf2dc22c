# SPDX-License-Identifier: GPL-3.0-or-later
"""Benchmark of operators/mesh_io.py on a 1M-quad grid (1001 x 1001 vertices).

    .venv/bin/python bench/bench_mesh_io.py [--n 1001] [--repeat 3]

Prints the best of ``--repeat`` runs, in ms, for:
- ``polymesh_to_mesh`` writing the PolyMesh's own edges (the default),
- ``polymesh_to_mesh(calc_edges=True)`` (Blender derives the edges),
- the same two with a UV map, edge creases and material indices,
- ``mesh_to_polymesh`` of the written mesh, bare and with those attributes,
- ``bmesh_to_polymesh`` on a smaller grid,
- and, in brackets, two parts of the above: the index check of
  ``polymesh_to_mesh`` and the ``PolyMesh`` constructor's validation.
"""

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="bench_mesh_io_"))
sys.path.insert(0, str(ROOT / "tools"))

import bpy  # noqa: E402
import bmesh  # noqa: E402

from addon_package import load_addon  # noqa: E402

load_addon()
from subdivision_schemes.operators import mesh_io  # noqa: E402
from subdivision_schemes.operators.mesh_io.write import check_for_blender  # noqa: E402
from subdivision_schemes.schemes import PolyMesh  # noqa: E402


def grid_polymesh(n):
    """(n-1)^2 quads on an n x n grid of vertices, edges built by PolyMesh."""
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1), indexing="ij")
    v0 = (i * n + j).ravel()
    quads = np.stack([v0, v0 + 1, v0 + n + 1, v0 + n], axis=1)
    x, y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n), indexing="ij")
    positions = np.stack([y.ravel(), x.ravel(), np.zeros(n * n)], axis=1)
    return PolyMesh(positions, np.arange(len(quads) + 1) * 4, quads.ravel())


def with_attributes(pm):
    pm = pm.copy()
    pm.edge_creases[::7] = 1.0
    corner_pos = pm.positions[pm.corner_verts]
    pm.uv_maps["UVMap"] = corner_pos[:, :2].copy()
    pm.face_attributes["material_index"] = np.arange(pm.n_faces) % 3
    return pm


def best_ms(fn, repeat):
    best = float("inf")
    result = None
    for _ in range(repeat):
        t = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t)
    return best * 1000.0, result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1001, help="vertices per grid side")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--bmesh-n", type=int, default=317,
                        help="vertices per side of the bmesh_to_polymesh grid")
    args = parser.parse_args()

    t = time.perf_counter()
    bare = grid_polymesh(args.n)
    rich = with_attributes(bare)
    print(f"grid: {bare.n_vertices} vertices, {bare.n_edges} edges, {bare.n_faces} faces, "
          f"{bare.n_corners} corners (built in {time.perf_counter() - t:.2f} s)")
    print(f"bpy {bpy.app.version_string}, repeat {args.repeat}, times are best-of in ms")

    mesh = bpy.data.meshes.new("bench")
    rows = []
    for label, pm in (("bare", bare), ("+UV, creases, material_index", rich)):
        for calc_edges in (False, True):
            ms, _ = best_ms(lambda: mesh_io.polymesh_to_mesh(pm, mesh, calc_edges=calc_edges),
                            args.repeat)
            how = "calc_edges=True" if calc_edges else "own edges"
            rows.append((f"polymesh_to_mesh, {how}, {label}", ms))
        assert mesh.validate(verbose=True) is False
        ms, back = best_ms(lambda: mesh_io.mesh_to_polymesh(mesh), args.repeat)
        rows.append((f"mesh_to_polymesh, {label}", ms))
        assert back.n_faces == pm.n_faces and back.n_edges == pm.n_edges

    ms, _ = best_ms(lambda: check_for_blender(bare, own_edges=True), args.repeat)
    rows.append(("(in polymesh_to_mesh, own edges: the input check)", ms))
    ms, _ = best_ms(lambda: PolyMesh(back.positions, back.face_offsets, back.corner_verts,
                                     edges=back.edges, corner_edges=back.corner_edges),
                    args.repeat)
    rows.append(("(in mesh_to_polymesh: PolyMesh validation)", ms))

    small = grid_polymesh(args.bmesh_n)
    mesh_io.polymesh_to_mesh(with_attributes(small), mesh)
    bm = bmesh.new()
    bm.from_mesh(mesh)
    ms, _ = best_ms(lambda: mesh_io.bmesh_to_polymesh(bm), 1)
    rows.append((f"bmesh_to_polymesh, {small.n_faces} faces, +UV, creases", ms))
    bm.free()
    bpy.data.meshes.remove(mesh)

    width = max(len(label) for label, _ in rows)
    for label, ms in rows:
        print(f"{label:<{width}}  {ms:8.1f}")


if __name__ == "__main__":
    main()
