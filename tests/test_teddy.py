"""Teddy (benchmark mesh 161, the paper's sec. 4.1 example): a head / body cut from one stroke.

What the data shows (checked by ``test_head_labels``): the teddy's up direction is +y (y runs from
-0.73 at the feet to 0.94 at the top of an ear). In the human segmentation ``seg/161/161_0.seg`` the
label centroids are: 0 body (y = -0.21), 1 and 2 the legs (y = -0.52, -0.51, x = +-0.49), 3 and 4 the
arms (y = 0.21, x = +-0.50), 5 the head (y = 0.56, 5211 faces), 6 and 7 the ears (y = 0.71 and 0.82,
x = +0.35 and -0.32, 960 and 962 faces). Head + ears = 7133 faces, the head size the paper reports.
So the three highest labels, {5, 6, 7}, are the head; the fourth highest (an arm) is far below.

The stroke is computed from the data: it starts at the vertex of the head (label 5) farthest from the
body's (label 0) face centroid (the top of the head) and ends at the vertex nearest that centroid (on
the belly). The cut must agree with head/not-head to 1 - RandIndex <= 0.03.
"""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

import harmseg_rs as hs
import meshes

HEAD = (5, 6, 7)


def one_minus_rand_index(a, b):
    """1 - RI over unordered pairs of faces, from the contingency table (METHOD.md sec. 9)."""
    a = np.asarray(a)
    b = np.asarray(b)
    assert a.shape == b.shape
    m = len(a)
    _, ai = np.unique(a, return_inverse=True)
    _, bi = np.unique(b, return_inverse=True)
    table = np.zeros((ai.max() + 1, bi.max() + 1), dtype=np.float64)
    np.add.at(table, (ai, bi), 1.0)

    def pairs(x):
        return (x * (x - 1) / 2).sum()

    same_a = pairs(table.sum(axis=1))
    same_b = pairs(table.sum(axis=0))
    same_both = pairs(table)
    disagree = same_a + same_b - 2 * same_both
    return disagree / (m * (m - 1) / 2)


def test_rand_index_helper():
    # METHOD.md sec. 9 test vector, and a brute-force count over pairs
    est = [0, 0, 1, 1, 2, 2]
    ref = [0, 1, 3, 2, 2, 2]
    assert one_minus_rand_index(est, ref) == pytest.approx(4 / 15, abs=1e-15)
    rng = np.random.default_rng(3)
    a = rng.integers(0, 3, 40)
    b = rng.integers(0, 4, 40)
    bad = sum((a[i] == a[j]) != (b[i] == b[j]) for i in range(40) for j in range(i + 1, 40))
    assert one_minus_rand_index(a, b) == pytest.approx(bad / (40 * 39 / 2), abs=1e-15)
    assert one_minus_rand_index(a, a) == 0


@pytest.fixture(scope="module")
def teddy(psb):
    path = psb / "off" / "161.off"
    mesh = hs.Mesh.load(str(path))
    human = np.loadtxt(psb / "seg" / "161" / "161_0.seg", dtype=np.int64)
    V = np.asarray(mesh.vertices)
    F = np.asarray(mesh.faces)
    assert len(human) == len(F)
    C = V[F].mean(axis=1)
    body_c = C[human == 0].mean(axis=0)
    head_v = np.unique(F[human == 5])
    p = int(head_v[np.argmax(np.linalg.norm(V[head_v] - body_c, axis=1))])
    q = int(np.argmin(np.linalg.norm(V - body_c, axis=1)))
    return {"mesh": mesh, "V": V, "F": F, "C": C, "human": human, "p": p, "q": q,
            "head": np.isin(human, HEAD)}


@pytest.fixture(scope="module")
def teddy_seg(teddy):
    return hs.segment(teddy["mesh"], [[teddy["p"], teddy["q"]]], preset="paper")


def _face_components(F, mask):
    idx = np.flatnonzero(mask)
    sub = F[idx]
    E = np.sort(np.vstack([sub[:, [0, 1]], sub[:, [1, 2]], sub[:, [2, 0]]]), axis=1)
    fid = np.tile(np.arange(len(idx)), 3)
    order = np.lexsort((E[:, 1], E[:, 0]))
    E, fid = E[order], fid[order]
    same = np.all(E[1:] == E[:-1], axis=1)
    k = len(idx)
    A = sp.csr_matrix((np.ones(same.sum()), (fid[:-1][same], fid[1:][same])), shape=(k, k))
    return connected_components(A, directed=False)[0]


def test_head_labels(teddy):
    """The labels at the top (+y) are 5, 6, 7, well above the rest; together they are one piece."""
    human, C, V = teddy["human"], teddy["C"], teddy["V"]
    extent = V.max(axis=0) - V.min(axis=0)
    assert int(np.argmax(extent)) == 1  # the teddy stands along y
    labels = np.unique(human)
    heights = np.array([C[human == k, 1].mean() for k in labels])
    order = labels[np.argsort(-heights)]
    assert set(order[:3].tolist()) == set(HEAD)
    hs_sorted = np.sort(heights)[::-1]
    assert hs_sorted[2] - hs_sorted[3] > 0.2 * extent[1]
    assert _face_components(teddy["F"], teddy["head"]) == 1
    assert teddy["head"].sum() == 7133  # the paper: "The head has ... 7133 faces"
    # the stroke: start high in the head, end on the body
    assert human[np.any(teddy["F"] == teddy["p"], axis=1)].tolist().count(5) >= 1
    assert np.all(human[np.any(teddy["F"] == teddy["q"], axis=1)] == 0)


