"""Splitting a subdivision surface: the control mesh of part of the limit surface.

``split_region(mesh, scheme, faces)`` keeps the chosen faces plus ``rings``
rings of faces around them (default ``SUPPORT_RINGS[scheme]``, the smallest
width that is exact, measured by ``measure_rings``), so that refining the
``Region`` reproduces the full surface over the chosen faces exactly, at every
level and at the limit.  Relative orders are kept; a region that would be a
bow-tie grows until it is a manifold; triangle schemes and Kobbelt cut it from
the prepared (triangulated or quadrangulated) mesh.

Source: the lecture's cube cut in two halves
(../shared/reference/lecture-subdivision-surfaces.txt).
Design notes: docs/rays-and-regions.md.
"""

from dataclasses import dataclass, field

import numpy as np

from ..catalog import get_scheme
from ..catalog.mid_edge import STARS_KEY
from ..core.checks import index_array, whole_number
from ..core.errors import OptionError
from ..core.mesh import INDEX, PolyMesh
from ..core.topology import Topology
from ..refiner.refiner import Refiner, prepare
from ..rules.options import (check_bool, check_boundary, check_mesh, check_uv_smooth,
                             face_budget)

# subdivide()'s keywords a Region keeps for its refiner (they do not change the support)
REFINER_OPTIONS = {"boundary": check_boundary, "uv_smooth": check_uv_smooth,
                   "limit": lambda value: check_bool(value, "limit"),
                   "use_creases": lambda value: check_bool(value, "use_creases"),
                   "max_faces": face_budget}

# Smallest exact ring width per scheme, measured with ``measure_rings`` on a
# torus (up to 6 levels), Suzanne with random semi-sharp creases (4 levels) and
# an open grid, with and without limit=True; one ring fewer differs by 1e-8
# (interpolatory sqrt(3)) to 0.1 (Catmull-Clark).  sqrt(3) needs 3 rings only
# with creases (crease edges are trisected every other step); Kobbelt, on its
# 4-point rule, reaches three rings; Mid-Edge's dual faces need two.
SUPPORT_RINGS = {
    "simple": 0,
    "catmull_clark": 1,
    "loop": 1,
    "doo_sabin": 1,
    "butterfly": 2,
    "mid_edge": 2,
    "sqrt3": 3,
    "kobbelt": 3,
    "sqrt3_interpolating": 4,
}


@dataclass
class Region:
    """The control mesh of the limit surface over some faces.

    - ``mesh``: a PolyMesh, the chosen faces plus their support rings (already
      prepared for the scheme: triangulated for triangle schemes);
    - ``faces``: (k,) the chosen faces' indices in ``mesh`` (for a triangle
      scheme on polygons: their triangles);
    - ``vertices``: (n,) the vertex of ``source`` each region vertex is;
    - ``face_origin``: (F_r,) the face of the input mesh each region face comes from;
    - ``source``: the mesh the region was cut from (the prepared input; for
      Kobbelt on non-quads it has more points than the input, and
      ``prepare_step`` maps the input's points to it), and
      ``source_face_origin`` the input face of each of its faces.
    """
    mesh: PolyMesh
    faces: np.ndarray
    vertices: np.ndarray
    face_origin: np.ndarray
    source_faces: np.ndarray
    rings: int
    scheme: str
    options: dict = field(default_factory=dict)
    source: PolyMesh = None
    prepare_step: object = None
    source_face_origin: np.ndarray = None

    def refiner(self, levels, **kwargs):
        """A Refiner of the region (the scheme's options as split)."""
        return Refiner(self.mesh, self.scheme, levels, **{**self.options, **kwargs})

    def child_faces(self, refiner):
        """Indices of the refiner's faces that come from the chosen faces."""
        return chosen_child_faces(refiner, self.faces)

    def positions(self, source_positions):
        """Region positions from new positions of ``source`` (a deforming cage)."""
        return np.asarray(source_positions)[self.vertices]


def chosen_child_faces(refiner, faces):
    """Faces of ``refiner``'s result whose base face (Level.origin) is in ``faces``."""
    mask = np.zeros(refiner.mesh.n_faces, dtype=bool)
    mask[np.asarray(faces, dtype=INDEX)] = True
    return np.flatnonzero(mask[refiner.level.origin("face")])


def support_rings(scheme):
    """The ring width ``split_region`` uses for ``scheme`` (``SUPPORT_RINGS``)."""
    name = get_scheme(scheme).name
    return SUPPORT_RINGS.get(name, 2)


