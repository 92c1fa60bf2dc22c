"""The visual report (operators/report.py, tools/report.py): pictures, page,
JSON, clean-up, the UI operator and the CLI, on a cube at tiny resolution."""

import importlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

pytestmark = pytest.mark.blender

ROOT = Path(__file__).resolve().parents[2]
SCHEMES = ("loop", "butterfly", "doo_sabin")
SIZE = 48
DATA = ("objects", "meshes", "materials", "images", "scenes", "cameras", "lights", "worlds")

CUBE_POSITIONS = [(x, y, z) for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)]
CUBE_FACES = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4),
              (1, 5, 7, 3)]


def data_counts():
    return {name: len(getattr(bpy.data, name)) for name in DATA}


@pytest.fixture(scope="module")
def addon(installed_extension):
    return {name: importlib.import_module(f"{installed_extension}.{name}")
            for name in ("schemes", "operators.report", "operators.report_render",
                         "operators.compare", "pipeline.picture")}


@pytest.fixture(scope="module")
def written(addon, tmp_path_factory):
    """One report of three schemes on a cube with a crease (Cycles, 48 px, 4 samples)."""
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    cube = addon["schemes"].PolyMesh.from_faces(CUBE_POSITIONS, CUBE_FACES,
                                                edge_creases={(0, 1): 0.8})
    out = tmp_path_factory.mktemp("report")
    (out / "notes.txt").write_text("the user's own file")
    before = data_counts()
    report = addon["operators.report"].write_report(
        cube, out, scheme_names=SCHEMES, levels=2, engine="CYCLES", size=SIZE, samples=4)
    after = data_counts()
    return report, out, before, after


def test_files_exist_and_nothing_partial_is_left(written):
    report, out, _before, _after = written
    names = {"index.html", "report.md", "report.json"} | {f"compare_{s}.png" for s in SCHEMES}
    assert {p.name for p in report.files} == names
    assert names | {"notes.txt"} == {p.name for p in out.iterdir()}   # no staging folder
    assert (out / "notes.txt").read_text() == "the user's own file"
    assert set(report.comparisons) == set(SCHEMES) and not report.errors


def test_nothing_left_in_blend_data(written):
    _report, _out, before, after = written
    assert after == before


def test_pictures_have_four_panels_and_are_not_blank(written, addon):
    """Cage, the heat map from two views, Catmull-Clark; a face count under
    every panel."""
    report, out, _before, _after = written
    height, width = addon["operators.report"].picture_shape(SIZE)
    assert width == 4 * SIZE
    top, _bottom = addon["pipeline.picture"].strip_heights(SIZE)
    for scheme in SCHEMES:
        pixels = addon["operators.report_render"].read_image(out / f"compare_{scheme}.png")
        assert pixels.shape == (height, width, 4)
        rgb = pixels[top:top + SIZE, :, :3]
        for panel in range(4):
            part = rgb[:, panel * SIZE:(panel + 1) * SIZE]
            drawn = (part < 0.95).any(axis=2)          # white background elsewhere
            assert 0.05 < drawn.mean() < 0.95, (scheme, panel, drawn.mean())
            legend = pixels[top + SIZE:, panel * SIZE:(panel + 1) * SIZE, :3]
            assert (legend.max(axis=2) < 0.5).any(), (scheme, panel)    # its face count
        saturation = rgb.max(axis=2) - rgb.min(axis=2)
        for panel in (1, 2):
            heat = saturation[:, panel * SIZE:(panel + 1) * SIZE] > 0.3
            assert heat.mean() > 0.05, (scheme, panel)   # the heat map is in colour
        assert (saturation[:, :SIZE] < 0.1).all()       # the cage panel is grey
        assert (saturation[:, 3 * SIZE:] < 0.1).all()   # and so is Catmull-Clark's


def _section(page, scheme):
    match = re.search(rf'<section id="{scheme}">(.*?)</section>', page, re.S)
    assert match, scheme
    return match.group(1)


