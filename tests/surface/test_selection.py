"""schemes.subdivide_selected (the core of Subdivide Selected Faces) without
Blender: the whole selection is plain subdivision; a partial one keeps the
other faces' points, closes the seam and keeps a closed mesh closed."""

import numpy as np
import pytest

import meshes
import schemes
from schemes.core.metrics import edge_face_counts, euler_characteristic

ALL = sorted(schemes.SCHEMES)


def _closed(mesh):
    return (edge_face_counts(mesh) == 2).all()


@pytest.mark.parametrize("scheme", ["catmull_clark", "loop", "butterfly", "simple"])
def test_selecting_everything_is_plain_subdivision(scheme):
    spatial = pytest.importorskip("scipy.spatial")
    mesh = meshes.suzanne()
    whole, new_faces = schemes.subdivide_selected(mesh, np.ones(mesh.n_faces, bool), scheme, 2)
    plain = schemes.subdivide(mesh, scheme, 2)
    assert new_faces.all() and whole.n_faces == plain.n_faces
    assert spatial.cKDTree(plain.positions).query(whole.positions)[0].max() < 1e-12


@pytest.mark.parametrize("scheme", ALL)
def test_a_partial_selection_closes_the_seam(scheme):
    mesh = meshes.torus_grid(8, 6)
    selected = np.zeros(mesh.n_faces, bool)
    selected[:mesh.n_faces // 2] = True
    result, new_faces = schemes.subdivide_selected(mesh, selected, scheme, 1)
    assert _closed(result)
    assert euler_characteristic(result) == euler_characteristic(mesh)
    # the unselected faces keep their corner positions, in their old order
    kept = np.flatnonzero(~selected)
    old = [mesh.positions[mesh.corner_verts[mesh.face_offsets[f]:mesh.face_offsets[f + 1]]]
           for f in kept]
    for f, points in zip(np.flatnonzero(~new_faces), old):
        corners = result.positions[result.corner_verts[
            result.face_offsets[f]:result.face_offsets[f + 1]]]
        assert all(np.abs(corners - p).sum(axis=1).min() == 0.0 for p in points)


def test_nothing_selected_is_refused():
    mesh = meshes.cube()
    with pytest.raises(schemes.GeometryError, match="no face is selected"):
        schemes.subdivide_selected(mesh, np.zeros(mesh.n_faces, bool), "loop", 1)
