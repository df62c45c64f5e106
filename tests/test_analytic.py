"""Analytic checks: results known in closed form on simple meshes (no reference implementation).

* Laplacian rows sum to 0 (METHOD.md sec. 3) and ``L = I - D^-1 W`` from ``edge_weights``.
* Isolines (METHOD.md sec. 5) of linear fields on a flat grid and on a tube have known lengths:
  on a grid ``[0, sx] x [0, sy]`` the level set of ``u = x / sx`` is the straight segment ``x = tau sx``
  of length ``sy`` (open); on a tube of ``n`` vertices around and radius ``r`` whose rings are aligned,
  every quad between two rings is crossed along a chord, so the level set of ``u = z / length`` is a
  closed regular n-gon of perimeter ``2 n r sin(pi / n)`` at ``z = tau length``.
* The least-squares field along a tube and a binary cut of a flat strip.
"""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

import harmseg_rs as hs
import meshes

KINDS = ["uniform", "cotangent", "concavity"]


def _mesh_cases():
    return {
        "grid": meshes.grid_plane(6, 5, 1.5, 1.0),
        "tube": meshes.tube(10, 7, radius=0.8, length=3.0),
        "icosphere": meshes.icosphere(2, 1.0),
        "ellipsoid": meshes.ellipsoid(2, 2.0, 1.0, 0.7),
        "capsule": meshes.capsule(12, 6, 3, 1.0, 3.0),
    }


MESH_CASES = _mesh_cases()


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", sorted(MESH_CASES))
def test_laplacian_rows_sum_to_zero(name, kind):
    V, F = MESH_CASES[name]
    mesh = hs.Mesh(V, F)
    L = hs.laplacian(mesh, kind=kind)
    assert sp.issparse(L)
    n = len(V)
    assert L.shape == (n, n)
    L = sp.csr_matrix(L, dtype=np.float64)
    rows = np.asarray(L.sum(axis=1)).ravel()
    assert np.abs(rows).max() <= 1e-12
    assert np.allclose(L.diagonal(), 1.0, atol=1e-14, rtol=0)
    # L = I - D^-1 W with W from edge_weights
    W = sp.csr_matrix(hs.edge_weights(mesh, kind=kind), dtype=np.float64)
    d = np.asarray(W.sum(axis=1)).ravel()
    assert np.all(d > 0)
    expect = sp.identity(n, format="csr") - sp.diags(1.0 / d) @ W
    assert abs(L - expect).max() <= 1e-12


@pytest.mark.parametrize("name", sorted(MESH_CASES))
def test_uniform_weights_are_adjacency(name):
    V, F = MESH_CASES[name]
    W = sp.csr_matrix(hs.edge_weights(hs.Mesh(V, F), kind="uniform"), dtype=np.float64)
    n = len(V)
    E = np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    A = sp.csr_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
    A = ((A + A.T) > 0).astype(np.float64)
    assert abs(W - A).max() == 0


