# SPDX-License-Identifier: GPL-3.0-or-later
"""Process ONE asset file for the batch command line (``pipeline/batch_cli.py``).

``process_file(src, dst, job)`` resets Blender to an empty factory scene,
imports ``src`` with Blender's own importer, subdivides every mesh object
with the NumPy core, and writes the result to ``dst`` with Blender's own
exporter. It returns a JSON-serialisable summary and never raises for bad
input (only ``KeyboardInterrupt`` / ``SystemExit`` pass through).

Formats (by file extension, lower case)
=======================================

========  =======================================  ====================================
format    import                                   export
========  =======================================  ====================================
blend     ``wm.open_mainfile`` (no UI, no scripts) ``wm.save_as_mainfile(copy=True)``
obj       ``wm.obj_import`` (validate meshes)      ``wm.obj_export`` (+ ``.mtl``)
ply       ``wm.ply_import``                        ``wm.ply_export`` (binary)
stl       ``wm.stl_import`` (validate meshes)      ``wm.stl_export`` (binary, one file)
glb       ``import_scene.gltf``                    ``export_scene.gltf`` GLB
gltf      ``import_scene.gltf``                    ``export_scene.gltf`` GLTF_EMBEDDED
========  =======================================  ====================================

Choices (each also stated in a summary warning where it applies):

- **Stitching.** glTF, PLY and STL store one vertex per distinct (position,
  normal, UV): Blender's glTF and PLY exporters split the surface at every
  UV seam and sharp edge, so a flat-shaded cube imports as twelve loose
  triangles, and subdivision would open every seam. For those formats faces
  are glued back along edges whose two end points have bit-identical
  positions (``pipeline/stitch.py``, then ``bmesh.ops.weld_verts``); UVs stay per
  corner, so seams remain UV seams. Points that merely coincide are not
  merged (no bow-tie vertex is made). STL's importer already merges equal
  positions itself, so an STL of shells that touch at a point (Suzanne) is
  refused with the core's bow-tie message. OBJ and .blend are indexed and
  are not stitched.
- **Modifiers.** The object's *base* mesh is subdivided and its modifiers are
  kept as they are, so the subdivision acts as the first step of the stack:
  armature and other deform modifiers keep working through the carried
  vertex groups, and a .blend output stays non-destructive. The exporters
  apply the modifiers (what the scene shows is what is written).
- **What is carried** is what ``mesh_io`` carries (positions, faces,
  creases, UV maps, materials, smooth/flat, sharp edges, seams, generic
  attributes, vertex groups). Shape keys and custom normals are not (the
  result gets Blender's normals from its smooth/flat shading); objects that
  are not meshes, and meshes linked from a library, are kept as they are.
- **Safety.** Auto-run of Python scripts is off in the preferences and for
  the .blend load (``use_scripts=False``), so registered text blocks never
  run and Python driver expressions are not evaluated (Blender's simple
  expressions, which run no Python, still are). ``src`` is only read.
  ``dst`` is written through temporary files in dst's folder and renamed
  into place (``os.replace``; ``os.link`` when ``overwrite`` is False, which
  refuses atomically if dst appeared meanwhile), only after every object
  succeeded. Every temporary file is removed, on errors too.

A crash inside Blender (a segmentation fault on some hostile file) cannot
be caught in-process; the caller's worker pool has to treat a dead worker as
a failed file.
"""

import json
import secrets
import time
from pathlib import Path

import numpy as np

import bpy
import bmesh   # after bpy: the bmesh module exists only once bpy is loaded

from .. import schemes
from ..pipeline.batch_job import (INPUT_FORMATS, OUTPUT_FORMATS, WELDED_FORMATS, BatchError,
                                  checked_job, error_location, file_format, new_summary,
                                  resolve_settings)
from ..pipeline.files import place, rewrite_obj_mtllib, same_file
from ..pipeline.jsonable import jsonable
from ..pipeline.numbering import locate, obj_vertex_numbers
from ..pipeline.stitch import stitch_map
from .common import operator_error
from .compare import compare_with_catmull_clark
from .mesh_io import (adopt_meshes, copy_materials, discard_meshes, mesh_to_polymesh,
                      polymesh_to_mesh)

__all__ = ["INPUT_FORMATS", "OUTPUT_FORMATS", "process_file", "reset_blender",
           "import_asset", "export_asset", "resolve_settings", "file_format"]


