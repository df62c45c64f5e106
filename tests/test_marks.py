"""Side marks and the snapping cut from Python (issue 19): the snapping energy against an
independent numpy/scipy reference (tests/snap_reference.py, from cut/snap.rs's module doc) and its
minimum against brute force, marks ending on their side through ``Segmenter.propose`` and
``hs.segment``, bad marks as ``HarmsegError`` naming the mark with nothing accepted changed,
sessions with marks through Python and the CLI, and the corrective user with marks."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import harmseg_rs as hs
import meshes
import snap_reference as ref
from conftest import REPO_DIR

N_AROUND, N_ALONG = 24, 41


def ring(k, j=0):
    return k * N_AROUND + j % N_AROUND


def necked_tube():
    """An open tube along z (0..4) with two necks, at z = 1.3 and z = 2.7; ring k is at
    z = k / 10 and its vertex j is k*24+j."""
    V, F = meshes.tube(N_AROUND, N_ALONG, radius=1.0, length=4.0)
    z = V[:, 2]
    r = 1.0 - 0.5 * np.exp(-(((z - 1.3) / 0.3) ** 2)) - 0.5 * np.exp(-(((z - 2.7) / 0.3) ** 2))
    V[:, :2] *= r[:, None]
    return V, F


# From the bottom (inside the new part) to the middle: the cut runs at the lower neck.
FIRST = [ring(3), ring(20)]
# From the top to the middle, on the rest: the cut runs at the upper neck.
SECOND = [ring(37, 5), ring(22, 5)]


def faces_around(F, vs):
    return np.isin(F, np.asarray(vs).ravel()).any(axis=1)


# --- the snapping energy against the reference --------------------------------------------


def bumpy_capsule():
    """A closed capsule along z with a groove at z = 2.4 (a valley for the crease terms)."""
    V, F = meshes.capsule(n_around=16, n_along=17, n_cap=4, radius=1.0, length=4.0)
    z = V[:, 2]
    V[:, :2] *= (1.0 - 0.35 * np.exp(-(((z - 2.4) / 0.25) ** 2)))[:, None]
    return V, F


def small_tube(seed):
    """A small jittered tube with a neck (few faces, for brute force)."""
    rng = np.random.default_rng(seed)
    V, F = meshes.tube(6, 8, radius=1.0, length=3.5)
    z = V[:, 2]
    V[:, :2] *= (1.0 - 0.3 * np.exp(-(((z - 1.75) / 0.4) ** 2)))[:, None]
    V += rng.normal(scale=0.03, size=V.shape)
    return V, F


def graph_of(mesh, u, tau, h, strokes, inside=(), outside=(), **kw):
    faces, cs, ce, pairs, side, seeds, e, labels = hs.snap_graph(mesh, u, tau, h, strokes, inside, outside, **kw)
    return (np.array(faces, dtype=np.int64), np.array(cs), np.array(ce), pairs, np.array(side, bool),
            np.array(seeds, dtype=np.int64), e, np.array(labels, bool))


def assert_terms_match(V, F, u, tau, h, strokes, inside=(), outside=(), **kw):
    """harmseg's snap graph (free faces, folded unary costs, pairs, sides, seeds) equals the
    reference's to 1e-9; returns both."""
    mesh = hs.Mesh(V, F)
    assert not any(v for k, v in mesh.repairs.items() if k != "components"), "the test mesh needs no repair"
    names = {"lam": "lam", "reach": "reach", "crease": "crease", "wall": "wall"}
    p = ref.snap_problem(V, F, u, tau, h, strokes, inside, outside, **{names[k]: v for k, v in kw.items() if k in names})
    got = graph_of(mesh, u, tau, h, strokes, inside, outside, **kw)
    faces, cs, ce, pairs, side, seeds, e, labels = got
    rf, rcs, rce, rpairs = p.folded()
    np.testing.assert_array_equal(faces, rf, err_msg="free faces")
    np.testing.assert_allclose(cs, rcs, rtol=0, atol=1e-9, err_msg="cost_start")
    np.testing.assert_allclose(ce, rce, rtol=0, atol=1e-9, err_msg="cost_end")
    assert [(k, l) for k, l, _ in pairs] == [(k, l) for k, l, _ in rpairs], "pairs"
    np.testing.assert_allclose([c for *_, c in pairs], [c for *_, c in rpairs], rtol=0, atol=1e-9, err_msg="pair weights")
    np.testing.assert_array_equal(side, p.side, err_msg="sides")
    np.testing.assert_array_equal(seeds, p.seeds, err_msg="seeds")
    return p, got


