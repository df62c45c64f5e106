"""Bad inputs raise ``hs.HarmsegError`` (a ``ValueError``) whose message names the problem
(CHOICES.md "Mesh", "Strokes and paths"; METHOD.md sec. 4; pyapi: "raised for every bad input"),
and valid inputs never give NaN.
"""

import numpy as np
import pytest

import harmseg_rs as hs
import meshes


def _raises(words, fn, *args, **kwargs):
    """fn(*args, **kwargs) raises HarmsegError and its message holds one of the words (any case)."""
    with pytest.raises(hs.HarmsegError) as info:
        fn(*args, **kwargs)
    msg = str(info.value).lower()
    assert msg.strip(), "empty error message"
    assert any(w.lower() in msg for w in words), f"message {msg!r} names none of {words}"
    return info.value


def _tet():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=np.float64)
    F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]], dtype=np.int64)
    return V, F


def test_error_type():
    assert isinstance(hs.HarmsegError, type)
    assert issubclass(hs.HarmsegError, ValueError)
    assert issubclass(hs.HarmsegError, Exception)


def test_valid_tet_is_accepted():
    V, F = _tet()
    m = hs.Mesh(V, F)
    assert m.n_vertices == 4 and m.n_faces == 4


# ---------------------------------------------------------------- mesh validation

def test_face_index_out_of_range():
    V, F = _tet()
    F = F.copy()
    F[2, 1] = 4
    _raises(["range", "index", "out of", "bound"], hs.Mesh, V, F)


def test_face_index_negative():
    V, F = _tet()
    F = F.copy()
    F[1, 0] = -1
    _raises(["range", "index", "negative", "out of", "bound"], hs.Mesh, V, F)


def test_nan_coordinate():
    V, F = _tet()
    V = V.copy()
    V[2, 1] = np.nan
    _raises(["nan", "finite"], hs.Mesh, V, F)


@pytest.mark.parametrize("val", [np.inf, -np.inf])
def test_inf_coordinate(val):
    V, F = _tet()
    V = V.copy()
    V[3, 0] = val
    _raises(["inf", "finite"], hs.Mesh, V, F)


def test_face_repeats_vertex():
    V, F = meshes.tube(6, 3)
    F = F.copy()
    F[4] = [F[4, 0], F[4, 1], F[4, 0]]
    _raises(["repeat", "degenerate", "duplicate", "same vertex", "twice"], hs.Mesh, V, F, strict=True)
    m = hs.Mesh(V, F)
    assert m.repairs["degenerate_faces"] == 1 and m.n_faces == len(F) and m.repaired.n_faces == len(F) - 1


def test_zero_area_face():
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], dtype=np.float64)
    F = np.array([[0, 1, 2], [0, 1, 3]], dtype=np.int64)
    _raises(["area", "degenerate", "collinear"], hs.Mesh, V, F, strict=True)
    m = hs.Mesh(V, F)
    assert m.repairs["degenerate_faces"] == 1 and m.repairs["unreferenced_vertices"] == 1
    assert list(m.file_to_repaired_face) == [-1, 0]


def test_non_manifold_edge():
    # three triangles on edge (0, 1)
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=np.float64)
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]], dtype=np.int64)
    _raises(["manifold"], hs.Mesh, V, F, strict=True)
    m = hs.Mesh(V, F)
    assert m.repairs["non_manifold_edges"] == 1 and m.repaired.n_components == 2


def test_unreferenced_vertex():
    V, F = _tet()
    V = np.vstack([V, [[5.0, 5.0, 5.0]]])
    _raises(["unreferenced", "unused", "referenced", "isolated", "no face"], hs.Mesh, V, F, strict=True)
    m = hs.Mesh(V, F)
    assert m.repairs["unreferenced_vertices"] == 1 and m.n_vertices == 5 and m.repaired.n_vertices == 4
    assert list(m.file_to_repaired_vertex) == [0, 1, 2, 3, -1]