# ================================================================ the API
def process_file(src, dst, job) -> dict:
    """Subdivide every mesh object of one asset file and write the result to dst.

    ``src``, ``dst``: paths (dst's suffix is the output format). ``job``: the
    dict of ``pipeline/batch_job.py``; ``compare`` adds
    ``compare_with_catmull_clark(...).as_dict()`` per object, ``overwrite``
    False refuses when dst exists.

    Returns ``{"input", "output", "format", "status": "ok" | "failed", "error",
    "warnings", "seconds", "objects": [{"name", "scheme", "levels",
    "vertices_in", "faces_in", "vertices_out", "faces_out", "seconds",
    "skipped", "error", "warnings", "comparison"}]}``. Never raises for bad or
    hostile input; never writes src; writes dst atomically and only when every
    object succeeded; leaves no temporary file behind.
    """
    start = time.perf_counter()
    summary = new_summary(src)
    try:
        src, dst = Path(src), Path(dst)
        summary["format"] = file_format(dst, OUTPUT_FORMATS, "output")
        _process(src, dst, checked_job(job), summary)
        summary["status"] = "ok"
        summary["output"] = str(dst)
    except BatchError as err:
        summary["error"] = str(err)
    except Exception as err:   # never let one file stop the run
        summary["error"] = (f"unexpected {type(err).__name__}: {err} "
                            f"({error_location(err)})")
    for entry in summary["objects"]:
        entry.pop("_modifiers", None)      # internal, never in a summary
    summary["seconds"] = round(time.perf_counter() - start, 6)
    return jsonable(summary)


def reset_blender():
    """An empty factory scene, with auto-run of scripts off."""
    _no_autoexec()
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    _no_autoexec()


# ================================================================ one file
def _process(src, dst, job, summary):
    warnings = summary["warnings"]
    in_fmt = file_format(src, INPUT_FORMATS, "input")
    out_fmt = summary["format"]
    if not src.exists():
        raise BatchError(f"{src}: input file not found")
    if not src.is_file():
        raise BatchError(f"{src}: not a file")
    if src.stat().st_size == 0:
        raise BatchError(f"{src}: empty file (0 bytes)")
    if same_file(src, dst):
        raise BatchError(f"{dst}: the output is the input file; refusing to overwrite it")
    if dst.exists() and not job["overwrite"]:
        raise BatchError(f"{dst}: exists (overwrite is off)")
    if dst.exists() and not dst.is_file():
        raise BatchError(f"{dst}: exists and is not a file")

    reset_blender()
    import_asset(src, in_fmt, warnings)
    _leave_edit_mode()

    meshes = [obj for obj in bpy.data.objects if obj.type == 'MESH']
    others = [obj for obj in bpy.data.objects if obj.type != 'MESH']
    if not any(len(obj.data.polygons) for obj in meshes):
        found = ", ".join(f"{o.name!r} ({o.type.lower()})" for o in bpy.data.objects[:5])
        raise BatchError(f"{src}: no mesh objects with faces"
                         + (f" (found {found}{', ...' if len(bpy.data.objects) > 5 else ''})"
                            if found else " (the file holds no objects)"))
    if others:
        warnings.append(f"{len(others)} object(s) that are not meshes kept as they are: "
                        + ", ".join(f"{o.name!r} ({o.type.lower()})" for o in others[:10])
                        + (", ..." if len(others) > 10 else ""))
    if in_fmt in WELDED_FORMATS:
        _weld(meshes, in_fmt, warnings)

    swaps = _subdivide_objects(meshes, job, summary["objects"], (src, in_fmt))
    modified = any(o["seconds"] is not None and o["_modifiers"] for o in summary["objects"])
    failed = [o for o in summary["objects"] if o["error"]]
    if failed:
        raise BatchError(f"{src}: {len(failed)} of {len(summary['objects'])} object(s) failed, "
                         f"nothing written: "
                         + "; ".join(f"object {o['name']!r}: {o['error']}" for o in failed[:4])
                         + ("; ..." if len(failed) > 4 else ""))
    adopt_meshes(swaps)
    if modified:
        warnings.append("modifiers are kept on their objects and act on the subdivided base "
                        "mesh" + ("" if out_fmt == "blend" else "; the exporter applies them"))
    export_asset(dst, out_fmt, overwrite=job["overwrite"], warnings=warnings)


