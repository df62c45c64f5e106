"""An independent numpy/scipy reference of the snapping cut (beyond the paper, issue 19).

Written from the module doc of ``crates/harmseg/src/cut/snap.rs`` (the spec), not from its code.
Every face ``f`` of the mesh gets a side (True: the strokes' start side) minimizing

    E = sum_f a_f w_f D_f(side_f) + lambda * sum_{f~g, side_f != side_g} c_fg

* data term: ``s_f = clip((mean of u over f - tau) / h, -1, 1)``, ``D_f(start) = max(0, -s_f)``,
  ``D_f(end) = max(0, s_f)``; ``a_f`` is the face's area over the mean face area;
* edge capacities (interior edges, between the two faces that share an edge):
  ``c_fg = (len / mean len) * k`` with ``k = 1 / (1 + crease * d / avg(d))`` on a concave edge and
  ``k = 1`` on a convex or flat one, ``d = 1 - cos`` of the angle between the face normals; means
  over the interior edges;
* hard faces: the faces around a stroke's start or an inside mark's vertex are on the start side,
  those around a stroke's end or an outside mark's vertex on the end side;
* the marks' reach: a mark the field puts on the other side (any face around it on the other
  field side) clears the data term within ``reach * depth`` of its faces, ``depth`` being its
  distance from the chosen isoline, by a crease-aware Dijkstra between face centroids (a step
  across a concave edge is ``1 + wall * d / avg(d)`` times longer); there ``w_f = dist / reach``
  (of the nearest such mark), elsewhere 1;
* faces with ``|s_f| = 1`` and ``w_f = 1`` keep their side, the others are free; after the cut,
  start-side faces not edge-connected through start-side faces to a seed (a face around a stroke
  start or an inside mark) go to the end side.

What the doc leaves open, and the reading taken here (each is what cut/snap.rs does too):

* a face around both a start-side and an end-side vertex (an inside mark next to an outside one)
  is not hard: it is free;
* "distance from the chosen isoline": the plain centroid Dijkstra distance from the faces that
  have an edge neighbour on the other field side (``s >= 0`` is the start side); a mark's depth is
  the largest over its faces;
* with several contradicting marks a face takes the smallest ``w`` and the side of that mark
  (ties to the first, inside marks before outside ones).

``mark_pull``: cut/snap.rs also gives the contradicting mark's side the data term the mark cleared:
a face within a mark's reach pays ``a_f (1 - w_f)`` on the side away from the mark. The module
doc does not say so (its energy has only ``a_f w_f D_f``); with ``mark_pull=False`` this reference
is the doc's energy as written.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra


@dataclass
class FaceGraph:
    area: np.ndarray  # (m,) area over the mean area
    centroid: np.ndarray  # (m, 3)
    ef: np.ndarray  # (k,) first face of each interior edge
    eg: np.ndarray  # (k,) second face
    length: np.ndarray  # (k,) edge length over the mean
    dn: np.ndarray  # (k,) 1 - cos over its mean
    concave: np.ndarray  # (k,) bool


def face_graph(V, F) -> FaceGraph:
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    cr = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    nrm = np.linalg.norm(cr, axis=1)
    area = 0.5 * nrm
    area = area / area.mean()
    normal = cr / nrm[:, None]
    centroid = V[F].mean(axis=1)
    # Interior edges: the two faces that use an (unordered) vertex pair.
    seen = {}
    pairs = []
    for f in range(m):
        for k in range(3):
            a, b = int(F[f, k]), int(F[f, (k + 1) % 3])
            key = (min(a, b), max(a, b))
            if key in seen:
                pairs.append((seen.pop(key), f, key))
            else:
                seen[key] = f
    ef = np.array([p[0] for p in pairs], dtype=np.int64)
    eg = np.array([p[1] for p in pairs], dtype=np.int64)
    ea = np.array([p[2][0] for p in pairs], dtype=np.int64)
    eb = np.array([p[2][1] for p in pairs], dtype=np.int64)
    length = np.linalg.norm(V[ea] - V[eb], axis=1)
    d = 1.0 - np.einsum("ij,ij->i", normal[ef], normal[eg])
    # The vertex of g opposite the shared edge rises above f's plane (and the other way round):
    # a valley.
    opp_g = F[eg].sum(axis=1) - ea - eb
    opp_f = F[ef].sum(axis=1) - ea - eb
    rise = np.einsum("ij,ij->i", normal[ef], V[opp_g] - V[ea]) + np.einsum("ij,ij->i", normal[eg], V[opp_f] - V[ea])
    concave = rise > 0.0
    dn = d / d.mean() if d.mean() > 1e-12 else np.zeros_like(d)
    return FaceGraph(area, centroid, ef, eg, length / length.mean(), dn, concave)


def _centroid_graph(g: FaceGraph, wall: float) -> sp.csr_matrix:
    m = len(g.area)
    step = np.linalg.norm(g.centroid[g.eg] - g.centroid[g.ef], axis=1)
    step = step * np.where(g.concave, 1.0 + wall * g.dn, 1.0)
    return sp.coo_matrix((step, (g.ef, g.eg)), shape=(m, m)).tocsr()


def _distances(graph: sp.csr_matrix, sources) -> np.ndarray:
    sources = np.asarray(sorted(set(int(s) for s in sources)), dtype=np.int64)
    if len(sources) == 0:
        return np.full(graph.shape[0], np.inf)
    return dijkstra(graph, directed=False, indices=sources, min_only=True)


@dataclass
class SnapProblem:
    """The reference's energy: per face data costs (``unary[:, 0]`` start, ``unary[:, 1]`` end),
    the capacities ``cap`` of the interior edges ``(ef, eg)``, the free faces, the side of every
    face (free ones: their field side), the seeds, ``w`` and ``s``."""

    unary: np.ndarray
    ef: np.ndarray
    eg: np.ndarray
    cap: np.ndarray
    free: np.ndarray
    side: np.ndarray
    seeds: np.ndarray
    w: np.ndarray
    s: np.ndarray

    def energy(self, start: np.ndarray) -> float:
        """E of a labelling of every face (True: start side)."""
        start = np.asarray(start, dtype=bool)
        data = np.where(start, self.unary[:, 0], self.unary[:, 1]).sum()
        return float(data + self.cap[start[self.ef] != start[self.eg]].sum())

    def folded(self):
        """The free faces' graph: (faces, cost_start, cost_end, pairs) with the edges to fixed
        faces folded into the unary costs, pairs ``(k, l, c)`` with ``k < l`` sorted."""
        faces = np.flatnonzero(self.free)
        node = -np.ones(len(self.free), dtype=np.int64)
        node[faces] = np.arange(len(faces))
        cs = self.unary[faces, 0].copy()
        ce = self.unary[faces, 1].copy()
        pairs = []
        for f, g, c in zip(self.ef, self.eg, self.cap):
            if self.free[f] and self.free[g]:
                a, b = sorted((node[f], node[g]))
                pairs.append((int(a), int(b), float(c)))
            elif self.free[f] or self.free[g]:
                k, other = (node[f], g) if self.free[f] else (node[g], f)
                if self.side[other]:
                    ce[k] += c
                else:
                    cs[k] += c
        pairs.sort(key=lambda p: (p[0], p[1]))
        return faces, cs, ce, pairs


def snap_problem(V, F, u, tau, h, strokes, inside=(), outside=(), lam=2.0, reach=3.0, crease=1.0, wall=4.0,
                 mark_pull=True) -> SnapProblem:
    """The snapping cut's energy on the mesh (V, F) for the field ``u`` (one value per vertex), the
    level ``tau``, the half-width ``h``, strokes and marks as vertex ids."""
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    u = np.asarray(u, dtype=np.float64)
    m, n = len(F), len(V)
    g = face_graph(V, F)
    mean_u = (u[F[:, 0]] + u[F[:, 1]] + u[F[:, 2]]) / 3.0
    s = np.clip((mean_u - tau) / h, -1.0, 1.0)
    field_side = s >= 0.0

    v_start = np.zeros(n, dtype=bool)
    v_end = np.zeros(n, dtype=bool)
    for st in strokes:
        v_start[st[0]] = True
        v_end[st[-1]] = True
    for mk in inside:
        v_start[list(mk)] = True
    for mk in outside:
        v_end[list(mk)] = True
    f_start = v_start[F].any(axis=1)
    f_end = v_end[F].any(axis=1)
    hard_start = f_start & ~f_end
    hard_end = f_end & ~f_start

    w = np.ones(m)
    pull = np.zeros(m, dtype=bool)
    marks = [(True, list(mk)) for mk in inside] + [(False, list(mk)) for mk in outside]
    if marks:
        neighbour_other = np.zeros(m, dtype=bool)
        differ = field_side[g.ef] != field_side[g.eg]
        neighbour_other[g.ef[differ]] = True
        neighbour_other[g.eg[differ]] = True
        depth = _distances(_centroid_graph(g, 0.0), np.flatnonzero(neighbour_other))
        crease_graph = _centroid_graph(g, wall)
        for is_inside, mk in marks:
            at = np.zeros(n, dtype=bool)
            at[mk] = True
            src = np.flatnonzero(at[F].any(axis=1))
            if not np.any(field_side[src] != is_inside):
                continue
            dep = depth[src]
            dep = dep[np.isfinite(dep)]
            r = reach * (dep.max() if len(dep) else 0.0)
            if r <= 0.0:
                continue
            dz = _distances(crease_graph, src)
            take = (dz < r) & (dz / r < w)
            w[take] = dz[take] / r
            pull[take] = is_inside

    a = g.area
    unary = np.zeros((m, 2))
    unary[:, 0] = a * w * np.maximum(0.0, -s)
    unary[:, 1] = a * w * np.maximum(0.0, s)
    if mark_pull:
        unary[:, 0] += np.where(pull, 0.0, a * (1.0 - w))
        unary[:, 1] += np.where(pull, a * (1.0 - w), 0.0)
    cap = lam * g.length * np.where(g.concave, 1.0 / (1.0 + crease * g.dn), 1.0)
    hard = hard_start | hard_end
    free = ~hard & ((w < 1.0) | (np.abs(s) < 1.0))
    side = np.where(hard, hard_start, field_side)
    seeds = np.flatnonzero(hard_start)
    return SnapProblem(unary, g.ef, g.eg, cap, free, side, seeds, w, s)


def brute_force(p: SnapProblem):
    """The minimum energy over every labelling of the free faces (the others at ``p.side``), by
    enumeration (at most 18 free faces): (energy, one minimizing labelling of every face)."""
    faces = np.flatnonzero(p.free)
    k = len(faces)
    assert k <= 18, f"{k} free faces: too many to enumerate"
    codes = np.arange(2**k, dtype=np.int64)
    bits = ((codes[:, None] >> np.arange(k)) & 1).astype(bool)  # (2^k, k)
    labels = np.repeat(p.side[None, :], len(codes), axis=0)
    labels[:, faces] = bits
    data = np.where(labels, p.unary[:, 0], p.unary[:, 1]).sum(axis=1)
    cut = (labels[:, p.ef] != labels[:, p.eg]).astype(np.float64) @ p.cap
    e = data + cut
    best = int(np.argmin(e))
    return float(e[best]), labels[best]


def connected_start(F, start, seeds) -> np.ndarray:
    """The start-side faces edge-connected through start-side faces to a start-side seed."""
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    seen = {}
    rows, cols = [], []
    for f in range(m):
        for k in range(3):
            a, b = int(F[f, k]), int(F[f, (k + 1) % 3])
            key = (min(a, b), max(a, b))
            if key in seen:
                o = seen.pop(key)
                if start[o] and start[f]:
                    rows.append(o)
                    cols.append(f)
            else:
                seen[key] = f
    adj = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(m, m)).tocsr()
    src = [int(f) for f in seeds if start[f]]
    keep = np.zeros(m, dtype=bool)
    if not src:
        return keep
    d = dijkstra(adj, directed=False, indices=src, min_only=True, unweighted=True)
    keep[np.isfinite(d)] = True
    return keep & np.asarray(start, dtype=bool)
