"""Property fuzzing of every public function that takes a mesh (Hypothesis).

Generated valid meshes (grids, tori, cubes, n-gons, strips; triangles split
off, faces removed where the mesh stays manifold; creases, UV seams, vertex
groups; coordinates from 1e-300 to 1.7e308), malformed meshes and hostile
argument values, one argument at a time.  Every call must, within
``LIMIT`` seconds:

- return a valid result (a result mesh passes ``Topology.of_mesh`` and
  ``validate``; finite input gives finite output) or raise a
  ``SubdivisionError`` (nothing else escapes, not even a ``TypeError``);
- leave its input unchanged.

Profiles (``HYPOTHESIS_PROFILE``): ``default`` (CI: seeded, the same cases
every run, about 30 s) and ``nightly`` (25 times as many, a new seed per run;
a failure prints the blob that reproduces it).
"""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import meshes
import schemes
from hostile import mobius, ngon, same, snapshot, within
from test_fuzz import brute_force_problem

LIMIT = 30.0              # seconds per call: a hang, not a slow machine
REFUSED = object()

settings.register_profile("default", max_examples=100, derandomize=True, deadline=None,
                          database=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.data_too_large])
settings.register_profile("nightly", parent=settings.get_profile("default"),
                          max_examples=2500, derandomize=False)
PROFILE = settings.get_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


def fuzz(examples=1.0):
    """The profile's settings, with ``examples`` times its max_examples."""
    return settings(PROFILE, max_examples=max(1, int(PROFILE.max_examples * examples)))


# ------------------------------------------------------------ valid meshes
SCALES = [1.0, 1.0, 1.0, 3e-7, 1e-300, 1e-150, 1e150, 1e300, 1.7e308]
FEW_FACES = ("quad", "triangle", "strip", "ngon")


@st.composite
def valid_meshes(draw, attributes=True):
    """A small manifold mesh with creases, UVs and point data."""
    kind = draw(st.sampled_from(["grid", "torus", "cube", "mixed_open", "mixed_closed",
                                 "ngon", "quad", "triangle", "strip"]))
    seed = draw(st.integers(0, 2 ** 16))
    rng = np.random.default_rng(seed)
    base = {"grid": lambda: meshes.open_grid(int(rng.integers(1, 4)), int(rng.integers(1, 4)),
                                             seed=seed),
            "torus": lambda: meshes.torus_grid(int(rng.integers(3, 5)), int(rng.integers(3, 5))),
            "cube": meshes.cube, "mixed_open": meshes.mixed_open,
            "mixed_closed": meshes.mixed_closed, "ngon": lambda: ngon(int(rng.integers(3, 9))),
            "quad": lambda: ngon(4), "triangle": lambda: ngon(3),
            "strip": lambda: meshes.open_grid(int(rng.integers(2, 6)), 1, seed=seed)}[kind]()
    faces = base.faces()
    if draw(st.booleans()):                       # split some quads into triangles
        faces = [f for face in faces for f in (
            [face[:3], (face[0], face[2], face[3])] if len(face) == 4 and rng.random() < 0.4
            else [face])]
    if len(faces) > 2 and draw(st.booleans()):    # remove a few faces, if still manifold
        kept = [f for f in faces if rng.random() > 0.2] or faces[:1]
        if brute_force_problem(kept, base.n_vertices) is None:
            faces = kept
    used = sorted({v for f in faces for v in f})
    remap = {v: i for i, v in enumerate(used)}
    faces = [[remap[v] for v in f] for f in faces]
    scale = draw(st.sampled_from(SCALES))
    positions = base.positions[used] + 0.05 * rng.standard_normal((len(used), 3))
    positions = positions / np.abs(positions).max() * scale
    mesh = schemes.PolyMesh.from_faces(positions, faces)
    if draw(st.booleans()):
        mesh = meshes.with_random_creases(mesh, seed)
    if attributes and draw(st.booleans()):
        uv = rng.random((mesh.n_vertices, 2))[mesh.corner_verts]
        uv[rng.random(mesh.n_corners) < 0.2] += 0.5          # seams
        weights = np.where(rng.random(mesh.n_vertices) < 0.3, np.nan, rng.random(mesh.n_vertices))
        mesh.uv_maps = {"UVMap": uv}
        mesh.point_attributes = {".vertex_group:g": weights,
                                 "count": rng.integers(0, 5, mesh.n_vertices),
                                 "flag": rng.random(mesh.n_vertices) < 0.5}
        mesh.face_attributes = {"material_index": rng.integers(0, 3, mesh.n_faces)}
    return mesh


