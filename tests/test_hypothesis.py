"""Property tests of the public Python API with hypothesis (issue 9 item 4): random vertex and face
arrays (NaN and infinite coordinates, huge and negative indices, degenerate and duplicate faces,
wrong shapes and dtypes), through ``Mesh(vertices, faces, strict=, weld=)``, ``Mesh.load``,
``mesh.repairs``, ``segment``, ``harmonic_field`` and ``Segmenter(...).propose / add_stroke``
with random strokes.

What must hold: a result or ``harmseg_rs.HarmsegError`` (a ``ValueError``), never another
exception or a crash, and nothing returned holds a NaN. Deterministic (``derandomize=True``) and
bounded (``max_examples``) so that CI time is fixed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import harmseg_rs as hs

SETTINGS = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

# Coordinates on a coarse grid (coincident vertices, degenerate faces), any float, non-finite.
coord = st.one_of(
    st.integers(-3, 3).map(lambda i: i * 0.5),
    st.floats(-10, 10, allow_nan=False),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e-308, 0.0, -0.0]),
)
finite_coord = st.one_of(st.integers(-3, 3).map(lambda i: i * 0.5), st.floats(-10, 10, allow_nan=False))


@st.composite
def arrays(draw, finite=False):
    """(vertices, faces): mostly well-formed, sometimes with odd ids, shapes or dtypes."""
    n = draw(st.integers(0, 24))
    c = finite_coord if finite else coord
    V = np.array(draw(st.lists(st.tuples(c, c, c), min_size=n, max_size=n)), dtype=np.float64).reshape(n, 3)
    m = draw(st.integers(0, 30))
    idx = st.integers(0, max(n - 1, 0))
    if not finite:
        idx = st.one_of(idx, idx, idx, st.sampled_from([-1, -(2**31), n, n + 1, 2**31, 2**62]))
    F = np.array(draw(st.lists(st.tuples(idx, idx, idx), min_size=m, max_size=m)), dtype=np.int64).reshape(m, 3)
    if not finite:
        shape = draw(st.integers(0, 12))
        if shape == 0:
            F = F.reshape(-1)  # a flat array
        elif shape == 1:
            V = V[:, :2]  # 2D vertices
        elif shape == 2:
            F = F.astype(np.float64)  # float faces
        elif shape == 3:
            F = F.astype(np.uint32) if (F >= 0).all() and (F < 2**32).all() else F
    return V, F


def _mesh(V, F, **kw):
    """The mesh, or None for an input refused with HarmsegError (any other exception fails)."""
    try:
        return hs.Mesh(V, F, **kw)
    except hs.HarmsegError as e:
        assert str(e), "an empty message"
        return None


def _check_repairs(m: hs.Mesh):
    r = m.repairs
    assert set(r) >= {"welded_vertices", "degenerate_faces", "duplicate_faces", "non_manifold_edges", "components"}
    assert all(isinstance(v, int) and v >= 0 for v in r.values()), r
    rep = m.repaired
    assert np.isfinite(rep.vertices).all()
    assert len(m.file_to_repaired_face) == m.n_faces
    assert len(m.repaired_to_file_face) == rep.n_faces
    assert len(m.file_to_repaired_vertex) == m.n_vertices
    # The maps agree: a file triangle kept in the operator maps to a face that maps back.
    f2r = np.asarray(m.file_to_repaired_face)
    r2f = np.asarray(m.repaired_to_file_face)
    kept = f2r >= 0
    assert (r2f[f2r[kept]] == np.flatnonzero(kept)).all()
    assert (kept.sum() + r["degenerate_faces"] + r["duplicate_faces"]) == m.n_faces


def _finite(x) -> bool:
    return bool(np.isfinite(np.asarray(x, dtype=np.float64)).all())


def _check_seg(m: hs.Mesh, seg):
    labels = np.asarray(seg.labels)
    assert labels.shape == (m.n_faces,)
    assert labels.min() >= 0
    for name in ("field", "values", "radii", "centreness", "concavity", "score"):
        assert _finite(getattr(seg, name)), name
    for line in seg.cut:
        assert _finite(line.points) and math.isfinite(line.length)


@settings(max_examples=400, **SETTINGS)
@given(arrays(), st.booleans(), st.booleans())
def test_mesh_from_arrays(arrays, strict, weld):
    V, F = arrays
    m = _mesh(V, F, strict=strict, weld=weld)
    if m is not None:
        assert m.n_faces == len(F.reshape(-1, 3)) and m.n_vertices == len(V)
        _check_repairs(m)


@st.composite
def strokes(draw, n):
    """Mostly one stroke of 2 to 4 distinct ids in range (a shuffled permutation: hypothesis'
    integers favour small values); sometimes odd ids (-1, n, 2**40), empty or short strokes."""
    if n >= 2 and draw(st.integers(0, 3)) > 0:
        perm = draw(st.permutations(list(range(n))))
        k = draw(st.integers(2, min(4, n)))
        out = [list(perm[:k])]
        if draw(st.booleans()) and n >= 2 * k:
            out.append(list(perm[k : 2 * k]))
        return out
    ids = st.one_of(st.integers(0, max(n - 1, 0)), st.sampled_from([-1, n, 2**40]))
    return draw(st.lists(st.lists(ids, max_size=4), max_size=3))


OUTCOMES: dict[str, int] = {}


def _call(fn, *args, **kw):
    """fn's result, or None for HarmsegError; another exception fails the test."""
    name = getattr(fn, "__name__", "call")
    try:
        out = fn(*args, **kw)
        OUTCOMES[name + " ok"] = OUTCOMES.get(name + " ok", 0) + 1
        return out
    except hs.HarmsegError as e:
        assert str(e)
        kind = str(e).split(":")[0].split(" '")[0]
        key = f"{name} error: {kind}"
        OUTCOMES[key] = OUTCOMES.get(key, 0) + 1
        return None
    except (TypeError, OverflowError) as e:
        # A stroke id that no integer type holds (-1, 2**40) may be refused by the conversion.
        assert "int" in str(e).lower() or "overflow" in str(e).lower(), repr(e)
        return None


