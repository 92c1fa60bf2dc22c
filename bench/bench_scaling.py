"""How Catmull-Clark's first evaluation grows with the input: time and peak memory
per output face.

    .venv/bin/python bench/bench_scaling.py [--repeat 3] [--max 1000000] [--levels 2]

Closed tori of about 1k, 10k, 100k and 1M quads (``--max`` drops the larger
ones), ``schemes.subdivide(cage, "catmull_clark", levels)``, limit off and on.
Time is the best of N (1 for the 1M case).  Memory is measured in a separate
call under ``tracemalloc`` (NumPy reports its buffers to it): the peak of
everything allocated during the call, which includes the result, divided by
the bytes of the result's arrays (positions, face offsets, corners, edges,
corner edges, creases); the target is 2.0 or less.
"""

import argparse
import os
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

import schemes  # noqa: E402
from meshes import torus_grid  # noqa: E402

SIZES = ((32, 32), (100, 100), (316, 316), (1000, 1000))


def result_bytes(mesh):
    arrays = (mesh.positions, mesh.face_offsets, mesh.corner_verts, mesh.edges,
              mesh.corner_edges, mesh.edge_creases, mesh.vertex_creases)
    return sum(a.nbytes for a in arrays)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--max", type=int, default=1_000_000, help="largest input faces")
    parser.add_argument("--levels", type=int, default=2)
    args = parser.parse_args(argv)
    print(f"{os.cpu_count()} cores, numpy {np.__version__}, level {args.levels}, "
          f"load {os.getloadavg()[0]:.2f}")
    header = (f"{'input':>9} {'limit':>5} {'out faces':>11} {'ms':>9} {'ns/face':>8} "
              f"{'peak MiB':>9} {'out MiB':>8} {'B/face':>7} {'peak/out':>8}")
    print(header + "\n" + "-" * len(header))
    for nu, nv in SIZES:
        if nu * nv > args.max:
            continue
        cage = torus_grid(nu, nv)
        for limit in (False, True):
            repeat = 1 if nu * nv >= 1_000_000 else args.repeat
            best = None
            for _ in range(repeat):
                start = time.perf_counter()
                result = schemes.subdivide(cage, "catmull_clark", args.levels, limit=limit)
                elapsed = time.perf_counter() - start
                best = elapsed if best is None else min(best, elapsed)
                faces, out = result.n_faces, result_bytes(result)
                del result
            tracemalloc.start()
            result = schemes.subdivide(cage, "catmull_clark", args.levels, limit=limit)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            del result
            print(f"{cage.n_faces:>9,} {'on' if limit else 'off':>5} {faces:>11,} "
                  f"{1000 * best:>9.1f} {1e9 * best / faces:>8.0f} {peak / 2**20:>9.1f} "
                  f"{out / 2**20:>8.1f} {peak / faces:>7.0f} {peak / out:>8.2f}", flush=True)
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