def tube_case():
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    u = hs.harmonic_field(mesh, [FIRST], kind="cotangent", preset="paper")
    seg = hs.segment(mesh, [FIRST])
    return V, F, u, seg.tau


@pytest.mark.parametrize(
    "kw",
    [
        {},
        {"lam": 0.5, "reach": 1.0, "crease": 3.0, "wall": 0.0},
        {"lam": 2.0, "reach": 3.0, "crease": 0.0, "wall": 8.0, "band": 2.0},
    ],
    ids=["defaults", "params-a", "params-b"],
)
def test_snap_graph_terms_match_the_reference_on_a_necked_tube(kw):
    V, F, u, tau = tube_case()
    h = kw.pop("band", 1.0) / 16.0
    # An inside click past the upper neck (the field says end side), an outside one painted at
    # the bottom (the field says start side): both contradict the field, so both reach.
    p, got = assert_terms_match(V, F, u, tau, h, [FIRST], inside=[[ring(31, 12)]],
                                outside=[[ring(1, 4), ring(1, 5), ring(1, 6)]], **kw)
    assert (p.w < 1.0).sum() > 20, "the marks' reach is exercised"
    assert p.free.sum() > 50


def test_snap_graph_terms_match_the_reference_on_a_grooved_capsule():
    V, F = bumpy_capsule()
    z = V[:, 2]
    u = (z - z.min()) / (z.max() - z.min())
    top, bottom = int(np.argmax(z)), int(np.argmin(z))
    # Cut near the middle; an inside click below the groove's valley and one on the other side of
    # it, an outside click above the cut: reach, wall and crease all act.
    below = int(np.argmin(np.abs(z - 2.1) + np.abs(V[:, 0] - 1.0)))
    across = int(np.argmin(np.abs(z - 1.2) + np.abs(V[:, 1] + 1.0)))
    above = int(np.argmin(np.abs(z - 3.4) + np.abs(V[:, 1] - 1.0)))
    p, _ = assert_terms_match(V, F, u, 0.6, 0.04, [[top, bottom]], inside=[[below], [across]], outside=[[above]])
    assert (p.w < 1.0).sum() > 20
    # A second configuration with no marks: only the band is free.
    p, _ = assert_terms_match(V, F, u, 0.45, 0.08, [[top, bottom]])
    assert (p.w == 1.0).all() and p.free.any()


def brute_cases():
    """Small problems (at most 18 free faces) with and without contradicting marks."""
    out = []
    for seed in range(40):
        V, F = small_tube(seed)
        rng = np.random.default_rng(100 + seed)
        z = V[:, 2]
        u = (z - z.min()) / (z.max() - z.min())
        top, bottom = 7 * 6 + int(rng.integers(6)), int(rng.integers(6))
        tau = float(rng.uniform(0.3, 0.7))
        h = float(rng.uniform(0.02, 0.08))
        kind = seed % 3
        inside, outside = [], []
        if kind >= 1:  # an inside click two rings below the level
            k = max(1, int(np.floor(tau * 7)) - 1)
            inside = [[k * 6 + int(rng.integers(6))]]
        if kind == 2:  # and an outside click two rings above it
            k = min(6, int(np.ceil(tau * 7)) + 1)
            outside = [[k * 6 + int(rng.integers(6))]]
        kw = {"reach": float(rng.uniform(0.3, 1.5)), "lam": float(rng.uniform(0.2, 2.0)),
              "crease": float(rng.uniform(0.0, 3.0)), "wall": float(rng.uniform(0.0, 6.0))}
        p = ref.snap_problem(V, F, u, tau, h, [[top, bottom]], inside, outside, **kw)
        if 3 <= p.free.sum() <= 18:
            out.append((seed, V, F, u, tau, h, [[top, bottom]], inside, outside, kw, p))
    return out


BRUTE = brute_cases()


def test_brute_force_cases_cover_marks():
    assert len(BRUTE) >= 12
    assert sum((c[-1].w < 1.0).any() for c in BRUTE) >= 4, "some cases have a mark's reach"


