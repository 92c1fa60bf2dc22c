"""pipeline/comparison.py, report_page.py, jsonable.py: the figures of a
comparison and the pages written from them, without Blender (the two results
come from the core; Blender's reference is stood in by our Catmull-Clark)."""

import html
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from subdivision_schemes import schemes
from subdivision_schemes.pipeline.comparison import measure, relative_change
from subdivision_schemes.pipeline.jsonable import jsonable, to_json
from subdivision_schemes.pipeline.labels import curve_scheme_label, scheme_label
from subdivision_schemes.pipeline.report_page import (Report, fmt, html_page, markdown_page,
                                                      write_json, write_pages)

CUBE = schemes.PolyMesh.from_faces(
    [(x, y, z) for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)],
    [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)])


def comparison(scheme="loop"):
    result = schemes.subdivide(CUBE, scheme, 1)
    reference = schemes.subdivide(CUBE, "catmull_clark", 1, limit=True)
    forward = np.linspace(0.0, 0.1, result.n_vertices)
    backward = np.full(reference.n_vertices, 0.2)
    return measure(CUBE, scheme, 1, result, reference, forward, backward,
                   times={"scheme": 0.002, "catmull_clark": 0.004},
                   settings={"boundary": "edge_only", "options": {}})


def test_measure_counts_changes_and_distances():
    c = comparison()
    assert c.counts["cage"] == (8, 6) and c.counts["scheme"][1] == 48
    assert c.distance["hausdorff"] == 0.2 and c.distance["max"] == 0.1
    assert c.area["cage"] == 24.0
    assert c.area["scheme_change"] == relative_change(c.area["scheme"], 24.0) < 0
    assert c.volume["cage"] == 8.0 and c.volume["scheme_change"] < 0
    assert set(c.smoothness) == {"scheme", "catmull_clark"}
    data = c.as_dict()
    assert json.loads(json.dumps(data)) == data           # plain JSON, tuples as lists
    assert data["counts"]["cage"] == [8, 6]
    assert c.distance["diagonal"] == pytest.approx(2 * math.sqrt(3))
    assert c.distance["relative"]["hausdorff"] == pytest.approx(0.2 / (2 * math.sqrt(3)))
    assert c.distance["samples"] == c.counts["scheme"][0] and c.distance["points_on_no_face"] == 0
    assert c.smoothness["scheme"]["gaussian_curvature"]["p99"] <= \
        c.smoothness["scheme"]["gaussian_curvature"]["max"]
    line = c.summary()
    assert line == ("Loop L1 vs Blender Catmull-Clark (limit surface off): Hausdorff 0.2 "
                    "(5.77% of the diagonal), mean 0.05, RMS 0.0583; faces 48 / 24; "
                    f"area {c.area['scheme_change']:+.2%}, volume {c.volume['scheme_change']:+.2%}; "
                    "2 ms / 4 ms")


def test_relative_change_and_jsonable():
    assert relative_change(3.0, -2.0) == 2.5
    assert relative_change(1.0, 0.0) is None and relative_change(None, 1.0) is None
    value = {1: (np.float32(0.5), np.int64(3), np.bool_(True)), "nan": float("nan"),
             "path": Path("a/b"), "set": {3, 1}, "array": np.arange(3), "other": object}
    got = jsonable(value)
    assert got["1"] == [0.5, 3, True] and got["nan"] is None and got["path"] == "a/b"
    assert got["set"] == [1, 3] and got["array"] == [0, 1, 2] and "object" in got["other"]
    assert json.loads(to_json({"x": math.inf})) == {"x": None}


def test_labels():
    assert [scheme_label(n) for n in ("catmull_clark", "sqrt3", "loop", "mid_edge")] == \
        ["Catmull-Clark", "\u221a3", "Loop", "Mid-Edge"]
    assert curve_scheme_label("cubic_bspline") == "Cubic B-Spline"
    assert curve_scheme_label("four_point") == "4-Point"


def test_fmt():
    assert fmt(None) == "\u2013" and fmt(True) == "yes" and fmt(np.int64(12)) == "12"
    assert fmt(0.000123456) == "0.0001235" and fmt(float("nan")) == "nan"
    assert fmt(0.0123, percent=True) == "+1.23%"


def report(tmp_path):
    r = Report(out_dir=tmp_path)
    for name in ("loop", "butterfly"):
        r.comparisons[name] = comparison(name)
        r.pictures[name] = tmp_path / f"compare_{name}.png"
        r.times[name] = {"compare": 0.1, "render": 0.2, "total": 0.3}
    r.errors["kobbelt"] = "face 0 has 3 corners & <more>"
    return r


SETTINGS = {"levels": 1, "engine": "WORKBENCH", "size": 48, "source": "cube.obj",
            "cage": {"vertices": 8, "faces": 6}}


