"""Independent numpy/scipy reference implementation of harmseg (METHOD.md sections 1-7).

Written from ``shared/method/METHOD.md`` (the spec) and ``docs/CHOICES.md`` (the choices the
project fixed), without looking at the Rust code, so that the tests can compare the two.
Everything works on plain arrays: ``V`` float64 (n, 3), ``F`` int (m, 3), 0-based.

Public functions
----------------
mesh_edges(F)                       undirected edges (a < b), sorted, and the face/edge tables
face_components(F)                  edge-connected face components (numbered by lowest face)
vertex_normals(V, F)                METHOD 1
edge_weights(V, F, kind, sigma)     METHOD 2, scipy.sparse.csr_matrix W[i, j] = w_ij
laplacian(V, F, kind, sigma)        METHOD 3, L = I - D^-1 W
stroke_path(V, F, stroke)           CHOICES: Dijkstra with (distance, id) heap
constraints(V, F, strokes)          the (vertex, value) constraint list incl. pinned components
field_least_squares(V, F, strokes, W, kind, sigma)   METHOD 4, normal equations
field_dirichlet(V, F, strokes, kind, sigma)          METHOD 4, symmetrized Dirichlet problem
isolines(V, F, u, tau)              METHOD 5, level-set components (dicts)
isoline_values(n)                   tau_i = i / (n + 1)
score(radii, t=None, sigma=2.0)     METHOD 6 -> (centreness, concavity, score)
segment(V, F, strokes, ...)         METHOD 5-7, one binary cut (dict)
segment_from_field(V, F, strokes, u, ...)  the same on a given field
successive(V, F, list_of_strokes, ...)  CHOICES "Successive cuts" (Segmenter)

Errors are raised as :class:`ReferenceError_` subclasses ``InvalidStroke`` and ``Failed``
(both ``ValueError``).
"""

import heapq
import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla


class ReferenceError_(ValueError):
    """Base error of the reference."""


class InvalidStroke(ReferenceError_):
    """A stroke the method cannot use (CHOICES "Strokes and paths")."""


class Failed(ReferenceError_):
    """The method found no cut (no candidate isoline, or an empty side)."""


KINDS = ("uniform", "cotangent", "concavity")


# ----------------------------------------------------------------------------------------------
# Mesh topology
# ----------------------------------------------------------------------------------------------

