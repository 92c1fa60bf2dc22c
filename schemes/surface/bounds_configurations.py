"""The configurations ``surface/bounds.py`` samples the Lebesgue constant on:
fans around a vertex of each valence (closed and at a boundary), crease
patterns, vertex creases and small polyhedra whose irregular vertices touch
(docs/bounds.md, "Computing L from the scheme's own masks").

``configurations(quads)`` lists them with the region (base faces) to sample
and the boundary modes; ``union(meshes)`` puts disjoint copies in one mesh so
one run samples them all.
"""

import functools
import math

import numpy as np

from ..core.mesh import INDEX, PolyMesh
from ..core.topology import Topology
from ..refinement.triangulate import triangulate
from ..refiner.refiner import quadrangulate

__all__ = ["configurations", "fan", "union"]


def fan(n, closed, quads, rings=4, creases=(), crease=1.0, vertex_crease=0.0, seed=0):
    """A fan of ``n`` sectors around vertex 0: triangular-lattice wedges (or
    rings x rings quad grids), closed (interior valence n, or 2n... see below)
    or open (a boundary vertex with n sectors).  ``creases``: ray indices whose
    edges get ``crease``."""
    rng = np.random.default_rng(seed)
    step = 2 * np.pi / n if closed else 1.6 * np.pi / n
    rays = n if closed else n + 1
    index, positions = {}, [np.zeros(3)]

    def point(j, a, b):
        """Index of a * e_j + b * e_{j+1} in sector j."""
        if a == 0 and b == 0:
            return 0
        if b == 0:
            key = ("ray", j % rays if closed else j, a)
        elif a == 0:
            key = ("ray", (j + 1) % rays if closed else j + 1, b)
        else:
            key = ("in", j, a, b)
        if key not in index:
            index[key] = len(positions)
            u = np.array([math.cos(step * j), math.sin(step * j), 0.0])
            v = np.array([math.cos(step * (j + 1)), math.sin(step * (j + 1)), 0.0])
            positions.append(a * u + b * v + [0, 0, 0.1 * rng.standard_normal()])
        return index[key]

    faces = []
    for j in range(n):
        for a in range(rings):
            for b in range(rings):
                if quads:
                    faces.append([point(j, a, b), point(j, a + 1, b), point(j, a + 1, b + 1),
                                  point(j, a, b + 1)])
                elif a + b < rings:
                    faces.append([point(j, a, b), point(j, a + 1, b), point(j, a, b + 1)])
                    if a + b < rings - 1:
                        faces.append([point(j, a + 1, b), point(j, a + 1, b + 1),
                                      point(j, a, b + 1)])
    edge_creases = {}
    for ray in creases:
        for a in range(rings):
            i = 0 if a == 0 else index[("ray", ray, a)]
            edge_creases[(i, index[("ray", ray, a + 1)])] = crease
    vertex_creases = {0: vertex_crease} if vertex_crease else None
    return PolyMesh.from_faces(np.array(positions), faces, edge_creases=edge_creases or None,
                               vertex_creases=vertex_creases)


def _cube():
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    return PolyMesh.from_faces(corners, faces)


def _fan_faces_per_sector(quads, rings):
    return rings * rings


def _region(mesh, centre, sector=None, per_sector=0, rings=2):
    """Base faces within ``rings`` rings of ``centre`` (of sector 0 only when
    ``sector`` is set: the fan is then n-fold symmetric and one sector is enough)."""
    topology = Topology.of_mesh(mesh)
    vertices = np.array([centre], INDEX)
    for _ in range(rings - 1):
        vertices = topology.face_vertices(topology.faces_around(vertices))
    faces = topology.faces_around(vertices)
    if sector:
        faces = faces[faces < per_sector]
    return faces


def configurations(quads, rings=4, full=True):
    """[(name, mesh, region faces or None for all, boundary modes)] for triangle
    (quads=False) or quad (quads=True) schemes (docs/bounds.md).  ``full=False``
    is the smaller set ``lebesgue_constant`` uses; the tests check that it
    reaches the maximum of the full set.  Made once per process (read-only
    meshes: the samplers only read them)."""
    return list(_configurations(bool(quads), int(rings), bool(full)))


