"""harmseg_rs against the independent numpy/scipy reference (tests/reference.py).

Tolerances (from the issue):
* edge weights (uniform, cotangent, concavity), Laplacian, vertex normals: 1e-12 absolute;
* stroke paths: identical;
* fields (least squares and dirichlet): 1e-8 relative, max|a - b| / max|b|;
* isolines: same number of components, same closed flags, lengths to 1e-9;
* candidate values, radii, centre-ness, concavity, score: 1e-9; identical ``chosen`` and labels;
* Segmenter (successive cuts): identical labels after every stroke.

The cases are generated meshes (tube, ellipsoid, grid plane, capsule) and benchmark meshes
(161 teddy, 1 human, 341 bearing) from the ``psb`` fixture (skipped, with the reason, when
the data is absent). ``harmseg_rs`` is imported unconditionally: if it is missing, the tests
fail rather than skip.
"""

import collections
import functools
import inspect

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.spatial import cKDTree

import harmseg_rs as hs  # no importorskip: a missing binding must fail the tests


# Tests that end, on some cases, in "both sides raise" must still reach a numeric comparison on
# at least one case each: a reference or binding that raised everywhere would otherwise pass.
_GUARDED = {"test_laplacian", "test_segment", "test_segment_kinds", "test_segment_two_strokes",
            "test_segment_options", "test_segmenter", "test_segment_benchmark_axes",
            "test_field_shared_start"}
_RAN: set = set()
_REACHED: "collections.Counter[str]" = collections.Counter()


def _reached():
    """Called by a guarded test once it has compared numbers."""
    _REACHED[inspect.stack()[1].function] += 1


@pytest.fixture(autouse=True)
def _record_run(request):
    _RAN.add(request.node.originalname)
    yield


@pytest.fixture(scope="module", autouse=True)
def _every_guarded_test_compared_numbers():
    yield
    missing = sorted(n for n in _RAN & _GUARDED if _REACHED[n] == 0)
    assert not missing, f"these tests never reached a numeric comparison (every case raised): {missing}"

import meshes
import reference as ref
from conftest import require

TOL_MATRIX = 1e-12
TOL_FIELD = 1e-8
TOL_ISO = 1e-9
TOL_SCORE = 1e-9

TABLE1_RADII = [0.329619, 0.291536, 0.263238, 0.241766, 0.224106, 0.209203, 0.197797,
                0.191638, 0.192596, 0.199868, 0.210924, 0.223829, 0.237291]


# ----------------------------------------------------------------------------------------------
# cases
# ----------------------------------------------------------------------------------------------

def extremes(V, axis=None, among=None):
    """[vertex with max coordinate, vertex with min coordinate] along ``axis`` (default: the
    longest bounding-box axis of the vertices ``among``, default all). Lowest id on ties."""
    idx = np.arange(len(V)) if among is None else np.asarray(among, dtype=np.int64)
    P = V[idx]
    if axis is None:
        axis = int(np.argmax(P.max(axis=0) - P.min(axis=0)))
    return [int(idx[np.argmax(P[:, axis])]), int(idx[np.argmin(P[:, axis])])]


def _gen_tube():
    V, F = meshes.tube(16, 13, 1.0, 4.0)
    return V, F, [[12 * 16 + 8, 0]]


def _gen_ellipsoid():
    V, F = meshes.ellipsoid(3, 2.0, 1.0, 0.7)
    return V, F, [extremes(V, 0)]


def _gen_grid():
    V, F = meshes.grid_plane(14, 10, 2.0, 1.0)
    return V, F, [[0, 15 * 11 - 1]]


def _gen_capsule():
    V, F = meshes.capsule(16, 17, 4, 1.0, 8.0)
    return V, F, [extremes(V, 2)]


GENERATED = {
    "tube": _gen_tube,
    "ellipsoid": _gen_ellipsoid,
    "grid": _gen_grid,
    "capsule": _gen_capsule,
}
BENCH = ["161", "1", "341"]
ALL_CASES = list(GENERATED) + ["psb" + b for b in BENCH]


class Case:
    """A mesh (reference arrays and harmseg_rs Mesh), its strokes, cached reference results."""

    def __init__(self, name, V, F, strokes):
        self.name = name
        self.V = np.ascontiguousarray(V, dtype=np.float64)
        self.F = np.ascontiguousarray(F, dtype=np.int64)
        self.strokes = strokes
        self.mesh = hs.Mesh(self.V, self.F)
        self._cache = {}

    def cached(self, key, fn):
        if key not in self._cache:
            self._cache[key] = fn()
        return self._cache[key]