@st.composite
def grid(draw):
    """A bumpy nx x ny grid, some faces removed, some duplicated or flipped, some vertices moved
    onto others: a surface with holes and defects, which strokes can cut."""
    nx, ny = draw(st.integers(2, 9)), draw(st.integers(2, 9))
    xs, ys = np.meshgrid(np.arange(nx + 1, dtype=np.float64), np.arange(ny + 1, dtype=np.float64))
    z = np.array(draw(st.lists(st.floats(-0.4, 0.4), min_size=xs.size, max_size=xs.size)))
    V = np.column_stack([xs.ravel(), ys.ravel(), z])
    F = []
    for j in range(ny):
        for i in range(nx):
            a, b, c, d = j * (nx + 1) + i, j * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i + 1, (j + 1) * (nx + 1) + i
            F += [[a, b, c], [a, c, d]]
    F = np.array(F, dtype=np.int64)
    keep = np.array(draw(st.lists(st.booleans(), min_size=len(F), max_size=len(F))))
    keep |= np.arange(len(F)) < 2
    F = F[keep | (np.arange(len(F)) % 5 != 0)]
    extra = draw(st.lists(st.tuples(st.integers(0, len(F) - 1), st.integers(0, 2)), max_size=4))
    for f, how in extra:
        t = F[f].copy()
        F = np.vstack([F, t[::-1] if how == 0 else t if how == 1 else [t[0], t[1], t[0]]])
    for a, b in draw(st.lists(st.tuples(st.integers(0, len(V) - 1), st.integers(0, len(V) - 1)), max_size=2)):
        V[a] = V[b]
    return V, F


@st.composite
def mesh_and_strokes(draw):
    V, F = draw(st.one_of(grid(), grid(), grid(), arrays(finite=True)))
    return V, F, draw(strokes(len(V)))


KINDS = st.sampled_from(["concavity", "cotangent", "uniform"])
FORMS = st.sampled_from(["least_squares", "dirichlet"])


@settings(max_examples=300, **SETTINGS)
@given(mesh_and_strokes(), KINDS, FORMS, st.integers(1, 20))
def test_segment_and_field(data, kind, formulation, n_isolines):
    V, F, S = data
    m = _mesh(V, F)
    if m is None:
        return
    seg = _call(hs.segment, m, S, kind=kind, formulation=formulation, n_isolines=n_isolines)
    if seg is not None:
        _check_seg(m, seg)
        assert set(np.unique(seg.labels)) <= {0, 1}
    u = _call(hs.harmonic_field, m, S, kind=kind, formulation=formulation)
    if u is not None:
        assert len(u) == m.n_vertices and _finite(u)


@settings(max_examples=200, **SETTINGS)
@given(mesh_and_strokes(), KINDS, st.sampled_from(["as_cut", "as_cut", "optimize", "exact"]))
def test_segmenter(data, kind, boundary):
    V, F, S = data
    m = _mesh(V, F)
    if m is None:
        return
    s = hs.Segmenter(m, kind=kind, boundary=boundary)
    for stroke in S:
        p = _call(s.propose, [stroke])
        if p is not None:
            _check_seg(m, p)
        seg = _call(s.add_stroke, stroke)
        if seg is not None:
            _check_seg(m, seg)
            assert (np.asarray(s.labels) == np.asarray(seg.labels)).all()
        assert len(s.labels) == m.n_faces and s.n_parts >= 1


@settings(max_examples=150, **SETTINGS)
@given(arrays(), st.sampled_from(["obj", "off", "ply"]), st.booleans())
def test_save_then_load(tmp_path_factory, arrays, ext, strict):
    """A mesh that loads from arrays saves and loads back (the same file triangles); random
    bytes in a mesh file give HarmsegError."""
    V, F = arrays
    m = _mesh(V, F)
    path = tmp_path_factory.mktemp("hyp") / f"m.{ext}"
    if m is not None:
        m.save(path)
        back = _call(hs.Mesh.load, path, strict=strict)
        if not strict:
            assert back is not None, "a saved mesh does not load"
        if back is not None:
            assert back.n_faces == m.n_faces
            _check_repairs(back)
    path.write_bytes(bytes(np.asarray(V, dtype=np.float64).tobytes()[:200]))
    _call(hs.Mesh.load, path)


def test_hypothesis_is_deterministic():
    """The settings above run a fixed set of examples (derandomize), so CI time is bounded."""
    assert SETTINGS["derandomize"] and SETTINGS["deadline"] is None


def test_zz_outcomes():
    """The random strokes reach the method: many segmentations succeed, not only refusals (runs
    after the properties above, in file order)."""
    print(OUTCOMES)
    if any(k.startswith("segment ") for k in OUTCOMES):
        assert OUTCOMES.get("segment ok", 0) >= 20, OUTCOMES
        assert OUTCOMES.get("add_stroke ok", 0) >= 20, OUTCOMES


if __name__ == "__main__":
    pytest.main([__file__, "-q"])
