# SPDX-License-Identifier: GPL-3.0-or-later
"""``Comparison``: the figures of one scheme against Blender's Catmull-Clark,
and how they are measured once both results and their distances exist.

``operators/compare.py`` makes the two results (ours with ``schemes``,
Blender's with its modifier) and the distances (Blender's BVH); this module
turns them into counts, distances, area and volume changes and smoothness
(``schemes.metrics``). What the figures mean: ``docs/comparison.md``.
"""

from dataclasses import dataclass, field

import numpy as np

from .. import schemes
from .distances import bounding_diagonal, two_sided
from .jsonable import jsonable
from .labels import scheme_label

__all__ = ["Comparison", "measure", "mesh_figures", "relative_change"]


@dataclass
class Comparison:
    """Figures of one scheme against Blender's Catmull-Clark.

    ``reference_distance`` (Blender's vertices -> the scheme's surface),
    ``settings`` and ``chordal_error`` are additions to the agreed fields;
    ``as_dict`` includes the last two."""
    scheme: str
    levels: int
    counts: dict
    times: dict
    distance: dict
    per_vertex_distance: np.ndarray
    area: dict
    volume: dict
    smoothness: dict
    result: "schemes.PolyMesh"
    reference: "schemes.PolyMesh"
    reference_distance: np.ndarray = None
    settings: dict = field(default_factory=dict)
    chordal_error: dict = None

    def as_dict(self) -> dict:
        """Everything but arrays and meshes, JSON-serialisable (NaN -> None)."""
        return jsonable({
            "scheme": self.scheme, "levels": self.levels, "settings": self.settings,
            "counts": self.counts, "times": self.times, "distance": self.distance,
            "area": self.area, "volume": self.volume, "smoothness": self.smoothness,
            "chordal_error": self.chordal_error,
        })

    def summary(self) -> str:
        """One line for a report."""
        d, a, v = self.distance, self.area, self.volume
        relative = d["relative"]["hausdorff"]
        share = "" if relative is None else f" ({relative:.2%} of the diagonal)"
        parts = [f"Hausdorff {d['hausdorff']:.3g}{share}, mean {d['mean']:.3g}, "
                 f"RMS {d['rms']:.3g}",
                 f"faces {self.counts['scheme'][1]:,} / {self.counts['catmull_clark'][1]:,}"]
        changes = [f"{what} {value:+.2%}" for what, value in
                   (("area", a["scheme_change"]), ("volume", v["scheme_change"]))
                   if value is not None]
        if changes:
            parts.append(", ".join(changes))
        parts.append(f"{self.times['scheme'] * 1e3:.0f} ms / "
                     f"{self.times['catmull_clark'] * 1e3:.0f} ms")
        if d["points_on_no_face"]:
            parts.append(f"vertices on no face left out: {d['points_on_no_face']}")
        return (f"{scheme_label(self.scheme)} L{self.levels} vs Blender Catmull-Clark "
                f"(limit surface {'on' if self.settings.get('limit') else 'off'}): "
                + "; ".join(parts))


def relative_change(value, base):
    """(value - base) / |base|, or None where either is missing or base is 0."""
    if value is None or base is None or base == 0:
        return None
    return (value - base) / abs(base)


def mesh_figures(mesh):
    """{"area", "volume", "smoothness"} of one mesh (computed once for a mesh
    that several comparisons share: the cage, Blender's result)."""
    return {"area": schemes.metrics.surface_area(mesh),
            "volume": schemes.metrics.signed_volume(mesh),
            "smoothness": schemes.metrics.smoothness(mesh)}


def measure(cage, scheme, levels, result, reference, forward, backward, *, times,
            settings, chordal_error=None, known=None) -> Comparison:
    """The Comparison of ``result`` (the scheme's) with ``reference``
    (Blender's Catmull-Clark) of ``cage``: ``forward`` are the distances of
    the result's vertices to the reference surface, ``backward`` those of
    the reference's vertices to the result's surface (NaN at vertices on no
    face). ``known``: ``mesh_figures`` already computed, by "cage" and
    "catmull_clark". Distances are also given relative to the diagonal of
    the cage's bounding box (``distance["relative"]``)."""
    meshes = {"cage": cage, "scheme": result, "catmull_clark": reference}
    figures = {k: (known or {}).get(k) or mesh_figures(m) for k, m in meshes.items()}
    area = {k: f["area"] for k, f in figures.items()}
    volume = {k: f["volume"] for k, f in figures.items()}
    for name in ("scheme", "catmull_clark"):
        area[name + "_change"] = relative_change(area[name], area["cage"])
        volume[name + "_change"] = relative_change(volume[name], volume["cage"])
    distance = two_sided(forward, backward)
    diagonal = bounding_diagonal(cage)
    distance["diagonal"] = diagonal
    distance["relative"] = {k: (distance[k] / diagonal if diagonal > 0 else None)
                            for k in ("mean", "rms", "max", "hausdorff")}
    return Comparison(
        scheme=scheme, levels=levels,
        counts={k: (m.n_vertices, m.n_faces) for k, m in meshes.items()},
        times=times, distance=distance, per_vertex_distance=forward,
        area=area, volume=volume,
        smoothness={k: figures[k]["smoothness"] for k in ("scheme", "catmull_clark")},
        result=result, reference=reference, reference_distance=backward,
        settings=settings, chordal_error=chordal_error)
