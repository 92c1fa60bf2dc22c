"""Save every scheme's results, or compare them with a saved set: the check that
a speed change leaves the results equal (to 1e-12 for floats, exactly for
integers and metadata).

    .venv/bin/python bench/golden_results.py save /tmp/golden.npz      # before
    .venv/bin/python bench/golden_results.py compare /tmp/golden.npz   # after

Cases: every scheme on the cube, Suzanne, a torus, an open grid, the mixed
meshes, three meshes with random semi-sharp creases and Suzanne with a random
UV map; levels 1-3 (3 on four of them), limit off and on, both boundary modes;
the limit normals at levels 1-2.  About 4,400 arrays, 40 s, a 0.6 GB file.
"""

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

import meshes  # noqa: E402
import schemes  # noqa: E402
from schemes.catalog import scheme_names  # noqa: E402

DEEP = ("suzanne", "suz_cr", "torus", "open_cr")      # also at level 3


def cages():
    base = {"cube": meshes.cube(), "suzanne": meshes.suzanne(),
            "torus": meshes.torus_grid(20, 14), "open": meshes.open_grid(6, 5),
            "mixc": meshes.mixed_closed(), "mixo": meshes.mixed_open(),
            "suz_cr": meshes.with_random_creases(meshes.suzanne(), 3),
            "open_cr": meshes.with_random_creases(meshes.open_grid(6, 5), 4),
            "torus_cr": meshes.with_random_creases(meshes.torus_grid(20, 14), 5)}
    with_uv = meshes.suzanne().copy()
    with_uv.uv_maps = {"UV": np.random.default_rng(1).random((with_uv.n_corners, 2))}
    base["suz_uv"] = with_uv
    return base


def cases():
    for scheme in scheme_names():
        for name, mesh in cages().items():
            for levels in (1, 2, 3):
                if levels == 3 and name not in DEEP:
                    continue
                for limit in (False, True):
                    for boundary in ("edge_only", "edge_and_corner"):
                        yield f"{scheme}|{name}|{levels}|{int(limit)}|{boundary}", \
                            scheme, mesh, levels, limit, boundary


def results():
    out = {}
    for key, scheme, mesh, levels, limit, boundary in cases():
        try:
            r = schemes.subdivide(mesh, scheme, levels, limit=limit, boundary=boundary,
                                  limit_normals=limit and levels < 3)
        except schemes.SubdivisionError as error:
            out[key + "|err"] = np.array(type(error).__name__)
            continue
        arrays = {"P": r.positions, "fo": r.face_offsets, "cv": r.corner_verts,
                  "ed": r.edges, "ec": r.edge_creases, "vc": r.vertex_creases}
        arrays.update({"uv" + n: uv for n, uv in r.uv_maps.items()})
        arrays.update({"pa" + n: np.asarray(a) for n, a in r.point_attributes.items()})
        arrays["meta"] = np.array(repr(sorted(r.metadata.items())))
        out.update({f"{key}|{part}": value for part, value in arrays.items()})
    return out


def differences(saved, now):
    """Lines naming each array that is missing, reshaped or different."""
    lines = []
    for key in sorted(set(saved) | set(now)):
        if key not in saved or key not in now:
            lines.append(f"missing {key} ({'now' if key in now else 'saved'} only)")
            continue
        a, b = saved[key], now[key]
        if a.dtype.kind == "U":
            if str(a) != str(b):
                lines.append(f"differs {key}: {a} / {b}")
        elif a.shape != b.shape or a.dtype.kind != b.dtype.kind:
            lines.append(f"shape {key}: {a.shape} {a.dtype} / {b.shape} {b.dtype}")
        elif a.dtype.kind in "iub":
            if not np.array_equal(a, b):
                lines.append(f"differs {key}")
        elif a.size and not np.max(np.abs(a - b)) <= 1e-12:
            lines.append(f"differs {key}: {np.max(np.abs(a - b)):.3g}")
    return lines


def main(argv):
    if len(argv) != 2 or argv[0] not in ("save", "compare"):
        sys.exit(__doc__)
    now = results()
    if argv[0] == "save":
        np.savez(argv[1], **now)
        print(f"{len(now)} arrays saved to {argv[1]}")
        return
    saved = np.load(argv[1])
    lines = differences({k: saved[k] for k in saved.files}, now)
    print("\n".join(lines + [f"compared {len(set(saved.files) | set(now))}, "
                             f"different {len(lines)}"]))
    sys.exit(1 if lines else 0)


if __name__ == "__main__":
    main(sys.argv[1:])