@pytest.mark.parametrize("shape", [(4, 4), (12,), (4, 2), (2, 2, 3)])
def test_faces_bad_shape(shape):
    V, F = _tet()
    G = np.zeros(shape, dtype=np.int64)
    flat = F.ravel()
    G.ravel()[:] = flat[: G.size] if G.size <= flat.size else np.resize(flat, G.size)
    _raises(["shape", "face", "(m, 3)", "column", "dimension"], hs.Mesh, V, G)


@pytest.mark.parametrize("shape", [(4, 2), (4, 4), (12,), (2, 2, 3)])
def test_vertices_bad_shape(shape):
    V, F = _tet()
    W = np.resize(V.ravel(), int(np.prod(shape))).reshape(shape)
    _raises(["shape", "vert", "(n, 3)", "column", "dimension"], hs.Mesh, W, F)


# ---------------------------------------------------------------- strokes

def _sphere():
    V, F = meshes.icosphere(2, 1.0)
    return hs.Mesh(V, F), V


def _field(mesh, strokes):
    return hs.harmonic_field(mesh, strokes, preset="paper")


def _field_dirichlet(mesh, strokes):
    return hs.harmonic_field(mesh, strokes, formulation="dirichlet", preset="paper")


def _segment(mesh, strokes):
    return hs.segment(mesh, strokes, preset="paper")


def _segmenter(mesh, strokes):
    s = hs.Segmenter(mesh, preset="paper")
    for st in strokes:
        s.add_stroke(st)


FUNCS = [_field, _field_dirichlet, _segment]
FUNC_IDS = ["field_ls", "field_dirichlet", "segment"]


@pytest.mark.parametrize("fn", FUNCS + [_segmenter], ids=FUNC_IDS + ["segmenter"])
def test_stroke_ends_coincide(fn):
    mesh, V = _sphere()
    p = int(np.argmax(V[:, 0]))
    mid = int(np.argmax(V[:, 2]))
    _raises(["same", "coincid", "equal", "identical", "distinct", "p == q"], fn, mesh, [[p, mid, p]])


@pytest.mark.parametrize("fn", FUNCS + [_segmenter], ids=FUNC_IDS + ["segmenter"])
def test_stroke_of_one_vertex(fn):
    mesh, _ = _sphere()
    _raises(["least", "2", "two", "short", "vertices"], fn, mesh, [[3]])


@pytest.mark.parametrize("fn", FUNCS + [_segmenter], ids=FUNC_IDS + ["segmenter"])
def test_stroke_vertex_out_of_range(fn):
    mesh, V = _sphere()
    n = len(V)
    _raises(["range", "index", "out of", "bound", "invalid vertex"], fn, mesh, [[0, n]])
    _raises(["range", "index", "out of", "bound", "invalid vertex", "negative"], fn, mesh, [[-1, 5]])


def test_stroke_path_vertex_out_of_range():
    mesh, V = _sphere()
    _raises(["range", "index", "out of", "bound", "invalid vertex"], hs.stroke_path, mesh, [0, len(V) + 3])
    _raises(["range", "index", "out of", "bound", "invalid vertex"], hs.stroke_path, mesh,
            [0, len(V), 7])


@pytest.mark.parametrize("fn", FUNCS + [_segmenter], ids=FUNC_IDS + ["segmenter"])
def test_stroke_on_two_components(fn):
    V, F = meshes.two_spheres(1, 1.0, 3.0)
    mesh = hs.Mesh(V, F)
    n1 = len(V) // 2
    _raises(["component", "connected", "region"], fn, mesh, [[0, n1 + 2]])


def test_stroke_path_on_two_components():
    V, F = meshes.two_spheres(1, 1.0, 3.0)
    mesh = hs.Mesh(V, F)
    n1 = len(V) // 2
    _raises(["component", "connected", "path", "reach"], hs.stroke_path, mesh, [1, n1 + 1])


@pytest.mark.parametrize("fn", [_field, _field_dirichlet, _segment], ids=FUNC_IDS)
def test_vertex_both_start_and_end(fn):
    mesh, V = _sphere()
    a = int(np.argmax(V[:, 0]))
    b = int(np.argmin(V[:, 0]))
    c = int(np.argmax(V[:, 1]))
    _raises(["start", "end", "both"], fn, mesh, [[a, b], [c, a]])