class Topology:
    """Edges and incidences of a triangle mesh.

    Attributes
    ----------
    n, m : int                  vertex and face counts
    edges : (e, 2) int64        undirected edges (a < b), sorted lexicographically
    face_edges : (m, 3) int64   face_edges[f, k] = id of edge (F[f,k], F[f,(k+1)%3])
    edge_faces : (e, 2) int64   the (one or two) faces of each edge, lowest first, -1 if none
    """

    def __init__(self, F, n=None):
        F = np.asarray(F, dtype=np.int64)
        self.F = F
        self.m = len(F)
        self.n = int(F.max()) + 1 if n is None else int(n)
        a = F.ravel()
        b = F[:, [1, 2, 0]].ravel()
        lo = np.minimum(a, b)
        hi = np.maximum(a, b)
        key = lo * self.n + hi
        ukey, inv = np.unique(key, return_inverse=True)
        self.edges = np.column_stack([ukey // self.n, ukey % self.n]).astype(np.int64)
        self.face_edges = inv.reshape(self.m, 3).astype(np.int64)
        ne = len(ukey)
        face_of = np.repeat(np.arange(self.m), 3)
        order = np.lexsort((face_of, inv))
        ef = np.full((ne, 2), -1, dtype=np.int64)
        inv_s = inv[order]
        face_s = face_of[order]
        first = np.ones(len(inv_s), dtype=bool)
        first[1:] = inv_s[1:] != inv_s[:-1]
        ef[inv_s[first], 0] = face_s[first]
        second = ~first
        if np.any(second):
            # a manifold edge has at most two faces
            ef[inv_s[second], 1] = face_s[second]
        self.edge_faces = ef
        self._edge_index = {(int(x), int(y)): i for i, (x, y) in enumerate(self.edges)}

    def edge_id(self, a, b):
        """Id of the undirected edge {a, b}, or None."""
        a, b = int(a), int(b)
        if a > b:
            a, b = b, a
        return self._edge_index.get((a, b))

    def neighbours(self):
        """List of sorted neighbour arrays N(i)."""
        e = self.edges
        src = np.concatenate([e[:, 0], e[:, 1]])
        dst = np.concatenate([e[:, 1], e[:, 0]])
        order = np.lexsort((dst, src))
        src, dst = src[order], dst[order]
        starts = np.searchsorted(src, np.arange(self.n + 1))
        return [dst[starts[i]:starts[i + 1]] for i in range(self.n)]

    def face_adjacency(self):
        """Sparse symmetric (m, m) adjacency of faces sharing an edge."""
        ef = self.edge_faces
        inner = ef[:, 1] >= 0
        a, b = ef[inner, 0], ef[inner, 1]
        data = np.ones(2 * len(a))
        return sp.csr_matrix((data, (np.concatenate([a, b]), np.concatenate([b, a]))),
                             shape=(self.m, self.m))


def mesh_edges(F):
    """Undirected edges (a < b), sorted lexicographically, as an (e, 2) int64 array."""
    return Topology(F).edges


def _components_of_faces(adj, faces_mask=None):
    """Connected components of the faces in ``faces_mask`` (all when None) under ``adj``.

    Returns an int array of component ids (-1 for faces outside the mask), numbered in
    order of their lowest face id.
    """
    m = adj.shape[0]
    if faces_mask is None:
        faces_mask = np.ones(m, dtype=bool)
    idx = np.flatnonzero(faces_mask)
    out = np.full(m, -1, dtype=np.int64)
    if len(idx) == 0:
        return out
    sub = adj[idx][:, idx]
    _, lab = csgraph.connected_components(sub, directed=False)
    # renumber by lowest face id: idx is increasing, so first occurrence order works
    _, first = np.unique(lab, return_index=True)
    order = np.argsort(first)
    remap = np.empty(len(order), dtype=np.int64)
    remap[order] = np.arange(len(order))
    out[idx] = remap[lab]
    return out


def face_components(F):
    """Edge-connected face components, numbered in order of their lowest face: (m,) int64."""
    top = Topology(F)
    return _components_of_faces(top.face_adjacency())


def _vertex_components(F, n):
    """Component id of every vertex (the component of its lowest face)."""
    fc = face_components(F)
    vc = np.full(n, np.iinfo(np.int64).max, dtype=np.int64)
    np.minimum.at(vc, F.ravel(), np.repeat(fc, 3))
    vc[vc == np.iinfo(np.int64).max] = -1
    return vc


# ----------------------------------------------------------------------------------------------
# METHOD 1: vertex normals
# ----------------------------------------------------------------------------------------------

def face_vectors(V, F):
    """Un-normalized face vectors (v1 - v0) x (v2 - v0), (m, 3)."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    e1 = V[F[:, 1]] - V[F[:, 0]]
    e2 = V[F[:, 2]] - V[F[:, 0]]
    return np.column_stack([
        e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1],
        e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2],
        e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0],
    ])


def _norm3(x):
    return np.sqrt(x[:, 0] * x[:, 0] + x[:, 1] * x[:, 1] + x[:, 2] * x[:, 2])


def vertex_normals(V, F):
    """Area-weighted vertex normals: normalized sum of the face vectors of the faces at each vertex.

    The sum is accumulated face by face in face order; a zero sum stays the zero vector.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    fv = face_vectors(V, F)
    acc = np.zeros((len(V), 3))
    np.add.at(acc, F.ravel(), np.repeat(fv, 3, axis=0))
    nrm = _norm3(acc)
    out = np.zeros_like(acc)
    ok = nrm > 0
    out[ok] = acc[ok] / nrm[ok, None]
    return out


# ----------------------------------------------------------------------------------------------
# METHOD 2: edge weights
# ----------------------------------------------------------------------------------------------

def _directed_pairs(top):
    """Both orientations of every edge: (i, j) arrays sorted by (i, j)."""
    e = top.edges
    i = np.concatenate([e[:, 0], e[:, 1]])
    j = np.concatenate([e[:, 1], e[:, 0]])
    eid = np.concatenate([np.arange(len(e)), np.arange(len(e))])
    order = np.lexsort((j, i))
    return i[order], j[order], eid[order]


def cotangent_edge_values(V, F, top=None):
    """w_e = 0.5 * sum over the faces (i, j, k) of edge e=(i, j) of cot = a.b / |a x b|,
    a = v_i - v_k, b = v_j - v_k. Returns (e,) float64 indexed like ``top.edges``."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    if top is None:
        top = Topology(F, len(V))
    cot_sum = np.zeros(len(top.edges))
    cots = []
    for k in range(3):
        # edge (F[:,k], F[:,k+1]) is opposite vertex F[:,k+2]
        vi = V[F[:, k]]
        vj = V[F[:, (k + 1) % 3]]
        vk = V[F[:, (k + 2) % 3]]
        a = vi - vk
        b = vj - vk
        dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]
        cr = np.column_stack([
            a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
        ])
        cots.append(dot / _norm3(cr))
    cots = np.column_stack(cots)  # (m, 3), cots[f, k] for edge face_edges[f, k]
    # sum per edge in face order (at most two terms, so the order does not matter anyway)
    np.add.at(cot_sum, top.face_edges.ravel(), cots.ravel())
    return 0.5 * cot_sum


def edge_weights(V, F, kind="concavity", sigma=0.5):
    """The weight matrix W (n x n, csr, sorted indices): W[i, j] = w_ij for every j in N(i).

    kind: ``uniform`` (1), ``cotangent`` (1/2 (cot a + cot b)) or ``concavity``
    (sigma * wn + (1 - sigma) * wc, METHOD 2; not symmetric).
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    n = len(V)
    top = Topology(F, n)
    i, j, eid = _directed_pairs(top)
    if kind == "uniform":
        w = np.ones(len(i))
    elif kind == "cotangent":
        w = cotangent_edge_values(V, F, top)[eid]
    elif kind == "concavity":
        N = vertex_normals(V, F)
        e = top.edges
        na, nb = N[e[:, 0]], N[e[:, 1]]
        dot = na[:, 0] * nb[:, 0] + na[:, 1] * nb[:, 1] + na[:, 2] * nb[:, 2]
        alpha_e = np.arccos(np.clip(dot, -1.0, 1.0))
        # mean as a plain sequential sum / count, edges in sorted order
        avg = float(np.cumsum(alpha_e)[-1]) / len(alpha_e) if len(alpha_e) else 0.0
        if avg == 0.0:
            wn_e = np.ones(len(e))
        else:
            wn_e = 1.0 / (1.0 + alpha_e / avg)
        wn = wn_e[eid]
        d = V[i] - V[j]
        ni = N[i]
        d2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]
        dn = d[:, 0] * ni[:, 0] + d[:, 1] * ni[:, 1] + d[:, 2] * ni[:, 2]
        kij = 2.0 * dn / d2
        wc = 1.0 / np.sqrt(np.abs(kij) + 1.0)
        w = sigma * wn + (1.0 - sigma) * wc
    else:
        raise ValueError(f"unknown weight kind {kind!r}")
    Wm = sp.csr_matrix((w, (i, j)), shape=(n, n))
    Wm.sort_indices()
    return Wm


# ----------------------------------------------------------------------------------------------
# METHOD 3: Laplacian
# ----------------------------------------------------------------------------------------------

def laplacian(V, F, kind="concavity", sigma=0.5, W=None):
    """Row-normalized Laplacian L = I - D^-1 W (csr). Raises if a row's weight sum is not > 0."""
    if W is None:
        W = edge_weights(V, F, kind, sigma)
    W = sp.csr_matrix(W)
    W.sort_indices()
    n = W.shape[0]
    d = _row_sums_sequential(W)
    if np.any(~(d > 0)):
        bad = int(np.flatnonzero(~(d > 0))[0])
        raise ReferenceError_(f"Laplacian row {bad} has weight sum {d[bad]} (not > 0)")
    rows = np.repeat(np.arange(n), np.diff(W.indptr))
    off = -(W.data / d[rows])
    L = sp.csr_matrix((off, W.indices.copy(), W.indptr.copy()), shape=(n, n)) + sp.identity(n, format="csr")
    L = sp.csr_matrix(L)
    L.sort_indices()
    return L


def _row_sums_sequential(W):
    """Row sums of a csr matrix, summing each row left to right in column order."""
    n = W.shape[0]
    counts = np.diff(W.indptr)
    maxc = counts.max() if n else 0
    d = np.zeros(n)
    # k-th entry of every row, added in order k = 0, 1, ...
    for k in range(maxc):
        has = counts > k
        d[has] += W.data[W.indptr[:-1][has] + k]
    return d


# ----------------------------------------------------------------------------------------------
# Strokes and paths
# ----------------------------------------------------------------------------------------------

def _edge_lengths_table(V, top):
    e = top.edges
    d = V[e[:, 1]] - V[e[:, 0]]
    return np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])


