"""Repair on load from Python: counts in ``mesh.repairs``, strict mode, labels and strokes that
address the file, the maps, and trimesh interoperation."""

import numpy as np
import pytest

import harmseg_rs as hs
import meshes
from conftest import require


def _octahedron():
    V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=np.float64)
    F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    return V, F


def _defective_tube():
    """A tube with a duplicate face, a zero-area face and an unreferenced vertex appended."""
    V, F = meshes.tube(12, 20)
    a, b = F[0, 0], F[0, 1]
    V2 = np.vstack([V, [(V[a] + V[b]) / 2], [[9.0, 9.0, 9.0]]])
    F2 = np.vstack([F, F[5], [[a, len(V), b]]])
    return V, F, V2, F2


def test_repairs_are_counted_and_strict_refuses():
    V, F, V2, F2 = _defective_tube()
    m = hs.Mesh(V2, F2)
    r = m.repairs
    assert (r["duplicate_faces"], r["degenerate_faces"], r["unreferenced_vertices"]) == (1, 1, 2)
    assert (m.n_vertices, m.n_faces) == (len(V2), len(F2))
    assert (m.repaired.n_vertices, m.repaired.n_faces) == (len(V), len(F))
    with pytest.raises(hs.HarmsegError, match="invalid mesh"):
        hs.Mesh(V2, F2, strict=True)
    assert hs.Mesh(V, F).repairs == {**{k: 0 for k in r}, "components": 1}


def test_labels_and_strokes_address_the_file():
    V, F, V2, F2 = _defective_tube()
    top, bottom = int(np.argmax(V[:, 2])), int(np.argmin(V[:, 2]))
    clean = hs.Segmenter(hs.Mesh(V, F), preset="paper")
    clean.add_stroke([top, bottom])
    s = hs.Segmenter(hs.Mesh(V2, F2), preset="paper")
    seg = s.add_stroke([top, bottom])
    assert seg.labels.shape == (len(F2),) and s.labels.shape == (len(F2),)
    np.testing.assert_array_equal(s.labels[: len(F)], clean.labels)
    assert s.labels[len(F)] == s.labels[5], "a duplicate takes its twin's label"
    assert s.labels[len(F) + 1] in (s.labels[0],), "the zero-area face takes its neighbour's label"
    assert seg.field.shape == (len(V2),)
    assert s.cuts == [[[top, bottom]]]
    with pytest.raises(hs.HarmsegError, match="no face"):
        s.propose([[len(V2) - 1, top]])


def test_maps_round_trip():
    V, F = _octahedron()
    F = np.vstack([F, F[:1]])  # a duplicate
    V = np.vstack([V, V[:1]])  # an unreferenced copy of vertex 0 (welded into it)
    m = hs.Mesh(V, F)
    f2r, r2f = m.file_to_repaired_face, m.repaired_to_file_face
    assert list(f2r) == list(range(8)) + [-1]
    assert list(r2f) == list(range(8))
    v2r = m.file_to_repaired_vertex
    assert v2r[6] == 0, "the welded copy maps to vertex 0"
    np.testing.assert_array_equal(m.repaired.vertices, m.vertices[m.repaired_to_file_vertex])


def test_trimesh_round_trip():
    trimesh = require("trimesh", "trimesh (pip install trimesh) is needed for this check")
    V, F = meshes.tube(12, 20)
    tm = trimesh.Trimesh(V, F, process=False)
    m = hs.Mesh.from_trimesh(tm)
    np.testing.assert_array_equal(m.vertices, V)
    s = hs.Segmenter(m, preset="paper")
    s.add_stroke([int(np.argmax(V[:, 2])), int(np.argmin(V[:, 2]))])
    back = m.to_trimesh(s.labels)
    np.testing.assert_array_equal(back.faces, F)
    np.testing.assert_array_equal(back.face_attributes["label"], s.labels)
    with pytest.raises(hs.HarmsegError):
        m.to_trimesh([0, 1])
