"""Ray intersection by recursive splitting against the uniform alternative.

    .venv/bin/python bench/bench_ray.py [--scheme catmull_clark] [--rays 100]

Meshes: Suzanne and a closed 125 x 80 torus (10k quads).  Tolerance: the
default, 1e-4 x the bounding-box diagonal.

- ours, cold: ``schemes.intersect_ray`` per ray (every call splits from scratch);
- ours, warm: one ``RayIntersector`` for all rays (parts split once are kept);
- ours, batch: a fresh ``RayIntersector`` (built inside the timing) and one
  ``intersect_many`` call for the first n rays, cast together;
- uniform: ``subdivide`` to the smallest level whose chordal error (max over
  edges of length x dihedral angle / 4) is within the same tolerance, with
  limit=True, + ``BVHTree.FromPolygons`` + one ``ray_cast`` per ray.

Prints times for 1, 10 and 100 rays and the ratios ours / uniform (below 1:
we are faster), and the crossover ray count where the uniform path's build
cost is paid back.  The scheme's Lebesgue constant (bounds.py) is computed
once per process before timing (it is 1 for Catmull-Clark and Loop).
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

import bpy  # noqa: E402,F401  (mathutils.bvhtree needs bpy imported)
import mathutils  # noqa: E402
from mathutils.bvhtree import BVHTree  # noqa: E402

import schemes  # noqa: E402
from meshes import suzanne, torus_grid  # noqa: E402
from ray_helpers import random_rays  # noqa: E402
from schemes.surface.bounds import lebesgue_constant  # noqa: E402
from schemes.core.metrics import chordal_error  # noqa: E402

LIMIT = {"catmull_clark": True, "loop": True, "doo_sabin": True}


def rays(mesh, n, seed=0):
    """The tests' random rays (tests/ray_helpers.py), directions normalised."""
    return [(o, d / np.linalg.norm(d)) for o, d in random_rays(mesh, n, seed)]


def uniform(mesh, scheme, tolerance, max_faces=6_000_000):
    """(deep level, its chordal error, build seconds, BVH) at the accuracy wanted."""
    level = 1
    while True:
        start = time.perf_counter()
        deep = schemes.subdivide(mesh, scheme, level, limit=LIMIT.get(scheme, False))
        verts = deep.positions.tolist()
        polys = deep.corner_verts.reshape(deep.n_faces, -1).tolist() \
            if (deep.face_sizes == deep.face_sizes[0]).all() \
            else np.split(deep.corner_verts, deep.face_offsets[1:-1])
        tree = BVHTree.FromPolygons(verts, polys)
        build = time.perf_counter() - start
        chord = chordal_error(deep)
        if chord <= tolerance or deep.n_faces * 4 > max_faces:
            return level, chord, build, tree, deep.n_faces
        level += 1


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--scheme", default="catmull_clark")
    parser.add_argument("--rays", type=int, default=100)
    args = parser.parse_args()
    scheme = args.scheme
    lebesgue_constant(scheme)                      # cached: not part of the timing
    counts = [n for n in (1, 10, 100) if n <= args.rays] or [args.rays]
    for name, mesh in (("suzanne", suzanne()), ("torus 10k", torus_grid(125, 80))):
        caster = schemes.RayIntersector(mesh, scheme)
        tol = caster.tolerance
        level, chord, build, tree, n_deep = uniform(mesh, scheme, tol)
        all_rays = rays(mesh, max(counts))
        # uniform per-ray cost
        start = time.perf_counter()
        for o, d in all_rays:
            tree.ray_cast(mathutils.Vector(o), mathutils.Vector(d))
        cast = (time.perf_counter() - start) / len(all_rays)
        # ours, cold: a fresh intersect_ray per ray (first 10 rays)
        start = time.perf_counter()
        cold_rays = all_rays[:10]
        for o, d in cold_rays:
            schemes.intersect_ray(mesh, scheme, o, d)
        cold = (time.perf_counter() - start) / len(cold_rays)
        # ours, warm: one RayIntersector, cumulative times at each count
        warm = {}
        start = time.perf_counter()
        hits = 0
        for i, (o, d) in enumerate(all_rays, 1):
            hits += caster.intersect(o, d) is not None
            if i in counts:
                warm[i] = time.perf_counter() - start
        # ours, batch: build + one intersect_many per count (from scratch each time)
        batch = {}
        for n in counts:
            origins = np.array([o for o, _ in all_rays[:n]])
            directions = np.array([d for _, d in all_rays[:n]])
            start = time.perf_counter()
            schemes.RayIntersector(mesh, scheme).intersect_many(origins, directions)
            batch[n] = time.perf_counter() - start
        print(f"\n{scheme} on {name} ({mesh.n_faces} faces), tolerance {tol:.2e}; "
              f"uniform: level {level}, {n_deep:,} faces, chordal error {chord:.2e}, "
              f"build {build:.2f} s, ray_cast {cast * 1e6:.1f} us/ray; "
              f"ours: {hits}/{len(all_rays)} hits, {caster.parts_visited} parts visited")
        print(f"{'rays':>6} {'ours cold s':>12} {'ours warm s':>12} {'ours batch s':>13} "
              f"{'uniform s':>10} {'cold/unif':>10} {'warm/unif':>10} {'batch/unif':>11}")
        for n in counts:
            unif = build + n * cast
            print(f"{n:>6} {cold * n:>12.3f} {warm[n]:>12.3f} {batch[n]:>13.3f} {unif:>10.3f} "
                  f"{cold * n / unif:>10.3f} {warm[n] / unif:>10.3f} {batch[n] / unif:>11.3f}")
        per_warm = warm[max(counts)] / max(counts)
        for label, per in (("cold", cold), ("warm", per_warm)):
            if per > cast:
                print(f"crossover ({label}): uniform wins beyond about "
                      f"{build / (per - cast):.0f} rays")
            else:
                print(f"crossover ({label}): ours wins at every ray count")


if __name__ == "__main__":
    main()
