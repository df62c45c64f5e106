"""harmseg against libigl (an independent implementation).

* Cotangent weights (METHOD.md sec. 2): ``w_ij = 1/2 (cot a_ij + cot b_ij)``. libigl's ``cotmatrix`` is
  the stiffness matrix ``C`` with ``C_ij = +1/2 (cot a + cot b)`` off the diagonal and
  ``C_ii = -sum_j C_ij`` (checked below on a hand-made quad), so ``W`` equals the off-diagonal part of
  ``C`` and the graph Laplacian ``D - W`` equals ``-C`` ("minus libigl's cotmatrix", METHOD.md sec. 2).
* The ``dirichlet`` field with cotangent weights equals ``igl.harmonic(V, F, b, bc, 1)`` (METHOD.md
  sec. 4).
"""

import numpy as np
import pytest
import scipy.sparse as sp

import harmseg_rs as hs
import meshes
from conftest import require

igl = require("igl", "libigl (pip install libigl) is needed for these checks")


def _tube():
    return meshes.tube(12, 9, radius=0.7, length=3.0)


def _ellipsoid():
    return meshes.ellipsoid(2, 2.0, 1.0, 0.6)


def _teddy(psb):
    return meshes.load_off(str(psb / "off" / "161.off"))


def _offdiag(C):
    C = sp.csr_matrix(C, dtype=np.float64)
    return (C - sp.diags(C.diagonal())).tocsr()


def _check_cot(V, F):
    mesh = hs.Mesh(V, F)
    W = hs.edge_weights(mesh, kind="cotangent")
    assert sp.issparse(W)
    n = len(V)
    assert W.shape == (n, n)
    W = sp.csr_matrix(W, dtype=np.float64)
    C = igl.cotmatrix(V, F)
    O = _offdiag(C)
    scale = abs(O).max()
    assert scale > 0
    # the weights are the off-diagonal of libigl's cotmatrix
    assert abs(W - O).max() <= 1e-12 * scale
    # no diagonal entries (j runs over N(i) only)
    assert np.all(W.diagonal() == 0)
    # nonzeros only on mesh edges
    E = np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    A = sp.csr_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
    A = ((A + A.T) > 0).astype(np.float64)
    Wc = W.tocoo()
    nz = Wc.data != 0
    assert np.all(A[Wc.row[nz], Wc.col[nz]] == 1)
    # D - W == -cotmatrix
    D = sp.diags(np.asarray(W.sum(axis=1)).ravel())
    assert abs((D - W) + sp.csr_matrix(C)).max() <= 1e-12 * scale * 10


def test_cotmatrix_sign_convention():
    """Hand check of libigl's convention (so the comparisons below mean what they say)."""
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.2]], dtype=np.float64)
    F = np.array([[0, 1, 2], [1, 3, 2]], dtype=np.int64)
    C = igl.cotmatrix(V, F).toarray()
    # edge (0, 1) is opposite the 45 degree angle at vertex 2 only: 1/2 cot(45) = 0.5
    assert C[0, 1] == pytest.approx(0.5, abs=1e-14)
    W = hs.edge_weights(hs.Mesh(V, F), kind="cotangent").toarray()
    assert W[0, 1] == pytest.approx(0.5, abs=1e-14)
    assert W[0, 2] == pytest.approx(0.5, abs=1e-14)
    assert W[0, 3] == 0
    # edge (1, 2) has two opposite angles: 90 degrees at 0 (cot 0) and the angle at 3
    a = V[1] - V[3]
    b = V[2] - V[3]
    cot3 = a.dot(b) / np.linalg.norm(np.cross(a, b))
    assert W[1, 2] == pytest.approx(0.5 * cot3, abs=1e-14)
    assert W[2, 1] == pytest.approx(0.5 * cot3, abs=1e-14)


def test_cotangent_weights_ellipsoid():
    _check_cot(*_ellipsoid())


def test_cotangent_weights_tube():
    _check_cot(*_tube())


def test_cotangent_weights_teddy(psb):
    _check_cot(*_teddy(psb))


def _farthest_pairs(V, k):
    """k (start, end) vertex pairs far apart, computed from the geometry."""
    pairs = []
    axis = np.argmax(V.max(0) - V.min(0))
    order = np.argsort(V[:, axis], kind="stable")
    for i in range(k):
        pairs.append([int(order[-1 - 3 * i]), int(order[3 * i])])
    return pairs


def _check_harmonic(V, F, strokes):
    mesh = hs.Mesh(V, F)
    u = hs.harmonic_field(mesh, strokes, formulation="dirichlet", kind="cotangent", preset="paper")
    u = np.asarray(u)
    assert u.shape == (len(V),)
    assert np.all(np.isfinite(u))
    starts = sorted({s[0] for s in strokes})
    ends = sorted({s[-1] for s in strokes})
    b = np.array(starts + ends, dtype=np.int64)
    bc = np.array([1.0] * len(starts) + [0.0] * len(ends), dtype=np.float64).reshape(-1, 1)
    ref = np.asarray(igl.harmonic(V, F, b, bc, 1)).reshape(-1)
    scale = max(1.0, np.abs(ref).max())
    assert np.abs(u - ref).max() <= 1e-8 * scale
    # the constraints hold exactly
    assert np.all(u[starts] == 1.0)
    assert np.all(u[ends] == 0.0)


def test_dirichlet_cotangent_equals_igl_harmonic_ellipsoid():
    V, F = _ellipsoid()
    _check_harmonic(V, F, _farthest_pairs(V, 1))


def test_dirichlet_cotangent_equals_igl_harmonic_ellipsoid_two_strokes():
    V, F = _ellipsoid()
    p = _farthest_pairs(V, 2)
    # strokes with an interior vertex too (only the two ends constrain the field)
    mid = int(np.argmin(np.abs(V[:, 0])))
    strokes = [[p[0][0], mid, p[0][1]], p[1]]
    _check_harmonic(V, F, strokes)


def test_dirichlet_cotangent_equals_igl_harmonic_tube():
    V, F = _tube()
    n_around = 12
    top = len(V) - n_around  # vertex 0 of the top ring
    _check_harmonic(V, F, [[top + 3, 0]])


def test_dirichlet_cotangent_equals_igl_harmonic_teddy(psb):
    V, F = _teddy(psb)
    _check_harmonic(V, F, _farthest_pairs(V, 1))
