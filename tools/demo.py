"""The main job on the bundled sample: subdivide it with every scheme.

    make demo            # or: .venv/bin/python tools/demo.py [--levels 3] [--out out/demo]
                         #     [--report-levels 2] [--engine WORKBENCH|CYCLES] [--no-report]

Reads samples/suzanne.obj, gives it a few creases, subdivides it with every
scheme in schemes.SCHEMES at levels 1..N (and Catmull-Clark's limit surface),
then a closed and an open polyline with every curve scheme, writes each result
as an OBJ and prints tables of counts and times. Then (needs bpy) the visual
report: every scheme against Blender's Catmull-Clark at --report-levels,
pictures and tables in <out>/report/index.html (tools/report.py).
"""

import argparse
import importlib.util
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import schemes  # noqa: E402
from schemes.core.obj_io import read_obj, write_obj  # noqa: E402


def sample_mesh():
    """Suzanne with her ears' outline creased and two vertex creases."""
    mesh = read_obj(ROOT / "samples" / "suzanne.obj")
    x = mesh.positions[:, 0]
    ends = mesh.edges
    ear = (np.abs(x[ends[:, 0]]) > 1.0) & (np.abs(x[ends[:, 1]]) > 1.0)
    mesh.edge_creases = np.where(ear, 0.7, 0.0)
    mesh.vertex_creases[[0, 1]] = 1.0
    return mesh


def run(levels, out_dir):
    mesh = sample_mesh()
    out_dir.mkdir(parents=True, exist_ok=True)
    print(f"sample: samples/suzanne.obj, {mesh.n_vertices} vertices, {mesh.n_faces} faces, "
          f"{int((mesh.edge_creases > 0).sum())} creased edges")
    print(f"{'scheme':<21}{'level':>6}{'limit':>7}{'vertices':>10}{'faces':>10}"
          f"{'ms':>9}  output")
    rows = []
    for scheme in schemes.SCHEMES:
        for level in range(1, levels + 1):
            for limit in ((False, True) if scheme == "catmull_clark" else (False,)):
                start = time.perf_counter()
                result = schemes.subdivide(mesh, scheme, level, limit=limit)
                elapsed = 1000 * (time.perf_counter() - start)
                name = f"{scheme}_L{level}{'_limit' if limit else ''}.obj"
                write_obj(result, out_dir / name)
                rows.append((scheme, level, limit, result.n_vertices, result.n_faces, elapsed))
                print(f"{scheme:<21}{level:>6}{'yes' if limit else 'no':>7}"
                      f"{result.n_vertices:>10}{result.n_faces:>10}{elapsed:>9.1f}  "
                      f"{(out_dir / name).relative_to(ROOT) if out_dir.is_relative_to(ROOT) else out_dir / name}")
    return rows


def run_curves(levels, out_dir):
    """Every curve scheme on a closed star and an open zigzag."""
    angles = np.arange(10) * np.pi / 5
    radius = np.where(np.arange(10) % 2 == 0, 1.0, 0.45)
    star = np.stack([radius * np.cos(angles), radius * np.sin(angles), np.zeros(10)], 1)
    zigzag = np.stack([np.arange(6.0), (np.arange(6) % 2) * 1.0, np.zeros(6)], 1)
    print(f"\ncurves: a closed 10-point star and an open 6-point zigzag, {levels} levels")
    print(f"{'scheme':<21}{'closed':>8}{'points':>8}{'ms':>9}  output")
    for scheme in schemes.CURVE_SCHEMES:
        for closed, points in ((True, star), (False, zigzag)):
            start = time.perf_counter()
            refined = schemes.subdivide_curve(points, scheme, levels, closed=closed)
            elapsed = 1000 * (time.perf_counter() - start)
            path = out_dir / f"curve_{scheme}_{'closed' if closed else 'open'}.obj"
            _write_polyline(refined, closed, path)
            print(f"{scheme:<21}{'yes' if closed else 'no':>8}{len(refined):>8}"
                  f"{elapsed:>9.2f}  {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")


def _write_polyline(points, closed, path):
    with open(path, "w", encoding="utf-8") as handle:
        np.savetxt(handle, points, fmt="v %.9g %.9g %.9g")
        order = list(range(1, len(points) + 1)) + ([1] if closed else [])
        handle.write("l " + " ".join(map(str, order)) + "\n")


def run_report(levels, out_dir, engine, size):
    """The visual report of every scheme on the sample (tools/report.py)."""
    if importlib.util.find_spec("bpy") is None:
        print("\nreport: skipped, the bpy module is not installed (make venv)")
        return None
    spec = importlib.util.spec_from_file_location("subdivision_schemes_report_tool",
                                                  ROOT / "tools" / "report.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    return tool.run(sample_mesh(), out_dir, levels=levels, engine=engine, size=size,
                    source="samples/suzanne.obj, ear outlines creased 0.7, "
                           "2 vertex creases")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--levels", type=int, default=3)
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "demo")
    parser.add_argument("--report-levels", type=int, default=2)
    parser.add_argument("--engine", choices=("WORKBENCH", "CYCLES"), default="WORKBENCH")
    parser.add_argument("--size", type=int, default=320, help="report: pixels per panel")
    parser.add_argument("--no-report", dest="report", action="store_false",
                        help="skip the visual report (and bpy)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    run(args.levels, args.out.resolve())
    run_curves(args.levels + 1, args.out.resolve())
    if args.report:
        run_report(args.report_levels, args.out.resolve() / "report", args.engine, args.size)
    print(f"\ndemo: {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
