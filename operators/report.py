# SPDX-License-Identifier: GPL-3.0-or-later
"""The visual comparison report: pictures and tables of every scheme against
Catmull-Clark, headless or from Object > Write Subdivision Report. This
module compares and renders; ``pipeline/`` composes the pictures
(``picture.py``, ``font.py``, ``png.py``) and writes the pages
(``report_page.py``).

    >>> from subdivision_schemes.operators.report import write_report
    >>> report = write_report(cage, "out/report", scheme_names=["loop", "butterfly"])
    >>> report.files          # index.html, report.md, report.json, compare_<scheme>.png

What it writes, into ``out_dir``:

- ``compare_<scheme>.png``: four panels side by side (``pipeline/picture.py``):
  the cage (flat, with its wireframe) and the Catmull-Clark result from the
  front, and between them the scheme's result coloured by its distance to
  Catmull-Clark (the colour attribute written by ``compare.write_distance``)
  from the front and from a second view facing its largest distance, or from
  the back when the front shows it (``pipeline/views.py``), the spot ringed
  where a view shows it. A title strip above and a legend strip below (every
  panel's face count, the colour bar with its distance scale) are drawn with
  NumPy (a 3x5 bitmap font, no font files). Size: ``picture_shape(size)``.
- ``index.html`` and ``report.md``: what the reference is and how distances
  are measured, a summary table of all schemes, then per scheme the picture
  and tables of the figures (counts, times and their ratio, distances, also
  relative to the bounding-box diagonal, area and volume, smoothness). Numbers
  are formatted by ``fmt``.
- ``report.json``: ``{"comparisons": {scheme: Comparison.as_dict()}, ...}``
  plus the settings, the pictures and their views, errors and the measured
  times.

Everything is first written into a hidden staging folder inside ``out_dir``
and moved into place only when the whole report succeeded; on an error the
staging folder is removed, so no partial report is left. Files of an earlier
report with the same names are replaced; other files in ``out_dir`` are left
alone.

Rendering happens in a scene built for the report (``bpy.data.scenes.new``,
``report_render.py``), never the user's: its objects, meshes, materials,
camera, light, world and the images read back are removed afterwards, also on
errors. Engines: Workbench (default) or Cycles on the CPU (16 samples);
README "Comparing" has the measured times. Blender's Catmull-Clark is made
once (``compare.blender_reference``) and its panel and the cage's are rendered
once, shared by every scheme; the comparisons run in a thread while the
main thread renders.
"""

import os
import shutil
import tempfile
import threading
import time
from pathlib import Path

import bpy
from bpy.props import BoolProperty, EnumProperty, IntProperty, StringProperty

from .. import schemes
from ..pipeline.colours import heat_ramp
from ..pipeline.picture import compose, picture_shape, scale_note
from ..pipeline.png import write_png
from ..pipeline.report_page import Report, fmt, write_json, write_pages
from .common import levels_property, scheme_label, use_creases_property
from .compare import blender_reference, compare_with_catmull_clark
from .mesh_io import mesh_to_polymesh
from .report_render import ENGINES, ReportScene

__all__ = ["write_report", "Report", "picture_shape", "fmt", "ENGINES",
           "OBJECT_OT_subdivision_schemes_write_report"]

# The compare options Blender's side takes (the rest are the schemes' own).
_REFERENCE_OPTIONS = ("boundary", "use_creases", "uv_smooth", "quality", "limit")