def test_concavity_weights_flat_plane_are_one():
    """On a flat plane all normals agree (alpha = 0 -> wn = 1) and k_ij = 0 (wc = 1): every w_ij = 1."""
    V, F = meshes.grid_plane(5, 4, 2.0, 1.0)
    W = sp.csr_matrix(hs.edge_weights(hs.Mesh(V, F), kind="concavity"), dtype=np.float64)
    assert W.nnz > 0
    assert np.allclose(W.data[W.data != 0], 1.0, atol=1e-12, rtol=0)
    # and the number of stored positive entries is twice the number of edges
    E = np.sort(np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    n_edges = len(np.unique(E, axis=0))
    assert np.count_nonzero(W.data) == 2 * n_edges


# ---------------------------------------------------------------- isolines on a grid plane

def test_plane_isoline_straight_open():
    nx, ny, sx, sy = 8, 5, 2.0, 1.3
    V, F = meshes.grid_plane(nx, ny, sx, sy)
    mesh = hs.Mesh(V, F)
    u = V[:, 0] / sx
    # values between vertex columns (columns at i / nx)
    values = [(i + 0.37) / nx for i in range(nx)]
    lines = hs.isolines(mesh, u, values)
    for tau in values:
        comps = [ln for ln in lines if ln.value == tau]
        assert len(comps) == 1, f"tau={tau}: {len(comps)} components"
        ln = comps[0]
        assert not ln.closed
        assert ln.component == 0
        assert abs(ln.length - sy) <= 1e-12
        P = np.asarray(ln.points)
        assert P.ndim == 2 and P.shape[1] == 3
        assert np.abs(P[:, 0] - tau * sx).max() <= 1e-12
        assert np.abs(P[:, 2]).max() == 0
        # the polyline spans the plane's height, from one border to the other
        assert min(P[0, 1], P[-1, 1]) <= 1e-12
        assert max(P[0, 1], P[-1, 1]) >= sy - 1e-12
        # length equals the sum of the polyline's segments
        seg = np.linalg.norm(np.diff(P, axis=0), axis=1).sum()
        assert abs(seg - ln.length) <= 1e-12


def test_plane_isoline_through_vertex_column():
    """A value equal to a vertex column (those vertices count as "above") still gives the segment x = tau sx."""
    nx, ny, sx, sy = 8, 5, 2.0, 1.3
    V, F = meshes.grid_plane(nx, ny, sx, sy)
    mesh = hs.Mesh(V, F)
    u = V[:, 0] / sx
    values = [3 / 8, 5 / 8]
    lines = hs.isolines(mesh, u, values)
    for tau in values:
        comps = [ln for ln in lines if ln.value == tau]
        assert len(comps) >= 1
        total = sum(ln.length for ln in comps)
        assert abs(total - sy) <= 1e-12
        for ln in comps:
            P = np.asarray(ln.points)
            assert np.abs(P[:, 0] - tau * sx).max() <= 1e-12


def test_plane_isoline_value_outside_field_is_empty():
    V, F = meshes.grid_plane(4, 4, 1.0, 1.0)
    u = V[:, 0]
    lines = hs.isolines(hs.Mesh(V, F), u, [1.5, -0.5])
    assert len(lines) == 0


# ---------------------------------------------------------------- isolines on a tube

def _ngon(n, r):
    return 2 * n * r * np.sin(np.pi / n)


@pytest.mark.parametrize("n_around", [3, 7, 16])
def test_tube_isoline_rings(n_around):
    n_along, r, length = 9, 0.75, 2.5
    V, F = meshes.tube(n_around, n_along, radius=r, length=length)
    mesh = hs.Mesh(V, F)
    u = V[:, 2] / length
    # ring k at u = k / (n_along - 1) = k / 8: values strictly between rings
    values = [(k + f) / (n_along - 1) for k in range(n_along - 1) for f in (0.1, 0.5, 0.93)]
    lines = hs.isolines(mesh, u, values)
    for tau in values:
        comps = [ln for ln in lines if ln.value == tau]
        assert len(comps) == 1, f"tau={tau}: {len(comps)} components"
        ln = comps[0]
        assert ln.closed
        assert abs(ln.length - _ngon(n_around, r)) <= 1e-12
        P = np.asarray(ln.points)
        assert np.abs(P[:, 2] - tau * length).max() <= 1e-12
        # every point lies on a chord of the n-gon, inside the circle
        rad = np.hypot(P[:, 0], P[:, 1])
        assert np.all(rad <= r + 1e-12)
        assert np.all(rad >= r * np.cos(np.pi / n_around) - 1e-12)
        # closed: the length includes the closing segment, the first point is not repeated
        seg = np.linalg.norm(np.diff(np.vstack([P, P[:1]]), axis=0), axis=1).sum()
        assert abs(seg - ln.length) <= 1e-12
        assert np.linalg.norm(P[0] - P[-1]) > 1e-9


def test_tube_isoline_on_vertex_rings():
    """Values exactly on an interior vertex ring (its vertices count as "above"): the ring itself."""
    n_around, n_along, r, length = 9, 5, 1.1, 2.0
    V, F = meshes.tube(n_around, n_along, radius=r, length=length)
    mesh = hs.Mesh(V, F)
    u = V[:, 2] / length
    values = [k / (n_along - 1) for k in range(1, n_along - 1)]
    lines = hs.isolines(mesh, u, values)
    for tau in values:
        comps = [ln for ln in lines if ln.value == tau]
        assert len(comps) == 1, f"tau={tau}: {len(comps)} components"
        ln = comps[0]
        assert ln.closed
        assert abs(ln.length - _ngon(n_around, r)) <= 1e-12
        P = np.asarray(ln.points)
        assert np.abs(P[:, 2] - tau * length).max() <= 1e-12


def test_tube_linear_field_even_rings():
    """A field linear along a tube gives evenly spaced rings at the 15 candidate values i / 16."""
    n_around, n_along, r, length = 12, 10, 0.6, 4.0  # rings at k / 9: never equal to i / 16
    V, F = meshes.tube(n_around, n_along, radius=r, length=length)
    mesh = hs.Mesh(V, F)
    u = V[:, 2] / length
    values = [i / 16 for i in range(1, 16)]
    lines = hs.isolines(mesh, u, values)
    zs = []
    for tau in values:
        comps = [ln for ln in lines if ln.value == tau]
        assert len(comps) == 1
        ln = comps[0]
        assert ln.closed
        P = np.asarray(ln.points)
        assert np.abs(P[:, 2] - tau * length).max() <= 1e-12
        assert abs(ln.length - _ngon(n_around, r)) <= 1e-12
        zs.append(P[:, 2].mean())
    gaps = np.diff(zs)
    assert np.abs(gaps - length / 16).max() <= 1e-12


def test_isolines_components_numbered_per_value():
    V, F = meshes.tube(8, 6, radius=1.0, length=2.0)
    u = V[:, 2] / 2.0
    values = [0.2, 0.45, 0.7]
    lines = hs.isolines(hs.Mesh(V, F), u, values)
    assert sorted({ln.value for ln in lines}) == values
    for tau in values:
        assert sorted(ln.component for ln in lines if ln.value == tau) == [0]


# ---------------------------------------------------------------- fields

@pytest.mark.parametrize("kind", KINDS)
def test_least_squares_field_along_tube(kind):
    n_around, n_along, length = 12, 13, 4.0
    V, F = meshes.tube(n_around, n_along, radius=0.7, length=length)
    mesh = hs.Mesh(V, F)
    start = (n_along - 1) * n_around + 2  # a vertex of the top ring
    end = 5  # a vertex of the bottom ring
    u = np.asarray(hs.harmonic_field(mesh, [[start, end]], kind=kind, preset="paper"))
    assert u.shape == (len(V),)
    assert np.all(np.isfinite(u))
    assert u[start] > 0.99
    assert u[end] < 0.01
    assert u.min() >= -0.05 and u.max() <= 1.05
    ring_mean = u.reshape(n_along, n_around).mean(axis=1)
    assert ring_mean[-1] > ring_mean[0]


@pytest.mark.parametrize("kind", KINDS)
def test_dirichlet_field_along_tube(kind):
    """Dirichlet (harmonic) field: maximum principle, values in [0, 1] (positive weights on this tube)."""
    n_around, n_along, length = 12, 13, 4.0
    V, F = meshes.tube(n_around, n_along, radius=0.7, length=length)
    mesh = hs.Mesh(V, F)
    start = (n_along - 1) * n_around + 2
    end = 5
    u = np.asarray(hs.harmonic_field(mesh, [[start, end]], formulation="dirichlet", kind=kind, preset="paper"))
    assert u[start] == 1.0 and u[end] == 0.0
    assert u.min() >= -1e-12 and u.max() <= 1 + 1e-12
    ring_mean = u.reshape(n_along, n_around).mean(axis=1)
    assert np.all(np.diff(ring_mean) > 0)


def test_dirichlet_field_is_harmonic_at_free_vertices():
    """(D' - W') u = 0 at every unconstrained vertex, W' the symmetrized weights (METHOD.md sec. 4)."""
    V, F = meshes.ellipsoid(2, 1.5, 1.0, 0.8)
    mesh = hs.Mesh(V, F)
    p, q = int(np.argmax(V[:, 0])), int(np.argmin(V[:, 0]))
    for kind in KINDS:
        u = np.asarray(hs.harmonic_field(mesh, [[p, q]], formulation="dirichlet", kind=kind, preset="paper"))
        W = sp.csr_matrix(hs.edge_weights(mesh, kind=kind), dtype=np.float64)
        Ws = 0.5 * (W + W.T)
        r = np.asarray(Ws.sum(axis=1)).ravel() * u - Ws @ u
        free = np.ones(len(V), bool)
        free[[p, q]] = False
        assert np.abs(r[free]).max() <= 1e-9, kind


# ---------------------------------------------------------------- binary cut of a strip

def _face_components(F, mask):
    """Number of edge-connected components of the faces in mask."""
    idx = np.flatnonzero(mask)
    sub = F[idx]
    E = np.vstack([sub[:, [0, 1]], sub[:, [1, 2]], sub[:, [2, 0]]])
    E = np.sort(E, axis=1)
    fid = np.tile(np.arange(len(idx)), 3)
    order = np.lexsort((E[:, 1], E[:, 0]))
    E, fid = E[order], fid[order]
    same = np.all(E[1:] == E[:-1], axis=1)
    a, b = fid[:-1][same], fid[1:][same]
    k = len(idx)
    A = sp.csr_matrix((np.ones(len(a)), (a, b)), shape=(k, k))
    return connected_components(A, directed=False)[0]


def test_segment_strip_two_connected_sides():
    nx, ny, sx, sy = 40, 4, 10.0, 1.0
    V, F = meshes.grid_plane(nx, ny, sx, sy)
    mesh = hs.Mesh(V, F)
    mid = ny // 2
    left = mid * (nx + 1) + 0
    right = mid * (nx + 1) + nx
    assert V[left, 0] == 0.0 and V[right, 0] == sx
    seg = hs.segment(mesh, [[left, right]], preset="paper")
    labels = np.asarray(seg.labels)
    assert labels.shape == (len(F),)
    assert set(np.unique(labels).tolist()) == {0, 1}
    for lab in (0, 1):
        assert _face_components(F, labels == lab) == 1, f"side {lab} not edge-connected"
    start_faces = np.any(F == left, axis=1)
    end_faces = np.any(F == right, axis=1)
    assert np.all(labels[start_faces] == 1)
    assert np.all(labels[end_faces] == 0)
    # the cut runs across the strip: the start side is to the left of the end side
    cx = V[F].mean(axis=1)[:, 0]
    assert cx[labels == 1].max() < cx[labels == 0].max()
    assert cx[labels == 1].min() < cx[labels == 0].min()
    # candidates: a subset of i / 16 in increasing order, chosen = argmin score
    vals = np.asarray(seg.values)
    assert len(vals) >= 1
    assert np.all(np.diff(vals) > 0)
    allowed = np.arange(1, 16) / 16
    assert all(np.min(np.abs(allowed - v)) <= 1e-15 for v in vals)
    score = np.asarray(seg.score)
    assert seg.chosen == int(np.argmin(score))
    assert np.allclose(score, np.asarray(seg.centreness) * np.asarray(seg.concavity), rtol=0, atol=1e-12)
    # the cut is one open line crossing the strip
    assert len(seg.cut) == 1
    assert not seg.cut[0].closed
    assert abs(seg.cut[0].value - vals[seg.chosen]) <= 1e-15
    assert len(seg.radii) == len(vals) == len(seg.centreness) == len(seg.concavity) == len(score)
    # r = l / (2 pi), l the length of the chosen level set's counting components
    length = sum(ln.length for ln in seg.cut)
    assert abs(np.asarray(seg.radii)[seg.chosen] * 2 * np.pi - length) <= 1e-12 * max(1.0, length)
    # the cut line crosses the whole strip: at least its height long
    assert length >= sy - 1e-9
    # the field is the least-squares field of the stroke (same defaults)
    u = np.asarray(hs.harmonic_field(mesh, [[left, right]], preset="paper"))
    assert np.abs(np.asarray(seg.field) - u).max() <= 1e-12


def test_segment_parameters_n_isolines_and_t():
    nx, ny = 30, 4
    V, F = meshes.grid_plane(nx, ny, 6.0, 1.0)
    mesh = hs.Mesh(V, F)
    mid = ny // 2
    stroke = [mid * (nx + 1), mid * (nx + 1) + nx]
    seg = hs.segment(mesh, [stroke], n_isolines=7, preset="paper")
    vals = np.asarray(seg.values)
    allowed = np.arange(1, 8) / 8
    assert 1 <= len(vals) <= 7
    assert all(np.min(np.abs(allowed - v)) <= 1e-15 for v in vals)
    # t given: centre-ness exp(-(i - t)^2 / (2 t^2)) over the candidates i = 1..N'
    seg = hs.segment(mesh, [stroke], t=3.0, preset="paper")
    n = len(seg.values)
    i = np.arange(1, n + 1)
    assert np.abs(np.asarray(seg.centreness) - np.exp(-((i - 3.0) ** 2) / 18.0)).max() <= 1e-12
    # t = None: t = N' / 2, and the scores are those of score_isolines on the radii
    seg = hs.segment(mesh, [stroke], preset="paper")
    cen, lam, sc = (np.asarray(a) for a in hs.score_isolines(np.asarray(seg.radii)))
    assert np.abs(np.asarray(seg.centreness) - cen).max() <= 1e-12
    assert np.abs(np.asarray(seg.concavity) - lam).max() <= 1e-12
    assert np.abs(np.asarray(seg.score) - sc).max() <= 1e-12
