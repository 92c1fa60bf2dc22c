# SPDX-License-Identifier: GPL-3.0-or-later
"""Catmull-Clark: this project's NumPy core against Blender's Subdivision Surface.

    .venv/bin/python bench/bench_catmull_clark.py [--quick] [--repeat N]

Closed tori of 100 x 100 (10k) and 316 x 316 (~100k) quads, levels 1-3, limit
surface off and on. Best of N (5; 3 with --quick, which also skips 100k at L3).

First evaluation
    Blender: a new object and mesh with the SUBSURF modifier (nothing cached),
    timing ``evaluated_depsgraph_get()`` + ``ob.evaluated_get(dg).to_mesh()``.
    In background mode the modifier defers tessellation to ``to_mesh()``, so
    both must be timed. Removing and re-adding the modifier on an object
    that has evaluated it does not rebuild everything (with limit off it is
    ~6x cheaper at L3); that case is printed too ("Bl re-add") but not used
    in the ratios.
    Ours: ``schemes.subdivide``; "+write" adds ``polymesh_to_mesh`` into a
    bpy Mesh, since Blender's number includes producing a mesh.
Re-evaluation after moving every cage vertex
    Blender: ``position`` written with foreach_set + ``mesh.update()``
    (untimed), then depsgraph + ``to_mesh()`` timed (topology cached).
    Ours: ``Refiner.evaluate`` with a Refiner built once; "+write" adds
    writing the positions into the existing bpy Mesh (foreach_set, float32).

Ratios are ours / Blender: below 1 means this project is faster.
"""

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="bench_cc_")
sys.path[:0] = [str(ROOT), str(ROOT / "tests"), str(ROOT / "tools")]

import bpy  # noqa: E402

import schemes  # noqa: E402
from addon_package import load_addon  # noqa: E402
from meshes import torus_grid  # noqa: E402

load_addon()
from subdivision_schemes.operators import mesh_io  # noqa: E402

F32 = np.float32


# ------------------------------------------------------------------ helpers
def best_of(repeat, run):
    """``run(k)`` returns a tuple of durations (s); the best of each, in ms."""
    best = None
    for k in range(repeat):
        times = run(k)
        best = times if best is None else tuple(map(min, best, times))
    return tuple(t * 1000.0 for t in best)


def moved(positions, k):
    """The cage moved slightly, differently for every repeat ``k``."""
    return positions + 1e-3 * (k + 1) * np.array([1.0, -0.5, 0.25])


def set_positions(mesh, positions):
    mesh.attributes["position"].data.foreach_set(
        "vector", np.ascontiguousarray(positions, dtype=F32).ravel())


# ------------------------------------------------------------------ Blender
def blender_cage(cage):
    """A new object linked to the scene, with a new mesh holding ``cage``."""
    ob = bpy.data.objects.new("cage", mesh_io.polymesh_to_mesh(cage, name="cage"))
    bpy.context.scene.collection.objects.link(ob)
    return ob


def remove_object(ob):
    mesh = ob.data
    bpy.data.objects.remove(ob)
    bpy.data.meshes.remove(mesh)


def add_subsurf(ob, level, limit, name="Subdivision", quality=3):
    for mod in list(ob.modifiers):
        ob.modifiers.remove(mod)
    mod = ob.modifiers.new(name, "SUBSURF")
    mod.levels = mod.render_levels = level
    mod.use_limit_surface = limit
    mod.quality = quality
    return mod


def blender_eval(ob):
    """Time depsgraph evaluation + to_mesh(); return (seconds, (verts, faces))."""
    t = time.perf_counter()
    dg = bpy.context.evaluated_depsgraph_get()
    evaluated = ob.evaluated_get(dg)
    result = evaluated.to_mesh()
    dt = time.perf_counter() - t
    counts = (len(result.vertices), len(result.polygons))
    evaluated.to_mesh_clear()
    return dt, counts


def blender_first(cage, level, limit, repeat, quality=3):
    """A fresh object and mesh every time: nothing cached anywhere."""
    counts = []

    def run(k):
        ob = blender_cage(cage)
        add_subsurf(ob, level, limit, quality=quality)
        dt, c = blender_eval(ob)
        counts.append(c)
        remove_object(ob)
        return (dt,)
    return best_of(repeat, run)[0], counts[-1]


def blender_readd(ob, level, limit, repeat):
    """The modifier removed and re-added (new name) on an object that has
    evaluated it already. Blender keeps part of its OpenSubdiv data on the
    object, so this is much cheaper than ``blender_first`` with limit off."""
    add_subsurf(ob, level, limit, "warm-up")
    blender_eval(ob)

    def run(k):
        add_subsurf(ob, level, limit, f"Subdivision {k}")
        return (blender_eval(ob)[0],)
    return best_of(repeat, run)[0]


def blender_reeval(ob, cage, repeat):
    """Move the cage, then evaluate the modifier ``ob`` has (evaluated once)."""
    def run(k):
        set_positions(ob.data, moved(cage.positions, k))
        ob.data.update()
        return (blender_eval(ob)[0],)
    return best_of(repeat, run)[0]