def cells(page, caption):
    """The rows of the HTML table with ``caption``, as lists of cell texts."""
    table = page.split(f"<caption>{html.escape(caption)}</caption>")[1].split("</table>")[0]
    return [[html.unescape(c) for c in re.findall(r"<t[dh]>(.*?)</t[dh]>", row)]
            for row in re.findall(r"<tr>(.*?)</tr>", table)]


def test_html_summary_and_figure_tables(tmp_path):
    r = report(tmp_path)
    page = html_page(r, SETTINGS, "Title <1>", {n: 0.1 for n in r.comparisons})
    assert "<title>Title &lt;1&gt;</title>" in page
    rows = cells(page, "Summary (distances to the Catmull-Clark result)")
    assert rows[0][:3] == ["scheme", "vertices", "faces"]
    loop = r.comparisons["loop"]
    assert rows[1][:3] == ["Loop", fmt(loop.counts["scheme"][0]), fmt(loop.counts["scheme"][1])]
    assert rows[1][8] == fmt(loop.distance["hausdorff"])
    assert rows[0][9] == "Hausdorff / diagonal" and rows[1][9] == "5.774%"     # 0.2 / 2 sqrt 3
    assert rows[1][10] == fmt(loop.area["scheme_change"], True)
    assert rows[3][:2] == ["Kobbelt", "refused: face 0 has 3 corners & <more>"]
    counts = cells(page, "Counts")
    assert counts[1] == ["vertices", "8", fmt(loop.counts["scheme"][0]),
                         fmt(loop.counts["catmull_clark"][0])]
    assert 'src="compare_loop.png"' in page and "Refused: face 0 has 3 corners &amp; &lt;more&gt;" in page


def test_markdown_and_files(tmp_path):
    r = report(tmp_path)
    maxima = {n: 0.1 for n in r.comparisons}
    md = markdown_page(r, SETTINGS, "Title", maxima)
    assert md.startswith("# Title\n") and "![Loop](compare_loop.png)" in md
    assert "| Kobbelt | refused: face 0 has 3 corners & <more> |" in md
    write_pages(tmp_path, r, SETTINGS, "Title", maxima)
    write_json(tmp_path, r, SETTINGS, "Title")
    assert (tmp_path / "index.html").read_text().startswith("<!DOCTYPE html>")
    assert (tmp_path / "report.md").read_text() == md
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["pictures"] == {"loop": "compare_loop.png", "butterfly": "compare_butterfly.png"}
    assert data["comparisons"]["loop"] == r.comparisons["loop"].as_dict()
    assert data["errors"] == r.errors and data["settings"] == SETTINGS


def test_pages_say_what_the_reference_is_and_use_words(tmp_path):
    r = report(tmp_path)
    loop = r.comparisons["loop"]
    for settings, words in ((SETTINGS, "with Use Limit Surface off, as the schemes' limit=False"),
                            ({**SETTINGS, "reference": {"limit": True, "quality": 3}},
                             "with Use Limit Surface on (quality 3)")):
        page = html_page(r, settings, "T", {n: 0.1 for n in r.comparisons})
        md = markdown_page(r, settings, "T", {n: 0.1 for n in r.comparisons})
        for text in (html.unescape(page), md):
            assert "Reference: Blender's own Subdivision Surface modifier (Catmull-Clark) at " \
                   "level 1, " + words in text
            assert "Distances are measured at vertices" in text
            assert "Vertices on no face are left out" in text
            assert "dihedral_deg" not in text and "angle_defect_sum" not in text
            assert "gaussian_curvature" not in text
            assert "Heat scale: blue 0 to red 0.1 (scene units; 2.89% of the diagonal)." in text
            assert f"Measured at {loop.counts['scheme'][0]:,} vertices of the result" in text
    page = html_page(r, SETTINGS, "T", {n: 0.1 for n in r.comparisons})
    smooth = cells(page.split('<section id="loop">')[1], "Smoothness")
    assert smooth[0] == ["", "Loop", "Catmull-Clark"]
    rows = {row[0]: row[1:] for row in smooth[1:]}
    curvature = loop.smoothness["scheme"]["gaussian_curvature"]
    assert rows["|Gaussian curvature|, 99th percentile"][0] == fmt(curvature["p99"])
    assert rows["|Gaussian curvature|, largest (one tiny vertex can set it)"][0] == \
        fmt(curvature["max"])
    assert rows["dihedral angle, largest (degrees)"][1] == \
        fmt(loop.smoothness["catmull_clark"]["dihedral_deg"]["max"])
    distance = cells(page.split('<section id="loop">')[1],
                     "Distance to the Catmull-Clark result (at vertices)")
    assert distance[2][0] == "of the bounding-box diagonal" and distance[2][4] == "5.774%"
    shared = html_page(r, {**SETTINGS, "shared_scale": True}, "T", {n: 0.1 for n in r.comparisons})
    assert "Heat scale (one scale for every scheme): blue 0 to red 0.1" in html.unescape(shared)
