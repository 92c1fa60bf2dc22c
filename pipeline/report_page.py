# SPDX-License-Identifier: GPL-3.0-or-later
"""The report's pages: ``index.html`` and ``report.md`` (a summary table of
every scheme, then per scheme its picture and the tables of its figures) and
``report.json``, written from a ``Report`` of ``Comparison`` objects. Numbers
are formatted by ``fmt``."""

import html
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .jsonable import to_json
from .labels import scheme_label

__all__ = ["Report", "fmt", "write_pages", "write_json", "html_page", "markdown_page"]


@dataclass
class Report:
    """What ``write_report`` wrote and measured."""
    out_dir: Path
    files: list = field(default_factory=list)           # Paths, in out_dir
    pictures: dict = field(default_factory=dict)        # scheme -> Path of its PNG
    comparisons: dict = field(default_factory=dict)     # scheme -> Comparison
    errors: dict = field(default_factory=dict)          # scheme -> message (refused)
    times: dict = field(default_factory=dict)           # seconds, see write_report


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
              "Hausdorff", "area change", "volume change")    # changes relative to the cage
    rows = []
    for name, c in report.comparisons.items():
        rows.append((scheme_label(name), fmt(c.counts["scheme"][0]), fmt(c.counts["scheme"][1]),
                     fmt(1000 * c.times["scheme"]), fmt(_ratio(c)),
                     fmt(c.distance["mean"]), fmt(c.distance["rms"]), fmt(c.distance["max"]),
                     fmt(c.distance["hausdorff"]), fmt(c.area.get("scheme_change"), True),
                     fmt((c.volume or {}).get("scheme_change"), True)))
    for name, message in report.errors.items():
        rows.append((scheme_label(name), "refused: " + message) + ("",) * (len(header) - 2))
    return header, rows


def _mesh_label(scheme, key):
    return {"scheme": scheme_label(scheme), "catmull_clark": "Catmull-Clark",
            "cage": "cage"}.get(key, key)


def _ratio(c):
    cc = c.times["catmull_clark"]
    return c.times["scheme"] / cc if cc > 0 else None


def _figure_tables(name, c):
    """Per-scheme tables: (caption, header, rows)."""
    tables = [
        ("Counts", ("", "cage", scheme_label(name), "Catmull-Clark"),
         [("vertices",) + tuple(fmt(c.counts[k][0]) for k in ("cage", "scheme", "catmull_clark")),
          ("faces",) + tuple(fmt(c.counts[k][1]) for k in ("cage", "scheme", "catmull_clark"))]),
        ("Times", ("", scheme_label(name), "Catmull-Clark", "ratio"),
         [("subdivision (ms)", fmt(1000 * c.times["scheme"]),
           fmt(1000 * c.times["catmull_clark"]), fmt(_ratio(c)))]),
        ("Distance to the Catmull-Clark result", ("mean", "RMS", "max", "Hausdorff"),
         [tuple(fmt(c.distance[k]) for k in ("mean", "rms", "max", "hausdorff"))]),
    ]
    keys = ("cage", "scheme", "catmull_clark", "scheme_change", "catmull_clark_change")
    header = ("", "cage", scheme_label(name), "Catmull-Clark", f"{scheme_label(name)} change",
              "Catmull-Clark change")
    rows = [("area",) + tuple(fmt(c.area.get(k), k.endswith("_change")) for k in keys)]
    if c.volume and c.volume.get("cage") is not None:
        rows.append(("volume",) + tuple(fmt(c.volume.get(k), k.endswith("_change"))
                                        for k in keys))
    else:
        rows.append(("volume", "open mesh") + ("",) * 4)
    tables.append(("Area and volume (changes relative to the cage)", header, rows))
    # smoothness: {mesh: {measure: {stat: value}}}
    rows, stats = [], []
    for mesh_key, measures in c.smoothness.items():
        for measure, values in (measures or {}).items():
            values = values if isinstance(values, dict) else {"value": values}
            stats += [k for k in values if k not in stats]
            rows.append((mesh_key, measure, values))
    if rows:
        tables.append(("Smoothness", ("", "measure") + tuple(stats),
                       [(_mesh_label(name, m), measure) + tuple(fmt(v.get(k)) for k in stats)
                        for m, measure, v in rows]))
    return tables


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
             "Each picture: the cage, the scheme's result coloured by its distance to the "
             "Catmull-Clark result (scale under it), the Catmull-Clark result. Figures in "
             "report.json.</p>"]
    header, rows = _summary_rows(report)
    parts.append(_html_table(header, rows, "Summary (distances to the Catmull-Clark result)"))
    for name, c in report.comparisons.items():
        picture = report.pictures[name].name
        parts.append(f"<section id=\"{esc(name)}\"><h2>{esc(scheme_label(name))}</h2>")
        parts.append(f"<img src=\"{esc(picture)}\" alt=\"{esc(scheme_label(name))}: cage, result "
                     f"with distance heat map, Catmull-Clark\">")
        parts.append(f"<p class=\"note\">Heat scale: blue 0 to red "
                     f"{esc(fmt(maxima[name]))} (scene units).</p>")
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
    parts = [f"# {title}", "", _settings_line(settings) + ".", "", "## Summary", ""]
    header, rows = _summary_rows(report)
    parts += [_md_table(header, rows), ""]
    for name, c in report.comparisons.items():
        parts += [f"## {scheme_label(name)}", "",
                  f"![{scheme_label(name)}]({report.pictures[name].name})", "",
                  f"Heat scale: blue 0 to red {fmt(maxima[name])} (scene units).", ""]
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
               "errors": report.errors, "times": report.times,
               "comparisons": {n: c.as_dict() for n, c in report.comparisons.items()}}
    (Path(folder) / "report.json").write_text(to_json(payload), encoding="utf-8")
