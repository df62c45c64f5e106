"""Independent numpy/scipy reference of the evaluation metrics (METHOD.md section 9).

Written from METHOD.md's definitions, not from the Rust code, and computed a different way where
that is natural (per face instead of per contingency cell, scipy's Dijkstra, Python integers for
the pair counts), so that tests/test_metrics.py can compare the two to 1e-12.

Everything works on plain arrays: ``V`` float64 (n, 3), ``F`` int (m, 3), labels int (m,), all
0-based. ``S1`` is the segmentation under test, ``S2`` the human one. Labels must be 0-based and
contiguous (``ValueError`` otherwise), as the benchmark requires.

Functions
---------
face_areas(V, F)                      |(v1 - v0) x (v2 - v0)| / 2
average_radius(V, F)                  area-weighted mean centroid distance to the area centroid
cut_vertices(F, labels)               sorted vertex ids on the cut
cut_discrepancy(V, F, a, b)           CD, or None when either has no cut
hamming(V, F, test, human)            (HD, Rm, Rf) by area
rand_index_error(a, b)                1 - RI over unordered face pairs
consistency_error(a, b, areas=None)   (GCE, LCE), face counts or areas
evaluate(V, F, test, human)           dict of all of the above
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph


def _labels(x, m=None):
    x = np.asarray(x)
    if x.ndim != 1 or x.size == 0 or x.dtype.kind not in "iu":
        raise ValueError("labels must be a non-empty 1-D integer array")
    x = x.astype(np.int64)
    if m is not None and len(x) != m:
        raise ValueError(f"{len(x)} labels for {m} faces")
    if x.min() < 0 or not np.array_equal(np.unique(x), np.arange(x.max() + 1)):
        raise ValueError("labels are not contiguous 0..k-1")
    return x


def face_areas(V, F):
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)


def average_radius(V, F):
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    A = face_areas(V, F)
    G = V[F].mean(axis=1)
    c = (A[:, None] * G).sum(axis=0) / A.sum()
    return float((A * np.linalg.norm(G - c, axis=1)).sum() / A.sum())


def _edge_faces(F):
    """(edges (e, 2) sorted a < b, faces (e, 2) with -1 for a missing second face)."""
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    he = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    hf = np.tile(np.arange(m), 3)
    he = np.sort(he, axis=1)
    keys, inv = np.unique(he, axis=0, return_inverse=True)
    inv = inv.ravel()
    order = np.argsort(inv, kind="stable")
    counts = np.bincount(inv, minlength=len(keys))
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    ef = np.full((len(keys), 2), -1, dtype=np.int64)
    ef[:, 0] = hf[order[start]]
    two = counts == 2
    ef[two, 1] = hf[order[start[two] + 1]]
    return keys, ef


def cut_vertices(F, labels):
    E, EF = _edge_faces(F)
    interior = EF[:, 1] >= 0
    lab = np.asarray(labels)
    cut = interior.copy()
    cut[interior] = lab[EF[interior, 0]] != lab[EF[interior, 1]]
    return np.unique(E[cut].ravel())


def _graph(V, F):
    V = np.asarray(V, dtype=np.float64)
    E, _ = _edge_faces(F)
    w = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    n = len(V)
    # Each undirected edge once: csgraph treats the matrix as undirected with directed=False.
    return sp.csr_matrix((w, (E[:, 0], E[:, 1])), shape=(n, n))


def cut_discrepancy(V, F, a, b):
    m = len(F)
    a, b = _labels(a, m), _labels(b, m)
    C1, C2 = cut_vertices(F, a), cut_vertices(F, b)
    if len(C1) == 0 or len(C2) == 0:
        return None
    G = _graph(V, F)
    d_to_2 = csgraph.dijkstra(G, directed=False, indices=C2, min_only=True)
    d_to_1 = csgraph.dijkstra(G, directed=False, indices=C1, min_only=True)
    total = d_to_2[C1].sum() + d_to_1[C2].sum()
    return float(total / (len(C1) + len(C2)) / average_radius(V, F))


def hamming(V, F, test, human):
    m = len(F)
    s1, s2 = _labels(test, m), _labels(human, m)
    A = face_areas(V, F)
    k1, k2 = s1.max() + 1, s2.max() + 1
    # Dense (k1, k2) table of intersection areas.
    inter = np.zeros((k1, k2))
    np.add.at(inter, (s1, s2), A)
    area1 = np.bincount(s1, weights=A, minlength=k1)
    area2 = np.bincount(s2, weights=A, minlength=k2)
    total = A.sum()
    rm = float((area2 - inter.max(axis=0)).sum() / total)
    rf = float((area1 - inter.max(axis=1)).sum() / total)
    return (rm + rf) / 2, rm, rf


def _pairs(n):
    n = int(n)
    return n * (n - 1) // 2


def rand_index_error(a, b):
    a, b = _labels(a), _labels(b)
    if len(a) != len(b):
        raise ValueError("different lengths")
    n = len(a)
    if n < 2:
        raise ValueError("needs 2 faces")
    _, nij = np.unique(np.stack([a, b], axis=1), axis=0, return_counts=True)
    same_both = sum(_pairs(x) for x in nij)
    same_a = sum(_pairs(x) for x in np.bincount(a))
    same_b = sum(_pairs(x) for x in np.bincount(b))
    # RI = (pairs together in both + pairs apart in both) / all pairs.
    total = _pairs(n)
    apart_both = total - same_a - same_b + same_both
    agree = same_both + apart_both
    return (total - agree) / total  # 1 - RI; exact integers, one rounding


def consistency_error(a, b, areas=None):
    a, b = _labels(a), _labels(b)
    if len(a) != len(b):
        raise ValueError("different lengths")
    m = len(a)
    w = np.ones(m) if areas is None else np.asarray(areas, dtype=np.float64)
    if w.shape != (m,) or not np.all(np.isfinite(w) & (w > 0)):
        raise ValueError("bad areas")
    size1 = np.bincount(a, weights=w)[a]  # |R1(f)|
    size2 = np.bincount(b, weights=w)[b]  # |R2(f)|
    pair, inv = np.unique(np.stack([a, b], axis=1), axis=0, return_inverse=True)
    inv = inv.ravel()
    size12 = np.bincount(inv, weights=w)[inv]  # |R1(f) & R2(f)|
    e12 = (size1 - size12) / size1  # |R1 \ R2| / |R1|
    e21 = (size2 - size12) / size2
    gce = min(e12.sum(), e21.sum()) / m
    lce = np.minimum(e12, e21).sum() / m
    return float(gce), float(lce)


def evaluate(V, F, test, human):
    hd, rm, rf = hamming(V, F, test, human)
    gce, lce = consistency_error(test, human)
    gce_a, lce_a = consistency_error(test, human, face_areas(V, F))
    return {
        "cd": cut_discrepancy(V, F, test, human),
        "hd": hd,
        "rm": rm,
        "rf": rf,
        "rand_index_error": rand_index_error(test, human),
        "gce": gce,
        "lce": lce,
        "gce_area": gce_a,
        "lce_area": lce_a,
    }