_CASES = {}


def _make_case(name, psb_dir=None):
    if name not in _CASES:
        if name in GENERATED:
            V, F, strokes = GENERATED[name]()
        else:
            V, F = meshes.load_off(psb_dir / "off" / f"{name[3:]}.off")
            strokes = [extremes(V)]
        _CASES[name] = Case(name, V, F, strokes)
    return _CASES[name]


@pytest.fixture(params=ALL_CASES)
def case(request):
    name = request.param
    if name in GENERATED:
        return _make_case(name)
    psb = request.getfixturevalue("psb")
    return _make_case(name, psb)


@pytest.fixture(params=list(GENERATED))
def gen_case(request):
    return _make_case(request.param)


# ----------------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------------

def sparse_max_abs_diff(A, B):
    """max |A - B| over all entries of two sparse matrices of the same shape."""
    A = sp.csr_matrix(A)
    B = sp.csr_matrix(B)
    assert A.shape == B.shape, (A.shape, B.shape)
    D = (A - B).tocsr()
    return float(np.abs(D.data).max()) if D.nnz else 0.0


def rel_diff(a, b):
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def assert_close(got, want, tol, what):
    got = np.asarray(got, dtype=np.float64)
    want = np.asarray(want, dtype=np.float64)
    assert got.shape == want.shape, f"{what}: shape {got.shape} != {want.shape}"
    if got.size:
        err = np.abs(got - want).ravel()
        k = int(np.argmax(err))
        assert err[k] <= tol, (f"{what}: max abs diff {err[k]:.3e} > {tol:.0e} at {k}: "
                               f"got {got.ravel()[k]!r}, reference {want.ravel()[k]!r}")


def ref_field(case, formulation="least_squares", kind="concavity", sigma=0.5, strokes=None):
    strokes = case.strokes if strokes is None else strokes
    key = ("field", formulation, kind, sigma, repr(strokes))
    return case.cached(key, lambda: ref.harmonic_field(case.V, case.F, strokes, formulation,
                                                         1000.0, kind, sigma))


def ref_segment(case, formulation="least_squares", kind="concavity", strokes=None):
    strokes = case.strokes if strokes is None else strokes
    key = ("segment", formulation, kind, repr(strokes))

    def run():
        try:
            return ref.segment(case.V, case.F, strokes, formulation=formulation, kind=kind)
        except ref.ReferenceError_ as e:
            return e
    return case.cached(key, run)


def group_isolines(lines):
    by = {}
    for ln in lines:
        by.setdefault(float(ln.value), []).append(ln)
    return by


def compare_components(got_lines, want_comps, tau, what):
    """Compare harmseg_rs Isolines of one value with reference components."""
    assert len(got_lines) == len(want_comps), \
        f"{what} tau={tau}: {len(got_lines)} components, reference {len(want_comps)}"
    gl = sorted(got_lines, key=lambda l: (l.length, l.closed))
    wl = sorted(want_comps, key=lambda c: (c["length"], c["closed"]))
    assert_close([l.length for l in gl], [c["length"] for c in wl], TOL_ISO,
                 f"{what} tau={tau} sorted lengths")
    assert [bool(l.closed) for l in gl] == [c["closed"] for c in wl], \
        f"{what} tau={tau}: closed flags differ"
    for l, c in zip(gl, wl):
        pts = np.asarray(l.points, dtype=np.float64)
        assert pts.shape == c["points"].shape, \
            f"{what} tau={tau}: {pts.shape[0]} points, reference {c['points'].shape[0]}"
        # the same crossing points (chain start and direction are free)
        d, _ = cKDTree(pts).query(c["points"])
        assert d.max() <= TOL_ISO, f"{what} tau={tau}: crossing point off by {d.max():.3e}"
        # the binding's own points in chain order add up to its length
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()
        if l.closed:
            seg += np.linalg.norm(pts[0] - pts[-1])
        assert abs(seg - l.length) <= TOL_ISO * max(1.0, l.length), \
            f"{what} tau={tau}: chain-order polyline length {seg} != .length {l.length}"


