# SPDX-License-Identifier: GPL-3.0-or-later
"""The report's pages: ``index.html`` and ``report.md`` (what the reference is
and how distances are measured, a summary table of every scheme, then per
scheme its picture and the tables of its figures, in words) and
``report.json``, written from a ``Report`` of ``Comparison`` objects. Numbers
are formatted by ``fmt``."""

import html
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .jsonable import to_json
from .labels import scheme_label

__all__ = ["Report", "fmt", "write_pages", "write_json", "html_page", "markdown_page",
           "reference_text", "scale_text"]


@dataclass
class Report:
    """What ``write_report`` wrote and measured."""
    out_dir: Path
    files: list = field(default_factory=list)           # Paths, in out_dir
    pictures: dict = field(default_factory=dict)        # scheme -> Path of its PNG
    comparisons: dict = field(default_factory=dict)     # scheme -> Comparison
    errors: dict = field(default_factory=dict)          # scheme -> message (refused)
    times: dict = field(default_factory=dict)           # seconds, see write_report
    views: dict = field(default_factory=dict)           # scheme -> {"second", "ringed"}


def fmt(value, percent=False):
    """How the report writes a number (the tests format with it too);
    ``percent``: a relative change, as "+1.23%"."""
    if value is None:
        return "\u2013"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    value = float(value)
    if math.isnan(value):
        return "nan"
    return f"{value:+.2%}" if percent else f"{value:.4g}"


def _summary_rows(report):
    header = ("scheme", "vertices", "faces", "time (ms)", "time / CC", "mean", "RMS", "max",
              "Hausdorff", "Hausdorff / diagonal", "area change", "volume change")
    rows = []
    for name, c in report.comparisons.items():
        rows.append((scheme_label(name), fmt(c.counts["scheme"][0]), fmt(c.counts["scheme"][1]),
                     fmt(1000 * c.times["scheme"]), fmt(_ratio(c)),
                     fmt(c.distance["mean"]), fmt(c.distance["rms"]), fmt(c.distance["max"]),
                     fmt(c.distance["hausdorff"]), _share(c.distance["relative"]["hausdorff"]),
                     fmt(c.area.get("scheme_change"), True),
                     fmt((c.volume or {}).get("scheme_change"), True)))
    for name, message in report.errors.items():
        rows.append((scheme_label(name), "refused: " + message) + ("",) * (len(header) - 2))
    return header, rows


def _share(fraction):
    """A fraction of the diagonal as a percentage (no sign)."""
    return fmt(None) if fraction is None else f"{fraction:.3%}"


def _ratio(c):
    cc = c.times["catmull_clark"]
    return c.times["scheme"] / cc if cc > 0 else None


# Smoothness rows, in words: (measure key, statistic key, what the reader reads).
_SMOOTHNESS_ROWS = (
    ("dihedral_deg", "mean", "dihedral angle between neighbouring faces, mean (degrees)"),
    ("dihedral_deg", "rms", "dihedral angle, RMS (degrees)"),
    ("dihedral_deg", "max", "dihedral angle, largest (degrees)"),
    ("gaussian_curvature", "mean", "|Gaussian curvature| (angle defect / area), mean"),
    ("gaussian_curvature", "p99", "|Gaussian curvature|, 99th percentile"),
    ("gaussian_curvature", "max", "|Gaussian curvature|, largest (one tiny vertex can set it)"),
    ("gaussian_curvature", "total_abs_angle_defect", "total |angle defect| (radians)"),
    ("gaussian_curvature", "angle_defect_sum", "sum of angle defects (radians; 2\u03c0\u03c7)"),
)