def test_no_strokes():
    mesh, _ = _sphere()
    with pytest.raises(hs.HarmsegError):
        hs.segment(mesh, [], preset="paper")


# ---------------------------------------------------------------- files

def test_load_missing_file(tmp_path):
    p = tmp_path / "does_not_exist.off"
    _raises(["not found", "no such", "missing", "exist", "open", "read", "does_not_exist"],
            hs.Mesh.load, str(p))


def test_load_garbage_off(tmp_path):
    p = tmp_path / "garbage.off"
    p.write_text("this is not\nan OFF file at all\n\x01\x02 nonsense 12 x\n")
    _raises(["off", "parse", "invalid", "format", "header", "garbage", "expected"], hs.Mesh.load, str(p))


def test_load_truncated_off(tmp_path):
    p = tmp_path / "trunc.off"
    p.write_text("OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n")
    _raises(["off", "parse", "invalid", "format", "face", "truncated", "expected", "end", "eof"],
            hs.Mesh.load, str(p))


def test_load_unknown_extension(tmp_path):
    p = tmp_path / "mesh.xyz"
    p.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    _raises(["extension", "format", "unsupported", "unknown", "xyz"], hs.Mesh.load, str(p))


def test_load_invalid_mesh_in_file(tmp_path):
    # a well-formed OFF whose face indexes past the vertices: mesh validation applies to files too
    p = tmp_path / "bad_index.off"
    p.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n")
    _raises(["range", "index", "out of", "bound"], hs.Mesh.load, str(p))


def test_save_unknown_extension(tmp_path):
    V, F = _tet()
    _raises(["extension", "format", "unsupported", "unknown", "xyz"], hs.Mesh(V, F).save,
            str(tmp_path / "out.xyz"))


def test_read_seg_missing(tmp_path):
    _raises(["not found", "no such", "missing", "exist", "open", "read", "nothere"], hs.read_seg,
            str(tmp_path / "nothere.seg"))


def test_read_seg_garbage(tmp_path):
    p = tmp_path / "bad.seg"
    p.write_text("0\n1\nbanana\n")
    _raises(["parse", "integer", "invalid", "label", "banana", "line"], hs.read_seg, str(p))


# ---------------------------------------------------------------- other arguments

def test_isolines_wrong_field_length():
    V, F = meshes.grid_plane(3, 3)
    mesh = hs.Mesh(V, F)
    _raises(["length", "field", "size", "vert", "shape"], hs.isolines, mesh, np.zeros(len(V) - 1), [0.5])
    _raises(["length", "field", "size", "vert", "shape"], hs.isolines, mesh, np.zeros(len(V) + 2), [0.5])


def test_isolines_nan_field():
    V, F = meshes.grid_plane(3, 3)
    u = V[:, 0].copy()
    u[2] = np.nan
    _raises(["nan", "finite", "field"], hs.isolines, hs.Mesh(V, F), u, [0.5])


def test_score_isolines_empty():
    _raises(["empty", "radii", "least", "no "], hs.score_isolines, [])


@pytest.mark.parametrize("fn", ["edge_weights", "laplacian"])
def test_invalid_kind(fn):
    V, F = _tet()
    mesh = hs.Mesh(V, F)
    _raises(["kind", "bogus", "unknown"], getattr(hs, fn), mesh, kind="bogus")


def test_invalid_kind_field_and_segment():
    mesh, V = _sphere()
    st = [[int(np.argmax(V[:, 0])), int(np.argmin(V[:, 0]))]]
    _raises(["kind", "bogus", "unknown"], hs.harmonic_field, mesh, st, kind="bogus")
    _raises(["kind", "bogus", "unknown"], hs.segment, mesh, st, kind="bogus")
    _raises(["kind", "bogus", "unknown"], hs.Segmenter, mesh, kind="bogus")


def test_invalid_formulation():
    mesh, V = _sphere()
    st = [[int(np.argmax(V[:, 0])), int(np.argmin(V[:, 0]))]]
    _raises(["formulation", "nonsense", "unknown"], hs.harmonic_field, mesh, st, formulation="nonsense")
    _raises(["formulation", "nonsense", "unknown"], hs.segment, mesh, st, formulation="nonsense")
    _raises(["formulation", "nonsense", "unknown"], hs.Segmenter, mesh, formulation="nonsense")