# ------------------------------------------------------- hostile values
HOSTILE = st.one_of(
    st.none(), st.booleans(), st.text(max_size=4),
    st.integers(-10 ** 25, 10 ** 25),
    st.floats(allow_nan=True, allow_infinity=True),
    st.lists(st.one_of(st.integers(-3, 30), st.floats(-2, 2)), max_size=6),
    st.dictionaries(st.text(max_size=2), st.integers(-2, 5), max_size=2),
    st.sampled_from([np.nan, np.inf, -np.inf, 2 ** 63 + 5, np.uint64(2 ** 63 + 5), 2 ** 70,
                     -1, 0, 1, 2, 2.5, 0.7, 10 ** 20, 1e308, -1e308, 1e-320, "edge_only",
                     np.array([1.5]), np.zeros((2, 2)), np.zeros((0, 3)), np.array(["a"]),
                     np.ones(3, bool), np.full((8, 3), np.nan), (1, 2, 3), [[0, 1, 2]],
                     {"position": [0, 0, 1]}, object(), b"x", 1j]))


def outcome(call, *inputs):
    """``call()``'s result, or REFUSED for a SubdivisionError; fails on anything
    else, on a hang, and when an input changed."""
    before = [snapshot(x) for x in inputs]
    with within(LIMIT):
        try:
            result = call()
        except schemes.SubdivisionError:
            result = REFUSED
    for old, new in zip(before, inputs):
        if old is not None:
            assert same(old, new), "the call changed its input"
    return result


def assert_valid_mesh(result, loose_edges=False):
    assert isinstance(result, schemes.PolyMesh)
    result.validate()
    schemes.Topology.of_mesh(result, loose_edges=loose_edges)
    assert np.isfinite(result.positions).all()
    for name, values in result.point_attributes.items():
        if name == "limit_normal":
            assert np.isfinite(values).all()


def corrupt(data, arguments, hostile=HOSTILE):
    """A copy of ``arguments`` (a dict) with at most one value replaced by a
    hostile one (sometimes none: the valid call)."""
    name = data.draw(st.sampled_from([None] + list(arguments)), label="corrupted")
    if name is not None:
        arguments = {**arguments, name: data.draw(hostile, label=name)}
    return arguments


SCHEMES = schemes.SCHEMES
NONNEGATIVE = ("simple", "catmull_clark", "loop", "sqrt3", "doo_sabin", "mid_edge")


# ------------------------------------------------------------------ tests
@fuzz(2)
@given(mesh=valid_meshes(), data=st.data())
def test_subdivide(mesh, data):
    scheme = data.draw(st.sampled_from(SCHEMES), label="scheme")
    kwargs = dict(mesh=mesh, scheme=scheme, levels=data.draw(st.integers(0, 2)),
                  boundary=data.draw(st.sampled_from(["edge_only", "edge_and_corner"])),
                  limit=data.draw(st.booleans()), use_creases=data.draw(st.booleans()),
                  uv_smooth=data.draw(st.sampled_from(schemes.UV_SMOOTH_MODES)),
                  limit_normals=data.draw(st.booleans()), max_faces=20_000)
    kwargs = corrupt(data, kwargs)
    result = outcome(lambda: schemes.subdivide(**kwargs), mesh)
    if result is not REFUSED:
        assert_valid_mesh(result)


@fuzz()
@given(mesh=valid_meshes(), data=st.data())
def test_refiner_and_its_evaluation(mesh, data):
    scheme = data.draw(st.sampled_from(SCHEMES), label="scheme")
    levels = data.draw(st.integers(0, 2))
    refiner = outcome(lambda: schemes.Refiner(mesh, scheme, levels, max_faces=20_000), mesh)
    if refiner is REFUSED:
        return
    values = data.draw(st.one_of(HOSTILE, st.just(mesh.positions * 0.5),
                                 st.just(np.ones((mesh.n_vertices, 2, 2)))), label="values")
    out = outcome(lambda: refiner.evaluate(values), values)
    if out is not REFUSED and np.isfinite(np.asarray(values, dtype=float)).all():
        assert np.isfinite(out).all() and len(out) == refiner.level.topology.n_vertices
    result = outcome(refiner.result, mesh)
    if result is not REFUSED and levels:
        assert_valid_mesh(result)
    if levels and hasattr(refiner.scheme, "tangent_masks"):
        normals = outcome(refiner.limit_normals, mesh)
        assert normals is REFUSED or np.isfinite(normals).all()