def test_page_shows_every_picture_and_figure(written, addon):
    report, out, _before, _after = written
    fmt = addon["operators.report"].fmt
    page = (out / "index.html").read_text(encoding="utf-8")
    markdown = (out / "report.md").read_text(encoding="utf-8")
    summary = page.split("<section", 1)[0]
    for scheme, c in report.comparisons.items():
        assert f'src="compare_{scheme}.png"' in page
        assert f"(compare_{scheme}.png)" in markdown
        section = _section(page, scheme)
        figures = [fmt(c.distance[k]) for k in ("mean", "rms", "max", "hausdorff")]
        figures += [fmt(n) for key in ("cage", "scheme", "catmull_clark")
                    for n in c.counts[key]]
        figures += [fmt(1000 * c.times["scheme"]), fmt(1000 * c.times["catmull_clark"]),
                    fmt(c.times["scheme"] / c.times["catmull_clark"]),
                    fmt(c.area["scheme_change"], True), fmt(c.volume["scheme_change"], True),
                    fmt(c.smoothness["scheme"]["dihedral_deg"]["mean"])]
        for figure in figures:
            assert f"<td>{figure}</td>" in section, (scheme, figure)
            assert f"| {figure} |" in markdown, (scheme, figure)
        for figure in (fmt(c.distance["hausdorff"]), fmt(c.counts["scheme"][1])):
            assert f"<td>{figure}</td>" in summary, (scheme, figure)


def test_json_holds_every_comparison(written):
    report, out, _before, _after = written
    payload = json.loads((out / "report.json").read_text(encoding="utf-8"))
    assert payload["comparisons"] == {s: c.as_dict() for s, c in report.comparisons.items()}
    assert payload["pictures"] == {s: f"compare_{s}.png" for s in SCHEMES}
    assert set(payload["views"]) == set(SCHEMES)
    assert payload["settings"]["reference"]["limit"] is False
    assert payload["settings"]["levels"] == 2 and payload["settings"]["size"] == SIZE
    assert set(payload["times"]) >= set(SCHEMES) | {"shared_render", "total"}


def heat_of(rgb):
    """The heat scale's 0..1 of each saturated pixel (by its hue: blue 0, green
    1/3, yellow 2/3, red 1), NaN where grey (background, rings, text)."""
    hi, lo = rgb.max(axis=-1), rgb.min(axis=-1)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    with np.errstate(all="ignore"):
        hue = np.where(hi == r, 60 * (g - b) / (hi - lo) % 360,
                       np.where(hi == g, 60 * (b - r) / (hi - lo) + 120,
                                60 * (r - g) / (hi - lo) + 240))
    t = np.where(hue <= 120, 1 - hue / 180, 1 / 3 - (hue - 120) / 360)
    return np.where(hi - lo > 0.3, t, np.nan)


def test_the_views_show_the_largest_distance(addon, tmp_path):
    """The largest distance of Loop on a cube with its back-left-bottom corner
    pulled out is hidden from the front: the front panel's warmest colour is
    well below the scale's top, the second panel faces it, rings it and
    shows the top of the scale there."""
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    positions = list(CUBE_POSITIONS)
    positions[2] = (-1.8, 1.8, -1.8)
    cage = addon["schemes"].PolyMesh.from_faces(positions, CUBE_FACES)
    size = 96
    report = addon["operators.report"].write_report(cage, tmp_path, scheme_names=["loop"],
                                                    levels=2, size=size)
    assert report.views["loop"] == {"second": "max", "ringed": [2]}
    top, _bottom = addon["pipeline.picture"].strip_heights(size)
    picture = addon["operators.report_render"].read_image(tmp_path / "compare_loop.png")
    rgb = picture[:, :, :3][top:top + size]
    front, second = heat_of(rgb[:, size:2 * size]), heat_of(rgb[:, 2 * size:3 * size])
    assert np.nanmax(front) < 0.85
    assert np.nanmax(second) > 0.93
    ring = (rgb[:, 2 * size:3 * size].max(axis=2) < 0.05)           # the ring's black
    rows, cols = np.nonzero(ring)
    centre = rows.mean(), cols.mean()
    warm = np.argwhere(second > 0.93)
    assert np.hypot(*(warm - centre).T).min() < size / 10            # inside the ring
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert "facing the largest distance, the largest distance ringed where it is in view" in page


def test_an_error_leaves_no_partial_report(addon, tmp_path, monkeypatch):
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    module = addon["operators.report"]
    cube = addon["schemes"].PolyMesh.from_faces(CUBE_POSITIONS, CUBE_FACES)
    calls = []

    def failing(path, picture):
        calls.append(path)
        if len(calls) == 2:
            raise OSError("disk full")
        return write_png(path, picture)

    write_png = module.write_png
    monkeypatch.setattr(module, "write_png", failing)
    before = data_counts()
    with pytest.raises(OSError, match="disk full"):
        module.write_report(cube, tmp_path, scheme_names=("loop", "doo_sabin"), levels=1,
                            engine="WORKBENCH", size=32)
    assert data_counts() == before
    assert list(tmp_path.iterdir()) == []