# ================================================================== main entry
def write_report(cage, out_dir, *, scheme_names=None, levels=2, engine="WORKBENCH", size=320,
                 samples=16, shared_scale=False, title=None, source="", progress=None,
                 **compare_options):
    """Compare ``scheme_names`` (default: every scheme) with Catmull-Clark on
    the PolyMesh ``cage`` and write the report into ``out_dir``.

    ``engine``: "WORKBENCH" or "CYCLES" (CPU); ``size``: pixels of one square
    panel; ``samples``: Cycles samples. ``shared_scale``: one distance scale
    (the largest maximum) for every picture instead of one per scheme.
    ``compare_options`` go to ``compare_with_catmull_clark`` (boundary,
    use_creases, limit, ...); Blender's side is made once with them.
    ``progress(done, total)`` is called after each step.
    A scheme that refuses the cage (``SubdivisionError``) is listed with its
    message instead of a picture; any other error removes the partial report
    and propagates.

    ``Report.times``: per scheme ``{"compare", "render", "total"}`` and
    ``"shared_render"`` (cage and Catmull-Clark panels), ``"page"``,
    ``"total"``; all in seconds.
    """
    start = time.perf_counter()
    names = list(schemes.SCHEMES if scheme_names is None else scheme_names)
    unknown = [n for n in names if n not in schemes.SCHEMES]
    if unknown or not names:
        raise ValueError(f"unknown schemes {unknown}; choose from {list(schemes.SCHEMES)}"
                         if unknown else "no scheme to report")
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {sorted(ENGINES)}, not {engine!r}")
    size = int(size)
    if size < 16:
        raise ValueError("size must be at least 16 pixels")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    report = Report(out_dir=out_dir)
    total_steps = 2 * len(names) + 3
    done = [0]

    def step():
        done[0] += 1
        if progress is not None:
            progress(done[0], total_steps)

    staging = Path(tempfile.mkdtemp(prefix=".report-", dir=out_dir))
    try:
        t0 = time.perf_counter()
        reference = blender_reference(cage, levels, **{
            k: v for k, v in compare_options.items() if k in _REFERENCE_OPTIONS})
        report.times["reference"] = time.perf_counter() - t0
        background = _Comparisons(cage, names, levels, reference, compare_options)
        try:
            with ReportScene(cage, engine, size, samples, staging) as stage:
                t0 = time.perf_counter()
                cage_panel = stage.render_cage()
                step()
                cc_panel = stage.render_catmull_clark(reference.mesh)
                step()
                report.times["shared_render"] = time.perf_counter() - t0
                maxima = {}
                for name in names:
                    comparison, report.times[name] = background.result(name)
                    step()
                    if isinstance(comparison, schemes.SubdivisionError):
                        report.errors[name] = str(comparison)
                        continue
                    report.comparisons[name] = comparison
                    maxima[name] = (background.largest() if shared_scale
                                    else float(comparison.distance["max"]))
                    t0 = time.perf_counter()
                    report.views[name] = _picture(stage, comparison, maxima[name], cage,
                                                  reference, levels,
                                                  staging / f"compare_{name}.png")
                    report.pictures[name] = out_dir / f"compare_{name}.png"
                    report.times[name]["render"] = time.perf_counter() - t0
                    step()
        finally:
            background.close()
        if not report.comparisons:
            raise schemes.SubdivisionError(
                "no scheme could subdivide this mesh: " + "; ".join(
                    f"{n}: {m}" for n, m in report.errors.items()))

        t0 = time.perf_counter()
        for entry in report.times.values():
            if isinstance(entry, dict):
                entry["total"] = entry["compare"] + entry["render"]
        settings = {"levels": levels, "engine": engine, "size": size, "samples": samples,
                    "shared_scale": bool(shared_scale), "source": str(source),
                    "schemes": names, "cage": {"vertices": cage.n_vertices,
                                               "faces": cage.n_faces},
                    "reference": reference.settings,
                    "options": {k: v for k, v in compare_options.items()}}
        title = title or f"Subdivision schemes against Catmull-Clark, level {levels}"
        write_pages(staging, report, settings, title, maxima)
        report.times["page"] = time.perf_counter() - t0
        report.times["total"] = time.perf_counter() - start
        write_json(staging, report, settings, title)
        step()
        for path in sorted(staging.iterdir()):
            if path.suffix in (".png", ".html", ".md", ".json") and path.is_file():
                target = out_dir / path.name
                os.replace(path, target)
                report.files.append(target)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return report


def _picture(stage, comparison, maximum, cage, reference, levels, path):
    """Render ``comparison``'s heat panels and write its picture to ``path``;
    returns its views ({"second": "max" or "back", "ringed": [panels]})."""
    label = f"{comparison.scheme.replace('_', ' ')} L{levels}"
    heat, kind, rings = stage.render_heat(comparison, maximum)
    picture = compose(
        [stage.panels["cage"], *heat, stage.panels["catmull_clark"]],
        ["CAGE", f"{label} FRONT", f"{label} {'AT MAX' if kind == 'max' else 'BACK'}",
         f"CATMULL-CLARK L{levels}"],
        [cage.n_faces, comparison.result.n_faces, comparison.result.n_faces,
         reference.mesh.n_faces],
        heat_ramp(maximum), maximum, stage.size,
        note=scale_note(maximum, comparison.distance["diagonal"]), rings=rings)
    write_png(path, picture)
    return {"second": kind, "ringed": [k for k, _row, _col in rings]}


