"""harmseg_rs.metrics (METHOD.md section 9) against its test vectors and against the independent
numpy/scipy reference tests/metrics_reference.py (to 1e-12), on random segmentations of generated
meshes and on human segmentations of benchmark meshes (``psb`` fixture: skipped, with the
reason, when the data is absent). ``harmseg_rs`` is imported unconditionally: if it is missing,
the tests fail rather than skip.
"""

import math

import numpy as np
import pytest

import harmseg_rs as hs  # no importorskip: a missing binding must fail the tests
import harmseg_rs.metrics as hm

import meshes
import metrics_reference as ref

TOL = 1e-12
KEYS = ["cd", "hd", "rm", "rf", "rand_index_error", "gce", "lce", "gce_area", "lce_area"]

EST = [0, 0, 1, 1, 2, 2]
REF = [0, 1, 3, 2, 2, 2]


def strip6():
    V, F = meshes.grid_plane(3, 1, 3.0, 1.0)
    assert len(F) == 6
    return V, F, hs.Mesh(V, F)


def compact(labels):
    """Relabel to 0..k-1 (the benchmark's convention) keeping the partition."""
    return np.unique(np.asarray(labels), return_inverse=True)[1].ravel().astype(np.int64)


def assert_scores_close(got, want, what):
    assert set(got) == set(KEYS), what
    for k in KEYS:
        g, w = got[k], want[k]
        if w is None or g is None:
            assert g is None and w is None, f"{what}: {k} {g} vs {w}"
        elif math.isinf(w):
            assert g == w, f"{what}: {k} {g} vs {w}"
        else:
            assert abs(g - w) <= TOL, f"{what}: {k} {g} vs {w} (diff {g - w:.3g})"


# --- METHOD.md's test vectors -----------------------------------------------------------------


def test_method_vectors():
    V, F, mesh = strip6()
    hd, rm, rf = hm.hamming(mesh, EST, REF)
    assert rm == pytest.approx(1 / 6, abs=1e-15)
    assert rf == pytest.approx(1 / 3, abs=1e-15)
    assert hd == pytest.approx(1 / 4, abs=1e-15)
    assert hm.rand_index_error(EST, REF) == pytest.approx(4 / 15, abs=1e-15)
    gce, lce = hm.consistency_error(EST, REF)
    assert gce == pytest.approx(2 / 9, abs=1e-15)
    assert lce == pytest.approx(1 / 12, abs=1e-15)
    assert hm.consistency_error(EST, REF, np.full(6, 0.5)) == pytest.approx((2 / 9, 1 / 12), abs=1e-15)
    s = hm.evaluate(mesh, np.array(EST), np.array(REF))
    want = dict(hd=1 / 4, rm=1 / 6, rf=1 / 3, rand_index_error=4 / 15, gce=2 / 9, lce=1 / 12, gce_area=2 / 9, lce_area=1 / 12)
    for k, v in want.items():
        assert s[k] == pytest.approx(v, abs=1e-15), k
    assert s["cd"] == hm.cut_discrepancy(mesh, EST, REF) > 0
    # The reference agrees with the vectors too.
    assert_scores_close(ref.evaluate(V, F, EST, REF), s, "reference on the test vectors")


def test_cut_discrepancy_by_hand():
    # 2 x 1 squares: faces (0,1,4), (0,4,3), (1,2,5), (1,5,4). a: left | right, C1 = {1, 4};
    # b: face 0 alone, C2 = {0, 1, 4}. Distances 0, 0 (C1 -> C2) and d(0, C1) = 1 over 5 cut
    # vertices; equal areas, centroids at sqrt5/6, sqrt17/6, sqrt17/6, sqrt5/6 from (1, 1/2).
    V, F = meshes.grid_plane(2, 1, 2.0, 1.0)
    assert F.tolist() == [[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]]
    mesh = hs.Mesh(V, F)
    a, b = [0, 0, 1, 1], [0, 1, 1, 1]
    want = 0.2 / ((math.sqrt(5) + math.sqrt(17)) / 12)
    assert hm.cut_discrepancy(mesh, a, b) == pytest.approx(want, rel=1e-14)
    assert ref.cut_discrepancy(V, F, a, b) == pytest.approx(want, rel=1e-14)
    assert ref.average_radius(V, F) == pytest.approx((math.sqrt(5) + math.sqrt(17)) / 12, rel=1e-15)