@pytest.mark.parametrize("case", BRUTE, ids=[f"seed{c[0]}" for c in BRUTE])
def test_snap_labelling_reaches_the_brute_force_minimum(case):
    seed, V, F, u, tau, h, strokes, inside, outside, kw, p = case
    _, got = assert_terms_match(V, F, u, tau, h, strokes, inside, outside, **kw)
    faces, cs, ce, pairs, side, seeds, e, labels = got
    full = side.copy()
    full[faces] = labels
    best, _ = ref.brute_force(p)
    assert p.energy(full) == pytest.approx(best, abs=1e-9), "harmseg's min cut is a minimum of E"
    # Its reported energy is that of the free faces' graph at its labels.
    graph_e = np.where(labels, p.folded()[1], p.folded()[2]).sum() + sum(c for k, l, c in pairs if labels[k] != labels[l])
    assert e == pytest.approx(graph_e, abs=1e-9)
    # The cut keeps the start side that is connected to a seed.
    cut = hs.snap_cut(hs.Mesh(V, F), u, tau, h, strokes, inside, outside, **kw)
    np.testing.assert_array_equal(cut, ref.connected_start(F, full, seeds))


def test_snap_cut_is_the_connected_start_side_of_the_minimum():
    V, F, u, tau = tube_case()
    inside, outside = [[ring(31, 12)]], [[ring(1, 5)]]
    p, got = assert_terms_match(V, F, u, tau, 1 / 16, [FIRST], inside, outside)
    faces, cs, ce, pairs, side, seeds, e, labels = got
    full = side.copy()
    full[faces] = labels
    cut = hs.snap_cut(hs.Mesh(V, F), u, tau, 1 / 16, [FIRST], inside, outside)
    assert cut.dtype == np.bool_ and cut.shape == (len(F),)
    np.testing.assert_array_equal(cut, ref.connected_start(F, full, seeds))
    assert cut[faces_around(F, inside)].all() and not cut[faces_around(F, outside)].any()


def test_a_segmenters_snap_proposal_is_the_snap_cut_of_its_field():
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    s = hs.Segmenter(mesh, boundary="snap", band=1.5, reach=1.5)
    assert s.boundary == "snap"
    inside = [[ring(31, 12)]]
    seg = s.propose([FIRST], inside=inside)
    h = 1.5 / (len(seg.values) + 1)
    cut = hs.snap_cut(mesh, seg.field, seg.tau, h, [FIRST], inside, band=1.5, reach=1.5)
    np.testing.assert_array_equal(seg.labels == 1, cut)


# --- marks end on their side ---------------------------------------------------------------


def test_inside_and_outside_marks_end_on_their_side_through_propose():
    V, F = necked_tube()
    s = hs.Segmenter(hs.Mesh(V, F))
    plain = s.propose([FIRST])
    # An outside mark painted below the lower neck, where the cut took it: it stays out.
    took = [[ring(11, 3), ring(11, 4), ring(10, 4)]]
    assert (plain.labels[faces_around(F, took)] == 1).all()
    seg = s.propose([FIRST], outside=took)
    assert (seg.labels[faces_around(F, took)] == 0).all()
    assert seg.inside == [] and seg.outside == took
    # An inside click past the lower neck, where the cut missed it (numpy integers), and an outside
    # mark the field agrees with.
    inside = [ring(16, 12)]
    outside = [[ring(19, 3), ring(19, 4)]]
    assert not (plain.labels[faces_around(F, inside)] == 1).any(), "without the mark its faces are on the end side"
    seg = s.propose([FIRST], inside=np.array(inside), outside=outside)
    assert (seg.labels[faces_around(F, inside)] == 1).all()
    assert (seg.labels[faces_around(F, outside)] == 0).all()
    assert seg.inside == [inside] and seg.outside == outside
    s.accept(seg)
    assert s.cut_marks == [([inside], outside)]
    # A second cut, on the rest, with a bare numpy click: its marks end on its side too (label 2).
    inside2, outside2 = [[ring(25, 5)]], [[ring(21, 17)]]
    plain2 = s.propose([SECOND])
    assert not (plain2.labels[faces_around(F, inside2)] == 2).any()
    seg2 = s.propose([SECOND], inside=np.int64(ring(25, 5)), outside=outside2)
    assert seg2.inside == inside2
    assert (seg2.labels[faces_around(F, inside2)] == 2).all()
    assert (seg2.labels[faces_around(F, outside2)] == 0).all()
    # The accepted cut's marks stay where they were.
    assert (seg2.labels[faces_around(F, inside)] == 1).all()
    s.accept(seg2)
    assert s.cut_marks == [([inside], outside), (inside2, outside2)]
    assert s.cut_rows == [None, None] and s.cuts == [[FIRST], [SECOND]]