# ================================================================ import
def import_asset(src, fmt, warnings=None):
    """Import ``src`` (format ``fmt``) into the current (empty) scene with
    Blender's own importer; BatchError with the importer's message."""
    path = str(src)
    if fmt == "blend":
        _no_autoexec()
        call = ("wm.open_mainfile", lambda: bpy.ops.wm.open_mainfile(
            filepath=path, load_ui=False, use_scripts=False))
    elif fmt == "obj":
        call = ("wm.obj_import", lambda: bpy.ops.wm.obj_import(
            filepath=path, validate_meshes=True, import_vertex_groups=False))
    elif fmt == "ply":
        call = ("wm.ply_import", lambda: bpy.ops.wm.ply_import(
            filepath=path, merge_verts=False, import_attributes=True))
    elif fmt == "stl":
        call = ("wm.stl_import", lambda: bpy.ops.wm.stl_import(
            filepath=path, use_mesh_validate=True))
    else:
        _ensure_gltf()
        call = ("import_scene.gltf", lambda: bpy.ops.import_scene.gltf(
            filepath=path, merge_vertices=True, import_shading='NORMALS'))
    name, run = call
    try:
        result = run()
    except Exception as err:   # RuntimeError carries the importer's ERROR reports
        raise BatchError(f"{src}: import failed ({name}): {operator_error(err)}") from None
    finally:
        _no_autoexec()
    if 'FINISHED' not in result:
        raise BatchError(f"{src}: import failed ({name} returned {sorted(result)})")


def _ensure_gltf():
    if not hasattr(bpy.types, "IMPORT_SCENE_OT_gltf"):
        import addon_utils
        addon_utils.enable("io_scene_gltf2", default_set=False)
    if not hasattr(bpy.types, "IMPORT_SCENE_OT_gltf"):
        raise BatchError("the glTF add-on (io_scene_gltf2) is not available")


def _weld(meshes, fmt, warnings):
    """Stitch faces split at seams (module docstring): see ``stitch_map``."""
    seen, merged = set(), 0
    for obj in meshes:
        mesh = obj.data
        if mesh.as_pointer() in seen or mesh.library is not None or not len(mesh.polygons):
            continue
        seen.add(mesh.as_pointer())
        targets = stitch_map(*_mesh_arrays(mesh))
        if not len(targets):
            continue
        bm = bmesh.new()
        try:
            bm.from_mesh(mesh)
            bm.verts.ensure_lookup_table()
            verts = bm.verts
            bmesh.ops.weld_verts(bm, targetmap={verts[i]: verts[j]
                                                for i, j in targets.tolist()})
            bm.to_mesh(mesh)
        finally:
            bm.free()
        merged += len(targets)
    if merged:
        warnings.append(f"{fmt} splits vertices at seams and sharp edges: stitched "
                        f"{merged} vertices back where faces share an edge")


def _mesh_arrays(mesh):
    nv, nc, nf = len(mesh.vertices), len(mesh.loops), len(mesh.polygons)
    positions = np.empty(nv * 3, np.float32)
    mesh.vertices.foreach_get("co", positions)
    corner_verts = np.empty(nc, np.int32)
    mesh.loops.foreach_get("vertex_index", corner_verts)
    starts = np.empty(nf, np.int32)
    mesh.polygons.foreach_get("loop_start", starts)
    offsets = np.append(starts, nc).astype(np.int64)
    return positions.reshape(nv, 3), corner_verts.astype(np.int64), offsets


