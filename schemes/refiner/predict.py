"""How many faces a request makes, without refining: for confirmations and UIs."""

from ..catalog import get_scheme
from ..core.topology import Topology
from ..rules.options import (check_bool, check_boundary, check_levels, check_mesh,
                             check_uv_smooth)
from .refiner import prepare

# subdivide()'s keywords that do not change the face count, and their checks
_COUNT_FREE = {"boundary": check_boundary, "uv_smooth": check_uv_smooth,
               "limit": lambda value: check_bool(value, "limit"),
               "use_creases": lambda value: check_bool(value, "use_creases")}


def predict_faces(mesh, scheme, levels, **options):
    """Faces ``subdivide(mesh, scheme, levels, **options)`` would make.

    Runs the scheme's own input preparation and checks (so a refused mesh
    raises the same error ``subdivide`` would) and its ``predict_faces``, which
    is exact for the primal schemes and an upper bound for the dual ones
    without creases (see their ``predict_faces``; over the face budget it may
    be a lower bound)."""
    check_mesh(mesh, "predict_faces").validate()
    scheme = get_scheme(scheme)
    levels = check_levels(levels)
    for key, check in _COUNT_FREE.items():
        if key in options:
            check(options[key])
    options = scheme.check_options({k: v for k, v in options.items() if k not in _COUNT_FREE})
    if levels == 0:
        return mesh.n_faces
    prepared = prepare(mesh, scheme, options).mesh
    topology = Topology.of_mesh(prepared)
    scheme.check_input(prepared, topology, options)
    return int(scheme.predict_faces(topology, levels, options))