def test_negative_sigma():
    mesh, V = _sphere()
    st = [[int(np.argmax(V[:, 0])), int(np.argmin(V[:, 0]))]]
    _raises(["sigma"], hs.edge_weights, mesh, kind="concavity", sigma=-0.5)
    _raises(["sigma"], hs.laplacian, mesh, kind="concavity", sigma=-0.5)
    _raises(["sigma"], hs.harmonic_field, mesh, st, sigma=-0.5)
    _raises(["sigma"], hs.segment, mesh, st, sigma=-0.5)
    _raises(["sigma"], hs.Segmenter, mesh, sigma=-0.5)


# ---------------------------------------------------------------- no NaN on valid input

VALID = {
    "icosphere": meshes.icosphere(2, 1.0),
    "ellipsoid": meshes.ellipsoid(2, 3.0, 1.0, 0.5),
    "tube": meshes.tube(10, 8, 0.5, 3.0),
    "capsule": meshes.capsule(12, 6, 3, 1.0, 3.0),
    "grid": meshes.grid_plane(8, 6, 2.0, 1.5),
}


@pytest.mark.parametrize("name", sorted(VALID))
@pytest.mark.parametrize("kind", ["uniform", "cotangent", "concavity"])
@pytest.mark.parametrize("formulation", ["least_squares", "dirichlet"])
def test_field_finite(name, kind, formulation):
    V, F = VALID[name]
    mesh = hs.Mesh(V, F)
    axis = int(np.argmax(V.max(0) - V.min(0)))
    p, q = int(np.argmax(V[:, axis])), int(np.argmin(V[:, axis]))
    u = np.asarray(hs.harmonic_field(mesh, [[p, q]], formulation=formulation, kind=kind, preset="paper"))
    assert u.shape == (len(V),)
    assert np.all(np.isfinite(u))
    assert u[p] > 0.99 and u[q] < 0.01
    W = hs.edge_weights(mesh, kind=kind)
    assert np.all(np.isfinite(W.data))
    L = hs.laplacian(mesh, kind=kind)
    assert np.all(np.isfinite(L.data))
    assert np.all(np.isfinite(np.asarray(hs.vertex_normals(mesh))))


@pytest.mark.parametrize("name", sorted(VALID))
def test_segment_finite(name):
    V, F = VALID[name]
    mesh = hs.Mesh(V, F)
    axis = int(np.argmax(V.max(0) - V.min(0)))
    p, q = int(np.argmax(V[:, axis])), int(np.argmin(V[:, axis]))
    seg = hs.segment(mesh, [[p, q]], preset="paper")
    for a in (seg.field, seg.values, seg.radii, seg.centreness, seg.concavity, seg.score):
        assert np.all(np.isfinite(np.asarray(a)))
    labels = np.asarray(seg.labels)
    assert set(np.unique(labels).tolist()) == {0, 1}


@pytest.mark.parametrize("formulation", ["least_squares", "dirichlet"])
def test_component_without_stroke_is_zero(formulation):
    """CHOICES.md: a component with no stroke vertex is pinned to 0, so its field is 0, never NaN."""
    V, F = meshes.two_spheres(1, 1.0, 3.0)
    mesh = hs.Mesh(V, F)
    n1 = len(V) // 2
    p = int(np.argmax(V[:n1, 2]))
    q = int(np.argmin(V[:n1, 2]))
    u = np.asarray(hs.harmonic_field(mesh, [[p, q]], formulation=formulation, kind="cotangent", preset="paper"))
    assert np.all(np.isfinite(u))
    assert np.abs(u[n1:]).max() <= 1e-9
    assert u[p] > 0.99 and u[q] < 0.01


def test_flat_vertex_normals_zero_alpha():
    """avg(alpha) = 0 on a flat plane: concavity weights are defined (wn = 1), not NaN."""
    V, F = meshes.grid_plane(4, 4)
    W = hs.edge_weights(hs.Mesh(V, F), kind="concavity")
    assert np.all(np.isfinite(W.data))


