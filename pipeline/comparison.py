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
from .distances import two_sided
from .jsonable import jsonable
from .labels import scheme_label

__all__ = ["Comparison", "measure", "relative_change"]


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
        area = "" if a["scheme_change"] is None else f"; area {a['scheme_change']:+.2%}"
        volume = "" if v["scheme_change"] is None else f", volume {v['scheme_change']:+.2%}"
        return (f"{scheme_label(self.scheme)} L{self.levels} vs Blender Catmull-Clark: "
                f"Hausdorff {d['hausdorff']:.3g}, mean {d['mean']:.3g}, RMS {d['rms']:.3g}; "
                f"faces {self.counts['scheme'][1]:,} / {self.counts['catmull_clark'][1]:,}; "
                f"{area}{volume}; "
                f"{self.times['scheme'] * 1e3:.0f} ms / "
                f"{self.times['catmull_clark'] * 1e3:.0f} ms")


def relative_change(value, base):
    """(value - base) / |base|, or None where either is missing or base is 0."""
    if value is None or base is None or base == 0:
        return None
    return (value - base) / abs(base)


def measure(cage, scheme, levels, result, reference, forward, backward, *, times,
            settings, chordal_error=None) -> Comparison:
    """The Comparison of ``result`` (the scheme's) with ``reference``
    (Blender's Catmull-Clark) of ``cage``: ``forward`` are the distances of
    the result's vertices to the reference surface, ``backward`` those of
    the reference's vertices to the result's surface."""
    meshes = {"cage": cage, "scheme": result, "catmull_clark": reference}
    area = {k: schemes.metrics.surface_area(m) for k, m in meshes.items()}
    volume = {k: schemes.metrics.signed_volume(m) for k, m in meshes.items()}
    for name in ("scheme", "catmull_clark"):
        area[name + "_change"] = relative_change(area[name], area["cage"])
        volume[name + "_change"] = relative_change(volume[name], volume["cage"])
    return Comparison(
        scheme=scheme, levels=levels,
        counts={k: (m.n_vertices, m.n_faces) for k, m in meshes.items()},
        times=times, distance=two_sided(forward, backward), per_vertex_distance=forward,
        area=area, volume=volume,
        smoothness={"scheme": schemes.metrics.smoothness(result),
                    "catmull_clark": schemes.metrics.smoothness(reference)},
        result=result, reference=reference, reference_distance=backward,
        settings=settings, chordal_error=chordal_error)