class _Graph:
    """Adjacency lists (sorted by neighbour id) with edge lengths, for the Dijkstra."""

    def __init__(self, V, F, top=None):
        V = np.asarray(V, dtype=np.float64)
        if top is None:
            top = Topology(F, len(V))
        self.top = top
        i, j, eid = _directed_pairs(top)
        length = _edge_lengths_table(V, top)[eid]
        starts = np.searchsorted(i, np.arange(top.n + 1))
        self.nbr = [j[starts[v]:starts[v + 1]].tolist() for v in range(top.n)]
        self.len = [length[starts[v]:starts[v + 1]].tolist() for v in range(top.n)]

    def shortest(self, s, t):
        """Shortest edge path s -> t (list of vertex ids), Dijkstra as fixed in CHOICES.md."""
        if s == t:
            return [s]
        n = self.top.n
        dist = [math.inf] * n
        pred = [-1] * n
        settled = [False] * n
        dist[s] = 0.0
        heap = [(0.0, s)]
        while heap:
            d, v = heapq.heappop(heap)
            if settled[v]:
                continue
            settled[v] = True
            if v == t:
                break
            for w, l in zip(self.nbr[v], self.len[v]):
                nd = d + l
                if nd < dist[w]:
                    dist[w] = nd
                    pred[w] = v
                    heapq.heappush(heap, (nd, w))
        if not settled[t]:
            raise InvalidStroke(f"no path from vertex {s} to vertex {t}")
        path = [t]
        while path[-1] != s:
            path.append(pred[path[-1]])
        return path[::-1]