def test_marks_end_on_their_side_through_segment():
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    inside, outside = [[ring(31, 12)], [ring(33, 0), ring(33, 1)]], [[ring(1, 4)]]
    plain = hs.segment(mesh, [FIRST])
    assert not (plain.labels[faces_around(F, inside[0])] == 1).any()
    seg = hs.segment(mesh, [FIRST], inside=inside, outside=outside)
    assert set(np.unique(seg.labels)) == {0, 1}
    for mk in inside:
        assert (seg.labels[faces_around(F, mk)] == 1).all()
    assert (seg.labels[faces_around(F, outside[0])] == 0).all()
    assert seg.inside == inside and seg.outside == outside and seg.strokes == [FIRST]
    # The same as a Segmenter's first proposal with the same parameters.
    s = hs.Segmenter(mesh, preset="paper")
    np.testing.assert_array_equal(
        hs.segment(mesh, [FIRST], inside=inside, preset="paper").labels, s.propose([FIRST], inside=inside).labels
    )


def test_marks_in_field_constrains_the_field():
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    v = ring(31, 12)
    a = hs.segment(mesh, [FIRST], inside=[v])
    b = hs.segment(mesh, [FIRST], inside=[v], marks_in_field=True)
    assert a.field[v] < 0.5 and b.field[v] == pytest.approx(1.0, abs=1e-2)
    s = hs.Segmenter(mesh, marks_in_field=True)
    assert s.propose([FIRST], inside=[v]).field[v] == pytest.approx(b.field[v], abs=1e-9)


def test_marks_in_a_file_with_repairs_address_the_files_vertices():
    # A tube whose seam is not welded in the arrays: the repair welds it; marks are file ids.
    V, F = necked_tube()
    V2 = np.vstack([V, V[ring(31, 12)][None]])
    extra = len(V2) - 1
    F2 = F.copy()
    F2[F2 == ring(31, 12)] = extra  # every face of that vertex uses its duplicate
    mesh = hs.Mesh(V2, F2)
    assert mesh.repairs["welded_vertices"] + mesh.repairs["unreferenced_vertices"] >= 1
    seg = hs.segment(mesh, [FIRST], inside=[extra])
    assert seg.inside == [[mesh.repaired_to_file_vertex[mesh.file_to_repaired_vertex[extra]]]]
    assert (seg.labels[faces_around(F2, [extra])] == 1).all()


# --- bad marks -----------------------------------------------------------------------------


@pytest.fixture
def cut_once():
    V, F = necked_tube()
    s = hs.Segmenter(hs.Mesh(V, F))
    s.add_stroke(FIRST)
    return s


BAD = [
    ("out of range", dict(inside=[[N_AROUND * N_ALONG + 7]]), ["inside mark 0", "out of range"]),
    ("negative", dict(inside=[ring(30)], outside=[ring(38), -3]), ["outside mark 1", "negative"]),
    ("negative numpy", dict(inside=np.array([-1])), ["inside mark 0", "negative"]),
    ("both", dict(inside=[ring(30, 2)], outside=[[ring(38), ring(30, 2)]]), ["both", "inside mark 0", "outside mark 0"]),
    ("other part", dict(inside=[ring(25, 5), ring(5)]), ["inside mark 1", "not on the piece"]),
    ("empty", dict(outside=[ring(38), []]), ["outside mark 1", "no vertex"]),
    ("not an id", dict(inside=[1.5]), ["inside mark 0", "not a vertex id"]),
    ("stroke end", dict(inside=[SECOND[-1]]), ["inside mark 0", "end of stroke 0"]),
]