# ---------------------------------------------------------------------- ours
def ours_first(cage, level, limit, target, repeat):
    out = []

    def run(k):
        t0 = time.perf_counter()
        result = schemes.subdivide(cage, "catmull_clark", level, limit=limit)
        t1 = time.perf_counter()
        mesh_io.polymesh_to_mesh(result, target)
        t2 = time.perf_counter()
        out[:] = [result]
        return t1 - t0, t2 - t0
    ms, ms_write = best_of(repeat, run)
    return ms, ms_write, (out[0].n_vertices, out[0].n_faces)


def ours_reeval(cage, level, limit, target, repeat):
    """``target`` already holds the subdivided topology (from ours_first)."""
    refiner = schemes.Refiner(cage, "catmull_clark", level, limit=limit)

    def run(k):
        positions = moved(cage.positions, k)
        t0 = time.perf_counter()
        result = refiner.evaluate(positions)
        t1 = time.perf_counter()
        set_positions(target, result)
        t2 = time.perf_counter()
        return t1 - t0, t2 - t0
    return best_of(repeat, run)


# --------------------------------------------------------------------- runs
def bench_case(ob, cage, level, limit, target, repeat):
    """One (mesh, level, limit) case: a row for each of the two tables."""
    bl_first, bl_counts = blender_first(cage, level, limit, repeat)
    first, first_write, counts = ours_first(cage, level, limit, target, repeat)
    assert counts == bl_counts, f"ours {counts} != Blender {bl_counts} (verts, faces)"
    bl_readd = blender_readd(ob, level, limit, repeat)
    bl_re = blender_reeval(ob, cage, repeat)
    re, re_write = ours_reeval(cage, level, limit, target, repeat)
    faces = counts[1]
    return (faces, bl_first, first, first_write, bl_readd), (faces, bl_re, re, re_write)


def run_all(quick, repeat):
    tables = {"first": [], "re": []}
    target = bpy.data.meshes.new("ours")
    for n in (100, 316):
        cage = torus_grid(n, n)
        ob = blender_cage(cage)
        for level in (1, 2, 3):
            if quick and n == 316 and level == 3:
                continue
            for limit in (False, True):
                first, re = bench_case(ob, cage, level, limit, target, repeat)
                key = (f"torus {n}x{n} ({cage.n_faces / 1000:.0f}k)", level, limit)
                tables["first"].append((*key, *first))
                tables["re"].append((*key, *re))
                print(f"  done: {key[0]} L{level} limit {'on' if limit else 'off'}",
                      file=sys.stderr, flush=True)
        remove_object(ob)
    return tables


# ------------------------------------------------------------------- output
def print_table(title, rows, extra=None):
    header = (f"{'mesh':<20} {'L':>1} {'faces':>9} {'limit':>5} {'Blender':>8} "
              f"{'ours':>8} {'ours+wr':>8} {'ours/Bl':>7} {'+wr/Bl':>7}")
    if extra:
        header += f"  {extra:>10}"
    print(f"\n{title} (ms, best of N)")
    print(header)
    print("-" * len(header))
    for name, level, limit, faces, bl, ours, ours_write, *more in rows:
        line = (f"{name:<20} {level:>1} {faces:>9,} {'on' if limit else 'off':>5} "
                f"{bl:>8.1f} {ours:>8.1f} {ours_write:>8.1f} "
                f"{ours / bl:>7.2f} {ours_write / bl:>7.2f}")
        print(line + "".join(f"  {m:>10.1f}" for m in more))


def ratio(rows, level, limit):
    row = next(r for r in rows if r[0].startswith("torus 100x100")
               and r[1] == level and r[2] == limit)
    return f"{row[5] / row[4]:.2f} (+write {row[6] / row[4]:.2f})"


def print_machine(repeat):
    print(f"machine: {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, {platform.system()} {platform.release()}")
    print(f"python {platform.python_version()}, numpy {np.__version__}, "
          f"bpy {bpy.app.version_string}, best of {repeat}")
    print(f"threads: Blender's modifier uses all cores ({os.cpu_count()} here); the NumPy "
          f"core uses a second thread for the positions and up to "
          f"{schemes.core.threads.threads()} for stencil columns")
    print(f"load: {os.getloadavg()[0]:.2f} (1-min average)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="best of 3 and no 100k torus at level 3")
    parser.add_argument("--repeat", type=int, help="repeats (default 5, 3 with --quick)")
    args = parser.parse_args()
    repeat = args.repeat or (3 if args.quick else 5)

    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    print_machine(repeat)
    tables = run_all(args.quick, repeat)
    print("\nvertex and face counts: ours == Blender in every case (asserted)")
    print_table("First evaluation (Blender: new object + modifier; ours: subdivide)",
                tables["first"], extra="Bl re-add")
    print("Bl re-add: Blender with the modifier removed and re-added on an object that "
          "had\nevaluated it (not a full rebuild; not used in the ratios)")
    print_table("Re-evaluation after moving all cage vertices "
                "(Blender: cached topology; ours: Refiner.evaluate)", tables["re"])
    print()
    first, re = tables["first"], tables["re"]
    print(f"first eval, 10k torus, L3: ours/Blender = {ratio(first, 3, False)} "
          f"(limit off) / {ratio(first, 3, True)} (limit on)")
    print(f"re-eval, 10k torus, L2: ours/Blender = {ratio(re, 2, False)} "
          f"(limit off) / {ratio(re, 2, True)} (limit on)")


if __name__ == "__main__":
    main()
