"""Minimal Wavefront OBJ reading and writing for PolyMesh (positions and faces).

Enough for samples, demos and tests without Blender; the Blender importers
handle everything else (materials, normals, groups).
"""

import numpy as np

from .errors import GeometryError
from .mesh import PolyMesh


def read_obj(path):
    """A PolyMesh from the ``v`` and ``f`` lines of an OBJ file (1-based or negative indices)."""
    positions, faces = [], []
    with open(path, encoding="utf-8") as handle:
        for number, line in enumerate(handle, 1):
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                try:
                    positions.append([float(x) for x in parts[1:4]])
                except ValueError:
                    raise GeometryError(f"{path}:{number}: bad vertex line") from None
            elif parts[0] == "f":
                try:
                    face = [int(token.split("/")[0]) for token in parts[1:]]
                except ValueError:
                    raise GeometryError(f"{path}:{number}: bad face line") from None
                count = len(positions)
                faces.append([i - 1 if i > 0 else count + i for i in face])
    return PolyMesh.from_faces(np.array(positions, dtype=float).reshape(-1, 3), faces)


def write_obj(mesh, path):
    """Write positions and faces; returns the path."""
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(f"# {mesh.n_vertices} vertices, {mesh.n_faces} faces\n")
        np.savetxt(handle, mesh.positions, fmt="v %.9g %.9g %.9g")
        sizes = mesh.face_sizes
        corners = mesh.corner_verts + 1
        if len(sizes) and (sizes == sizes[0]).all():
            np.savetxt(handle, corners.reshape(-1, sizes[0]),
                       fmt="f" + " %d" * int(sizes[0]))
        else:
            for face in np.split(corners, mesh.face_offsets[1:-1]):
                handle.write("f " + " ".join(map(str, face.tolist())) + "\n")
    return path
