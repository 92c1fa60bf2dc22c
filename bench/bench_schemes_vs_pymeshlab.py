"""Every scheme against the fastest C++ peer installed (pymeshlab), in one run.

    .venv/bin/python bench/bench_schemes_vs_pymeshlab.py [--repeat 3] [--quick]

Closed tori: a triangulated one of 10k triangles for the triangle schemes, one
of 10k quads for the others (and a 100k pair without ``--quick``).  Loop and
Butterfly at level 3 and Doo-Sabin at level 1 (pymeshlab's Doo-Sabin makes one
level whatever ``iterations`` says) are timed against pymeshlab's filters on a
MeshSet that already holds the mesh (loading timed apart and subtracted, as in
bench_triangle_schemes.py); both make the same number of faces (asserted).
√3, interpolatory √3, Mid-Edge and Kobbelt have no filter in pymeshlab (nor
in any other C++ library installable here), so they print ns per output face
beside Catmull-Clark's on the same quads (levels 3; Mid-Edge at 2, since each
of its levels is a half step).  Best of N, ms; the ratio is ours / peer (the
target is 0.5 or less).
"""

import argparse
import os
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
from schemes.refinement.triangulate import triangulate  # noqa: E402

PEERS = {
    "loop": (3, lambda ms, levels: ms.meshing_surface_subdivision_loop(
        loopweight="Loop", iterations=levels, threshold=pymeshlab.PercentageValue(1e-9))),
    "butterfly": (3, lambda ms, levels: ms.meshing_surface_subdivision_butterfly(
        iterations=levels, threshold=pymeshlab.PercentageValue(1e-9))),
    "doo_sabin": (1, lambda ms, levels: ms.meshing_surface_subdivision_doo_sabin(
        iterations=levels)),
}
ALONE = {"sqrt3": 3, "sqrt3_interpolating": 3, "mid_edge": 2, "kobbelt": 3,
         "catmull_clark": 3}


def pymeshlab_ms(mesh, scheme, repeat):
    levels, run_filter = PEERS[scheme]
    loaded = pymeshlab_loader(mesh)

    def run():
        ms = loaded()
        run_filter(ms, levels)
        return ms

    load = best_of(repeat, loaded)
    total = best_of(repeat, run)
    ms = run()
    out = ms.current_mesh()
    faces = len(out.polygonal_face_list()) if scheme == "doo_sabin" else out.face_number()
    return total - load, faces


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="10k meshes only")
    args = parser.parse_args(argv)
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, numpy {np.__version__}; "
          f"pymeshlab single-threaded, ours up to 2 threads; best of {args.repeat}, ms; "
          f"load {os.getloadavg()[0]:.2f}")
    header = (f"{'mesh':<12}{'scheme':<21}{'L':>2}{'faces':>11}{'ours':>9}{'peer':>9}"
              f"{'ours/peer':>10}{'ns/face':>9}")
    print(header + "\n" + "-" * len(header))
    sizes = ((100, 100),) if args.quick else ((100, 100), (316, 316))
    for nu, nv in sizes:
        quads = torus_grid(nu, nv)
        tris = triangulate(torus_grid(nu, nv // 2))
        for scheme in list(PEERS) + list(ALONE):
            mesh = tris if scheme in ("loop", "butterfly", "sqrt3", "sqrt3_interpolating") \
                else quads
            label = f"{mesh.n_faces // 1000}k {'tris' if mesh is tris else 'quads'}"
            levels = PEERS[scheme][0] if scheme in PEERS else ALONE[scheme]
            ours = best_of(args.repeat, lambda: schemes.subdivide(mesh, scheme, levels))
            faces = schemes.subdivide(mesh, scheme, levels).n_faces
            per_face = 1e6 * ours / faces
            if scheme in PEERS:
                peer, peer_faces = pymeshlab_ms(mesh, scheme, args.repeat)
                assert peer_faces == faces, (scheme, peer_faces, faces)
                print(f"{label:<12}{scheme:<21}{levels:>2}{faces:>11,}{ours:>9.1f}{peer:>9.1f}"
                      f"{ours / peer:>10.2f}{per_face:>9.0f}", flush=True)
            else:
                print(f"{label:<12}{scheme:<21}{levels:>2}{faces:>11,}{ours:>9.1f}"
                      f"{'-':>9}{'-':>10}{per_face:>9.0f}", flush=True)
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
