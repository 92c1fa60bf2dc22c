"""The 4-point rule along crease and boundary polylines of a mesh, shared by the
interpolating schemes (modified Butterfly, Kobbelt).

9/16 (a + b) - 1/16 (p_a + p_b) on each sharp edge (a, b), the univariate
4-point rule (N. Dyn, D. Levin, J. A. Gregory, "A 4-point interpolatory
subdivision scheme for curve design", CAGD 4, 1987; subdivision-rules.md §5.3,
§7.3, §8.3).  p_a continues the polyline beyond a where a has exactly two
crease edges, else it is the extrapolation 2a - b (OpenMesh's boundary rule);
vertex sharpness tau = min(s_v, 1) blends the two, so a sharp vertex ends the
curve (OpenSubdiv's fractional blend, §1.6).  A sharp edge follows only sharp
edges, a semi-sharp one any crease edge.  So a boundary edge point depends only
on boundary vertices, and meshes sharing a boundary stay joined.
"""

import numpy as np

from ..core.mesh import INDEX

SHARP = 1.0          # effective sharpness from which an edge is a boundary for the stencils


def four_point_entries(topology, rows, scale, sharp, crease, vertex_s, place):
    """9/16 (a + b) - 1/16 (p_a + p_b) along the crease polyline, p beyond an end
    by continuation or 2a - b (DLG 1987 4-point rule; OpenMesh boundary rule)."""
    edges = topology.edges
    own = sharp[rows]
    parts = []
    count_s, ids_s = _incident_sums(topology, sharp)
    count_c, ids_c = _incident_sums(topology, crease)
    for end, other in ((0, 1), (1, 0)):
        a, b = edges[rows, end], edges[rows, other]
        # the rows are in their own set: a sharp edge follows sharp edges, a
        # semi-sharp one any crease edge (module docstring)
        chain = np.where(own, count_s[a], count_c[a]) == 2
        beyond = np.rint(np.where(own, ids_s[a], ids_c[a]) - rows).astype(INDEX)
        beyond = np.where(chain, beyond, 0)
        far = edges[beyond, 0] + edges[beyond, 1] - a
        tau = np.where(chain, np.clip(vertex_s[a], 0.0, 1.0), 1.0)
        parts += [(rows, a, scale * (9.0 / 16.0 - tau / 8.0), *place),
                  (rows, b, scale * tau / 16.0, *place),
                  (rows[chain], far[chain], -scale[chain] * (1.0 - tau[chain]) / 16.0,
                   *place)]
    return parts


def _incident_sums(topology, chosen):
    """(N,) how many chosen edges meet each vertex and the sum of their indices
    (the index of the other one where exactly two meet)."""
    ids = np.flatnonzero(chosen)
    ends = topology.edges[ids].reshape(-1)
    n = topology.n_vertices
    return (np.bincount(ends, minlength=n),
            np.bincount(ends, np.repeat(ids, 2).astype(float), minlength=n))
