"""Segmenter.prepare() and the low-rank update (issue 8) against the scipy reference.

A prepared Segmenter keeps one Cholesky factor per part and solves every stroke as a low-rank
update of it (METHOD.md 4, crates/harmseg/src/field/solver.rs). Its fields must equal the reference's
least-squares and Dirichlet fields (tests/reference.py, SuperLU of the same systems) to 1e-8
relative, with the same chosen isoline and the same labels, over several strokes on one
prepared Segmenter; the fresh direct path ("fresh") must agree with it; re-scoring must equal a
new proposal; the cache must respect its budget.
"""

import numpy as np
import pytest

import harmseg_rs as hs

import meshes
import reference as ref

TOL_FIELD = 1e-8


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300))


def neck_tube():
    V, F = meshes.tube(24, 40, radius=1.0, length=4.0)
    z = V[:, 2]
    r = 1.0 - 0.5 * np.exp(-(((z - 2.0) / 0.4) ** 2))
    V = V.copy()
    V[:, 0] *= r
    V[:, 1] *= r
    return V, F


def strokes_for(V, n, seed):
    """Pairs of vertices far apart along the mesh's longest axis (likely to give a cut)."""
    rng = np.random.default_rng(seed)
    axis = int(np.argmax(V.max(axis=0) - V.min(axis=0)))
    order = np.argsort(V[:, axis])
    lo, hi = order[: len(V) // 4], order[-(len(V) // 4):]
    return [[int(rng.choice(lo)), int(rng.choice(hi))] for _ in range(n)]


def cases(psb=None):
    out = [("neck tube", *neck_tube())]
    if psb is not None:
        m = hs.Mesh.load(psb / "off" / "161.off")
        out.append(("161", np.asarray(m.vertices), np.asarray(m.faces)))
    return out


def assert_prepared_strokes_match_the_reference(name, V, F, seg, strokes, route, **options):
    """Each stroke on the prepared ``seg``: no new cache entry, the route ``route``, and the
    reference's field (to TOL_FIELD), chosen isoline and labels (``options`` go to
    ``reference.segment``); a stroke the reference refuses is refused too."""
    seg.prepare()
    prepared = seg.cache_bytes
    assert prepared > 0
    compared = 0
    for stroke in strokes:
        try:
            want = ref.segment(V, F, [stroke], **options)
        except ref.ReferenceError_:
            with pytest.raises(hs.HarmsegError):
                seg.propose([stroke])
            continue
        got = seg.propose([stroke])
        assert seg.last_route == route
        assert seg.cache_bytes == prepared, f"{name}: a stroke after prepare() built something new"
        d = rel(got.field, want["field"])
        assert d <= TOL_FIELD, f"{name} {options} {stroke}: field differs by {d:.2e}"
        assert int(got.chosen) == want["chosen"], f"{name} {stroke}: chosen isoline differs"
        diff = np.flatnonzero(np.asarray(got.labels) != want["labels"])
        assert len(diff) == 0, f"{name} {stroke}: {len(diff)} labels differ"
        compared += 1
    assert compared >= 3, f"{name}: only {compared} strokes gave a cut"


@pytest.mark.parametrize("formulation", ["least_squares", "dirichlet"])
def test_prepared_updates_equal_the_reference(psb, formulation):
    for name, V, F in cases(psb):
        seg = hs.Segmenter(hs.Mesh(V, F), formulation=formulation, preset="paper")
        assert seg.solve_method == "auto"
        assert_prepared_strokes_match_the_reference(
            name, V, F, seg, strokes_for(V, 6, seed=3), "update", formulation=formulation)


@pytest.mark.parametrize("kind", ["uniform", "cotangent"])
def test_one_ring_route_equals_the_reference(psb, kind):
    """solve_method="onering" (the route "auto" takes on large parts): the one-ring factor and its
    low-rank update (crates/harmseg/src/field/onering.rs) against the scipy reference's SuperLU of the
    two-ring least-squares system."""
    for name, V, F in cases(psb):
        seg = hs.Segmenter(hs.Mesh(V, F), preset="paper", kind=kind)
        seg.solve_method = "onering"
        assert_prepared_strokes_match_the_reference(
            name, V, F, seg, strokes_for(V, 5, seed=11), "onering", kind=kind)


def test_auto_takes_the_one_ring_route_from_its_threshold():
    V, F = neck_tube()
    mesh = hs.Mesh(V, F)
    stroke = strokes_for(V, 1, seed=2)
    seg = hs.Segmenter(mesh)  # the defaults: cotangent weights, least squares
    assert seg.solve_method == "auto" and seg.last_route is None
    assert seg.one_ring_from == 200_000
    seg.propose(stroke)
    assert seg.last_route == "update"
    seg.one_ring_from = len(V)
    seg.propose(stroke)
    assert seg.last_route == "onering"
    paper = hs.Segmenter(mesh, preset="paper")  # concavity weights: the two-ring update
    paper.one_ring_from = 0
    paper.propose(stroke)
    assert paper.last_route == "update"


def test_one_ring_refuses_what_it_cannot_solve():
    V, F = neck_tube()
    seg = hs.Segmenter(hs.Mesh(V, F), preset="paper")  # concavity weights: not symmetric
    seg.solve_method = "onering"
    assert seg.solve_method == "onering"
    with pytest.raises(hs.HarmsegError, match="one-ring"):
        seg.propose(strokes_for(V, 1, seed=1))
    seg = hs.Segmenter(hs.Mesh(V, F), formulation="dirichlet", kind="cotangent")
    seg.solve_method = "onering"
    with pytest.raises(hs.HarmsegError, match="one-ring"):
        seg.propose(strokes_for(V, 1, seed=1))


def test_update_equals_the_fresh_direct_path(psb):
    for name, V, F in cases(psb):
        mesh = hs.Mesh(V, F)
        a = hs.Segmenter(mesh, preset="paper")
        b = hs.Segmenter(mesh, preset="paper")
        b.solve_method = "fresh"
        compared = raised = 0
        for stroke in strokes_for(V, 4, seed=5):
            try:
                x = a.propose([stroke])
            except hs.HarmsegError:
                raised += 1
                with pytest.raises(hs.HarmsegError):  # the fresh path refuses it too
                    b.propose([stroke])
                continue
            y = b.propose([stroke])
            assert a.last_route == "update" and b.last_route == "fresh"
            assert rel(x.field, y.field) <= TOL_FIELD
            assert np.array_equal(np.asarray(x.labels), np.asarray(y.labels))
            compared += 1
        assert compared >= 2, f"{name}: {raised} of {compared + raised} strokes raised; too few compared"
    with pytest.raises(hs.HarmsegError):
        b.solve_method = "cholmod"


def test_prepare_after_accept_and_the_budget():
    V, F = neck_tube()
    mesh = hs.Mesh(V, F)
    seg = hs.Segmenter(mesh, preset="paper")
    seg.prepare()
    one = seg.cache_bytes
    top = int(np.argmax(V[:, 2]))
    bottom = int(np.argmin(V[:, 2]))
    cut = seg.propose([[top, bottom]])
    seg.accept(cut)
    assert seg.n_parts == 2
    seg.prepare([0, 1])
    assert seg.cache_bytes > one
    with pytest.raises(hs.HarmsegError):
        seg.prepare([5])
    seg.cache_budget = one // 2
    assert seg.cache_budget == one // 2
    assert seg.cache_bytes <= one // 2
    seg.propose([[top, int(np.argsort(V[:, 2])[-200])]])
    assert seg.cache_bytes <= one // 2


def test_rescore_equals_a_new_proposal():
    V, F = neck_tube()
    mesh = hs.Mesh(V, F)
    top, bottom = int(np.argmax(V[:, 2])), int(np.argmin(V[:, 2]))
    seg = hs.Segmenter(mesh, preset="paper")
    cut = seg.propose([[top, bottom]])
    for n_isolines, score_sigma in [(9, 2.0), (21, 3.0)]:
        r = seg.rescore(cut, n_isolines=n_isolines, score_sigma=score_sigma)
        want = hs.Segmenter(mesh, n_isolines=n_isolines, score_sigma=score_sigma, preset="paper").propose([[top, bottom]])
        assert np.array_equal(np.asarray(r.values), np.asarray(want.values))
        assert int(r.chosen) == int(want.chosen)
        assert np.array_equal(np.asarray(r.labels), np.asarray(want.labels))
        assert np.array_equal(np.asarray(r.field), np.asarray(want.field))