def _check_stroke(stroke, n):
    s = [int(x) for x in np.asarray(stroke).ravel()]
    if len(s) < 2:
        raise InvalidStroke("a stroke needs at least 2 vertices")
    for v in s:
        if v < 0 or v >= n:
            raise InvalidStroke(f"stroke vertex {v} out of range (n = {n})")
    if s[0] == s[-1]:
        raise InvalidStroke(f"stroke starts and ends at the same vertex {s[0]}")
    return s


def stroke_path(V, F, stroke, graph=None):
    """Vertex ids (int64 array) of the stroke's path: shortest edge paths between its
    consecutive vertices, concatenated (junction vertices not repeated)."""
    V = np.asarray(V, dtype=np.float64)
    s = _check_stroke(stroke, len(V))
    if graph is None:
        graph = _Graph(V, F)
    path = [s[0]]
    for a, b in zip(s[:-1], s[1:]):
        seg = graph.shortest(a, b)
        path.extend(seg[1:])
    return np.array(path, dtype=np.int64)


def _validate_strokes(V, F, strokes):
    n = len(V)
    strokes = [_check_stroke(s, n) for s in strokes]
    if len(strokes) == 0:
        raise InvalidStroke("no stroke")
    starts = {s[0] for s in strokes}
    ends = {s[-1] for s in strokes}
    both = starts & ends
    if both:
        raise InvalidStroke(f"vertex {min(both)} is both a stroke start and a stroke end")
    vc = _vertex_components(np.asarray(F, dtype=np.int64), n)
    for s in strokes:
        comps = {int(vc[v]) for v in s}
        if len(comps) > 1:
            raise InvalidStroke(f"stroke {s} has vertices on different components")
    return strokes, vc


