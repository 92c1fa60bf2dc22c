# SPDX-License-Identifier: GPL-3.0-or-later
"""Adaptive (camera-driven) refinement against uniform subdivision.

    .venv/bin/python bench/bench_adaptive.py [--repeat N]

Meshes: Suzanne (Catmull-Clark) and a closed 100 x 100 torus (10k quads,
Catmull-Clark and Loop) with a 1920 x 1080, 50 mm camera looking at part of
it. For a pixel tolerance the adaptive result gets a level per patch; the
uniform alternative is ``subdivide(mesh, scheme, L, limit=True)`` at the
largest level L the adaptive result needed for the same tolerance. Timed,
best of N (3): adaptive = evaluator + level choice + tessellation; "camera
move" = level choice + tessellation for a camera nudged sideways, with the
tessellator kept (as the live modifier does: grids of patches whose level did
not change are reused). Ratios are adaptive / uniform.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

import schemes  # noqa: E402
from schemes.refinement.triangulate import triangulate  # noqa: E402
from schemes.surface.adaptive import AdaptiveTessellator  # noqa: E402
from meshes import suzanne, torus_grid  # noqa: E402


def look_at(eye, target, up=(0, 0, 1)):
    eye, target, up = (np.asarray(x, float) for x in (eye, target, up))
    back = (eye - target) / np.linalg.norm(eye - target)
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    rot = np.stack([right, np.cross(back, right), back])
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = rot, -rot @ eye
    return m


def best(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return min(times), out


def run(name, mesh, scheme, camera, tolerance, max_level, repeat):
    def adaptive():
        tess = AdaptiveTessellator(mesh, scheme)
        levels = tess.patch_levels(max_level=max_level, camera=camera,
                                   pixel_tolerance=tolerance)
        return tess, levels, tess.tessellate(levels)

    t_adaptive, (tess, levels, result) = best(adaptive, repeat)
    nudged = {**camera, "matrix": np.array(camera["matrix"], float)}
    nudged["matrix"][0, 3] += 0.05                 # 5 cm sideways
    views = [camera, nudged]

    def move():                                     # alternate: each call follows the other
        views.reverse()
        moved = tess.patch_levels(max_level=max_level, camera=views[0],
                                  pixel_tolerance=tolerance)
        return moved, tess.tessellate(moved)

    t_move, (moved, _) = best(move, repeat)
    level = int(levels.max())
    t_uniform, uniform = best(lambda: schemes.subdivide(mesh, scheme, level, limit=True),
                              repeat)
    counts = np.bincount(levels)
    print(f"{name:<28} tol {tolerance:>4.1f}px  levels {int(levels.min())}..{level} "
          f"(patches per level {counts.tolist()})")
    print(f"  adaptive   {t_adaptive * 1e3:9.1f} ms  {result.n_faces:>10,} faces  "
          f"(camera move: {t_move * 1e3:.1f} ms, {(moved != levels).mean():.1%} of the "
          f"patches change level)")
    print(f"  uniform L{level} {t_uniform * 1e3:9.1f} ms  {uniform.n_faces:>10,} faces")
    print(f"  ratio      time {t_adaptive / t_uniform:6.3f}  (move {t_move / t_uniform:.3f})"
          f"  faces {result.n_faces / uniform.n_faces:6.3f}")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    cam = {"resolution": (1920, 1080), "lens": 50.0}
    print(f"numpy {np.__version__}; evaluator schemes.surface.evaluate.LimitEvaluator "
          f"(grids evaluated in bulk per patch kind and level)")
    run("suzanne catmull_clark", suzanne(), "catmull_clark",
        {**cam, "matrix": look_at((0.6, -2.5, 0.6), (0.2, 0, 0.2))}, 4.0, 5, args.repeat)
    torus = torus_grid(100, 100, major=1.0, minor=0.35)
    torus_cam = {**cam, "matrix": look_at((2.6, -1.2, 0.9), (1.0, 0.0, 0.0))}
    run("torus 10k catmull_clark", torus, "catmull_clark", torus_cam, 4.0, 5, args.repeat)
    run("torus 10k loop (triangles)", triangulate(torus),
        "loop", torus_cam, 4.0, 5, args.repeat)


if __name__ == "__main__":
    main()
