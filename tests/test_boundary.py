"""Boundary optimization, exact split, exports and sessions (METHOD.md section 8) from Python.

The minimum cut is checked against an independent max-flow solver (scipy.sparse.csgraph,
capacities scaled to integers) and against brute force on tiny bands.
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import maximum_flow

import harmseg_rs as hs
import meshes

SCALE = 1e6


def scipy_min_energy(cost_start, cost_end, pairs):
    """Minimum of sum E1 + sum pair weights over cut pairs, as an s-t max flow in integers.

    Source s = start side: cutting s->k (capacity cost_end[k]) puts k on the end side. With
    m_k = min of the two costs taken out first, E = flow / SCALE + sum m_k.
    """
    n = len(cost_start)
    cs, ce = np.asarray(cost_start), np.asarray(cost_end)
    m = np.minimum(cs, ce)
    s, t = n, n + 1
    rows, cols, caps = [], [], []
    for k in range(n):
        if ce[k] - m[k] > 0:
            rows.append(s), cols.append(k), caps.append(ce[k] - m[k])
        if cs[k] - m[k] > 0:
            rows.append(k), cols.append(t), caps.append(cs[k] - m[k])
    for k, l, w in pairs:
        rows += [k, l]
        cols += [l, k]
        caps += [w, w]
    caps = np.rint(np.asarray(caps) * SCALE).astype(np.int32)
    g = sp.csr_matrix((caps, (rows, cols)), shape=(n + 2, n + 2))
    g.sum_duplicates()
    flow = maximum_flow(g, s, t).flow_value
    return flow / SCALE + m.sum(), len(rows)


def energy(cost_start, cost_end, pairs, start):
    e = sum(cost_start[k] if start[k] else cost_end[k] for k in range(len(start)))
    return e + sum(w for k, l, w in pairs if start[k] != start[l])


def teddy_cut(psb):
    mesh = hs.Mesh.load(psb / "off" / "161.off")
    return mesh, hs.segment(mesh, [[8732, 13695]], preset="paper")


def test_min_cut_equals_scipy_max_flow_on_the_teddy(psb):
    mesh, seg = teddy_cut(psb)
    r = seg.optimize_boundary(levels=1)
    m, u, tau = r.mesh, r.field, seg.tau
    F = m.faces
    high = u[F].mean(axis=1) >= tau
    band = hs._core.refinement_band(m, u.tolist(), tau)
    faces, cs, ce, pairs, e, labels = hs._core.boundary_min_cut(m, u.tolist(), tau, band, high.tolist())
    assert len(faces) == sum(band) > 300
    assert abs(energy(cs, ce, pairs, labels) - e) < 1e-9
    ref, n_arcs = scipy_min_energy(cs, ce, pairs)
    # Rounding each capacity to 1/SCALE moves the optimum by at most n_arcs / (2 SCALE).
    assert abs(ref - e) <= n_arcs / (2 * SCALE) + 1e-9, (ref, e)


def test_min_cut_equals_brute_force_on_tiny_bands():
    V, F = meshes.grid_plane(4, 2, 4.0, 2.0)
    mesh = hs.Mesh(V, F)
    rng = np.random.default_rng(7)
    for trial in range(12):
        u = np.clip(V[:, 0] / 4.0 + 0.15 * rng.standard_normal(len(V)), 0, 1)
        tau = 0.5
        band = np.zeros(len(F), bool)
        band[rng.choice(len(F), size=10, replace=False)] = True
        side = u[F].mean(axis=1) >= tau
        lam = [0.0, 0.3, 1.0, 3.0][trial % 4]
        faces, cs, ce, pairs, e, labels = hs._core.boundary_min_cut(
            mesh, u.tolist(), tau, band.tolist(), side.tolist(), eta=0.5, lam=lam
        )
        best = min(energy(cs, ce, pairs, s) for s in itertools.product([False, True], repeat=len(faces)))
        assert abs(best - e) < 1e-12, (trial, best, e)


def test_optimized_teddy_boundary_is_shorter_and_keeps_the_parts(psb):
    mesh, seg = teddy_cut(psb)
    r = seg.optimize_boundary(levels=1, eta=0.5, lam=1.0)
    assert r.mesh.n_boundary_edges == 0
    # Euler characteristic unchanged.
    def euler(m):
        F = m.faces
        e = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
        return m.n_vertices - len(e) + m.n_faces
    assert euler(r.mesh) == euler(mesh) == 2
    # Original vertices first, unchanged; field unchanged there.
    np.testing.assert_array_equal(r.mesh.vertices[: mesh.n_vertices], mesh.vertices)
    np.testing.assert_array_equal(r.field[: mesh.n_vertices], seg.field)
    assert set(np.unique(r.labels)) == {0, 1}
    assert (r.original_labels != seg.labels).sum() < mesh.n_faces / 50
    assert len(r.parent_face) == r.mesh.n_faces and r.parent_face.max() < mesh.n_faces


def test_exact_split_boundary_is_the_isoline(psb):
    mesh, seg = teddy_cut(psb)
    x = seg.split_exact()
    F = x.mesh.faces
    V = x.mesh.vertices
    lab = x.labels
    # Boundary edges: shared by faces of different labels.
    e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    f = np.tile(np.arange(len(F)), 3)
    key = np.sort(e, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, f = key[order], f[order]
    same = (key[1:] == key[:-1]).all(axis=1)
    i = np.nonzero(same)[0]
    cut = lab[f[i]] != lab[f[i + 1]]
    bedges = key[i][cut]
    assert len(bedges) > 50
    np.testing.assert_allclose(x.field[bedges], seg.tau, atol=1e-12)
    length = np.linalg.norm(V[bedges[:, 0]] - V[bedges[:, 1]], axis=1).sum()
    iso = sum(c.length for c in seg.cut)
    assert abs(length - iso) < 1e-12 * iso
    pts = np.concatenate([c.points for c in seg.cut])
    verts = {tuple(p) for p in V[np.unique(bedges)]}
    assert all(tuple(p) in verts for p in pts)


def test_exports_round_trip(tmp_path, psb):
    mesh = hs.Mesh.load(psb / "off" / "161.off")
    s = hs.Segmenter(mesh, preset="paper")
    s.add_stroke([8732, 13695])
    labels = s.labels
    for ext in ("obj", "ply", "off"):
        paths = hs.write_parts(mesh, labels, tmp_path / ext, ext)
        assert len(paths) == 2
        for k, p in enumerate(paths):
            part = hs.Mesh.load(p)
            assert part.n_faces == (labels == k).sum()
            # The part's faces are the original faces, renumbered.
            F = mesh.faces[labels == k]
            np.testing.assert_array_equal(part.vertices[part.faces], mesh.vertices[F])
    hs.write_colored_ply(mesh, labels, tmp_path / "colored.ply")
    back = hs.Mesh.load(tmp_path / "colored.ply")
    np.testing.assert_array_equal(back.faces, mesh.faces)
    hs.write_seg(tmp_path / "l.seg", labels)
    np.testing.assert_array_equal(hs.read_seg(tmp_path / "l.seg"), labels)
    s.save_session(tmp_path / "s.json", psb / "off" / "161.off")
    doc = json.loads((tmp_path / "s.json").read_text())
    assert doc["format"] == "harmseg-session" and doc["version"] == 2
    assert [c["strokes"] for c in doc["cuts"]] == [[[8732, 13695]]]
    assert doc["cuts"][0]["row"] is None and doc["cuts"][0]["params"]["boundary"] == doc["params"]["boundary"]
    t = hs.Segmenter.load_session(tmp_path / "s.json")
    np.testing.assert_array_equal(t.labels, labels)
    assert not list(tmp_path.glob(".*.tmp")), "no temporary files are left behind"


def test_session_errors(tmp_path, psb):
    p = tmp_path / "bad.json"
    p.write_text('{"format": "something else", "version": 1}')
    with pytest.raises(hs.HarmsegError, match="not a harmseg session"):
        hs.Segmenter.load_session(p)
    p.write_text('{"format": "harmseg-session", "version": 99}')
    with pytest.raises(hs.HarmsegError, match="version 99"):
        hs.Segmenter.load_session(p)
    # A changed mesh is detected by its hash.
    V, F = meshes.icosphere(2)
    mp = tmp_path / "ball.off"
    hs.Mesh(V, F).save(mp)
    s = hs.Segmenter(hs.Mesh.load(mp), preset="paper")
    s.add_stroke([int(np.argmax(V[:, 2])), int(np.argmin(V[:, 2]))])
    s.save_session(tmp_path / "ball.json", mp)
    hs.Mesh(V * 2.0, F).save(mp)
    with pytest.raises(hs.HarmsegError, match="changed"):
        hs.Segmenter.load_session(tmp_path / "ball.json")


def carried_back(r, before):
    """The refinement's labels carried back to the original faces by area, in numpy: each face the
    refinement covers takes the refined label with the largest share of its area (ties: the
    smaller label), the others keep ``before``."""
    V, F = r.mesh.vertices, r.mesh.faces
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    k = int(r.labels.max()) + 1
    uniq, inv = np.unique(r.parent_face * k + r.labels, return_inverse=True)
    a = np.bincount(inv, weights=area)
    face, lab = uniq // k, uniq % k
    order = np.lexsort((lab, -a, face))
    f = face[order]
    first = order[np.r_[True, f[1:] != f[:-1]]]
    out = np.array(before, np.int64).copy()
    out[face[first]] = lab[first]
    return out


def test_segmenter_boundary_options(psb):
    mesh = hs.Mesh.load(psb / "off" / "161.off")
    for mode in ("optimize", "exact"):
        s = hs.Segmenter(mesh, boundary=mode, levels=1, preset="paper")
        seg = s.add_stroke([8732, 13695])
        assert seg.refinement is not None
        np.testing.assert_array_equal(s.labels, carried_back(seg.refinement, np.zeros(mesh.n_faces, np.int64)))
        assert s.n_parts == 2
    with pytest.raises(hs.HarmsegError, match="boundary"):
        hs.Segmenter(mesh, boundary="smooth", preset="paper")
    with pytest.raises(hs.HarmsegError, match="eta"):
        hs.Segmenter(mesh, boundary="optimize", eta=2.0, preset="paper").add_stroke([8732, 13695])