def _figure_tables(name, c):
    """Per-scheme tables: (caption, header, rows)."""
    label = scheme_label(name)
    d = c.distance
    tables = [
        ("Counts", ("", "cage", label, "Catmull-Clark"),
         [("vertices",) + tuple(fmt(c.counts[k][0]) for k in ("cage", "scheme", "catmull_clark")),
          ("faces",) + tuple(fmt(c.counts[k][1]) for k in ("cage", "scheme", "catmull_clark"))]),
        ("Times", ("", label, "Catmull-Clark", "ratio"),
         [("subdivision (ms)", fmt(1000 * c.times["scheme"]),
           fmt(1000 * c.times["catmull_clark"]), fmt(_ratio(c)))]),
        ("Distance to the Catmull-Clark result (at vertices)", ("", "mean", "RMS", "max",
                                                                "Hausdorff"),
         [("scene units",) + tuple(fmt(d[k]) for k in ("mean", "rms", "max", "hausdorff")),
          ("of the bounding-box diagonal",)
          + tuple(_share(d["relative"][k]) for k in ("mean", "rms", "max", "hausdorff"))]),
    ]
    keys = ("cage", "scheme", "catmull_clark", "scheme_change", "catmull_clark_change")
    header = ("", "cage", label, "Catmull-Clark", f"{label} change", "Catmull-Clark change")
    rows = [("area",) + tuple(fmt(c.area.get(k), k.endswith("_change")) for k in keys)]
    if c.volume and c.volume.get("cage") is not None:
        rows.append(("volume",) + tuple(fmt(c.volume.get(k), k.endswith("_change"))
                                        for k in keys))
    else:
        rows.append(("volume", "open mesh") + ("",) * 4)
    tables.append(("Area and volume (changes relative to the cage)", header, rows))
    smooth = c.smoothness
    tables.append(("Smoothness", ("", label, "Catmull-Clark"),
                   [(words,) + tuple(fmt((smooth.get(mesh) or {}).get(measure, {}).get(stat))
                                     for mesh in ("scheme", "catmull_clark"))
                    for measure, stat, words in _SMOOTHNESS_ROWS]))
    return tables


def _measured_at(c):
    """What the distances were measured at, and what was left out."""
    d = c.distance
    text = (f"Measured at {d['samples']:,} vertices of the result and "
            f"{d['reverse']['samples']:,} of Catmull-Clark's")
    left = d["points_on_no_face"] + d["reverse"]["points_on_no_face"]
    if left:
        text += (f"; {d['points_on_no_face']} and {d['reverse']['points_on_no_face']} "
                 f"vertices on no face (not on either surface) left out")
    return text + "."


def reference_text(settings):
    """Sentences saying what the reference surface is and how distances are
    measured, for the top of both pages."""
    ref = settings.get("reference") or {}
    levels = settings["levels"]
    if ref.get("limit"):
        surface = (f"with Use Limit Surface on (quality {ref.get('quality', 3)}), as the "
                   f"schemes' limit=True: its vertices lie on the Catmull-Clark limit surface")
    else:
        surface = (f"with Use Limit Surface off, as the schemes' limit=False: its level-{levels} "
                   f"mesh, not the limit surface")
    boundary = {"edge_and_corner": "Keep Corners"}.get(ref.get("boundary"), "All")
    creases = "on" if ref.get("use_creases", True) else "off"
    return [f"Reference: Blender's own Subdivision Surface modifier (Catmull-Clark) at level "
            f"{levels}, {surface}; boundary smooth {boundary}, creases {creases}. The reference "
            f"surface is the polygon mesh through its vertices (each polygon split around its "
            f"centre).",
            "Distances are measured at vertices: from every vertex of a scheme's result to the "
            "nearest point of the reference surface (the heat colours and mean, RMS, max), and "
            "from every reference vertex back to the result's surface; Hausdorff is the larger "
            "of the two largest distances. Vertices on no face are left out. Distances are in "
            "scene units and relative to the diagonal of the cage's bounding box."]


def scale_text(settings, maximum, diagonal):
    """The heat scale under a picture, in words."""
    shared = " (one scale for every scheme)" if settings.get("shared_scale") else ""
    relative = f"; {maximum / diagonal:.2%} of the diagonal" if diagonal > 0 else ""
    return f"Heat scale{shared}: blue 0 to red {fmt(maximum)} (scene units{relative})."


def _views_text(report, name):
    view = report.views.get(name) or {}
    second = ("from the back (the front view shows the largest distance)"
              if view.get("second") == "back" else "facing the largest distance")
    return (f"Panels: the cage; the result from the front and {second}, the largest "
            f"distance ringed where it is in view; Catmull-Clark from the front.")


_CSS = """body{font:14px/1.4 system-ui,sans-serif;margin:2em;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.2em}th,td{border:1px solid #ccc;
padding:.2em .6em;text-align:right}th:first-child,td:first-child{text-align:left}
th{background:#f2f2f2}img{max-width:100%;image-rendering:auto}caption{text-align:left;
font-weight:600;padding:.2em 0}section{margin-top:2.5em}.note{color:#666}"""