def test_teddy_head_cut(teddy, teddy_seg):
    labels = np.asarray(teddy_seg.labels)
    F = teddy["F"]
    assert labels.shape == (len(F),)
    assert set(np.unique(labels).tolist()) == {0, 1}
    err = one_minus_rand_index(labels == 1, teddy["head"])
    assert err <= 0.03, f"1 - RI = {err:.4f}"
    # the head side holds the stroke start, the body side the end
    assert np.all(labels[np.any(F == teddy["p"], axis=1)] == 1)
    assert np.all(labels[np.any(F == teddy["q"], axis=1)] == 0)
    # both sides are edge-connected (a neck cut of a closed genus-0 surface)
    assert _face_components(F, labels == 1) == 1
    assert _face_components(F, labels == 0) == 1


def test_teddy_cut_details(teddy, teddy_seg):
    seg = teddy_seg
    n = len(teddy["V"])
    field = np.asarray(seg.field)
    assert field.shape == (n,)
    assert np.all(np.isfinite(field))
    assert field[teddy["p"]] > 0.99 and field[teddy["q"]] < 0.01
    vals = np.asarray(seg.values)
    score = np.asarray(seg.score)
    assert 1 <= len(vals) <= 15
    assert np.all(np.isfinite(score))
    assert seg.chosen == int(np.argmin(score))
    assert np.abs(score - np.asarray(seg.centreness) * np.asarray(seg.concavity)).max() <= 1e-12
    # the cut components are closed (closed mesh) and their length is 2 pi r of the chosen line
    assert len(seg.cut) >= 1
    assert all(ln.closed for ln in seg.cut)
    length = sum(ln.length for ln in seg.cut)
    assert abs(np.asarray(seg.radii)[seg.chosen] * 2 * np.pi - length) <= 1e-9 * length
    # the scores agree with score_isolines on the radii, t = N'/2
    cen, lam, sc = (np.asarray(a) for a in hs.score_isolines(np.asarray(seg.radii)))
    assert np.abs(sc - score).max() <= 1e-12
    # cut side by the rule of METHOD.md sec. 7: label-1 faces have mean field >= tau*
    tau = vals[seg.chosen]
    fmean = field[teddy["F"]].mean(axis=1)
    assert np.all(fmean[np.asarray(seg.labels) == 1] >= tau)


def test_segmenter_same_as_segment(teddy, teddy_seg):
    s = hs.Segmenter(teddy["mesh"], preset="paper")
    assert s.n_parts == 1
    assert np.all(np.asarray(s.labels) == 0)
    seg = s.add_stroke([teddy["p"], teddy["q"]])
    assert np.array_equal(np.asarray(seg.labels), np.asarray(teddy_seg.labels))
    assert np.array_equal(np.asarray(s.labels), np.asarray(teddy_seg.labels))
    # The Segmenter solves by a low-rank update of its kept factor, segment() afresh: equal to
    # well within the 1e-8 relative the update promises (measured ~5e-12).
    assert np.abs(np.asarray(seg.field) - np.asarray(teddy_seg.field)).max() <= 1e-10
    assert s.n_parts == 2
    first = np.asarray(s.labels).copy()
    assert s.undo() is True
    assert s.n_parts == 1
    assert np.all(np.asarray(s.labels) == 0)
    assert s.undo() is False
    assert s.n_parts == 1
    assert s.redo() is True
    assert s.n_parts == 2
    assert np.array_equal(np.asarray(s.labels), first)
    assert s.redo() is False
    assert s.n_parts == 2


def test_segmenter_second_stroke_arm(teddy):
    """A second stroke, arm tip -> belly, cuts the arm off the body part; the head keeps label 1."""
    human, V, F, C = teddy["human"], teddy["V"], teddy["F"], teddy["C"]
    body_c = C[human == 0].mean(axis=0)
    # the arm: of labels 3 and 4, the one at +x (see the module docstring)
    arm = 3 if C[human == 3, 0].mean() > 0 else 4
    arm_v = np.unique(F[human == arm])
    tip = int(arm_v[np.argmax(np.linalg.norm(V[arm_v] - body_c, axis=1))])
    s = hs.Segmenter(teddy["mesh"], preset="paper")
    s.add_stroke([teddy["p"], teddy["q"]])
    head_side = np.asarray(s.labels) == 1
    seg = s.add_stroke([tip, teddy["q"]])
    labels = np.asarray(s.labels)
    assert np.array_equal(labels, np.asarray(seg.labels))
    assert s.n_parts == 3
    assert set(np.unique(labels).tolist()) == {0, 1, 2}
    assert np.array_equal(labels == 1, head_side)  # the head part is untouched
    new = labels == 2
    assert np.all(labels[np.any(F == tip, axis=1)] == 2)
    assert not np.any(new & head_side)
    human_arm = human == arm
    # 0.75: with METHOD.md 7's changed rule (components ending on the head cut count) 79% of
    # the new part is the human arm (it was >= 80% when they did not count).
    assert (new & human_arm).sum() >= 0.75 * new.sum()
    assert (new & human_arm).sum() >= 0.8 * human_arm.sum()
    # the field is 0 outside the solved part (vertices used only by head faces)
    field = np.asarray(seg.field)
    used_elsewhere = np.zeros(len(V), bool)
    used_elsewhere[F[~head_side].ravel()] = True
    only_head = np.zeros(len(V), bool)
    only_head[F[head_side].ravel()] = True
    only_head &= ~used_elsewhere
    assert only_head.sum() > 0
    assert np.all(field[only_head] == 0)
    assert s.undo() is True
    assert s.n_parts == 2
    assert np.array_equal(np.asarray(s.labels) == 1, head_side)