def constraints(V, F, strokes):
    """Constraint list [(vertex, value)]: per stroke (p, 1), (q, 0); then, for every component
    holding no stroke vertex, (its lowest vertex id, 0)."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    strokes, vc = _validate_strokes(V, F, strokes)
    cons = []
    for s in strokes:
        cons.append((s[0], 1.0))
        cons.append((s[-1], 0.0))
    used = {int(vc[v]) for s in strokes for v in s}
    ncomp = int(vc.max()) + 1
    for c in range(ncomp):
        if c not in used:
            cons.append((int(np.flatnonzero(vc == c)[0]), 0.0))
    return cons


# ----------------------------------------------------------------------------------------------
# METHOD 4: the field
# ----------------------------------------------------------------------------------------------

def field_least_squares(V, F, strokes, W=1000.0, kind="concavity", sigma=0.5, L=None,
                        refine=2):
    """Least-squares field: solve (L^T L + W^2 P^T P) u = W^2 P^T B (METHOD 4).

    One penalty row per constraint (see :func:`constraints`). Solved with a sparse LU
    (SuperLU) plus ``refine`` steps of iterative refinement on the normal equations.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    n = len(V)
    cons = constraints(V, F, strokes)
    if L is None:
        L = laplacian(V, F, kind, sigma)
    L = sp.csr_matrix(L)
    rows = np.arange(len(cons))
    cols = np.array([c[0] for c in cons], dtype=np.int64)
    B = np.array([c[1] for c in cons], dtype=np.float64)
    P = sp.csr_matrix((np.ones(len(cons)), (rows, cols)), shape=(len(cons), n))
    w2 = float(W) * float(W)
    M = (L.T @ L + w2 * (P.T @ P)).tocsc()
    rhs = w2 * (P.T @ B)
    lu = spla.splu(M)
    u = lu.solve(rhs)
    for _ in range(refine):
        r = rhs - M @ u
        u = u + lu.solve(r)
    return u


def field_dirichlet(V, F, strokes, kind="concavity", sigma=0.5, W=None):
    """Dirichlet harmonic field with the symmetrized weights (METHOD 4): W' = (W + W^T)/2,
    L' = D' - W', u fixed at the unique constrained vertices, solve L'_ff u_f = -L'_fc u_c."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    n = len(V)
    cons = constraints(V, F, strokes)
    if W is None:
        W = edge_weights(V, F, kind, sigma)
    W = sp.csr_matrix(W)
    Ws = 0.5 * (W + W.T)
    Ls = sp.diags(np.asarray(Ws.sum(axis=1)).ravel()) - Ws
    Ls = sp.csr_matrix(Ls)
    u = np.zeros(n)
    fixed = {}
    for v, val in cons:
        fixed[v] = val
    c = np.array(sorted(fixed), dtype=np.int64)
    u[c] = [fixed[v] for v in c]
    free = np.setdiff1d(np.arange(n), c)
    if len(free):
        Lff = Ls[free][:, free].tocsc()
        Lfc = Ls[free][:, c]
        rhs = -(Lfc @ u[c])
        lu = spla.splu(Lff)
        uf = lu.solve(rhs)
        for _ in range(2):
            uf = uf + lu.solve(rhs - Lff @ uf)
        u[free] = uf
    return u


def harmonic_field(V, F, strokes, formulation="least_squares", weight=1000.0, kind="concavity",
                   sigma=0.5):
    """Dispatch to :func:`field_least_squares` or :func:`field_dirichlet`."""
    if formulation == "least_squares":
        return field_least_squares(V, F, strokes, weight, kind, sigma)
    if formulation == "dirichlet":
        return field_dirichlet(V, F, strokes, kind, sigma)
    raise ValueError(f"unknown formulation {formulation!r}")


# ----------------------------------------------------------------------------------------------
# METHOD 5: isolines
# ----------------------------------------------------------------------------------------------

def isoline_values(n=15):
    """tau_i = i / (n + 1), i = 1..n."""
    return np.array([i / (n + 1) for i in range(1, n + 1)], dtype=np.float64)


def isolines(V, F, u, tau, top=None):
    """Components of the level set u = tau of the piecewise-linear field.

    A vertex is "above" when u >= tau; every face with vertices on both sides holds one
    segment between the crossing points of its two crossed edges; a crossed edge (a, b),
    a < b, is crossed at V_a + t (V_b - V_a), t = (tau - u_a) / (u_b - u_a).
    Components are chains of faces linked by shared crossed edges, numbered by their
    lowest face id.

    Returns a list of dicts with keys: ``index`` (component number), ``faces`` (face ids in
    chain order), ``points`` ((k, 3), chain order; a loop does not repeat its first point),
    ``closed`` (bool), ``length`` (sum of segment lengths), ``edges`` (set of crossed edge
    ids), ``edge_pairs`` (set of (a, b) vertex pairs, a < b) and ``end_edges`` (edge ids
    at the ends of an open chain).
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    u = np.asarray(u, dtype=np.float64)
    if top is None:
        top = Topology(F, len(V))
    above = u >= tau
    e = top.edges
    crossed = above[e[:, 0]] != above[e[:, 1]]
    fe = top.face_edges
    fcross = crossed[fe]  # (m, 3)
    straddle = np.flatnonzero(fcross.any(axis=1))
    if len(straddle) == 0:
        return []
    # crossing points of crossed edges
    ce = np.flatnonzero(crossed)
    a, b = e[ce, 0], e[ce, 1]
    t = (tau - u[a]) / (u[b] - u[a])
    pts = np.full((len(e), 3), np.nan)
    pts[ce] = V[a] + t[:, None] * (V[b] - V[a])
    # each straddling face: its two crossed edges in local order
    face_two = np.empty((len(straddle), 2), dtype=np.int64)
    for r, f in enumerate(straddle):
        ks = np.flatnonzero(fcross[f])
        face_two[r] = fe[f, ks]
    seg = pts[face_two[:, 0]] - pts[face_two[:, 1]]
    seg_len = _norm3(seg)
    # face-face links through crossed edges
    ef = top.edge_faces[ce]
    inner = ef[:, 1] >= 0
    pos = np.full(top.m, -1, dtype=np.int64)
    pos[straddle] = np.arange(len(straddle))
    la = pos[ef[inner, 0]]
    lb = pos[ef[inner, 1]]
    ns = len(straddle)
    adj = sp.csr_matrix((np.ones(2 * len(la)), (np.concatenate([la, lb]), np.concatenate([lb, la]))),
                        shape=(ns, ns))
    ncomp, lab = csgraph.connected_components(adj, directed=False)
    _, first = np.unique(lab, return_index=True)
    order = np.argsort(first)  # straddle is increasing: first index = lowest face
    seg_of = {int(f): r for r, f in enumerate(straddle)}
    out = []
    for new_idx, old in enumerate(order):
        members = np.flatnonzero(lab == old)
        faces = straddle[members]
        edge_set = set(int(x) for x in face_two[members].ravel())
        # open when some crossed edge of the component has only one face in the mesh
        ends = [x for x in sorted(edge_set) if top.edge_faces[x, 1] < 0]
        closed = len(ends) == 0
        # walk the chain
        start_face = int(faces.min())
        if closed:
            cur_edge = int(face_two[seg_of[start_face], 0])
            fcur = start_face
        else:
            cur_edge = ends[0]
            fcur = int(top.edge_faces[cur_edge, 0])
        chain_faces = []
        chain_pts = [pts[cur_edge]]
        visited = set()
        while True:
            visited.add(fcur)
            chain_faces.append(fcur)
            two = face_two[seg_of[fcur]]
            nxt = int(two[1]) if int(two[0]) == cur_edge else int(two[0])
            ef2 = top.edge_faces[nxt]
            other = int(ef2[1]) if int(ef2[0]) == fcur else int(ef2[0])
            cur_edge = nxt
            if other < 0 or other in visited:
                if not closed:
                    chain_pts.append(pts[cur_edge])
                break
            chain_pts.append(pts[cur_edge])
            fcur = other
        length = float(np.sum(seg_len[members]))
        out.append({
            "index": new_idx,
            "faces": np.array(chain_faces, dtype=np.int64),
            "points": np.array(chain_pts),
            "closed": bool(closed),
            "length": length,
            "edges": edge_set,
            "edge_pairs": {(int(e[x, 0]), int(e[x, 1])) for x in edge_set},
            "end_edges": ends,
        })
    return out