@pytest.mark.parametrize("kw,words", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_a_bad_mark_raises_naming_it_and_changes_nothing(cut_once, kw, words):
    s = cut_once
    before = (s.labels.copy(), s.n_parts, s.cuts, s.cut_marks)
    with pytest.raises(hs.HarmsegError) as e:
        s.propose([SECOND], **kw)
    for w in words:
        assert w in str(e.value), f"{w!r} not in {e.value}"
    assert str(e.value).startswith("invalid mark: ")
    np.testing.assert_array_equal(s.labels, before[0])
    assert (s.n_parts, s.cuts, s.cut_marks) == before[1:]
    # The Segmenter still cuts.
    s.accept(s.propose([SECOND], inside=[ring(25, 5)]))
    assert s.n_parts == 3


def test_bad_marks_in_segment_raise_harmseg_error():
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    for kw, word in [
        (dict(inside=[-1]), "negative"),
        (dict(inside=[10**6]), "out of range"),
        (dict(inside=[5], outside=[[5]]), "both"),
        (dict(inside=[[]]), "no vertex"),
        (dict(inside=["7"]), "not a vertex id"),
    ]:
        with pytest.raises(hs.HarmsegError, match=word):
            hs.segment(mesh, [FIRST], **kw)
    # A negative id is a HarmsegError (a ValueError), not an OverflowError.
    with pytest.raises(ValueError) as e:
        hs.segment(mesh, [FIRST], inside=[-(2**70)])
    assert isinstance(e.value, hs.HarmsegError)


def test_bad_snap_parameters_and_boundary_raise_harmseg_error():
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    with pytest.raises(hs.HarmsegError, match="'snap'"):
        hs.Segmenter(mesh, boundary="snapping")
    s = hs.Segmenter(mesh, boundary="snap", band=0.0)
    with pytest.raises(hs.HarmsegError, match="band"):
        s.propose([FIRST])
    with pytest.raises(hs.HarmsegError, match="wall"):
        hs.snap_cut(mesh, np.linspace(0, 1, len(V)), 0.5, 0.1, [FIRST], wall=-1.0)
    with pytest.raises(hs.HarmsegError, match="inside mark 0"):
        hs.snap_graph(mesh, np.linspace(0, 1, len(V)), 0.5, 0.1, [FIRST], inside=[-2])


# --- sessions ------------------------------------------------------------------------------


def cli():
    """The harmseg CLI: $HARMSEG_CLI, else $CARGO_TARGET_DIR/release/harmseg, else
    <repo>/target/release/harmseg; missing skips (fails under CI=true)."""
    cands = [os.environ.get("HARMSEG_CLI")]
    if os.environ.get("CARGO_TARGET_DIR"):
        cands.append(str(pathlib.Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "harmseg"))
    cands.append(str(REPO_DIR / "target" / "release" / "harmseg"))
    for c in cands:
        if c and pathlib.Path(c).exists():
            return pathlib.Path(c)
    msg = "the harmseg CLI is not built: run `cargo build --release -p harmseg-cli`"
    if os.environ.get("CI") == "true":
        pytest.fail(msg)
    pytest.skip(msg)


def test_a_session_with_marks_replays_in_python_and_the_cli(tmp_path):
    mp = tmp_path / "necks.off"
    V, F = necked_tube()
    hs.Mesh(V, F).save(mp)
    s = hs.Segmenter(hs.Mesh.load(mp), boundary="snap", reach=1.5)
    s.accept(s.propose([FIRST], inside=[ring(16, 12)], outside=[[ring(19, 3), ring(19, 4)]]))
    s.accept(s.propose([SECOND], inside=[[ring(25, 5)]]))
    marks = s.cut_marks
    s.save_session(tmp_path / "s.json", mp)
    doc = json.loads((tmp_path / "s.json").read_text())
    assert doc["cuts"][0]["inside"] == [[ring(16, 12)]]
    assert doc["cuts"][0]["outside"] == [[ring(19, 3), ring(19, 4)]]
    assert doc["cuts"][1]["inside"] == [[ring(25, 5)]] and "outside" not in doc["cuts"][1]
    t = hs.Segmenter.load_session(tmp_path / "s.json")
    np.testing.assert_array_equal(t.labels, s.labels)
    assert t.cut_marks == marks and t.n_parts == 3
    # Without its marks the session would not give these labels.
    plain = hs.Segmenter(hs.Mesh.load(mp), boundary="snap", reach=1.5)
    plain.add_stroke(FIRST)
    plain.add_stroke(SECOND)
    assert (plain.labels != s.labels).any()
    out = tmp_path / "replayed"
    r = subprocess.run([str(cli()), "replay", str(tmp_path / "s.json"), "-o", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    np.testing.assert_array_equal(hs.read_seg(out / "labels.seg"), s.labels)
    again = json.loads((out / "session.json").read_text())
    assert [c.get("inside", []) for c in again["cuts"]] == [m[0] for m in marks]


# --- the corrective user with marks --------------------------------------------------------


def test_eval_benchmark_plays_the_corrective_user_with_marks(psb):
    res = hs.eval_benchmark(psb, ids=[161, 1], protocol="corrective-marks", max_segs=1, progress=False)
    rows = res.rows
    assert {r["model"] for r in rows} == {161, 1}
    assert all(r["protocol"] == "corrective-marks" for r in rows)
    assert "corrective-marks" in res.files["results.csv"]
    for r in rows:
        assert r["targets"] >= 1 and r["nos90"] is not None and 1 <= r["nos90"] <= 5
        assert r["ri1"] is not None and r["ri2"] is not None
    # The same library evaluation, one model, under the name the CLI takes too.
    one = hs._core.eval_model(str(psb), 161, ["default"], "corrective-marks", 1)
    assert json.loads(one) == json.loads(res.models[[json.loads(m)["model"] for m in res.models].index(161)])