@functools.lru_cache(maxsize=None)
def _configurations(quads, rings, full):
    regular = 4 if quads else 6
    per = _fan_faces_per_sector(quads, rings)
    both, edge = ("edge_only", "edge_and_corner"), ("edge_only",)
    out = []

    def add(name, mesh, modes, symmetric=False):
        out.append((name, mesh, _region(mesh, 0, symmetric, per), modes))

    for n in range(3, 17):
        add(f"valence {n}", fan(n, True, quads, rings, seed=n), edge, symmetric=True)
    for m in range(1, 7):
        add(f"boundary {m} sectors", fan(m, False, quads, rings, seed=m), both)
    values = (1.0, 0.5, 0.3) if full else (1.0, 0.3)
    for n in (range(3, 11) if full else range(3, 9)):
        patterns = {"crease": (0, n // 2), "crease 1|n-1": (0, 1), "dart": (0,),
                    "corner": (0, max(1, n // 3), max(2, 2 * n // 3))}
        for label, rays in patterns.items():
            if len(set(rays)) < len(rays):
                continue
            for value in values:
                add(f"{label} valence {n} crease {value}",
                    fan(n, True, quads, rings, rays, value, seed=n), edge)
    for m in (2, 3):        # a crease ending at a boundary, with semi-sharp values
        add(f"boundary {m} sectors crease", fan(m, False, quads, rings, (1,), 1.0), both)
        add(f"boundary {m} sectors crease 0.5", fan(m, False, quads, rings, (1,), 0.5), both)
    add("vertex crease 1", fan(regular, True, quads, rings, vertex_crease=1.0), edge)
    add("vertex crease 0.5", fan(5, True, quads, rings, vertex_crease=0.5), edge)
    for name, mesh in _polyhedra():     # irregular vertices next to each other
        if quads and not (mesh.face_sizes == 4).all():
            mesh = quadrangulate(mesh)[0]
        elif not quads:
            mesh = triangulate(mesh)
        out.append((name, mesh, np.arange(mesh.n_faces), edge))
    return tuple(out)


def _polyhedra():
    """Small closed meshes whose irregular vertices touch: the cube, a prism
    capped by a pentagon and a fan (as ``tests/meshes.mixed_closed``), and
    bipyramids."""
    out = [("cube", _cube())]
    angles = np.arange(5) * 2 * np.pi / 5
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros(5)], 1)
    # (the geometry picks the quads' diagonals when triangulated: this one is
    # tests/meshes.mixed_closed, whose diagonals make a worse configuration)
    positions = np.concatenate([ring + [0, 0, -1], ring * [1.2, 0.9, 1] + [0, 0, 1],
                                [[0.1, 0.0, 1.8]]])
    faces = ([list(range(4, -1, -1))] + [[k, (k + 1) % 5, 5 + (k + 1) % 5, 5 + k]
                                         for k in range(5)]
             + [[5 + k, 5 + (k + 1) % 5, 10] for k in range(5)])
    out.append(("capped prism", PolyMesh.from_faces(positions, faces)))
    for n in (3, 4, 5, 7):
        a = np.arange(n) * 2 * np.pi / n
        positions = np.concatenate([np.stack([np.cos(a), np.sin(a), np.zeros(n)], 1),
                                    [[0, 0, 1.0], [0, 0, -1.0]]])
        faces = [[k, (k + 1) % n, n] for k in range(n)] + \
            [[(k + 1) % n, k, n + 1] for k in range(n)]
        out.append((f"bipyramid {n}", PolyMesh.from_faces(positions, faces)))
    return out


def union(meshes):
    """One PolyMesh of disjoint copies; returns (mesh, vertex offsets, face offsets)."""
    positions, faces, creases, vcreases, offsets, face_offsets = [], [], {}, [], [], []
    start = 0
    for mesh in meshes:
        offsets.append(start)
        face_offsets.append(len(faces))
        positions.append(mesh.positions)
        for f in range(mesh.n_faces):
            faces.append(mesh.corner_verts[mesh.face_offsets[f]:mesh.face_offsets[f + 1]]
                         + start)
        for (a, b), c in zip(mesh.edges, mesh.edge_creases):
            if c > 0:
                creases[(int(a) + start, int(b) + start)] = float(c)
        vcreases.append(mesh.vertex_creases)
        start += mesh.n_vertices
    return (PolyMesh.from_faces(np.concatenate(positions), faces, edge_creases=creases or None,
                                vertex_creases=np.concatenate(vcreases)),
            np.array(offsets, INDEX), np.array(face_offsets, INDEX))