# ----------------------------------------------------------------------------------------------
# METHOD 6: score
# ----------------------------------------------------------------------------------------------

def score(radii, t=None, sigma=2.0):
    """Centre-ness, concavity (Lambda) and score M of a list of radii (METHOD 6).

    t defaults to len(radii) / 2. Returns three (N,) float64 arrays (cen, lam, M).
    """
    r = np.asarray(radii, dtype=np.float64)
    N = len(r)
    if t is None:
        t = N / 2.0
    t = float(t)
    i = np.arange(1, N + 1, dtype=np.float64)
    cen = np.exp(-((i - t) ** 2) / (2.0 * t * t))
    ks = np.arange(1, N + 1)
    fk = np.exp(-((ks - 1.0) ** 2) / (2.0 * sigma * sigma))
    lam = np.zeros(N)
    for ii in range(1, N + 1):
        lo = np.maximum(ii - ks, 1)
        hi = np.minimum(ii + ks, N)
        lam_ik = 2.0 * r[ii - 1] - r[lo - 1] - r[hi - 1]
        lam[ii - 1] = np.sum(fk * lam_ik) / np.sum(fk)
    return cen, lam, cen * lam


# ----------------------------------------------------------------------------------------------
# METHOD 5-7: one binary cut
# ----------------------------------------------------------------------------------------------