def split_region(mesh, scheme, faces, *, rings=None, attributes=True, **options):
    """The Region of ``mesh`` whose subdivision with ``scheme`` reproduces the
    full surface over ``faces`` (indices of ``mesh``'s faces, or a boolean mask).

    ``rings`` overrides the scheme's support width (``SUPPORT_RINGS``; fewer
    rings are not exact).  ``options`` are ``subdivide``'s: the scheme's options
    and ``boundary``, ``limit``, ``use_creases``, ``uv_smooth``, ``max_faces``,
    which ``Region.refiner`` uses; ``attributes=False`` carries only positions
    and creases.  A mesh ``subdivide`` refuses (non-manifold, inconsistently
    oriented) is refused with the same error.
    """
    check_mesh(mesh, "split_region").validate()
    scheme_obj = get_scheme(scheme)
    kept_options = {k: REFINER_OPTIONS[k](v) for k, v in options.items()
                    if k in REFINER_OPTIONS}
    options = scheme_obj.check_options({k: v for k, v in options.items()
                                        if k not in REFINER_OPTIONS})
    rings = support_rings(scheme) if rings is None else whole_number(rings, "rings")
    if rings < 0:
        raise OptionError(f"rings must be 0 or more, got {rings}")
    attributes = check_bool(attributes, "attributes")
    chosen = face_selection(faces, mesh.n_faces)

    prepared = prepare(mesh, scheme_obj, options)
    source, origin = prepared.mesh, prepared.face_origin
    topology = Topology.of_mesh(source)          # what subdivide() refuses, refused here
    scheme_obj.check_input(source, topology, dict(options))
    chosen = chosen[origin]           # the chosen faces of the prepared mesh
    keep = grow_rings(source, chosen, rings)
    region, vertices, kept = cut(source, keep, attributes=attributes)
    return Region(region, np.flatnonzero(chosen[kept]), vertices, origin[kept], kept,
                  rings, scheme_obj.name, {**options, **kept_options}, source,
                  prepared.step, origin)


def face_selection(faces, n_faces, name="faces"):
    """(F,) bool from face indices (whole numbers in 0..F-1) or a boolean mask."""
    if isinstance(faces, np.ndarray) and faces.dtype == bool or (
            isinstance(faces, (list, tuple)) and len(faces)
            and all(isinstance(f, (bool, np.bool_)) for f in faces)):
        mask = np.asarray(faces, dtype=bool)
        if mask.shape != (n_faces,):
            raise OptionError(f"a face mask needs {n_faces} entries, got shape {mask.shape}")
        return mask.copy()
    index = index_array(faces, name).reshape(-1)
    if len(index) and (index.min() < 0 or index.max() >= n_faces):
        bad = index[(index < 0) | (index >= n_faces)][0]
        raise OptionError(f"{name} must be in 0..{n_faces - 1}, got {bad}")
    chosen = np.zeros(n_faces, dtype=bool)
    chosen[index] = True
    return chosen


def grow_rings(mesh, chosen, rings):
    """(F,) bool: ``chosen`` and the faces within ``rings`` vertex rings of it,
    grown further around any vertex where the faces would meet as a bow-tie."""
    corner_faces = mesh.corner_faces()
    keep = chosen.copy()
    for _ in range(rings):
        grown = _faces_at(mesh, corner_faces, keep)
        if grown.sum() == keep.sum():     # every face reachable is kept: more rings add none
            break
        keep = grown
    while True:
        pinched = _bow_tie_vertices(mesh, corner_faces, keep)
        if not len(pinched):
            return keep
        at = np.zeros(mesh.n_vertices, dtype=bool)
        at[pinched] = True
        grown = keep.copy()
        grown[corner_faces[at[mesh.corner_verts]]] = True
        if grown.sum() == keep.sum():     # a bow-tie of the mesh itself: nothing to add
            return keep
        keep = grown


def _faces_at(mesh, corner_faces, keep):
    """keep plus every face sharing a vertex with a kept face."""
    used = np.zeros(mesh.n_vertices, dtype=bool)
    used[mesh.corner_verts[keep[corner_faces]]] = True
    out = keep.copy()
    out[corner_faces[used[mesh.corner_verts]]] = True
    return out


def _bow_tie_vertices(mesh, corner_faces, keep):
    """Vertices where the kept faces form more than one fan.  An open fan has one
    corner whose incoming edge has no kept face on its other side, so a vertex
    with k > 1 such corners has k fans (a vertex with a closed fan has all its faces)."""
    corners = np.flatnonzero(keep[corner_faces])
    if not len(corners):
        return corners
    topology = Topology.of_mesh(mesh, check=False)
    twins = topology.corner_twins()
    incoming_twin = twins[topology.prev_corners()[corners]]
    open_side = (incoming_twin < 0) | ~keep[corner_faces[np.maximum(incoming_twin, 0)]]
    fans = np.bincount(mesh.corner_verts[corners[open_side]], minlength=mesh.n_vertices)
    return np.flatnonzero(fans > 1)


