"""Doo-Sabin against pymeshlab's Doo-Sabin filter on the same mesh, in one run.

    .venv/bin/python bench/bench_doo_sabin.py [--repeat 5]

Meshes: closed tori of 100 x 100 (10k) and 316 x 316 (~100k) quads, one level
(pymeshlab's ``meshing_surface_subdivision_doo_sabin`` makes one level whatever
``iterations`` says).  Times ``schemes.subdivide`` on a PolyMesh and the
pymeshlab filter on a MeshSet that already holds the mesh (the polygons are
handed over as polygons; loading is timed separately and subtracted, as in
bench_triangle_schemes.py).  Reading pymeshlab's result back as polygons
(``polygonal_face_list``) is printed apart, not included.  Both make the same
number of faces and points (asserted).  Best of N; the ratio is ours /
pymeshlab (below 1: we are faster).  pymeshlab places points at
(vertex + centroid)/2, not at Doo-Sabin's weights, so only the work is
compared, not the surfaces.  Also prints Mid-Edge and Doo-Sabin's
``Refiner.evaluate`` (re-evaluation with cached stencils), which pymeshlab
has no counterpart for.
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
from timing import best_of, pymeshlab_loader  # noqa: E402
from meshes import torus_grid  # noqa: E402


def pymeshlab_times(mesh, repeat):
    loaded = pymeshlab_loader(mesh)

    def run():
        ms = loaded()
        ms.meshing_surface_subdivision_doo_sabin(iterations=1)
        return ms

    load = best_of(repeat, loaded)
    total = best_of(repeat, run)
    ms = run()                     # keep the MeshSet alive: its meshes point into it
    out = ms.current_mesh()
    read = best_of(repeat, out.polygonal_face_list)
    return total - load, load, read, len(out.polygonal_face_list()), out.vertex_number()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    print(f"machine: {platform.machine()}, numpy {np.__version__}, pymeshlab "
          f"{getattr(pymeshlab, '__version__', '?')}; one level, best of {args.repeat}, ms")
    print(f"{'mesh':<12}{'faces out':>11}{'ours':>9}{'pymeshlab':>11}{'ours/pml':>10}"
          f"{'pml load':>10}{'pml read':>10}{'re-eval':>9}{'mid_edge':>10}")
    for n in (100, 316):
        mesh = torus_grid(n, n)
        label = f"{mesh.n_faces / 1000:.0f}k quads"
        ours = best_of(args.repeat, lambda: schemes.subdivide(mesh, "doo_sabin", 1))
        result = schemes.subdivide(mesh, "doo_sabin", 1)
        theirs, load, read, faces, points = pymeshlab_times(mesh, args.repeat)
        assert (faces, points) == (result.n_faces, result.n_vertices), \
            (faces, points, result.n_faces, result.n_vertices)
        refiner = schemes.Refiner(mesh, "doo_sabin", 1)
        moved = mesh.positions + 1e-3
        again = best_of(args.repeat, lambda: refiner.evaluate(moved))
        mid = best_of(args.repeat, lambda: schemes.subdivide(mesh, "mid_edge", 1))
        print(f"{label:<12}{result.n_faces:>11,}{ours:>9.1f}{theirs:>11.1f}"
              f"{ours / theirs:>10.2f}{load:>10.1f}{read:>10.1f}{again:>9.1f}{mid:>10.1f}")


if __name__ == "__main__":
    main()