def _candidates(V, F, u, paths, values, top, cut_edges=frozenset()):
    """For each tau: the counting components crossing a stroke path, if it is a candidate."""
    path_edges = []
    for p in paths:
        s = set()
        for a, b in zip(p[:-1], p[1:]):
            eid = top.edge_id(a, b)
            s.add(eid)
        path_edges.append(s)
    cands = []
    for tau in values:
        comps = isolines(V, F, u, tau, top)
        # METHOD.md 7 (changed): components ending on an earlier cut count like any other;
        # cut_edges is kept for the callers but no longer filters.
        counting = comps
        ok = all(any(c["edges"] & pe for c in counting) for pe in path_edges)
        if not ok:
            continue
        used = [c for c in counting if any(c["edges"] & pe for pe in path_edges)]
        length = 0.0
        for c in used:
            length += c["length"]
        cands.append((float(tau), length, used))
    return cands


def _binary_cut(F, u, tau, starts, top):
    """Start side: faces with mean vertex value >= tau connected, through such faces, to a
    face holding a stroke start (and itself >= tau). Returns a bool mask of start-side faces."""
    F = np.asarray(F, dtype=np.int64)
    mean = (u[F[:, 0]] + u[F[:, 1]] + u[F[:, 2]]) / 3.0
    hi = mean >= tau
    comp = _components_of_faces(top.face_adjacency(), hi)
    start_set = np.zeros(len(u), dtype=bool)
    start_set[list(starts)] = True
    holds = start_set[F].any(axis=1) & hi
    keep = set(int(c) for c in comp[holds])
    return np.isin(comp, list(keep)) & hi if keep else np.zeros(len(F), dtype=bool)


def _segment_core(V, F, strokes, n_isolines, formulation, W, kind, sigma, t, score_sigma,
                  cut_edges=frozenset(), field=None):
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    strokes, _ = _validate_strokes(V, F, strokes)
    top = Topology(F, len(V))
    if field is None:
        u = harmonic_field(V, F, strokes, formulation, W, kind, sigma)
    else:
        u = np.asarray(field, dtype=np.float64)
    graph = _Graph(V, F, top)
    paths = [stroke_path(V, F, s, graph).tolist() for s in strokes]
    values = isoline_values(n_isolines)
    cands = _candidates(V, F, u, paths, values, top, cut_edges)
    if not cands:
        raise Failed("no candidate isoline crosses every stroke path")
    vals = np.array([c[0] for c in cands])
    lengths = np.array([c[1] for c in cands])
    radii = lengths / (2.0 * math.pi)
    cen, lam, M = score(radii, t, score_sigma)
    chosen = int(np.argmin(M))
    tau = vals[chosen]
    start_mask = _binary_cut(F, u, tau, [s[0] for s in strokes], top)
    if start_mask.all() or not start_mask.any():
        raise Failed("the cut leaves a side empty")
    return {
        "labels": start_mask.astype(np.int64),
        "chosen": chosen,
        "values": vals,
        "lengths": lengths,
        "radii": radii,
        "centreness": cen,
        "concavity": lam,
        "score": M,
        "field": u,
        "cut": cands[chosen][2],
        "paths": paths,
        "_mesh": (V, F),
    }


def segment(V, F, strokes, n_isolines=15, formulation="least_squares", W=1000.0,
            kind="concavity", sigma=0.5, t=None, score_sigma=2.0):
    """One binary cut using all strokes (METHOD 5-7, CHOICES "Cut and labels").

    Returns a dict: labels ((m,) int64, 1 = start side, 0 = end side), chosen (0-based index
    into the candidate arrays), values, lengths, radii, centreness, concavity, score (each (N',)),
    field ((n,)), cut (the chosen level set's counting components crossing a path, dicts as in
    :func:`isolines`), paths (stroke paths), _mesh ((V, F) the cut ran on).
    """
    return _segment_core(V, F, strokes, n_isolines, formulation, W, kind, sigma, t, score_sigma)


def segment_from_field(V, F, strokes, u, n_isolines=15, t=None, score_sigma=2.0):
    """:func:`segment` on a given field ``u`` (isolines, candidates, scoring and the binary cut
    only), e.g. to check the rest of the pipeline on another implementation's field."""
    return _segment_core(V, F, strokes, n_isolines, None, None, None, None, t, score_sigma,
                         field=u)


