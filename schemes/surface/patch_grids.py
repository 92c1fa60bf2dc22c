"""Limit positions of many adaptive patches at once (``PatchGrids``).

Patches of one kind share one weight matrix (grid parameters x control
points: the evaluator's own formulas, ``evaluate.py`` and ``stam.py``),
applied to all their control points with one matrix product.
"""

import numpy as np

from ..core.mesh import INDEX, REAL
from .evaluate import BOUNDARY, EXTRAORDINARY, REGULAR
from .stam import eigenstructure, stam_weights

MAX_DESCENT = 4      # local refinement steps in bulk, then PatchGrids._pending


class PatchGrids:
    """Limit positions of many patches at one shared set of parameters.

    Patches of one kind share one weight matrix (parameters x control points),
    applied to all their control points with one matrix product: the
    evaluator's own formulas (``evaluate.py``, ``stam.py``) -- the regular
    B-spline / box-spline basis, ghosted boundary patches, Stam's
    extraordinary patches. Patches that need local refinement take the
    evaluator's refinement step and recurse on their children (``_refined``),
    at most MAX_DESCENT times (``_pending``). An evaluator without a
    ``LimitEvaluator``'s cage state goes through ``evaluator.evaluate``.
    """

    def __init__(self, evaluator):
        self.evaluator = evaluator
        self.state = getattr(evaluator, "cage_state", None)
        self.rules = getattr(evaluator, "rules", None)
        self.bulk = self.state is not None and self.rules is not None
        self.descend = getattr(evaluator, "descend", None)
        self._weights = {}            # (parameter key, patch kind) -> (P, K)

    def positions(self, faces, uv, key):
        """(len(faces), P, 3) limit positions at parameters ``uv`` (P, 2), the
        same on every patch; ``key`` names ``uv`` for the weight cache."""
        faces = np.asarray(faces, INDEX)
        if not self.bulk:
            return self._evaluate(faces, uv)
        return self._on_state(self.state, faces, uv, key, (faces, uv), 0)

    def _on_state(self, state, faces, uv, key, origin, depth):
        """Positions on the patches ``faces`` of ``state`` (the cage level or a
        local refinement of it, ``depth`` steps down); ``origin``: the cage
        patches and parameters of the same points."""
        out = np.empty((len(faces), len(uv), 3))
        for kind, rows, control in self._groups(state, faces):
            if kind is not None:
                out[rows] = self._weights_for(key, uv, kind) @ control
            elif self.descend is not None and depth < MAX_DESCENT:
                out[rows] = self._refined(state, faces[rows], uv, key,
                                          (origin[0][rows], origin[1]), depth)
            else:
                out[rows] = self._pending(origin[0][rows], origin[1])
        return out

    def _pending(self, faces, uv):
        """Points still in refined patches after MAX_DESCENT steps: at a corner of
        the cage patch (a vertex that never gets a patch) the exact limit
        position from the masks (``subdivide(..., limit=True)``'s), elsewhere
        ``evaluator.evaluate``."""
        out = np.empty((len(faces), len(uv), 3))
        match = (uv[:, None, :] == self.rules.CORNER_PARAMS[None]).all(axis=2)
        at_corner = match.any(axis=1)
        if at_corner.any():
            topology = self.state.level.topology
            corner = topology.face_offsets[faces][:, None] + np.argmax(match[at_corner], axis=1)
            limit = self.state.limit_positions(self.evaluator.options)
            out[:, at_corner] = limit[topology.corner_verts[corner]]
        if not at_corner.all():
            out[:, ~at_corner] = self._evaluate(faces, uv[~at_corner])
        return out

    def _refined(self, state, faces, uv, key, origin, depth):
        """Patches that need local refinement: the evaluator's own refinement
        step around them, then each child's share of ``uv`` on the child patch."""
        rules = self.rules
        child = rules.which_child(uv)
        kids = np.unique(child)
        first_of = [int(np.flatnonzero(child == b)[0]) for b in kids]
        p = np.tile(uv[first_of], (len(faces), 1))        # one point per (patch, child)
        jac = np.broadcast_to(np.eye(2), (len(p), 2, 2)).copy()
        sub, sub_faces, _p, _jac = self.descend(state, np.repeat(faces, len(kids)), p, jac)
        sub_faces = np.asarray(sub_faces, INDEX).reshape(len(faces), len(kids))
        out = np.empty((len(faces), len(uv), 3))
        for column, b in enumerate(kids):
            cols = np.flatnonzero(child == b)
            t = uv[cols] @ rules.CHILD_M[b].T + rules.CHILD_O[b]
            out[:, cols] = self._on_state(sub, sub_faces[:, column], t, (key, int(b)),
                                          (origin[0], origin[1][cols]), depth + 1)
        return out

    def _evaluate(self, faces, uv):
        sample = self.evaluator.evaluate(np.repeat(faces, len(uv)), np.tile(uv[:, 0], len(faces)),
                                         np.tile(uv[:, 1], len(faces)))
        return np.asarray(sample.positions, REAL).reshape(len(faces), len(uv), 3)

    def _groups(self, state, faces):
        """(kind, rows of ``faces``, control points) per patch kind; kind None:
        patches that need local refinement."""
        rules = self.rules
        kind = state.kind[faces]
        rows = np.flatnonzero(kind == REGULAR)
        if len(rows):
            yield ("regular",), rows, state.control(faces[rows], 0, rules.regular, rules)
        boundary = np.flatnonzero(kind == BOUNDARY)
        corner = state.boundary_corner[faces[boundary]]
        for r in np.unique(corner):
            rows = boundary[corner == r]
            yield ("boundary", int(r)), rows, rules.boundary_control(
                state.level.topology, state.positions, faces[rows], r, state.sharp_e)
        odd = np.flatnonzero(kind == EXTRAORDINARY)
        valence = state.valence[faces[odd]]
        for n in np.unique(valence):
            rows = odd[valence == n]
            corner = state.ev_corner[faces[rows]]
            control = state.control(faces[rows], corner, n, rules)   # seen from the corner
            for r in np.unique(corner):
                yield ("stam", int(n), int(r)), rows[corner == r], control[corner == r]
        rest = np.flatnonzero(~np.isin(kind, (REGULAR, BOUNDARY, EXTRAORDINARY)))
        if len(rest):
            yield None, rest, None

    def _weights_for(self, key, uv, kind):
        if (key, kind) not in self._weights:
            rules, options = self.rules, self.evaluator.options
            if kind[0] == "regular":
                weights = rules.basis(uv, options)[0]
            elif kind[0] == "boundary":
                r = kind[1]
                weights = rules.basis(uv @ rules.ROT_M[r].T + rules.ROT_O[r], options)[0]
            else:
                weights = self._stam_weights(uv, *kind[1:])
            self._weights[key, kind] = weights
        return self._weights[key, kind]

    def _stam_weights(self, uv, n, r):
        """(P, K) weights on the 2N + 8 / N + 6 control points seen from the
        extraordinary corner r (Stam's evaluation: stam.stam_weights)."""
        rules, options = self.rules, self.evaluator.options
        eig = eigenstructure(self.evaluator.scheme_name, n, options)
        q = uv @ rules.ROT_M[r].T + rules.ROT_O[r]
        return stam_weights(rules, eig, q, options)[0]


# ==================================================================== camera