def test_refused_scheme_is_listed(addon, tmp_path, monkeypatch):
    """A scheme that refuses the cage is listed with its message; the others
    are still reported."""
    bpy.ops.wm.read_homefile(use_factory_startup=True, use_empty=True)
    module = addon["operators.report"]
    compare = module.compare_with_catmull_clark

    def refusing(cage, scheme, *args, **kwargs):
        if scheme == "loop":
            raise addon["schemes"].TopologyError("loop refuses this cage")
        return compare(cage, scheme, *args, **kwargs)

    monkeypatch.setattr(module, "compare_with_catmull_clark", refusing)
    cube = addon["schemes"].PolyMesh.from_faces(CUBE_POSITIONS, CUBE_FACES)
    report = module.write_report(cube, tmp_path, scheme_names=("loop", "doo_sabin"), levels=1,
                                 engine="WORKBENCH", size=32)
    assert report.errors == {"loop": "loop refuses this cage"}
    assert set(report.comparisons) == {"doo_sabin"}
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert "loop refuses this cage" in page and not (tmp_path / "compare_loop.png").exists()
    payload = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"))
    assert payload["errors"] == {"loop": "loop refuses this cage"}


class _Recorder:
    """A stand-in for a menu's ``self``: records the operators a draw function adds."""

    def __init__(self):
        self.layout = self
        self.operators = []

    def operator(self, idname, **_kwargs):
        self.operators.append(idname)
        return type("Props", (), {})()

    def __getattr__(self, _name):
        return lambda *args, **kwargs: self


def test_operator_writes_the_report(installed_extension, empty_scene, tmp_path):
    name = "object.subdivision_schemes_write_report"
    recorder = _Recorder()
    for draw in bpy.types.VIEW3D_MT_object._dyn_ui_initialize():
        draw(recorder, bpy.context)
    assert name in recorder.operators                       # Object menu

    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.active_object
    before = data_counts()
    result = bpy.ops.object.subdivision_schemes_write_report(
        directory=str(tmp_path), schemes={"catmull_clark", "doo_sabin"}, levels=1,
        engine="WORKBENCH", size=32, shared_scale=True)
    assert result == {'FINISHED'}
    assert data_counts() == before
    assert bpy.context.active_object == obj and len(bpy.context.scene.objects) == 1
    payload = json.loads((tmp_path / "report.json").read_text(encoding="utf-8"))
    assert set(payload["comparisons"]) == {"catmull_clark", "doo_sabin"}
    assert payload["settings"]["source"] == obj.name
    assert payload["settings"]["shared_scale"] is True
    for scheme in ("catmull_clark", "doo_sabin"):
        assert (tmp_path / f"compare_{scheme}.png").is_file()


def test_cli_on_a_tiny_obj(tmp_path):
    obj = tmp_path / "cube.obj"
    obj.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in CUBE_POSITIONS)
                   + "".join("f " + " ".join(str(i + 1) for i in f) + "\n" for f in CUBE_FACES))
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "report.py"), str(obj), "--schemes", "loop",
         "catmull_clark", "--levels", "1", "--size", "32", "--shared-scale", "--out", str(out)],
        capture_output=True, text=True, timeout=120, env=dict(os.environ), cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "index.html" in done.stdout
    payload = json.loads((out / "report.json").read_text(encoding="utf-8"))
    assert set(payload["comparisons"]) == {"loop", "catmull_clark"}
    assert payload["settings"]["shared_scale"] is True
    assert payload["settings"]["engine"] == "WORKBENCH"
    rows = {line.split()[0]: line.split() for line in done.stdout.splitlines()
            if line.startswith(("loop ", "catmull_clark "))}
    loop = payload["comparisons"]["loop"]
    # the area change as the page shows it (a percentage), Hausdorff also over the diagonal
    assert f"{loop['area']['scheme_change']:+.2%}" in rows["loop"]
    assert f"{loop['distance']['relative']['hausdorff']:.2%}" in rows["loop"]
    assert float(rows["catmull_clark"][2]) < 1e-5          # like with like: Blender's own
    assert {p.name for p in out.iterdir()} == {
        "index.html", "report.md", "report.json", "compare_loop.png",
        "compare_catmull_clark.png"}