def test_identical_is_zero_and_one_segment_has_no_cd():
    V, F = meshes.icosphere(2)
    mesh = hs.Mesh(V, F)
    lab = compact(np.arange(len(F)) * 5 // len(F))
    s = hm.evaluate(mesh, lab, lab)
    assert s == {k: 0.0 for k in KEYS}
    one = np.zeros(len(F), dtype=np.int64)
    assert hm.cut_discrepancy(mesh, one, lab) is None
    assert hm.cut_discrepancy(mesh, lab, one) is None
    assert hm.evaluate(mesh, one, one)["cd"] is None


# --- against the reference ----------------------------------------------------------------------


def _generated():
    return {
        "grid": meshes.grid_plane(9, 6, 3.0, 2.0),
        "icosphere": meshes.icosphere(3),
        "ellipsoid": meshes.ellipsoid(2, 2.0, 1.0, 0.5),
        "capsule": meshes.capsule(16, 9, 4, 1.0, 4.0),
        "tube": meshes.tube(12, 10, 1.0, 4.0),
        "two_spheres": meshes.two_spheres(2, 1.0, 3.0),
    }


def _random_segmentations(V, F, rng):
    """iid labels, nearest-seed patches, a coarse patching of few segments."""
    m = len(F)
    G = np.asarray(V)[np.asarray(F)].mean(axis=1)
    out = []
    for k in (2, 7):
        out.append(compact(rng.integers(0, k, m)))
    for k in (2, 4, 12):
        seeds = G[rng.choice(m, size=k, replace=False)]
        out.append(compact(np.argmin(((G[:, None, :] - seeds[None]) ** 2).sum(-1), axis=1)))
    return out


@pytest.mark.parametrize("name", list(_generated()))
def test_reference_generated(name):
    V, F = _generated()[name]
    mesh = hs.Mesh(V, F)
    rng = np.random.default_rng(sum(map(ord, name)))
    segs = _random_segmentations(V, F, rng)
    for i, a in enumerate(segs):
        for j, b in enumerate(segs):
            got = hm.evaluate(mesh, a, b)
            assert_scores_close(got, ref.evaluate(V, F, a, b), f"{name} seg {i} vs {j}")
            # The separate functions give the same numbers as evaluate.
            assert hm.hamming(mesh, a, b) == (got["hd"], got["rm"], got["rf"])
            assert hm.rand_index_error(a, b) == got["rand_index_error"]
            assert hm.consistency_error(a, b) == (got["gce"], got["lce"])
            assert hm.cut_discrepancy(mesh, a, b) == got["cd"]
            areas = ref.face_areas(V, F)
            ga, la = hm.consistency_error(a, b, areas)
            assert abs(ga - got["gce_area"]) <= TOL and abs(la - got["lce_area"]) <= TOL


def test_reference_disconnected_cd_infinite():
    V, F = meshes.two_spheres(1, 1.0, 3.0)
    mesh = hs.Mesh(V, F)
    G = V[F].mean(axis=1)
    left = G[:, 0] < np.median(G[:, 0])
    # a cuts both spheres, b only the left one: a's cut on the right sphere cannot reach C2.
    a = compact(2 * left + (G[:, 2] > 0))
    b = compact(np.where(left, (G[:, 2] > 0).astype(int), 2))
    assert hm.cut_discrepancy(mesh, a, b) == math.inf
    assert ref.cut_discrepancy(V, F, a, b) == math.inf


def test_symmetries():
    V, F = meshes.capsule(16, 9, 4, 1.0, 4.0)
    mesh = hs.Mesh(V, F)
    segs = _random_segmentations(V, F, np.random.default_rng(7))
    for a in segs:
        for b in segs:
            hd1, rm1, rf1 = hm.hamming(mesh, a, b)
            hd2, rm2, rf2 = hm.hamming(mesh, b, a)
            assert (rm1, rf1) == (rf2, rm2)
            assert hd1 == hd2
            assert hm.rand_index_error(a, b) == hm.rand_index_error(b, a)
            assert hm.consistency_error(a, b) == pytest.approx(hm.consistency_error(b, a), abs=1e-15)
            assert hm.cut_discrepancy(mesh, a, b) == pytest.approx(hm.cut_discrepancy(mesh, b, a), abs=1e-15)
            gce, lce = hm.consistency_error(a, b)
            assert 0 <= lce <= gce <= 1


def test_label_input_types():
    V, F, mesh = strip6()
    base = hm.evaluate(mesh, EST, REF)
    for conv in (list, tuple, np.array, lambda x: np.array(x, np.int32), lambda x: np.array(x, np.uint8)):
        assert hm.evaluate(mesh, conv(EST), conv(REF)) == base


# --- benchmark meshes ---------------------------------------------------------------------------


def _psb_case(psb, model, k1, k2):
    off = psb / "off" / f"{model}.off"
    mesh = hs.Mesh.load(off)
    V, F = meshes.load_off(off)
    a = hs.read_seg(psb / "seg" / str(model) / f"{model}_{k1}.seg")
    b = hs.read_seg(psb / "seg" / str(model) / f"{model}_{k2}.seg")
    return mesh, V, F, a, b


@pytest.mark.parametrize("model,k1,k2", [(161, 0, 1), (1, 0, 1), (1, 2, 5), (341, 0, 3)])
def test_reference_psb(psb, model, k1, k2):
    mesh, V, F, a, b = _psb_case(psb, model, k1, k2)
    got = hm.evaluate(mesh, a, b)
    assert_scores_close(got, ref.evaluate(V, F, a, b), f"model {model} seg {k1} vs {k2}")
    assert got["cd"] is not None and got["cd"] > 0
    back = hm.evaluate(mesh, b, a)
    assert (back["rm"], back["rf"]) == (got["rf"], got["rm"])
    assert back["rand_index_error"] == got["rand_index_error"]
    # Random labels on the benchmark mesh too.
    r = compact(np.random.default_rng(model).integers(0, 6, len(F)))
    assert_scores_close(hm.evaluate(mesh, r, b), ref.evaluate(V, F, r, b), f"model {model} random vs {k2}")


def test_psb_one_segment_has_no_cd(psb):
    mesh, V, F, one, b = _psb_case(psb, 363, 1, 0)
    assert one.max() == 0, "363_1.seg is the benchmark's one-segment file"
    assert hm.cut_discrepancy(mesh, b, one) is None
    assert hm.cut_discrepancy(mesh, one, b) is None
    s = hm.evaluate(mesh, b, one)
    assert s["cd"] is None
    assert_scores_close(s, ref.evaluate(V, F, b, one), "363 seg 0 vs 1")


# --- errors -------------------------------------------------------------------------------------


def test_errors():
    V, F, mesh = strip6()
    with pytest.raises(hs.HarmsegError, match="not contiguous.*benchmark"):
        hm.evaluate(mesh, [0, 0, 2, 2, 3, 3], REF)
    with pytest.raises(hs.HarmsegError, match="human.*not contiguous"):
        hm.hamming(mesh, EST, [1, 1, 2, 2, 1, 1])
    with pytest.raises(hs.HarmsegError, match="3 labels but the mesh has 6 faces"):
        hm.cut_discrepancy(mesh, EST, [0, 1, 1])
    with pytest.raises(hs.HarmsegError, match="different numbers of faces"):
        hm.rand_index_error([0, 1], [0, 1, 1])
    with pytest.raises(hs.HarmsegError, match="different numbers of faces"):
        hm.consistency_error([0, 1], [0, 1, 1])
    with pytest.raises(hs.HarmsegError, match="negative label"):
        hm.rand_index_error([0, -1], [0, 1])
    with pytest.raises(hs.HarmsegError, match="integer labels"):
        hm.rand_index_error([0.0, 1.0], [0, 1])
    with pytest.raises(hs.HarmsegError, match="1-D"):
        hm.rand_index_error([[0, 1]], [[0, 1]])
    with pytest.raises(hs.HarmsegError, match="empty"):
        hm.rand_index_error([], [])
    with pytest.raises(hs.HarmsegError, match="areas has 5"):
        hm.consistency_error(EST, REF, np.ones(5))
    with pytest.raises(hs.HarmsegError, match="face 2"):
        hm.consistency_error(EST, REF, [1, 1, 0, 1, 1, 1])
    with pytest.raises(hs.HarmsegError, match="face 0"):
        hm.consistency_error(EST, REF, [np.nan, 1, 1, 1, 1, 1])
    # HarmsegError is a ValueError.
    with pytest.raises(ValueError):
        hm.evaluate(mesh, EST, EST[:5])
