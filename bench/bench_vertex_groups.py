# SPDX-License-Identifier: GPL-3.0-or-later
"""Vertex-group I/O of operators/mesh_io.py at 100k vertices.

    .venv/bin/python bench/bench_vertex_groups.py [--n 317] [--groups 2] [--repeat 3]

A grid of n x n vertices (317 x 317 = 100,489) with ``--groups`` vertex groups,
each with random weights on 60% of the vertices (some of them 0). Prints the
best of ``--repeat`` runs, in ms, for ``read_vertex_groups`` (a Python loop:
Blender has no bulk API for deform weights), ``write_vertex_groups`` through
``geometry.attribute_convert`` and through ``VertexGroup.add`` (the
fallback), and the per-vertex ``VertexGroup.add`` loop for comparison.
"""

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="bench_vgroups_"))
sys.path.insert(0, str(ROOT / "tools"))

import bpy  # noqa: E402

from addon_package import load_addon  # noqa: E402

load_addon()
from subdivision_schemes.operators import mesh_io  # noqa: E402


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append((time.perf_counter() - start) * 1e3)
    return min(times)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=317)
    parser.add_argument("--groups", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=args.n - 1, y_subdivisions=args.n - 1)
    ob = bpy.context.object
    me = ob.data
    nv = len(me.vertices)
    rng = np.random.default_rng(0)
    groups = {}
    for k in range(args.groups):
        weights = rng.random(nv)
        weights[rng.random(nv) < 0.05] = 0.0
        weights[rng.random(nv) < 0.4] = np.nan
        groups[f"G{k}"] = weights
    members = sum(int(np.isfinite(w).sum()) for w in groups.values())
    print(f"bpy {bpy.app.version_string}: {nv} vertices, {args.groups} groups, "
          f"{members} memberships")
    mesh_io.write_vertex_groups(ob, me, groups)
    got = mesh_io.read_vertex_groups(ob)
    for name, want in groups.items():
        assert np.array_equal(np.isnan(got[name]), np.isnan(want))
        assert np.allclose(np.nan_to_num(got[name]), np.nan_to_num(want), atol=1e-7)

    rows = [
        ("read_vertex_groups", lambda: mesh_io.read_vertex_groups(ob)),
        ("write_vertex_groups (attribute_convert)",
         lambda: mesh_io.write_vertex_groups(ob, me, groups)),
        ("write_vertex_groups (use_operator=False)",
         lambda: mesh_io.write_vertex_groups(ob, me, groups, use_operator=False)),
        ("write_vertex_groups on a mesh without object (temporary object)",
         lambda: mesh_io.write_vertex_groups(None, me, groups)),
    ]

    def per_vertex_add():
        ob.vertex_groups.clear()
        for name, weights in groups.items():
            add = ob.vertex_groups.new(name=name).add
            member = np.flatnonzero(np.isfinite(weights))
            for i, w in zip(member.tolist(), weights[member].tolist()):
                add((i,), w, 'REPLACE')
    rows.append(("per-vertex VertexGroup.add loop (reference)", per_vertex_add))
    for label, fn in rows:
        print(f"{best(fn, args.repeat):8.1f} ms  {label}")


if __name__ == "__main__":
    main()