class _Comparisons:
    """``compare_with_catmull_clark`` of every scheme against one reference,
    in a thread, while the main thread renders (Blender releases the GIL while
    it renders; the comparisons use NumPy and their own BVH trees, never
    Blender's data). ``result(name)`` waits for one."""

    def __init__(self, cage, names, levels, reference, options):
        self.args = cage, levels, reference, options
        self.names = list(names)
        self.outcomes = {}
        self.ready = {name: threading.Event() for name in self.names}
        self.stopping = threading.Event()
        self.thread = threading.Thread(target=self._run, name="report comparisons",
                                       daemon=True)
        self.thread.start()

    def _run(self):
        cage, levels, reference, options = self.args
        for name in self.names:
            if self.stopping.is_set():
                return
            t0 = time.perf_counter()
            try:
                outcome = compare_with_catmull_clark(cage, name, levels, reference=reference,
                                                     **options)
            except BaseException as err:          # handed to the main thread
                outcome = err
            self.outcomes[name] = (outcome, {"compare": time.perf_counter() - t0,
                                             "render": 0.0})
            self.ready[name].set()

    def result(self, name):
        """(Comparison or the SubdivisionError it raised, times); any other
        error is raised here."""
        self.ready[name].wait()
        outcome, times = self.outcomes[name]
        if isinstance(outcome, BaseException) and not isinstance(outcome,
                                                                 schemes.SubdivisionError):
            raise outcome
        return outcome, times

    def largest(self):
        """The largest distance maximum of all schemes (waits for all)."""
        found = [self.result(n)[0] for n in self.names]
        return max(float(c.distance["max"]) for c in found
                   if not isinstance(c, schemes.SubdivisionError))

    def close(self):
        self.stopping.set()
        self.thread.join()


# ================================================================== operator
# Static enum items: Blender keeps the strings.
_SCHEME_ITEMS = tuple((name, scheme_label(name),
                       f"Compare {scheme_label(name)} with Catmull-Clark")
                      for name in schemes.SCHEMES)
MAX_REPORT_LEVELS = 5     # the report renders every scheme at these levels


class OBJECT_OT_subdivision_schemes_write_report(bpy.types.Operator):
    """Compare subdivision schemes with Catmull-Clark on the active mesh and write a
    report (pictures and tables, HTML and Markdown) into a folder"""

    bl_idname = "object.subdivision_schemes_write_report"
    bl_label = "Write Subdivision Report\u2026"
    bl_options = {'REGISTER'}

    directory: StringProperty(name="Folder", subtype='DIR_PATH',
                              description="Folder the report is written into")
    filter_folder: BoolProperty(default=True, options={'HIDDEN', 'SKIP_SAVE'})
    schemes: EnumProperty(name="Schemes", description="Schemes to compare with Catmull-Clark",
                          items=_SCHEME_ITEMS, options={'ENUM_FLAG'},
                          default={item[0] for item in _SCHEME_ITEMS})
    levels: levels_property("Subdivision levels of every result", default=2,
                            max=MAX_REPORT_LEVELS)
    engine: EnumProperty(name="Engine", description="Render engine (on the CPU)",
                         items=(("WORKBENCH", "Workbench", "Workbench, studio light (fast)"),
                                ("CYCLES", "Cycles", "Cycles on the CPU, 16 samples")),
                         default="WORKBENCH")
    size: IntProperty(name="Panel Size", description="Width and height of each panel, pixels",
                      default=320, min=64, max=2048, subtype='PIXEL')
    use_creases: use_creases_property()
    shared_scale: BoolProperty(name="Shared Scale", default=False,
                               description="One distance scale (the largest) for every "
                                           "scheme's picture, instead of one each")

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == 'MESH' and context.mode == 'OBJECT'

    def invoke(self, context, event):
        if not self.directory:
            blend = bpy.data.filepath
            base = os.path.dirname(blend) if blend else tempfile.gettempdir()
            self.directory = os.path.join(base, "subdivision_report", "")
        context.window_manager.fileselect_add(self)
        return {'RUNNING_MODAL'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "levels")
        layout.prop(self, "engine")
        layout.prop(self, "size")
        layout.prop(self, "use_creases")
        layout.prop(self, "shared_scale")
        layout.label(text="Schemes")
        layout.column(align=True).prop(self, "schemes")

    def execute(self, context):
        if not self.directory:
            self.report({'ERROR'}, "Choose a folder for the report")
            return {'CANCELLED'}
        chosen = [name for name in schemes.SCHEMES if name in self.schemes]
        if not chosen:
            self.report({'ERROR'}, "Choose at least one scheme")
            return {'CANCELLED'}
        obj = context.active_object
        cage = mesh_to_polymesh(obj.data, uv=False, attributes=False)
        wm = context.window_manager
        wm.progress_begin(0, 2 * len(chosen) + 3)
        try:
            report = write_report(cage, bpy.path.abspath(self.directory), scheme_names=chosen,
                                  levels=self.levels, engine=self.engine, size=self.size,
                                  source=obj.name, use_creases=self.use_creases,
                                  shared_scale=self.shared_scale,
                                  progress=lambda done, _total: wm.progress_update(done))
        except (schemes.SubdivisionError, ValueError, OSError) as err:
            self.report({'ERROR'}, str(err))
            return {'CANCELLED'}
        finally:
            wm.progress_end()
        index = report.out_dir / "index.html"
        refused = f"; refused: {', '.join(report.errors)}" if report.errors else ""
        self.report({'INFO'}, f"Report of {len(report.comparisons)} scheme(s) written to "
                              f"{index} in {report.times['total']:.1f} s{refused}")
        return {'FINISHED'}


classes = (OBJECT_OT_subdivision_schemes_write_report,)