def test_segmenter_stroke_across_parts():
    """After a cut, a stroke whose ends lie in different parts is an InvalidStroke; the state is kept."""
    n_around, n_along = 10, 21
    V, F = meshes.tube(n_around, n_along, 0.5, 6.0)
    mesh = hs.Mesh(V, F)
    top = (n_along - 1) * n_around
    s = hs.Segmenter(mesh, preset="paper")
    s.add_stroke([top, 0])
    assert s.n_parts == 2
    before = np.asarray(s.labels).copy()
    # the top ring is on the start side, the bottom ring on the end side
    assert np.all(before[np.any(F == top + 5, axis=1)] == 1)
    assert np.all(before[np.any(F == 5, axis=1)] == 0)
    _raises(["part", "region", "component"], s.add_stroke, [top + 5, 5])
    assert s.n_parts == 2
    assert np.array_equal(np.asarray(s.labels), before)
    assert s.redo() is False


def test_a_huge_label_is_an_error_not_an_abort(tmp_path):
    """One label of 2**62 (or just above the face count) in otherwise valid labels: every
    function that takes labels refuses it with a message before allocating anything for it
    (issue 17: write_parts and simulate_strokes aborted the interpreter)."""
    mesh = hs.Mesh(*meshes.capsule())
    for huge in (2**62, mesh.n_faces):
        labels = np.zeros(mesh.n_faces, dtype=np.int64)
        labels[0] = huge
        calls = [
            lambda: hs.write_parts(mesh, labels, tmp_path / "parts"),
            lambda: hs.write_colored_ply(mesh, labels, tmp_path / "c.ply"),
            lambda: hs.simulate_strokes(mesh, labels),
            lambda: hs.Segmenter(mesh).reproduce(labels),
            lambda: hs.metrics.evaluate(mesh, labels, np.zeros(mesh.n_faces, dtype=np.int64)),
        ]
        for call in calls:
            _raises(["contiguous", "label"], call)
    assert not (tmp_path / "c.ply").exists() and not (tmp_path / "parts").exists()


@pytest.mark.parametrize("bad", [-1, -3, 2**70, 1.5, True])
def test_a_negative_or_huge_count_is_a_harmseg_error(bad):
    """Counts and indices (n_isolines, levels, rows, parts, labels, budgets) raise HarmsegError
    naming the argument, not OverflowError or TypeError (issue 17)."""
    mesh = hs.Mesh(*meshes.capsule())
    stroke = [[0, mesh.n_vertices - 1]]
    s = hs.Segmenter(mesh)
    seg = s.propose(stroke)
    calls = {
        "n_isolines": [lambda: hs.segment(mesh, stroke, n_isolines=bad),
                       lambda: hs.Segmenter(mesh, n_isolines=bad),
                       lambda: s.rescore(seg, n_isolines=bad)],
        "levels": [lambda: hs.Segmenter(mesh, levels=bad), lambda: seg.optimize_boundary(levels=bad)],
        "row": [lambda: s.choose_row(seg, bad)],
        "parts": [lambda: s.prepare([bad])],
        "label": [lambda: s.set_part(bad, "x")],
        "cache_budget": [lambda: setattr(s, "cache_budget", bad)],
        "one_ring_from": [lambda: setattr(s, "one_ring_from", bad)],
    }
    for name, fns in calls.items():
        for fn in fns:
            _raises([name], fn)
    # Nothing changed: the Segmenter still cuts.
    assert s.propose(stroke).labels.max() == 1


def test_vertex_normals_have_one_row_per_file_vertex():
    """Like ``Mesh.vertices``, labels and strokes, normals address the file's vertices: a vertex
    the repair dropped gets zeros, the others their normal on the repaired mesh (issue 17)."""
    V, F = meshes.capsule()
    clean = np.asarray(hs.vertex_normals(hs.Mesh(V, F)))
    m = hs.Mesh(np.vstack([V, [[9.0, 9.0, 9.0]]]), F)
    n = np.asarray(hs.vertex_normals(m))
    assert n.shape == (m.n_vertices, 3) == (len(V) + 1, 3)
    np.testing.assert_allclose(n[:-1], clean, atol=1e-12)
    assert np.all(n[-1] == 0.0)
