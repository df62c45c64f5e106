"""The paper's Table 1 (sec. 4.1, teddy 161: 13 isolines) through ``hs.score_isolines``.

The radii, centre-ness ("Central index"), concavity ("Isoline local index") and score ("Final evaluation
index") columns below are copied from ``shared/method/paper.md``. METHOD.md sec. 6: the table is
reproduced with t = 7.5 (centre-ness exact; the paper's 0.9801994 / 0.9459594 carry a stray digit but
agree to 1e-6); the concavity of lines 1-9 agrees to 2e-4 (lines 10-13 differ more: the paper clamps at
its 15 lines, of which the table shows 13); line 8 has the smallest score.
"""

import math

import numpy as np
import pytest

import harmseg_rs as hs

RADII = [0.329619, 0.291536, 0.263238, 0.241766, 0.224106, 0.209203, 0.197797,
         0.191638, 0.192596, 0.199868, 0.210924, 0.223829, 0.237291]
CENTRENESS = [0.686908, 0.764228, 0.83527, 0.89683, 0.945959, 0.9801994, 0.99778,
              0.99778, 0.980199, 0.9459594, 0.89683, 0.83527, 0.764228]
CONCAVITY = [0.069181, 0.0145211, -0.0125843, -0.0218866, -0.0251432, -0.0290432, -0.0343168,
             -0.0376692, -0.0334415, -0.0206012, 0.00189612, 0.0407296, 0.104099]
SCORE = [0.0475209, 0.0110974, -0.0105113, -0.0196285, -0.0237845, -0.0284681, -0.0342406,
         -0.0375856, -0.0327793, -0.0194879, 0.00170049, 0.0340203, 0.0795552]


def _score(radii, t=None, sigma=2.0):
    res = hs.score_isolines(radii, t=t, sigma=sigma)
    assert len(res) == 3
    cen, lam, score = (np.asarray(a) for a in res)
    n = len(radii)
    for a in (cen, lam, score):
        assert a.shape == (n,)
        assert a.dtype == np.float64
    return cen, lam, score


def _formula(radii, t, sigma=2.0):
    """METHOD.md sec. 6 written out directly (1-based i, k; clamped indices)."""
    r = [float(x) for x in radii]
    n = len(r)
    cen, lam = [], []
    fk = [math.exp(-((k - 1) ** 2) / (2 * sigma * sigma)) for k in range(1, n + 1)]
    for i in range(1, n + 1):
        cen.append(math.exp(-((i - t) ** 2) / (2 * t * t)))
        acc = 0.0
        for k in range(1, n + 1):
            lo = max(i - k, 1)
            hi = min(i + k, n)
            acc += fk[k - 1] * (2 * r[i - 1] - r[lo - 1] - r[hi - 1])
        lam.append(acc / sum(fk))
    cen, lam = np.array(cen), np.array(lam)
    return cen, lam, cen * lam


def test_table1_centreness():
    cen, _, _ = _score(RADII, t=7.5)
    assert np.abs(cen - np.array(CENTRENESS)).max() <= 1e-5


def test_table1_concavity_lines_1_to_9():
    _, lam, _ = _score(RADII, t=7.5)
    assert np.abs(lam[:9] - np.array(CONCAVITY[:9])).max() <= 2e-4


def test_table1_score_lines_1_to_9():
    _, _, score = _score(RADII, t=7.5)
    assert np.abs(score[:9] - np.array(SCORE[:9])).max() <= 2e-4


def test_table1_chooses_line_8():
    _, _, score = _score(RADII, t=7.5)
    assert int(np.argmin(score)) + 1 == 8


def test_table1_score_is_product():
    cen, lam, score = _score(RADII, t=7.5)
    assert np.abs(score - cen * lam).max() <= 1e-12


def test_table1_matches_formula():
    cen, lam, score = _score(RADII, t=7.5)
    ecen, elam, escore = _formula(RADII, 7.5)
    assert np.abs(cen - ecen).max() <= 1e-12
    assert np.abs(lam - elam).max() <= 1e-12
    assert np.abs(score - escore).max() <= 1e-12


def test_t_none_is_half_the_count():
    a = _score(RADII, t=None)
    b = _score(RADII, t=len(RADII) / 2)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)
    # and differs from t = 7.5 (so the parameter is used)
    c = _score(RADII, t=7.5)
    assert not np.allclose(a[0], c[0])
    # the default is t=None
    d = tuple(np.asarray(x) for x in hs.score_isolines(RADII))
    for x, y in zip(a, d):
        assert np.array_equal(x, y)


@pytest.mark.parametrize("n", [1, 2, 5, 15, 20])
def test_formula_random_radii(n):
    rng = np.random.default_rng(n)
    radii = rng.uniform(0.05, 2.0, n)
    for t, sigma in [(None, 2.0), (3.0, 2.0), (None, 0.7), (n / 2 + 1, 5.0)]:
        cen, lam, score = _score(radii.tolist(), t=t, sigma=sigma)
        ecen, elam, escore = _formula(radii, n / 2 if t is None else t, sigma)
        assert np.abs(cen - ecen).max() <= 1e-12
        assert np.abs(lam - elam).max() <= 1e-12
        assert np.abs(score - escore).max() <= 1e-12


def test_accepts_numpy_array():
    a = _score(np.array(RADII), t=7.5)
    b = _score(RADII, t=7.5)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)


def test_constant_radii_have_zero_concavity():
    _, lam, score = _score([0.3] * 9)
    assert np.abs(lam).max() <= 1e-15
    assert np.abs(score).max() <= 1e-15