# ================================================================ subdivide
def _subdivide_objects(meshes, job, entries, source):
    """Subdivide each object into a new mesh (not yet assigned). Returns
    [(obj, new mesh)]; per-object problems go into the entries, located in
    ``source`` ((path, format)) by ``_located``."""
    results = {}   # (old mesh pointer, settings key) -> (new mesh, first object name, counts)
    swaps = []
    for obj in meshes:
        scheme, levels, options, skip = resolve_settings(job, obj.name)
        mesh = obj.data
        entry = {"name": obj.name, "scheme": scheme, "levels": levels,
                 "vertices_in": len(mesh.vertices), "faces_in": len(mesh.polygons),
                 "vertices_out": None, "faces_out": None, "seconds": None,
                 "skipped": False, "error": None, "warnings": [], "comparison": None,
                 "_modifiers": False}
        entries.append(entry)
        notes = entry["warnings"]
        if skip:
            entry["skipped"] = True
            notes.append("skipped by an override: kept as it is")
            continue
        if obj.library is not None or mesh.library is not None or obj.override_library:
            entry["skipped"] = True
            notes.append("linked from a library: kept as it is")
            continue
        if not len(mesh.polygons):
            entry["skipped"] = True
            notes.append("has no faces: kept as it is")
            continue
        if obj.modifiers:
            entry["_modifiers"] = True
            names = ", ".join(f"{m.name} ({m.type.lower()})" for m in obj.modifiers)
            notes.append(f"modifiers kept, acting on the subdivided base mesh: {names}")
            if any(m.type in ('SUBSURF', 'MULTIRES') for m in obj.modifiers):
                notes.append("a Subdivision Surface / Multiresolution modifier subdivides "
                             "the result again")
        if mesh.shape_keys is not None:
            notes.append(f"{len(mesh.shape_keys.key_blocks)} shape key(s) not carried")
        if mesh.has_custom_normals:
            notes.append("custom normals not carried (the result uses its smooth/flat "
                         "shading)")
        key = (mesh.as_pointer(), json.dumps([scheme, levels, options], sort_keys=True,
                                             default=repr))
        if key in results:
            new, first, counts = results[key]
            entry["vertices_out"], entry["faces_out"] = counts
            entry["seconds"] = 0.0
            notes.append(f"shares its mesh with {first!r}: subdivided once")
            swaps.append((obj, new))
            continue
        began = time.perf_counter()
        cage = None
        try:
            if mesh.is_editmode:
                raise BatchError("its mesh is in edit mode")
            cage = mesh_to_polymesh(mesh, vertex_groups=obj)
            result = schemes.subdivide(cage, scheme, levels, **options)
            new = bpy.data.meshes.new(mesh.name)
            try:
                polymesh_to_mesh(result, new, vertex_groups=True)
                copy_materials(mesh, new)
                _copy_custom_properties(mesh, new)
            except BaseException:
                bpy.data.meshes.remove(new)
                raise
        except schemes.SubdivisionError as err:
            entry["error"] = _located(err, mesh, cage, *source)
            continue
        except BatchError as err:
            entry["error"] = str(err)
            continue
        except Exception as err:
            entry["error"] = f"{type(err).__name__}: {err} ({error_location(err)})"
            continue
        finally:
            entry["seconds"] = round(time.perf_counter() - began, 6)
        counts = (len(new.vertices), len(new.polygons))
        entry["vertices_out"], entry["faces_out"] = counts
        if any(k[0] == mesh.as_pointer() for k in results):
            notes.append("shares its mesh with an object of other settings: gets a mesh "
                         "of its own")
        results[key] = (new, obj.name, counts)
        swaps.append((obj, new))
        if job["compare"]:
            entry["comparison"] = _compare(cage, scheme, levels, options, notes)
    if any(e["error"] for e in entries):
        discard_meshes(new for new, _first, _counts in results.values())
        return []
    return swaps


def _located(err, mesh, cage, src, fmt):
    """The core's message with its indices in the file's own numbering
    (``pipeline/numbering.py``). A topology message is taken from the cage
    itself, so that it names the cage's faces, not those of its
    triangulation."""
    message, own = str(err), False
    if isinstance(err, schemes.TopologyError) and cage is not None:
        try:
            schemes.Topology.of_mesh(cage)
        except schemes.TopologyError as again:
            message, own = str(again), True
    positions, corner_verts, offsets = _mesh_arrays(mesh)
    numbers, kind = None, {"blend": "Blender's, from 0"}.get(fmt, "the imported mesh's, from 0")
    if fmt == "obj":
        try:
            numbers = obj_vertex_numbers(Path(src).read_bytes().splitlines(), positions)
        except OSError:
            numbers = None
        kind = ("the OBJ file's, from 1" if numbers is not None
                else "Blender's, from 0 (not matched to the OBJ file's)")
    corners = (lambda f: corner_verts[offsets[f]:offsets[f + 1]]) \
        if own and numbers is not None else None
    return locate(message, positions, corners, numbers, file_kind=kind)


def _compare(cage, scheme, levels, options, notes):
    try:
        return compare_with_catmull_clark(cage, scheme, levels, **options).as_dict()
    except Exception as err:
        notes.append(f"comparison with Catmull-Clark failed: {type(err).__name__}: {err}")
        return None