@fuzz()
@given(mesh=valid_meshes(attributes=False), data=st.data())
def test_predict_faces_matches_subdivide(mesh, data):
    scheme = data.draw(st.sampled_from(SCHEMES), label="scheme")
    kwargs = corrupt(data, dict(levels=data.draw(st.integers(0, 3)),
                                boundary="edge_and_corner"))
    predicted = outcome(lambda: schemes.predict_faces(mesh, scheme, **kwargs), mesh)
    if predicted is REFUSED:
        return
    result = outcome(lambda: schemes.subdivide(mesh, scheme, max_faces=10 ** 6, **kwargs))
    if result is not REFUSED:
        assert result.n_faces <= predicted            # exact, or an upper bound (dual)


@fuzz()
@given(mesh=valid_meshes(), data=st.data())
def test_limit_evaluation(mesh, data):
    scheme = data.draw(st.sampled_from(["catmull_clark", "loop"]), label="scheme")
    evaluator = outcome(lambda: schemes.LimitEvaluator(mesh, scheme), mesh)
    if evaluator is REFUSED:
        return
    n = evaluator.patch_mesh.n_faces
    count = data.draw(st.integers(1, 6))
    kwargs = corrupt(data, dict(face_ids=data.draw(st.lists(st.integers(0, max(n - 1, 0)),
                                                            min_size=count, max_size=count)),
                                u=[0.25] * count, v=[0.5] * count,
                                strict=data.draw(st.booleans())))
    sample = outcome(lambda: evaluator.evaluate(**kwargs))
    if sample is not REFUSED:
        assert np.isfinite(sample.positions).all()
        if kwargs["strict"] is True:
            assert np.isfinite(sample.normals).all()
    levels = data.draw(st.one_of(st.integers(0, 1), HOSTILE), label="levels")
    normals = outcome(lambda: evaluator.vertex_normals(levels, strict=False))
    assert normals is REFUSED or normals.shape[1:] == (3,)


@fuzz()
@given(mesh=valid_meshes(), data=st.data())
def test_split_region(mesh, data):
    scheme = data.draw(st.sampled_from(SCHEMES), label="scheme")
    faces = data.draw(st.lists(st.integers(0, mesh.n_faces - 1), min_size=1, max_size=3))
    kwargs = corrupt(data, dict(mesh=mesh, scheme=scheme, faces=faces,
                                rings=data.draw(st.sampled_from([None, 0, 1, 2])),
                                boundary="edge_only", attributes=True))
    region = outcome(lambda: schemes.split_region(**kwargs), mesh)
    if region is not REFUSED:
        assert_valid_mesh(region.mesh)
        refined = outcome(lambda: region.refiner(1, max_faces=20_000).result(), region.mesh)
        if refined is not REFUSED:
            assert_valid_mesh(refined)


@fuzz()
@given(mesh=valid_meshes(attributes=False), data=st.data())
def test_rays(mesh, data):
    scheme = data.draw(st.sampled_from(NONNEGATIVE), label="scheme")
    centre = mesh.positions.mean(axis=0) / 2 + mesh.positions.max(axis=0) / 2
    extent = float(np.abs(mesh.positions).max())
    kwargs = corrupt(data, dict(mesh=mesh, scheme=scheme,
                                origin=centre + [0.01 * extent, 0, 3 * extent],
                                direction=[0.0, 0.1, -1.0], max_depth=8))
    hit = outcome(lambda: schemes.intersect_ray(**kwargs), mesh)
    if hit is not REFUSED and hit is not None:
        assert np.isfinite(hit.t) and np.isfinite(hit.point).all()
    many = outcome(lambda: schemes.RayIntersector(mesh, scheme, max_depth=6).intersect_many(
        data.draw(HOSTILE, label="origins"), [[0, 0, -1.0]]), mesh)
    assert many is REFUSED or isinstance(many, list)


@fuzz()
@given(mesh=valid_meshes(), data=st.data())
def test_adaptive_subdivide(mesh, data):
    scheme = data.draw(st.sampled_from(["catmull_clark", "loop"]), label="scheme")
    extent = float(np.abs(mesh.positions).max())
    camera = data.draw(st.sampled_from([
        None, {"position": [0, 0, 5 * extent], "resolution": (64, 48)},
        {"matrix": np.eye(4), "type": "ORTHO", "ortho_scale": 2.0},
        {"matrix": np.eye(4), "fov": 0.8, "near": 0.01}]), label="camera")
    kwargs = corrupt(data, dict(mesh=mesh, scheme=scheme, max_level=data.draw(st.integers(0, 3)),
                                flatness=data.draw(st.sampled_from([None, 0.0, 1e-3 * extent])),
                                camera=camera, pixel_tolerance=2.0, balance=True,
                                max_faces=20_000, limit_normals=data.draw(st.booleans())))
    result = outcome(lambda: schemes.adaptive_subdivide(**kwargs), mesh)
    if result is not REFUSED:
        result.validate()
        assert np.isfinite(result.positions).all()