def _html_table(header, rows, caption=None):
    esc = html.escape
    out = ["<table>"]
    if caption:
        out.append(f"<caption>{esc(caption)}</caption>")
    out.append("<tr>" + "".join(f"<th>{esc(h)}</th>" for h in header) + "</tr>")
    for row in rows:
        out.append("<tr>" + "".join(f"<td>{esc(str(v))}</td>" for v in row) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def _settings_line(settings):
    cage = settings["cage"]
    source = f"{settings['source']}: " if settings["source"] else ""
    return (f"{source}cage {cage['vertices']} vertices, {cage['faces']} faces; level "
            f"{settings['levels']}; rendered with {settings['engine'].title()} at "
            f"{settings['size']}\u00d7{settings['size']} per panel")


def html_page(report, settings, title, maxima):
    esc = html.escape
    parts = [f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
             f"<title>{esc(title)}</title><style>{_CSS}</style></head><body>",
             f"<h1>{esc(title)}</h1>", f"<p class=\"note\">{esc(_settings_line(settings))}. "
             "Figures in report.json.</p>"]
    parts += [f"<p>{esc(text)}</p>" for text in reference_text(settings)]
    header, rows = _summary_rows(report)
    parts.append(_html_table(header, rows, "Summary (distances to the Catmull-Clark result)"))
    for name, c in report.comparisons.items():
        picture = report.pictures[name].name
        parts.append(f"<section id=\"{esc(name)}\"><h2>{esc(scheme_label(name))}</h2>")
        parts.append(f"<img src=\"{esc(picture)}\" alt=\"{esc(scheme_label(name))}: cage, "
                     f"result with distance heat map from two views, Catmull-Clark\">")
        parts.append(f"<p class=\"note\">{esc(_views_text(report, name))} "
                     f"{esc(scale_text(settings, maxima[name], c.distance['diagonal']))} "
                     f"{esc(_measured_at(c))}</p>")
        for caption, header, rows in _figure_tables(name, c):
            parts.append(_html_table(header, rows, caption))
        parts.append("</section>")
    for name, message in report.errors.items():
        parts.append(f"<section id=\"{esc(name)}\"><h2>{esc(scheme_label(name))}</h2>"
                     f"<p>Refused: {esc(message)}</p></section>")
    parts.append("</body></html>\n")
    return "\n".join(parts)


def _md_table(header, rows):
    def line(cells):
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"
    return "\n".join([line(header), line(["---"] * len(header))] + [line(r) for r in rows])


def markdown_page(report, settings, title, maxima):
    parts = [f"# {title}", "", _settings_line(settings) + ".", ""]
    for text in reference_text(settings):
        parts += [text, ""]
    parts += ["## Summary", ""]
    header, rows = _summary_rows(report)
    parts += [_md_table(header, rows), ""]
    for name, c in report.comparisons.items():
        parts += [f"## {scheme_label(name)}", "",
                  f"![{scheme_label(name)}]({report.pictures[name].name})", "",
                  f"{_views_text(report, name)} "
                  f"{scale_text(settings, maxima[name], c.distance['diagonal'])} "
                  f"{_measured_at(c)}", ""]
        for caption, header, rows in _figure_tables(name, c):
            parts += [f"**{caption}**", "", _md_table(header, rows), ""]
    for name, message in report.errors.items():
        parts += [f"## {scheme_label(name)}", "", f"Refused: {message}", ""]
    return "\n".join(parts)


def write_pages(folder, report, settings, title, maxima):
    """Write index.html and report.md of ``report`` into ``folder``.
    ``settings``: the report's settings (levels, engine, size, cage counts,
    source, ...); ``maxima``: the top of each scheme's distance scale."""
    folder = Path(folder)
    (folder / "index.html").write_text(html_page(report, settings, title, maxima),
                                       encoding="utf-8")
    (folder / "report.md").write_text(markdown_page(report, settings, title, maxima),
                                      encoding="utf-8")


def write_json(folder, report, settings, title):
    """Write report.json: the title, settings, pictures, errors, times and every
    ``Comparison.as_dict()``."""
    payload = {"title": title, "settings": settings,
               "pictures": {n: p.name for n, p in report.pictures.items()},
               "views": report.views, "errors": report.errors, "times": report.times,
               "comparisons": {n: c.as_dict() for n, c in report.comparisons.items()}}
    (Path(folder) / "report.json").write_text(to_json(payload), encoding="utf-8")
