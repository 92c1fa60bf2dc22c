# SPDX-License-Identifier: GPL-3.0-or-later
"""Catmull-Clark first evaluation: ``schemes.subdivide`` against Blender's SUBSURF.

    .venv/bin/python bench/bench_first_evaluation.py [--quick] [--repeat N]

Both run in this process, one case after the other, best of N (5; 3 with
--quick, which skips the 100k-quad mesh).  Cages: a closed 100 x 100 torus
(10k quads), Suzanne subdivided twice (7,872 quads, extraordinary vertices and
boundaries), the 10k torus with random semi-sharp edge and vertex creases, at
levels 1-3; a 316 x 316 torus (100k quads) at level 2.  Limit surface off and
on (Blender: Use Limit Surface, quality 3, its default).  With the limit on,
"Bl q10" is Blender at quality 10, where its patches come closest to the
exact limit ours gives (at quality 3 they are up to 4e-3 off at boundary
corners and darts, tests/blender/test_compare_blender.py; on this bench's
creased torus at level 1, 2.0e-4 at quality 3 and 4.1e-7 at quality 10), and
"/q10" our time over that one: the comparison at (nearly) equal exactness.

Blender: a new object and mesh with the modifier (nothing cached), timing
``evaluated_depsgraph_get()`` + ``to_mesh()`` (as bench_catmull_clark.py).
Ours: ``schemes.subdivide`` (the PolyMesh, not written into Blender), and
"+wr" adds ``polymesh_to_mesh``.  Ratios are ours / Blender (below 1: faster).
"""

import argparse
import os
import sys
import time

import bench_catmull_clark as cc  # noqa: E402  (sets up bpy and the add-on)

import schemes  # noqa: E402
from meshes import suzanne, torus_grid, with_random_creases  # noqa: E402

import bpy  # noqa: E402


def cages(quick):
    torus = torus_grid(100, 100)
    monkey = schemes.subdivide(suzanne(), "catmull_clark", 2)
    monkey = schemes.PolyMesh(monkey.positions, monkey.face_offsets, monkey.corner_verts)
    out = [("torus 10k", torus, (1, 2, 3)), ("Suzanne x2 (7,872)", monkey, (1, 2, 3)),
           ("torus 10k creased", with_random_creases(torus, 7), (1, 2, 3))]
    if not quick:
        out.append(("torus 100k", torus_grid(316, 316), (2,)))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeat", type=int)
    args = parser.parse_args()
    repeat = args.repeat or (3 if args.quick else 5)
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    cc.print_machine(repeat)
    target = bpy.data.meshes.new("ours")
    header = (f"{'mesh':<20} {'L':>1} {'limit':>5} {'faces':>9} {'Blender':>8} {'ours':>8} "
              f"{'ours+wr':>8} {'ours/Bl':>7} {'+wr/Bl':>7} {'Bl q10':>8} {'/q10':>5}")
    print("\nFirst evaluation (ms, best of N)\n" + header + "\n" + "-" * len(header))
    worst = 0.0
    for name, cage, levels in cages(args.quick):
        for level in levels:
            for limit in (False, True):
                bl, bl_counts = cc.blender_first(cage, level, limit, repeat)
                ours, ours_wr, counts = cc.ours_first(cage, level, limit, target, repeat)
                assert counts == bl_counts, (counts, bl_counts)
                worst = max(worst, ours / bl)
                exact = ""
                if limit:
                    bl10 = cc.blender_first(cage, level, limit, repeat, quality=10)[0]
                    exact = f" {bl10:>8.1f} {ours / bl10:>5.2f}"
                print(f"{name:<20} {level:>1} {'on' if limit else 'off':>5} {counts[1]:>9,} "
                      f"{bl:>8.1f} {ours:>8.1f} {ours_wr:>8.1f} {ours / bl:>7.2f} "
                      f"{ours_wr / bl:>7.2f}{exact}", flush=True)
    print(f"\nworst ours/Blender: {worst:.2f}")
    print(f"load after: {os.getloadavg()[0]:.2f} (1-min load average)")


if __name__ == "__main__":
    sys.exit(main())