@fuzz()
@given(mesh=valid_meshes(), data=st.data())
def test_subdivide_selected(mesh, data):
    scheme = data.draw(st.sampled_from(SCHEMES), label="scheme")
    selected = np.asarray(data.draw(st.lists(st.booleans(), min_size=mesh.n_faces,
                                             max_size=mesh.n_faces)))
    kwargs = corrupt(data, dict(pm=mesh, selected=selected, scheme=scheme,
                                levels=data.draw(st.integers(0, 2)), limit=False,
                                use_creases=True, boundary="edge_only"))
    result = outcome(lambda: schemes.subdivide_selected(**kwargs), mesh, selected)
    if result is not REFUSED:
        assert_valid_mesh(result[0], loose_edges=True)


@fuzz()
@given(mesh=valid_meshes(attributes=False), data=st.data())
def test_limit_bounds(mesh, data):
    scheme = data.draw(st.sampled_from(SCHEMES), label="scheme")   # default options: cached
    kwargs = corrupt(data, dict(mesh=mesh, scheme=scheme, boundary="edge_only"))
    box = outcome(lambda: schemes.limit_bounds(**kwargs), mesh)
    if box is not REFUSED:
        assert np.isfinite(box[0]).all() and np.isfinite(box[1]).all()
        slack = 1e-12 * np.abs(mesh.positions).max()
        assert (box[0] <= mesh.positions.min(axis=0) + slack).all()
        assert (box[1] >= mesh.positions.max(axis=0) - slack).all()
    points = data.draw(st.one_of(st.just(mesh.positions), HOSTILE), label="points")
    L = data.draw(st.one_of(st.just(1.5), HOSTILE), label="L")
    box = outcome(lambda: schemes.control_bounds(points, L), points)
    assert box is REFUSED or (np.isfinite(box[0]).all() and np.isfinite(box[1]).all())


@fuzz()
@given(data=st.data())
def test_curves(data):
    n = data.draw(st.integers(0, 8))
    scale = data.draw(st.sampled_from(SCALES))
    points = np.random.default_rng(n).random((n, 3)) * scale
    kwargs = dict(points=points, levels=data.draw(st.integers(0, 4)),
                  closed=data.draw(st.booleans()), max_points=10 ** 5)
    if data.draw(st.booleans()):
        kwargs["scheme"] = data.draw(st.sampled_from(schemes.CURVE_SCHEMES))
    else:
        kwargs["kernel"] = data.draw(st.lists(st.floats(-1e308, 1e308), min_size=2, max_size=6))
    kwargs = corrupt(data, kwargs)
    curve = outcome(lambda: schemes.subdivide_curve(**kwargs), points)
    if curve is not REFUSED:
        assert np.isfinite(curve).all() or not np.isfinite(points).all()


# refused by PolyMesh.from_faces itself
CONSTRUCTION = ["nan", "inf", "index out of range", "negative index", "repeated vertex",
                "two corners", "huge index", "float index", "bad crease key", "crease 2.0",
                "uv (C,)", "uv nan", "short point attribute"]
# refused by every function that refines, when the faces really are broken
TOPOLOGY = ["third face on an edge", "flipped face", "bow-tie", "mobius"]
MUTATIONS = CONSTRUCTION + TOPOLOGY + ["no faces"]