def cut(mesh, keep, *, attributes=True):
    """(PolyMesh of the kept faces, their vertices in ``mesh``, kept face indices),
    every relative order kept; creases and (optionally) attributes carried."""
    kept = np.flatnonzero(keep)
    sizes = mesh.face_sizes[kept]
    offsets = np.zeros(len(kept) + 1, dtype=INDEX)
    np.cumsum(sizes, out=offsets[1:])
    starts = mesh.face_offsets[kept]
    corners = np.repeat(starts - offsets[:-1], sizes) + np.arange(offsets[-1], dtype=INDEX)
    old_verts = mesh.corner_verts[corners]
    old_edges = mesh.corner_edges[corners]
    vertices, corner_verts = np.unique(old_verts, return_inverse=True)
    edge_ids, corner_edges = np.unique(old_edges, return_inverse=True)
    remap = np.full(mesh.n_vertices, -1, dtype=INDEX)
    remap[vertices] = np.arange(len(vertices), dtype=INDEX)
    edges = remap[mesh.edges[edge_ids]]
    extra = {}
    if attributes:
        extra = dict(
            uv_maps={k: np.asarray(v)[corners] for k, v in mesh.uv_maps.items()},
            point_attributes={k: np.asarray(v)[vertices]
                              for k, v in mesh.point_attributes.items()},
            corner_attributes={k: np.asarray(v)[corners]
                               for k, v in mesh.corner_attributes.items()},
            face_attributes={k: np.asarray(v)[kept] for k, v in mesh.face_attributes.items()},
            edge_attributes={k: np.asarray(v)[edge_ids]
                             for k, v in mesh.edge_attributes.items()})
    region = PolyMesh(mesh.positions[vertices], offsets, corner_verts.reshape(-1),
                      edges=edges, corner_edges=corner_edges.reshape(-1),
                      edge_creases=mesh.edge_creases[edge_ids],
                      vertex_creases=mesh.vertex_creases[vertices],
                      metadata=cut_metadata(mesh.metadata, vertices), validate=False, **extra)
    return region, vertices.astype(INDEX), kept


def cut_metadata(metadata, points):
    """Metadata for a mesh whose point i is point ``points[i]`` of the mesh
    ``metadata`` came with: Mid-Edge's crease stars (``mid_edge.STARS_KEY``)
    name points, so they are renumbered (a cut keeps those inside it)."""
    out = dict(metadata)
    if STARS_KEY in out:
        out[STARS_KEY] = np.flatnonzero(np.isin(points, out[STARS_KEY])).astype(INDEX)
    return out


def join_metadata(metadatas, point_offsets):
    """Metadata for disjoint meshes joined in order (their points shifted by
    ``point_offsets``): the first one's, with every mesh's crease stars."""
    out = dict(metadatas[0])
    if any(STARS_KEY in m for m in metadatas):
        out[STARS_KEY] = np.concatenate(
            [np.asarray(m.get(STARS_KEY, []), dtype=INDEX) + offset
             for m, offset in zip(metadatas, point_offsets)])
    return out


# ------------------------------------------------------------- measuring support
def region_matches(mesh, scheme, faces, rings, levels, *, limit=False, atol=1e-12,
                   **options):
    """(exact, max difference) of the chosen faces' children after ``levels``
    levels: refined as a region with ``rings`` rings vs refined whole."""
    full = Refiner(mesh, scheme, levels, limit=limit, **options)
    region = split_region(mesh, scheme, faces, rings=rings, **options)
    part = region.refiner(levels, limit=limit)
    want = _face_points(full, chosen_child_faces(full, _prepared_chosen(region, faces, mesh)),
                        full.evaluate(full.cage.positions))
    got = _face_points(part, region.child_faces(part), part.evaluate(region.mesh.positions))
    if want.shape != got.shape:
        return False, np.inf
    diff = float(np.abs(want - got).max()) if want.size else 0.0
    return diff <= atol, diff


def _prepared_chosen(region, faces, mesh):
    chosen = np.zeros(mesh.n_faces, dtype=bool)
    chosen[np.asarray(faces)] = True
    return np.flatnonzero(chosen[region.source_face_origin])


def _face_points(refiner, faces, positions):
    """(corners, 3) the corner positions of some faces, in order.  Regions keep
    the mesh's relative orders, so the chosen faces' children come in the same
    order in the region's refinement as in the whole mesh's."""
    topology = refiner.level.topology
    offsets = topology.face_offsets
    sizes = offsets[faces + 1] - offsets[faces]
    first = np.repeat(offsets[faces], sizes)
    step = np.arange(int(sizes.sum())) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    return positions[topology.corner_verts[first + step]]


def measure_rings(mesh, scheme, faces, levels=3, *, limit=False, max_rings=4, **options):
    """The smallest ring width whose region reproduces the full surface over
    ``faces`` after ``levels`` levels, or None if none up to ``max_rings`` does."""
    for rings in range(max_rings + 1):
        if region_matches(mesh, scheme, faces, rings, levels, limit=limit, **options)[0]:
            return rings
    return None


__all__ = ["Region", "split_region", "chosen_child_faces", "support_rings",
           "SUPPORT_RINGS", "measure_rings", "region_matches", "grow_rings", "cut",
           "face_selection"]
