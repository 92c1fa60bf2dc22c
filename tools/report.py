"""Write the visual comparison report (every scheme against Catmull-Clark), headless.

    .venv/bin/python tools/report.py [mesh.obj | file.blend [object]] [--schemes loop butterfly]
        [--levels 2] [--out out/report] [--engine WORKBENCH|CYCLES] [--size 320] [--samples 16]
        [--shared-scale] [--limit] [--no-creases]

Default input: samples/suzanne.obj. A .blend is opened and its object (default:
the active object, else the first mesh object) is read with its creases. Writes
index.html, report.md, report.json and compare_<scheme>.png into --out and
prints the figures and the time per scheme. See operators/report.py.
"""

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from addon_package import PACKAGE, load_addon  # noqa: E402,F401


def read_cage(source, object_name=None):
    """(PolyMesh, label) from an OBJ or from a mesh object in a .blend."""
    load_addon()
    from subdivision_schemes.schemes.core.obj_io import read_obj

    source = Path(source)
    if source.suffix.lower() == ".obj":
        return read_obj(source), source.name
    if source.suffix.lower() != ".blend":
        raise SystemExit(f"error: {source}: expected a .obj or a .blend file")
    import bpy
    from subdivision_schemes.operators.mesh_io import mesh_to_polymesh

    bpy.ops.wm.open_mainfile(filepath=str(source))
    if object_name:
        obj = bpy.data.objects.get(object_name)
        if obj is None or obj.type != 'MESH':
            raise SystemExit(f"error: {source}: no mesh object named {object_name!r}")
    else:
        active = bpy.context.view_layer.objects.active if bpy.context.view_layer else None
        meshes = [o for o in bpy.data.objects if o.type == 'MESH']
        obj = active if active is not None and active.type == 'MESH' else (
            meshes[0] if meshes else None)
        if obj is None:
            raise SystemExit(f"error: {source}: no mesh object")
    return mesh_to_polymesh(obj.data, uv=False, attributes=False), f"{source.name}:{obj.name}"


def run(cage, out_dir, *, scheme_names=None, levels=2, engine="WORKBENCH", size=320,
        samples=16, source="", quiet=False, **options):
    """Write the report and print a table; returns operators.report.Report."""
    load_addon()
    import bpy  # noqa: F401  (the add-on's operators need it)
    from subdivision_schemes.operators.report import fmt, write_report

    report = write_report(cage, out_dir, scheme_names=scheme_names, levels=levels,
                          engine=engine, size=size, samples=samples, source=source, **options)
    if quiet:
        return report
    limit = "on" if options.get("limit") else "off"
    print(f"\nreport: {source}, {cage.n_vertices} vertices, {cage.n_faces} faces, level "
          f"{levels}, {engine.title()} {size}x{size} per panel; against Blender's "
          f"Catmull-Clark, limit surface {limit} on both sides; distances at vertices")
    print(f"{'scheme':<21}{'faces':>8}{'hausdorff':>11}{'/ diag':>9}{'mean':>11}{'area':>9}"
          f"{'compare s':>11}{'render s':>10}{'total s':>9}")
    for name, c in report.comparisons.items():
        t = report.times[name]
        relative = c.distance["relative"]["hausdorff"]
        print(f"{name:<21}{c.counts['scheme'][1]:>8}{fmt(c.distance['hausdorff']):>11}"
              f"{'' if relative is None else f'{relative:.2%}':>9}"
              f"{fmt(c.distance['mean']):>11}{fmt(c.area['scheme_change'], True):>9}"
              f"{t['compare']:>11.2f}{t['render']:>10.2f}{t['total']:>9.2f}")
    for name, message in report.errors.items():
        print(f"{name:<21}refused: {message}")
    index = report.out_dir / "index.html"
    shown = index.relative_to(ROOT) if index.is_relative_to(ROOT) else index
    print(f"Blender's Catmull-Clark {report.times['reference']:.2f} s, shared renders (cage, "
          f"Catmull-Clark) {report.times['shared_render']:.2f} s, page "
          f"{report.times['page']:.2f} s, report {report.times['total']:.1f} s: {shown}")
    return report


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", nargs="?", default=str(ROOT / "samples" / "suzanne.obj"),
                        help="an .obj, or a .blend (then optionally an object name)")
    parser.add_argument("object", nargs="?", help="object in the .blend")
    parser.add_argument("--schemes", nargs="+", metavar="SCHEME",
                        help="schemes to compare (default: all)")
    parser.add_argument("--levels", type=int, default=2)
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "report")
    parser.add_argument("--engine", choices=("WORKBENCH", "CYCLES"), default="WORKBENCH",
                        help="Workbench (default, fast) or Cycles on the CPU")
    parser.add_argument("--size", type=int, default=320, help="pixels per panel (square)")
    parser.add_argument("--samples", type=int, default=16, help="Cycles samples")
    parser.add_argument("--shared-scale", action="store_true",
                        help="one distance scale (the largest) for every scheme's picture")
    parser.add_argument("--limit", action="store_true",
                        help="vertices on the limit surface, the schemes' and Blender's")
    parser.add_argument("--no-creases", action="store_true", help="ignore the mesh's creases")
    args = parser.parse_args(argv)
    cage, label = read_cage(args.source, args.object)
    from subdivision_schemes.schemes import SubdivisionError

    try:
        run(cage, args.out.resolve(), scheme_names=args.schemes, levels=args.levels,
            engine=args.engine, size=args.size, samples=args.samples, source=label,
            shared_scale=args.shared_scale, limit=args.limit,
            use_creases=not args.no_creases)
    except (ValueError, SubdivisionError) as err:
        raise SystemExit(f"error: {err}") from None


if __name__ == "__main__":
    main()