# ----------------------------------------------------------------------------------------------
# Successive cuts (Segmenter)
# ----------------------------------------------------------------------------------------------

def submesh(V, F, face_ids):
    """Submesh of the given faces: vertices renumbered in increasing original id, faces in
    increasing original face id. Returns (Vs, Fs, vertex_ids, face_ids)."""
    face_ids = np.sort(np.asarray(face_ids, dtype=np.int64))
    Fo = np.asarray(F, dtype=np.int64)[face_ids]
    vids = np.unique(Fo)
    remap = np.full(len(V), -1, dtype=np.int64)
    remap[vids] = np.arange(len(vids))
    return np.asarray(V, dtype=np.float64)[vids], remap[Fo], vids, face_ids


def successive(V, F, list_of_strokes, n_isolines=15, formulation="least_squares", W=1000.0,
               kind="concavity", sigma=0.5, t=None, score_sigma=2.0):
    """Apply strokes one after another, as ``Segmenter.add_stroke`` (CHOICES "Successive cuts").

    Each stroke cuts the lowest label whose faces use both its ends, restricted to the
    edge-connected component of that part's faces using p (which must use q too); that
    region becomes a submesh on which the field, isolines (every component counts, also one
    that is open and ends on a cut edge: METHOD.md 7), scoring and the binary cut run. Its start side gets the label k = number of parts
    before the cut.

    Returns (labels, steps): final (m,) int64 labels and one dict per stroke, the
    :func:`segment` dict of the submesh cut plus ``labels`` (the full labels after the cut),
    ``field`` (full-mesh field, 0 outside the region), ``sub_field``, ``vertex_ids``,
    ``face_ids``, ``part``.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    n, m = len(V), len(F)
    full_top = Topology(F, n)
    adj = full_top.face_adjacency()
    labels = np.zeros(m, dtype=np.int64)
    n_parts = 1
    steps = []
    for stroke in list_of_strokes:
        s = _check_stroke(stroke, n)
        p, q = s[0], s[-1]
        part = None
        for lab in range(n_parts):
            fl = F[labels == lab]
            if np.any(fl == p) and np.any(fl == q):
                part = lab
                break
        if part is None:
            raise InvalidStroke(f"no part holds both stroke ends {p} and {q}")
        in_part = labels == part
        comp = _components_of_faces(adj, in_part)
        p_faces = np.flatnonzero(in_part & (F == p).any(axis=1))
        cp = int(comp[p_faces[0]])
        if len(set(int(comp[f]) for f in p_faces)) != 1:
            # p on several components of the part: the region is the lowest one (ambiguous)
            cp = int(min(comp[f] for f in p_faces))
        region = np.flatnonzero(comp == cp)
        if not np.any(F[region] == q):
            raise InvalidStroke("stroke ends lie on different regions of the part")
        Vs, Fs, vids, fids = submesh(V, F, region)
        remap = np.full(n, -1, dtype=np.int64)
        remap[vids] = np.arange(len(vids))
        sub_stroke = remap[np.array(s)]
        if np.any(sub_stroke < 0):
            raise InvalidStroke("stroke vertex outside the part being cut")
        sub_top = Topology(Fs, len(Vs))
        cut_edges = set()
        for eid in np.flatnonzero(sub_top.edge_faces[:, 1] < 0):
            a, b = sub_top.edges[eid]
            feid = full_top.edge_id(vids[a], vids[b])
            if full_top.edge_faces[feid, 1] >= 0:
                cut_edges.add(int(eid))
        res = _segment_core(Vs, Fs, [sub_stroke.tolist()], n_isolines, formulation, W, kind,
                            sigma, t, score_sigma, frozenset(cut_edges))
        new_labels = labels.copy()
        new_labels[fids[res["labels"] == 1]] = n_parts
        full_u = np.zeros(n)
        full_u[vids] = res["field"]
        step = dict(res)
        step.update({
            "sub_labels": res["labels"],
            "labels": new_labels,
            "sub_field": res["field"],
            "field": full_u,
            "vertex_ids": vids,
            "face_ids": fids,
            "part": part,
            "cut_edges": cut_edges,
        })
        steps.append(step)
        labels = new_labels
        n_parts += 1
    return labels, steps