def _copy_custom_properties(old, new):
    for key in old.keys():
        try:
            new[key] = old[key]
        except Exception:
            pass


# ================================================================ export
def export_asset(dst, fmt, *, overwrite=False, warnings=None):
    """Write the current scene to ``dst`` in format ``fmt`` through temporary
    files in dst's folder, then rename them into place."""
    folder = dst.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise BatchError(f"{dst}: cannot create the output folder: {err}") from None
    token = secrets.token_hex(6)
    tmp = folder / f".{dst.stem}.{token}.tmp{dst.suffix}"
    leftovers = [tmp, Path(str(tmp) + "@"), Path(str(tmp) + "1"), tmp.with_suffix(".mtl"),
                 folder / f".{dst.stem}.{token}.fix{dst.suffix}"]
    try:
        _export(tmp, fmt)
        if not tmp.is_file():
            raise BatchError(f"{dst}: the {fmt} exporter wrote nothing")
        final = tmp
        companions = []
        if fmt == "obj":
            final, companions = rewrite_obj_mtllib(tmp, dst, leftovers[-1])
        for path, target in companions:        # .mtl first, the main file last
            place(path, target, overwrite)
        place(final, dst, overwrite)
    finally:
        for path in leftovers:
            try:
                path.unlink()
            except FileNotFoundError:
                pass
            except OSError:
                pass


def _export(tmp, fmt):
    path = str(tmp)
    _no_autoexec()
    if fmt == "blend":
        name, run = "wm.save_as_mainfile", lambda: bpy.ops.wm.save_as_mainfile(
            filepath=path, copy=True, check_existing=False)
    elif fmt == "obj":
        name, run = "wm.obj_export", lambda: bpy.ops.wm.obj_export(
            filepath=path, check_existing=False, export_selected_objects=False,
            apply_modifiers=True, export_uv=True, export_normals=True, export_colors=True,
            export_materials=True, path_mode='AUTO', export_triangulated_mesh=False,
            export_vertex_groups=False, export_animation=False)
    elif fmt == "ply":
        name, run = "wm.ply_export", lambda: bpy.ops.wm.ply_export(
            filepath=path, check_existing=False, export_selected_objects=False,
            apply_modifiers=True, export_uv=True, export_normals=True,
            export_colors='SRGB', export_attributes=True, export_triangulated_mesh=False,
            ascii_format=False)
    elif fmt == "stl":
        name, run = "wm.stl_export", lambda: bpy.ops.wm.stl_export(
            filepath=path, check_existing=False, export_selected_objects=False,
            apply_modifiers=True, ascii_format=False, use_batch=False)
    else:
        _ensure_gltf()
        name, run = "export_scene.gltf", lambda: _gltf_export(path, fmt)
    try:
        result = run()
    except BatchError:
        raise
    except Exception as err:
        raise BatchError(f"export failed ({name}): {operator_error(err)}") from None
    if 'FINISHED' not in result:
        raise BatchError(f"export failed ({name} returned {sorted(result)})")


def _gltf_export(path, fmt):
    options = dict(filepath=path, check_existing=False, export_apply=True,
                   export_texcoords=True, export_normals=True, export_materials='EXPORT',
                   export_attributes=True, export_extras=False, export_yup=True,
                   use_selection=False, use_visible=False, use_renderable=False,
                   will_save_settings=False)
    if fmt == "glb":
        return bpy.ops.export_scene.gltf(export_format='GLB', **options)
    # One self-contained .gltf: the embedded variant, which the add-on only
    # offers with its preference "Allow glTF Embedded format".
    addon = bpy.context.preferences.addons.get("io_scene_gltf2")
    prefs = addon.preferences if addon is not None else None
    old = getattr(prefs, "allow_embedded_format", None)
    if prefs is not None and old is not None:
        prefs.allow_embedded_format = True
    try:
        return bpy.ops.export_scene.gltf(export_format='GLTF_EMBEDDED', **options)
    finally:
        if prefs is not None and old is not None:
            prefs.allow_embedded_format = old


# ================================================================ helpers
def _no_autoexec():
    try:
        bpy.context.preferences.filepaths.use_scripts_auto_execute = False
    except AttributeError:
        pass


def _leave_edit_mode():
    try:
        if bpy.context.mode != 'OBJECT' and bpy.ops.object.mode_set.poll():
            bpy.ops.object.mode_set(mode='OBJECT')
    except Exception:
        pass
