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


def _space_order(V):
    """numpy reference of the order harmseg gives the vertices of a large clean file: each
    coordinate quantized to 21 bits in the bounding box's largest side, the bits interleaved
    (x lowest), ties by id."""
    lo = V.min(axis=0)
    scale = ((1 << 21) - 1) / (V.max(axis=0) - lo).max()
    q = ((V - lo) * scale).astype(np.uint64)
    code = np.zeros(len(V), dtype=np.uint64)
    for b in range(21):
        for a in range(3):
            code |= ((q[:, a] >> np.uint64(b)) & np.uint64(1)) << np.uint64(3 * b + a)
    return np.lexsort((np.arange(len(V)), code))


def test_a_large_clean_file_is_renumbered_along_space_and_cuts_the_same(tmp_path):
    V, F = meshes.tube(320, 330)
    V[:, :2] *= (1.0 - 0.5 * np.exp(-((V[:, 2] - 2.0) ** 2)))[:, None]  # a waist to cut at
    rng = np.random.default_rng(7)
    perm = rng.permutation(len(V))
    new_id = np.empty(len(V), dtype=np.int64)
    new_id[perm] = np.arange(len(V))
    Vs, Fs = V[perm], new_id[F][rng.permutation(len(F))]
    assert len(Vs) >= 100_000
    path = tmp_path / "tube.off"
    hs.Mesh(Vs, Fs).save(path)
    m = hs.Mesh.load(path)
    # The file's arrays and ids, nothing repaired; the method runs on the renumbered mesh.
    np.testing.assert_array_equal(m.vertices, Vs)
    np.testing.assert_array_equal(m.faces, Fs)
    assert all(v == 0 for k, v in m.repairs.items() if k != "components")
    order = m.repaired_to_file_vertex
    np.testing.assert_array_equal(order, _space_order(Vs))
    np.testing.assert_array_equal(m.file_to_repaired_vertex[order], np.arange(len(Vs)))
    rank = np.empty(len(Vs), dtype=np.int64)
    rank[order] = np.arange(len(Vs))
    np.testing.assert_array_equal(m.repaired_to_file_face, np.argsort(rank[Fs].min(axis=1), kind="stable"))
    np.testing.assert_array_equal(m.repaired.vertices, Vs[order])
    np.testing.assert_array_equal(m.repaired.faces, rank[Fs[m.repaired_to_file_face]])
    # A mesh from the same arrays keeps the caller's order; both cut the same file triangles.
    arrays = hs.Mesh(Vs, Fs)
    np.testing.assert_array_equal(arrays.repaired_to_file_vertex, np.arange(len(Vs)))
    stroke = [int(np.argmin(np.abs(Vs[:, 2] - 1.0))), int(np.argmin(np.abs(Vs[:, 2] - 3.0)))]
    a, b = hs.Segmenter(m).propose([stroke]), hs.Segmenter(arrays).propose([stroke])
    assert a.chosen == b.chosen
    np.testing.assert_array_equal(a.labels, b.labels)
    assert 0.2 < a.labels.mean() < 0.8, "not a cut across the tube"
    np.testing.assert_allclose(a.field, b.field, atol=1e-9)