# ----------------------------------------------------------------------------------------------
# METHOD 1-3
# ----------------------------------------------------------------------------------------------

def test_vertex_normals(case):
    got = np.asarray(hs.vertex_normals(case.mesh))
    assert_close(got, ref.vertex_normals(case.V, case.F), TOL_MATRIX, f"{case.name} normals")


@pytest.mark.parametrize("kind", ["uniform", "cotangent", "concavity"])
def test_edge_weights(case, kind):
    got = hs.edge_weights(case.mesh, kind=kind, sigma=0.5)
    assert sp.issparse(got)
    want = ref.edge_weights(case.V, case.F, kind, 0.5)
    err = sparse_max_abs_diff(got, want)
    assert err <= TOL_MATRIX, f"{case.name} {kind} weights: max abs diff {err:.3e}"
    # every ordered neighbour pair is present (explicit zeros aside) and nothing else
    g = sp.csr_matrix(got)
    g.eliminate_zeros()
    w = want.copy()
    w.eliminate_zeros()
    assert (abs(g) > 0).nnz == (abs(w) > 0).nnz


@pytest.mark.parametrize("sigma", [0.0, 0.3, 1.0])
def test_concavity_weights_sigma(gen_case, sigma):
    got = hs.edge_weights(gen_case.mesh, kind="concavity", sigma=sigma)
    want = ref.edge_weights(gen_case.V, gen_case.F, "concavity", sigma)
    assert sparse_max_abs_diff(got, want) <= TOL_MATRIX


@pytest.mark.parametrize("kind", ["uniform", "cotangent", "concavity"])
def test_laplacian(case, kind):
    try:
        want = ref.laplacian(case.V, case.F, kind, 0.5)
    except ref.ReferenceError_:
        with pytest.raises(hs.HarmsegError):
            hs.laplacian(case.mesh, kind=kind, sigma=0.5)
        return
    got = hs.laplacian(case.mesh, kind=kind, sigma=0.5)
    assert sp.issparse(got)
    err = sparse_max_abs_diff(got, want)
    assert err <= TOL_MATRIX, f"{case.name} {kind} Laplacian: max abs diff {err:.3e}"
    rows = np.abs(np.asarray(sp.csr_matrix(got).sum(axis=1)).ravel()).max()
    assert rows <= 1e-12, f"row sums of L up to {rows:.3e}"
    _reached()


# ----------------------------------------------------------------------------------------------
# strokes
# ----------------------------------------------------------------------------------------------