def mutated(name, mesh, rng):
    """(positions, faces, from_faces keywords) of ``mesh`` broken by ``name``."""
    p, f = mesh.positions.copy(), [list(face) for face in mesh.faces()]
    extra = {}
    if name in ("nan", "inf"):
        p[rng.integers(len(p))] = np.nan if name == "nan" else -np.inf
    elif name == "index out of range":
        f[-1][-1] = len(p) + 3
    elif name == "negative index":
        f[0][0] = -1
    elif name == "repeated vertex":
        f[0][1] = f[0][0]
    elif name == "two corners":
        f.append([0, 1])
    elif name == "third face on an edge":
        p = np.vstack([p, [[9, 9, 9]]])
        f.append([f[0][0], f[0][1], len(p) - 1])
    elif name == "flipped face":
        f.append(f[0][::-1]) if len(f) == 1 else f.__setitem__(0, f[0][::-1])
    elif name == "bow-tie":
        p = np.vstack([p, [[5, 5, 5], [6, 5, 5]]])
        f.append([f[0][0], len(p) - 2, len(p) - 1])
    elif name == "huge index":
        f[0][0] = 2 ** 70
    elif name == "float index":
        f[0][0] = 0.5
    elif name == "no faces":
        f = []
    elif name == "bad crease key":
        extra["edge_creases"] = {(f[0][0], f[0][1], 0): 1.0}
    elif name == "crease 2.0":
        extra["edge_creases"] = {(f[0][0], f[0][1]): 2.0}
    elif name == "uv (C,)":
        extra["uv_maps"] = {"UVMap": np.zeros(sum(map(len, f)))}
    elif name == "uv nan":
        extra["uv_maps"] = {"UVMap": np.full((sum(map(len, f)), 2), np.nan)}
    elif name == "short point attribute":
        extra["point_attributes"] = {"w": np.zeros(max(len(p) - 1, 0))}
    elif name == "mobius":
        m = mobius()
        p, f = m.positions, [list(face) for face in m.faces()]
    return p, f, extra


@fuzz(2)
@given(mesh=valid_meshes(attributes=False), data=st.data())
def test_malformed_meshes_everywhere(mesh, data):
    """A broken mesh is refused by from_faces or by the function it is given to
    (or, for a mesh without faces, gives an empty result)."""
    name = data.draw(st.sampled_from(MUTATIONS), label="mutation")
    rng = np.random.default_rng(data.draw(st.integers(0, 1000)))
    positions, faces, extra = mutated(name, mesh, rng)
    broken = outcome(lambda: schemes.PolyMesh.from_faces(positions, faces, **extra),
                     positions, faces)
    if broken is REFUSED:
        return
    scheme = data.draw(st.sampled_from(SCHEMES), label="scheme")
    limit_scheme = data.draw(st.sampled_from(["catmull_clark", "loop"]), label="limit scheme")
    calls = {
        "subdivide": lambda: schemes.subdivide(broken, scheme, 1),
        "predict_faces": lambda: schemes.predict_faces(broken, scheme, 1),
        "split_region": lambda: schemes.split_region(broken, scheme, [0]),
        "subdivide_selected": lambda: schemes.subdivide_selected(
            broken, np.ones(broken.n_faces, bool), scheme),
        "LimitEvaluator": lambda: schemes.LimitEvaluator(broken, limit_scheme).vertex_normals(
            1, strict=False),
        "intersect_ray": lambda: schemes.intersect_ray(broken, "catmull_clark", [0, 0, 9],
                                                       [0, 0, -1]),
        "adaptive_subdivide": lambda: schemes.adaptive_subdivide(broken, limit_scheme,
                                                                 max_level=1),
        "limit_bounds": lambda: schemes.limit_bounds(broken, "loop")}
    which = data.draw(st.sampled_from(sorted(calls)), label="function")
    result = outcome(calls[which], broken)
    if name in CONSTRUCTION:
        raise AssertionError(f"from_faces accepted a mesh with {name}")
    problem = brute_force_problem(faces, len(positions)) if faces else None
    if problem is not None and which != "limit_bounds":     # (which reads positions only)
        assert result is REFUSED, f"{which} accepted a mesh whose {problem}"


@fuzz()
@given(data=st.data())
def test_constructors_and_budget(data):
    """PolyMesh.from_faces, PolyMesh(...) and set_face_budget with hostile values."""
    cube = meshes.cube()
    kwargs = corrupt(data, dict(positions=cube.positions, faces=meshes.CUBE_FACES,
                                edge_creases={(0, 1): 0.5}, vertex_creases={7: 1.0}))
    built = outcome(lambda: schemes.PolyMesh.from_faces(**kwargs), kwargs["positions"])
    if built is not REFUSED:
        built.validate()
        schemes.subdivide(built, "catmull_clark", 1)
    kwargs = corrupt(data, dict(positions=cube.positions, face_offsets=cube.face_offsets,
                                corner_verts=cube.corner_verts, edges=cube.edges,
                                corner_edges=cube.corner_edges))
    built = outcome(lambda: schemes.PolyMesh(**kwargs))
    if built is not REFUSED:
        built.validate()
    budget = schemes.get_face_budget()
    try:
        value = data.draw(HOSTILE, label="budget")
        if outcome(lambda: schemes.set_face_budget(value)) is not REFUSED:
            assert schemes.get_face_budget() >= 1
    finally:
        schemes.set_face_budget(budget)
