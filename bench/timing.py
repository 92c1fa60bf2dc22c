"""Timing shared by the bench scripts (run as ``python bench/<script>.py``, so
this folder is on ``sys.path``)."""

import time


def best_of(repeat, run):
    """The fastest of ``repeat`` calls of ``run()``, in milliseconds."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return 1000 * min(times)


def pymeshlab_loader(mesh):
    """A function that loads ``mesh`` (a PolyMesh) into a new pymeshlab MeshSet:
    the peer's load step, timed apart from its filter."""
    import numpy as np
    import pymeshlab

    vertices = mesh.positions
    polygons = [np.asarray(f, dtype=np.uint32) for f in mesh.faces()]
    if mesh.face_sizes.max() == 3 == mesh.face_sizes.min():
        polygons = np.array(polygons)        # a triangle mesh as one (F, 3) array

    def loaded():
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(vertices, polygons))
        return ms
    return loaded
