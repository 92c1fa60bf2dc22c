"""``Level``: one level of refinement (topology, crease sharpness, the way back).

Like OpenSubdiv's ``Vtr::Level``: the topology of one level with its
sharpness, plus the splits that lead to it from the base, from which each
element's base element (its origin) is composed on demand.
"""

from dataclasses import dataclass, field

import numpy as np

from ..core.mesh import INDEX
from ..core.topology import Topology


@dataclass
class Level:
    """One level of refinement: topology, crease sharpness and the way back.

    ``edge_s``/``vertex_s`` are the crease-derived sharpness (decaying per level)
    without what the boundary rules add.  ``splits`` holds one Split per step
    from the base; the origins that map each element back to the base mesh
    are composed from them only when attributes need them.
    """
    topology: Topology
    edge_s: np.ndarray
    vertex_s: np.ndarray
    splits: list = field(default_factory=list)
    metadata: dict = field(default_factory=dict)

    def child(self, topology, edge_s, vertex_s, split):
        return Level(topology, edge_s, vertex_s, self.splits + [split], dict(self.metadata))

    def origin(self, kind):
        """(count,) the base element of each element of this level: kind is
        "face", "edge" (-1 for edges made inside a face), "point" or "corner"."""
        origin = None
        for split in self.splits:
            step = getattr(split, kind + "_origin")()
            origin = step if origin is None else compose_origin(origin, step)
        if origin is None:
            count = {"face": self.topology.n_faces, "edge": self.topology.n_edges,
                     "point": self.topology.n_vertices,
                     "corner": self.topology.n_corners}[kind]
            origin = np.arange(count, dtype=INDEX)
        return origin


def compose_origin(parent_origin, child_origin):
    """Map child elements to the base through the parent's origins (-1 stays -1)."""
    return np.where(child_origin >= 0, parent_origin[np.maximum(child_origin, 0)], -1)
