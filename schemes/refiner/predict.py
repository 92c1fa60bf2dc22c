"""How many faces a request makes, without refining: for confirmations and UIs."""

from ..catalog import get_scheme
from ..core.errors import OptionError
from ..core.topology import Topology
from ..rules.options import check_levels
from .refiner import prepare


def predict_faces(mesh, scheme, levels, **options):
    """Faces ``subdivide(mesh, scheme, levels, **options)`` would make.

    Runs the scheme's own input preparation and checks (so a refused mesh
    raises the same error ``subdivide`` would) and its ``predict_faces``, which
    is exact for the primal schemes and an upper bound for the dual ones
    without creases (see their ``predict_faces``)."""
    scheme = get_scheme(scheme)
    levels = check_levels(levels)
    options = {k: v for k, v in options.items()
               if k not in ("boundary", "limit", "use_creases", "uv_smooth")}
    options = scheme.check_options(options)
    if levels == 0:
        return mesh.n_faces
    if not hasattr(mesh, "n_faces"):
        raise OptionError(f"predict_faces() needs a PolyMesh, got {type(mesh).__name__}")
    prepared = prepare(mesh, scheme, options).mesh
    topology = Topology.of_mesh(prepared)
    scheme.check_input(prepared, topology, options)
    return int(scheme.predict_faces(topology, levels, options))