def _extra_strokes(case):
    """The case's strokes plus a 3-vertex stroke and a reversed one."""
    n = len(case.V)
    s = case.strokes[0]
    mid = extremes(case.V, axis=(int(np.argmax(np.ptp(case.V, axis=0))) + 1) % 3)[0]
    out = [list(s), [s[1], s[0]], [s[0], mid, s[1]], [0, n - 1], [n // 3, (2 * n) // 3]]
    return [x for x in out if x[0] != x[-1]]


def test_stroke_path(case):
    graph = ref._Graph(case.V, case.F)
    for s in _extra_strokes(case):
        got = np.asarray(hs.stroke_path(case.mesh, s), dtype=np.int64)
        want = ref.stroke_path(case.V, case.F, s, graph)
        assert got.tolist() == want.tolist(), f"{case.name} stroke {s}: path differs"


def test_stroke_path_array_input(gen_case):
    s = np.array(gen_case.strokes[0], dtype=np.int64)
    got = np.asarray(hs.stroke_path(gen_case.mesh, s))
    assert got.tolist() == ref.stroke_path(gen_case.V, gen_case.F, s).tolist()


# ----------------------------------------------------------------------------------------------
# METHOD 4
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("formulation", ["least_squares", "dirichlet"])
def test_field(case, formulation):
    got = np.asarray(hs.harmonic_field(case.mesh, case.strokes, formulation=formulation,
                                       weight=1000.0, kind="concavity", sigma=0.5, preset="paper"))
    want = ref_field(case, formulation)
    err = rel_diff(got, want)
    assert err <= TOL_FIELD, f"{case.name} {formulation}: relative field diff {err:.3e}"


@pytest.mark.parametrize("formulation", ["least_squares", "dirichlet"])
@pytest.mark.parametrize("kind", ["uniform", "cotangent"])
def test_field_kinds(gen_case, formulation, kind):
    got = np.asarray(hs.harmonic_field(gen_case.mesh, gen_case.strokes, formulation=formulation,
                                       weight=1000.0, kind=kind, sigma=0.5, preset="paper"))
    want = ref_field(gen_case, formulation, kind)
    assert rel_diff(got, want) <= TOL_FIELD


@pytest.mark.parametrize("weight", [10.0, 1e5])
def test_field_weight(gen_case, weight):
    got = np.asarray(hs.harmonic_field(gen_case.mesh, gen_case.strokes,
                                       formulation="least_squares", weight=weight, preset="paper"))
    want = ref.field_least_squares(gen_case.V, gen_case.F, gen_case.strokes, W=weight)
    assert rel_diff(got, want) <= TOL_FIELD


def test_field_two_strokes(gen_case):
    s = gen_case.strokes[0]
    n = len(gen_case.V)
    # a second stroke parallel to the first, between the neighbours of its ends
    nb = ref.Topology(gen_case.F, n).neighbours()
    s2 = [int(nb[s[0]][0]), int(nb[s[1]][-1])]
    strokes = [s, s2]
    for form in ["least_squares", "dirichlet"]:
        got = np.asarray(hs.harmonic_field(gen_case.mesh, strokes, formulation=form, preset="paper"))
        want = ref.harmonic_field(gen_case.V, gen_case.F, strokes, form)
        assert rel_diff(got, want) <= TOL_FIELD, form


def test_field_pinned_component():
    """A component holding no stroke vertex is pinned to 0 at its lowest vertex."""
    V, F = meshes.two_spheres(2)
    mesh = hs.Mesh(V, F)
    s = extremes(V[: len(V) // 2], 0)
    for form in ["least_squares", "dirichlet"]:
        got = np.asarray(hs.harmonic_field(mesh, [s], formulation=form, preset="paper"))
        want = ref.harmonic_field(V, F, [s], form)
        assert np.all(np.isfinite(got))
        assert rel_diff(got, want) <= TOL_FIELD, form


# ----------------------------------------------------------------------------------------------
# METHOD 5
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("formulation", ["least_squares", "dirichlet"])
def test_isolines(case, formulation):
    u = ref_field(case, formulation)  # the same field for both sides
    values = ref.isoline_values(15)
    got = group_isolines(hs.isolines(case.mesh, u, values))
    top = ref.Topology(case.F, len(case.V))
    for tau in values:
        want = ref.isolines(case.V, case.F, u, tau, top)
        compare_components(got.get(float(tau), []), want, tau, f"{case.name} {formulation}")


def test_isolines_component_order(case):
    """Components are numbered by their lowest face id (CHOICES)."""
    u = ref_field(case)
    values = ref.isoline_values(15)
    got = group_isolines(hs.isolines(case.mesh, u, values))
    top = ref.Topology(case.F, len(case.V))
    for tau in values:
        want = ref.isolines(case.V, case.F, u, tau, top)
        g = sorted(got.get(float(tau), []), key=lambda l: l.component)
        assert [l.component for l in g] == list(range(len(g)))
        assert_close([l.length for l in g], [c["length"] for c in want], TOL_ISO,
                     f"{case.name} tau={tau} lengths by component index")


def test_isolines_analytic_plane_and_tube():
    V, F = meshes.grid_plane(10, 7, 2.0, 1.5)
    u = V[:, 0] / 2.0
    lines = hs.isolines(hs.Mesh(V, F), u, [0.33, 0.5, 0.71])
    assert len(lines) == 3
    for ln in lines:
        assert not ln.closed
        assert abs(ln.length - 1.5) <= 1e-12
    n = 12
    V, F = meshes.tube(n, 9, 1.0, 4.0)
    u = V[:, 2] / 4.0
    lines = hs.isolines(hs.Mesh(V, F), u, [0.3, 0.5, 0.77])
    assert len(lines) == 3
    for ln in lines:
        assert ln.closed
        assert abs(ln.length - 2 * n * np.sin(np.pi / n)) <= 1e-12


# ----------------------------------------------------------------------------------------------
# METHOD 6
# ----------------------------------------------------------------------------------------------

def test_score_table1():
    cen, lam, score = hs.score_isolines(TABLE1_RADII, t=7.5, sigma=2.0)
    rc, rl, rs = ref.score(TABLE1_RADII, t=7.5, sigma=2.0)
    assert_close(cen, rc, TOL_SCORE, "centreness")
    assert_close(lam, rl, TOL_SCORE, "concavity")
    assert_close(score, rs, TOL_SCORE, "score")
    assert int(np.argmin(score)) == 7  # the paper's line 8


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("t,sigma", [(None, 2.0), (3.0, 1.0), (None, 0.7)])
def test_score_random(seed, t, sigma):
    rng = np.random.default_rng(seed)
    radii = rng.uniform(0.1, 1.0, size=5 + 4 * seed)
    got = hs.score_isolines(radii, t=t, sigma=sigma)
    want = ref.score(radii, t=t, sigma=sigma)
    for g, w, name in zip(got, want, ["centreness", "concavity", "score"]):
        assert_close(g, w, TOL_SCORE, name)


# ----------------------------------------------------------------------------------------------
# METHOD 5-7: segment
# ----------------------------------------------------------------------------------------------

TIE = 1e-12


def check_chosen(seg, want, what, full=None):
    """``seg.chosen`` must be the reference's. Exception: when several candidates' scores tie
    with the smallest to within TIE (rounding noise, e.g. equal rings of a cylinder, where the
    two sides' summation orders give scores of +-1e-16 around 0), any tied index is accepted,
    and the labels expected are the reference's binary cut at the binding's chosen value.
    Returns the labels to expect (full-mesh labels when ``full`` = (labels_before, face_ids,
    new_label) of a successive step)."""
    chosen = int(seg.chosen)
    if chosen == want["chosen"]:
        return want["labels"]
    sc = np.asarray(want["score"])
    tied = np.flatnonzero(sc <= sc.min() + TIE)
    assert chosen in tied, (f"{what}: chosen {chosen} (score {sc[chosen]!r}), reference "
                            f"{want['chosen']} (score {sc[want['chosen']]!r})")
    V, F = want["_mesh"]
    top = ref.Topology(F, len(V))
    starts = [p[0] for p in want["paths"]]
    mask = ref._binary_cut(F, want["field"] if full is None else want["sub_field"],
                           want["values"][chosen], starts, top)
    if full is None:
        return mask.astype(np.int64)
    before, fids, new_label = full
    out = before.copy()
    out[fids[mask]] = new_label
    return out


def compare_segmentation(seg, want, what):
    assert_close(seg.values, want["values"], TOL_SCORE, f"{what} values")
    assert_close(seg.radii, want["radii"], TOL_SCORE, f"{what} radii")
    assert_close(seg.centreness, want["centreness"], TOL_SCORE, f"{what} centreness")
    assert_close(seg.concavity, want["concavity"], TOL_SCORE, f"{what} concavity")
    assert_close(seg.score, want["score"], TOL_SCORE, f"{what} score")
    want_labels = check_chosen(seg, want, what)
    labels = np.asarray(seg.labels)
    assert labels.dtype == np.int64
    diff = np.flatnonzero(labels != want_labels)
    assert len(diff) == 0, (f"{what}: {len(diff)} labels differ, first faces {diff[:10].tolist()} "
                            f"(got {labels[diff[:10]].tolist()})")
    assert rel_diff(seg.field, want["field"]) <= TOL_FIELD, f"{what} field"


def compare_on_own_field(seg, V, F, strokes, what, n_isolines=15, t=None, score_sigma=2.0):
    """Isolines, candidates, scores, chosen and labels of the reference run on the binding's
    own field: equal to 1e-9 / exactly, whatever the two linear solvers' rounding (a field
    difference of ~1e-10, the least-squares system's conditioning limit, can move radii by a
    few 1e-9 on some meshes)."""
    own = ref.segment_from_field(V, F, strokes, np.asarray(seg.field), n_isolines, t, score_sigma)
    compare_segmentation(seg, own, what + " (on its own field)")


@pytest.mark.parametrize("formulation", ["least_squares", "dirichlet"])
def test_segment(case, formulation):
    want = ref_segment(case, formulation)
    if isinstance(want, ref.ReferenceError_):
        with pytest.raises(hs.HarmsegError):
            hs.segment(case.mesh, case.strokes, formulation=formulation, preset="paper")
        return
    seg = hs.segment(case.mesh, case.strokes, n_isolines=15, formulation=formulation,
                     weight=1000.0, kind="concavity", sigma=0.5, t=None, score_sigma=2.0, preset="paper")
    compare_on_own_field(seg, case.V, case.F, case.strokes, f"{case.name} {formulation}")
    compare_segmentation(seg, want, f"{case.name} {formulation}")
    _reached()
    # the chosen cut: the counting components crossing a stroke path
    assert len(seg.cut) == len(want["cut"])
    assert_close(sorted(l.length for l in seg.cut), sorted(c["length"] for c in want["cut"]),
                 TOL_ISO, f"{case.name} cut lengths")
    assert abs(sum(l.length for l in seg.cut) / (2 * np.pi) - want["radii"][want["chosen"]]) <= TOL_ISO


@pytest.mark.parametrize("kind", ["uniform", "cotangent"])
def test_segment_kinds(gen_case, kind):
    want = ref_segment(gen_case, "least_squares", kind)
    if isinstance(want, ref.ReferenceError_):
        with pytest.raises(hs.HarmsegError):
            hs.segment(gen_case.mesh, gen_case.strokes, kind=kind, preset="paper")
        return
    seg = hs.segment(gen_case.mesh, gen_case.strokes, kind=kind, preset="paper")
    compare_segmentation(seg, want, f"{gen_case.name} {kind}")
    _reached()


def test_segment_two_strokes(gen_case):
    s = gen_case.strokes[0]
    nb = ref.Topology(gen_case.F, len(gen_case.V)).neighbours()
    strokes = [s, [int(nb[s[0]][0]), int(nb[s[1]][-1])]]
    want = ref_segment(gen_case, "least_squares", "concavity", strokes)
    if isinstance(want, ref.ReferenceError_):
        with pytest.raises(hs.HarmsegError):
            hs.segment(gen_case.mesh, strokes, preset="paper")
        return
    compare_segmentation(hs.segment(gen_case.mesh, strokes, preset="paper"), want, f"{gen_case.name} 2 strokes")
    _reached()


def test_segment_options(gen_case):
    """n_isolines, t and score_sigma reach the scoring."""
    for n_iso, t, ss in [(9, None, 2.0), (15, 5.0, 1.5)]:
        try:
            want = ref.segment(gen_case.V, gen_case.F, gen_case.strokes, n_isolines=n_iso, t=t,
                               score_sigma=ss)
        except ref.ReferenceError_:
            with pytest.raises(hs.HarmsegError):
                hs.segment(gen_case.mesh, gen_case.strokes, n_isolines=n_iso, t=t, score_sigma=ss, preset="paper")
            continue
        seg = hs.segment(gen_case.mesh, gen_case.strokes, n_isolines=n_iso, t=t, score_sigma=ss, preset="paper")
        compare_segmentation(seg, want, f"{gen_case.name} n={n_iso} t={t} sigma={ss}")
        _reached()


# ----------------------------------------------------------------------------------------------
# Successive cuts (Segmenter)
# ----------------------------------------------------------------------------------------------

def next_stroke(V, F, labels):
    """A deterministic stroke inside the largest part: the extremes, along that part's longest
    axis, of the vertices used only by that part's faces."""
    counts = np.bincount(labels)
    part = int(np.argmax(counts))
    inside = np.zeros(len(V), dtype=bool)
    inside[np.unique(F[labels == part])] = True
    inside[np.unique(F[labels != part])] = False
    return extremes(V, among=np.flatnonzero(inside))


def successive_case(case, n_strokes):
    """Strokes (first = the case's stroke, then :func:`next_stroke`) and the reference result."""

    def run():
        strokes = [list(case.strokes[0])]
        labels = np.zeros(len(case.F), dtype=np.int64)
        steps = []
        for k in range(n_strokes):
            if k > 0:
                strokes.append(next_stroke(case.V, case.F, labels))
            try:
                labels, st = ref.successive(case.V, case.F, strokes)
            except ref.ReferenceError_ as e:
                return strokes, steps, e
            steps = st
        return strokes, steps, None
    return case.cached(("successive", n_strokes), run)


@pytest.mark.parametrize("n_strokes", [3])
def test_segmenter(case, n_strokes):
    strokes, steps, err = successive_case(case, n_strokes)
    s = hs.Segmenter(case.mesh, n_isolines=15, formulation="least_squares", weight=1000.0,
                     kind="concavity", sigma=0.5, score_sigma=2.0, preset="paper")
    for k, stroke in enumerate(strokes):
        if k == len(steps) and err is None:
            break
        if k == len(steps):
            assert err is not None
            with pytest.raises(hs.HarmsegError):
                s.add_stroke(stroke)
            break
        seg = s.add_stroke(stroke)
        want = steps[k]
        what = f"{case.name} stroke {k} {stroke}"
        before = steps[k - 1]["labels"] if k else np.zeros(len(case.F), dtype=np.int64)
        want_labels = check_chosen(seg, want, what, (before, want["face_ids"], k + 1))
        if int(seg.chosen) != want["chosen"]:
            # a rounding tie was broken differently: later reference steps no longer apply
            steps = steps[:k + 1]
            err = None
        got_labels = np.asarray(seg.labels)
        diff = np.flatnonzero(got_labels != want_labels)
        assert len(diff) == 0, (f"{what}: {len(diff)} labels differ, first faces {diff[:10].tolist()}"
                                f" got {got_labels[diff[:10]].tolist()} "
                                f"reference {want_labels[diff[:10]].tolist()}")
        assert np.array_equal(np.asarray(s.labels), want_labels)
        assert s.n_parts == k + 2
        assert_close(seg.values, want["values"], TOL_SCORE, f"{what} values")
        assert_close(seg.radii, want["radii"], TOL_SCORE, f"{what} radii")
        assert_close(seg.score, want["score"], TOL_SCORE, f"{what} score")
        assert rel_diff(seg.field, want["field"]) <= TOL_FIELD, f"{what} field"
        _reached()
    if steps:
        lab = np.asarray(s.labels)
        assert sorted(np.unique(lab).tolist()) == list(range(len(steps) + 1))


def test_segmenter_undo_redo(gen_case):
    strokes, steps, err = successive_case(gen_case, 2)
    if len(steps) < 2:
        pytest.skip(f"reference could not make two cuts on {gen_case.name}: {err}")
    s = hs.Segmenter(gen_case.mesh, preset="paper")
    for st in strokes:
        s.add_stroke(st)
    assert np.array_equal(np.asarray(s.labels), steps[1]["labels"])
    assert s.undo() is True
    assert np.array_equal(np.asarray(s.labels), steps[0]["labels"])
    assert s.n_parts == 2
    assert s.redo() is True
    assert np.array_equal(np.asarray(s.labels), steps[1]["labels"])
    assert s.redo() is False


# ----------------------------------------------------------------------------------------------
# Self-checks of the reference itself (independent of harmseg_rs)
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["uniform", "cotangent", "concavity"])
def test_reference_laplacian_rows_sum_to_zero(gen_case, kind):
    L = ref.laplacian(gen_case.V, gen_case.F, kind, 0.5)
    assert np.abs(np.asarray(L.sum(axis=1)).ravel()).max() <= 1e-14
    assert np.all(L.diagonal() == 1.0)


def test_reference_cotangent_matches_igl(gen_case):
    igl = require("igl", "libigl (pip install libigl) is needed for this check")
    C = sp.csr_matrix(igl.cotmatrix(gen_case.V, gen_case.F))
    W = ref.edge_weights(gen_case.V, gen_case.F, "cotangent")
    # igl's cotmatrix is W off the diagonal and -rowsum(W) on it: -cotmatrix = D - W
    D = sp.diags(np.asarray(W.sum(axis=1)).ravel())
    assert sparse_max_abs_diff(D - W, -C) <= 1e-12


def test_reference_dirichlet_matches_igl_harmonic(gen_case):
    igl = require("igl", "libigl (pip install libigl) is needed for this check")
    s = gen_case.strokes[0]
    u = ref.field_dirichlet(gen_case.V, gen_case.F, [s], kind="cotangent")
    ui = igl.harmonic(gen_case.V, gen_case.F, np.array([s[0], s[-1]], dtype=np.int64),
                      np.array([[1.0], [0.0]]), 1)
    assert np.abs(u - np.asarray(ui).ravel()).max() <= 1e-10


def test_reference_least_squares_is_not_harmonic():
    V, F = meshes.ellipsoid(3, 2.0, 1.0, 1.0)
    s = extremes(V, 0)
    a = ref.field_least_squares(V, F, [s], kind="cotangent")
    b = ref.field_dirichlet(V, F, [s], kind="cotangent")
    assert 0.1 < np.abs(a - b).max() < 0.4  # METHOD 4: they differ by ~0.2
    assert abs(a[s[0]] - 1) < 1e-4 and abs(a[s[1]]) < 1e-4


def test_reference_score_table1():
    cen_t = [0.686908, 0.764228, 0.83527, 0.89683, 0.945959, 0.9801994, 0.99778, 0.99778,
             0.980199, 0.9459594, 0.89683, 0.83527, 0.764228]
    cen, lam, M = ref.score(TABLE1_RADII, t=7.5)
    assert np.abs(cen - cen_t).max() <= 1e-6
    assert np.allclose(M, cen * lam, rtol=0, atol=1e-15)
    assert int(np.argmin(M)) == 7


def test_reference_isolines_analytic():
    V, F = meshes.grid_plane(10, 7, 2.0, 1.5)
    for tau in [0.33, 0.5, 0.71]:
        c = ref.isolines(V, F, V[:, 0] / 2.0, tau)
        assert len(c) == 1 and not c[0]["closed"] and abs(c[0]["length"] - 1.5) <= 1e-12
    n = 12
    V, F = meshes.tube(n, 9, 1.0, 4.0)
    for tau in [0.3, 0.5, 0.77]:
        c = ref.isolines(V, F, V[:, 2] / 4.0, tau)
        assert len(c) == 1 and c[0]["closed"]
        assert abs(c[0]["length"] - 2 * n * np.sin(np.pi / n)) <= 1e-12
        assert len(c[0]["points"]) == 2 * n  # one crossing per ring edge and per diagonal


@pytest.mark.parametrize("mid", ["1", "41", "82"])
@pytest.mark.parametrize("formulation", ["least_squares", "dirichlet"])
def test_segment_benchmark_axes(psb, mid, formulation):
    """Strokes between the extremes along each axis: field to 1e-8 and, on the binding's own
    field, identical candidates, chosen and labels (1e-9 for the numbers)."""
    V, F = meshes.load_off(psb / "off" / f"{mid}.off")
    mesh = hs.Mesh(V, F)
    for ax in range(3):
        strokes = [extremes(V, ax)]
        what = f"{mid} axis {ax} {formulation} {strokes}"
        try:
            u = ref.harmonic_field(V, F, strokes, formulation)
        except ref.ReferenceError_:
            with pytest.raises(hs.HarmsegError):
                hs.harmonic_field(mesh, strokes, formulation=formulation, preset="paper")
            continue
        assert rel_diff(hs.harmonic_field(mesh, strokes, formulation=formulation, preset="paper"), u) <= TOL_FIELD, what
        try:
            ref.segment_from_field(V, F, strokes, u)
        except ref.ReferenceError_:
            with pytest.raises(hs.HarmsegError):
                hs.segment(mesh, strokes, formulation=formulation, preset="paper")
            continue
        seg = hs.segment(mesh, strokes, formulation=formulation, preset="paper")
        compare_on_own_field(seg, V, F, strokes, what)
        _reached()


def test_field_shared_start(gen_case):
    """A vertex starting two strokes is penalized twice (least squares), fixed once (dirichlet)."""
    s = gen_case.strokes[0]
    nb = ref.Topology(gen_case.F, len(gen_case.V)).neighbours()
    strokes = [s, [s[0], int(nb[s[1]][0])]]
    for form in ["least_squares", "dirichlet"]:
        got = np.asarray(hs.harmonic_field(gen_case.mesh, strokes, formulation=form, preset="paper"))
        want = ref.harmonic_field(gen_case.V, gen_case.F, strokes, form)
        assert rel_diff(got, want) <= TOL_FIELD, form
    # a small W makes the double penalty visible (~1e-4 with W = 10, ~5e-9 with W = 1000)
    got = np.asarray(hs.harmonic_field(gen_case.mesh, strokes, weight=10.0, preset="paper"))
    want = ref.field_least_squares(gen_case.V, gen_case.F, strokes, W=10.0)
    assert rel_diff(got, want) <= TOL_FIELD
    want = ref_segment(gen_case, "least_squares", "concavity", strokes)
    if isinstance(want, ref.ReferenceError_):
        with pytest.raises(hs.HarmsegError):
            hs.segment(gen_case.mesh, strokes, preset="paper")
    else:
        compare_segmentation(hs.segment(gen_case.mesh, strokes, preset="paper"), want, f"{gen_case.name} shared start")
        _reached()
