"""Triangle schemes against pymeshlab's filters on the same mesh, in one run.

    .venv/bin/python bench/bench_triangle_schemes.py [--repeat 3] [--levels 3]

Meshes: closed triangulated tori of about 10k and 100k triangles.  For each
scheme that pymeshlab has (Loop with Loop's weights, the 8-point Butterfly),
times ``schemes.subdivide`` and the pymeshlab filter (best of N, the mesh
already loaded into a MeshSet for pymeshlab, a PolyMesh for us) and prints
the ratio ours / pymeshlab (below 1: we are faster).  √3 and interpolatory √3
have no pymeshlab filter and are timed alone.
"""

import argparse
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

import pymeshlab  # noqa: E402

import schemes  # noqa: E402
from timing import best_of  # noqa: E402
from meshes import torus_grid  # noqa: E402
from schemes.refinement.triangulate import triangulate  # noqa: E402

PYMESHLAB_FILTERS = {
    "loop": lambda ms, levels: ms.meshing_surface_subdivision_loop(
        loopweight="Loop", iterations=levels, threshold=pymeshlab.PercentageValue(1e-9)),
    "butterfly": lambda ms, levels: ms.meshing_surface_subdivision_butterfly(
        iterations=levels, threshold=pymeshlab.PercentageValue(1e-9)),
}


def time_pymeshlab(mesh, scheme, levels, repeat):
    vertices, faces = mesh.positions, np.array(mesh.faces())

    def run():
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(vertices, faces))
        PYMESHLAB_FILTERS[scheme](ms, levels)
        return ms.current_mesh().face_number()

    load = best_of(repeat, lambda: pymeshlab.MeshSet().add_mesh(pymeshlab.Mesh(vertices, faces)))
    return best_of(repeat, run) - load, run()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--levels", type=int, default=3)
    args = parser.parse_args(argv)
    print(f"machine: {platform.machine()}, numpy {np.__version__}, "
          f"pymeshlab {pymeshlab.__version__ if hasattr(pymeshlab, '__version__') else '?'}; "
          f"both single-threaded here; best of {args.repeat}, ms")
    print(f"{'mesh':<14}{'scheme':<22}{'L':>2}{'faces':>11}{'ours':>10}{'pymeshlab':>11}"
          f"{'ours/pml':>10}")
    for nu, nv in ((100, 50), (316, 158)):
        mesh = triangulate(torus_grid(nu, nv))
        label = f"{mesh.n_faces // 1000}k tris"
        for scheme in [s for s in ("loop", "butterfly", "sqrt3", "sqrt3_interpolating")
                       if s in schemes.SCHEMES]:
            levels = args.levels
            ours = best_of(args.repeat, lambda: schemes.subdivide(mesh, scheme, levels))
            faces = schemes.subdivide(mesh, scheme, levels).n_faces
            if scheme in PYMESHLAB_FILTERS:
                theirs, their_faces = time_pymeshlab(mesh, scheme, levels, args.repeat)
                assert their_faces == faces, (scheme, their_faces, faces)
                print(f"{label:<14}{scheme:<22}{levels:>2}{faces:>11,}{ours:>10.1f}"
                      f"{theirs:>11.1f}{ours / theirs:>10.2f}")
            else:
                print(f"{label:<14}{scheme:<22}{levels:>2}{faces:>11,}{ours:>10.1f}"
                      f"{'-':>11}{'-':>10}")


if __name__ == "__main__":
    main()
