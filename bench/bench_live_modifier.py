# SPDX-License-Identifier: GPL-3.0-or-later
"""The live modifier against Blender's Subdivision Surface modifier, same cage.

    .venv/bin/python bench/bench_live_modifier.py [--quick] [--repeat N] [--above mirror]

The extension is built and installed into a throwaway user folder, then a
closed 100 x 100 torus (10k quads) gets either Blender's SUBSURF modifier
(limit surface off, and on: Blender's default) or a Subdivision Schemes
Catmull-Clark modifier (limit off), levels 1-3: on the bare cage, and below a
Mirror (the torus moved off the mirror plane, so 20k quads reach the
subdivision; ``--above`` picks one of the two).  Timed, best of N (5; 3 with
--quick):

edit (object mode)
    every cage vertex moved (``foreach_set`` + ``mesh.update()``, untimed),
    then ``view_layer.update()`` + ``evaluated_get(dg).to_mesh()`` timed: for
    ours that includes the depsgraph handler (read the cage, apply the cached
    stencils, write the result's positions) and Geometry Nodes copying the
    result into the cage's evaluated mesh.
edit (edit mode)
    every vertex moved through ``bmesh.from_edit_mesh`` +
    ``bmesh.update_edit_mesh`` (untimed), the rest as above.
topology
    one face deleted (untimed), then the same timing: ours rebuilds the
    Refiner and writes the whole mesh; Blender rebuilds its refiner.
Loop and Doo-Sabin rows show what the other schemes cost in the same setting
(no Blender peer).

Ratios are ours / Blender: below 1 means the live modifier follows faster.
"""

import argparse
import importlib
import importlib.util
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="bench_live_")
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import bpy  # noqa: E402
import bmesh  # noqa: E402

from meshes import torus_grid  # noqa: E402


def install_extension():
    spec = importlib.util.spec_from_file_location("build_extension",
                                                  ROOT / "tools" / "build_extension.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    zip_path = tool.build_extension(Path(tempfile.mkdtemp(prefix="bench_live_dist_")))
    bpy.ops.extensions.package_install_files(filepath=str(zip_path), repo="user_default",
                                             enable_on_install=True)
    module = "bl_ext.user_default.subdivision_schemes"
    import addon_utils
    addon_utils.enable(module, default_set=True)
    return importlib.import_module(f"{module}.operators.live_modifier")


def new_cage(pm, above):
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    me = bpy.data.meshes.new("torus")
    me.from_pydata(pm.positions.tolist(), [], [list(f) for f in pm.faces()])
    me.update()
    obj = bpy.data.objects.new("torus", me)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    if above == "mirror":
        obj.modifiers.new("Mirror", "MIRROR")
    return obj


def evaluate(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    evaluated.to_mesh()
    n = len(evaluated.data.polygons)
    evaluated.to_mesh_clear()
    return n


def timed_update(obj):
    start = time.perf_counter()
    bpy.context.view_layer.update()
    evaluate(obj)
    return (time.perf_counter() - start) * 1e3


def move_object_mode(obj, k):
    me = obj.data
    pos = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", pos)
    pos += np.float32(1e-3 * (1 if k % 2 else -1))
    me.vertices.foreach_set("co", pos)
    me.update()


def move_edit_mode(obj, k):
    bm = bmesh.from_edit_mesh(obj.data)
    delta = 1e-3 * (1 if k % 2 else -1)
    for vertex in bm.verts:
        vertex.co.z += delta
    bmesh.update_edit_mesh(obj.data)


def delete_a_face(obj, k):
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.faces.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[bm.faces[k]], context='FACES_ONLY')
    bm.to_mesh(obj.data)
    bm.free()
    obj.data.update()


def add_peer(obj, live, kind, levels, limit):
    if kind == "blender":
        mod = obj.modifiers.new("Subdivision", "SUBSURF")
        mod.levels = mod.render_levels = levels
        mod.use_limit_surface = limit
        mod.uv_smooth = 'NONE'
    else:
        mod = live.add_modifier(obj, kind)
        settings = live.settings_of(mod)
        settings.levels = settings.render_levels = levels
        settings.use_limit_surface = limit
    evaluate(obj)


def run_case(pm, live, kind, levels, limit, action, repeat, above):
    best = np.inf
    obj = new_cage(pm, above)
    add_peer(obj, live, kind, levels, limit)
    if action == "edit mode":
        bpy.ops.object.mode_set(mode='EDIT')
    for k in range(repeat):
        if action == "object mode":
            move_object_mode(obj, k)
        elif action == "edit mode":
            move_edit_mode(obj, k)
        else:
            delete_a_face(obj, k)
        best = min(best, timed_update(obj))
    if action == "edit mode":
        bpy.ops.object.mode_set(mode='OBJECT')
    return best


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeat", type=int, default=None)
    parser.add_argument("--above", choices=("none", "mirror"), action="append",
                        help="what is above the subdivision (default: both, in turn)")
    args = parser.parse_args()
    repeat = args.repeat or (3 if args.quick else 5)
    live = install_extension()
    pm = torus_grid(100, 100)
    pm.positions[:, 0] += 2.0          # off the mirror plane: a Mirror makes two tori
    for above in args.above or ("none", "mirror"):
        print(f"# live modifier vs SUBSURF, torus {pm.n_faces} quads, above: {above}, "
              f"best of {repeat}, {platform.machine()}, bpy {bpy.app.version_string}")
        print(f"{'change':<12} {'L':>2} {'Blender lim off':>16} {'Blender lim on':>15} "
              f"{'ours CC':>8} {'ratio off':>9} {'ratio on':>9} {'Loop':>8} {'Doo-Sabin':>9}")
        for action in ("object mode", "edit mode", "topology"):
            for levels in (1, 2, 3):
                case = dict(action=action, repeat=repeat, above=above)
                blender_off = run_case(pm, live, "blender", levels, False, **case)
                blender_on = run_case(pm, live, "blender", levels, True, **case)
                ours = run_case(pm, live, "catmull_clark", levels, False, **case)
                loop = run_case(pm, live, "loop", levels, False, **case)
                dual = run_case(pm, live, "doo_sabin", levels, False, **case)
                print(f"{action:<12} {levels:>2} {blender_off:>13.1f} ms "
                      f"{blender_on:>12.1f} ms {ours:>5.1f} ms {ours / blender_off:>9.2f} "
                      f"{ours / blender_on:>9.2f} {loop:>5.1f} ms {dual:>6.1f} ms", flush=True)


if __name__ == "__main__":
    main()
