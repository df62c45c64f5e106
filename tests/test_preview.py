"""``Segmenter.preview`` (issue 18): the coarse proxy's cut, checked against the numpy reference
of METHOD.md 5-7 on the preview's own field, against the exact proposal, and refused by accept."""

import numpy as np
import pytest

import harmseg_rs as hs
import meshes
import reference as ref
from test_reference import compare_on_own_field


def necked_tube():
    """An open tube (48 x 120 rings) with a neck at z = 2: 5,760 vertices."""
    V, F = meshes.tube(48, 120, length=4.0)
    scale = 1.0 - 0.55 * np.exp(-(((V[:, 2] - 2.0) / 0.35) ** 2))
    V[:, :2] *= scale[:, None]
    return V, F


A, B = 3 * 48, 116 * 48  # ring 3 (z = 0.1) and ring 116 (z = 3.9)


def segmenter(V, F, preset="default"):
    s = hs.Segmenter(hs.Mesh(V, F), preset=preset)
    s.preview_sizes = (0, 600)
    return s


def test_a_previews_table_and_cut_are_the_reference_steps_on_its_own_field():
    V, F = necked_tube()
    s = segmenter(V, F, preset="paper")
    seg = s.preview([[A, B]])
    assert seg.is_preview
    compare_on_own_field(seg, V, F, [[A, B]], "preview on the necked tube")
    # The field is the proxy's, prolonged, not the exact one (measured here: a mean difference
    # of 0.06, from the coarse mesh's own concavity weights), and makes the same choice.
    exact = s.propose([[A, B]])
    assert not exact.is_preview
    u, w = np.asarray(seg.field), np.asarray(exact.field)
    assert np.abs(u - w).max() > 1e-6
    assert np.abs(u - ref.harmonic_field(V, F, [[A, B]])).mean() < 0.1
    assert seg.values[seg.chosen] == exact.values[exact.chosen]


@pytest.mark.parametrize("marks", [None, "marks"])
def test_a_preview_has_the_exact_proposals_strokes_and_marks(marks):
    V, F = necked_tube()
    s = segmenter(V, F)
    inside = [[int(np.argmin(np.linalg.norm(V - [1.0, 0.0, 3.0], axis=1)))]] if marks else None
    outside = [[int(np.argmin(np.linalg.norm(V - [-1.0, 0.0, 1.0], axis=1)))]] if marks else None
    seg = s.preview([[A, B]], inside=inside, outside=outside)
    exact = s.propose([[A, B]], inside=inside, outside=outside)
    assert seg.is_preview and not exact.is_preview
    assert seg.strokes == exact.strokes == [[A, B]]
    assert seg.inside == exact.inside and seg.outside == exact.outside
    agree = float(np.mean(np.asarray(seg.labels) == np.asarray(exact.labels)))
    assert agree >= 0.95, agree


def test_accept_refuses_a_preview_with_a_clear_error():
    V, F = necked_tube()
    s = segmenter(V, F)
    seg = s.preview([[A, B]])
    with pytest.raises(hs.HarmsegError, match="preview"):
        s.accept(seg)
    assert s.n_parts == 1
    s.accept(s.propose([[A, B]]))
    assert s.n_parts == 2


def test_a_small_part_previews_exactly_and_sizes_are_checked():
    V, F = necked_tube()
    s = hs.Segmenter(hs.Mesh(V, F))
    assert s.preview_sizes[0] > len(V)
    seg = s.preview([[A, B]])
    assert not seg.is_preview
    np.testing.assert_array_equal(seg.labels, s.propose([[A, B]]).labels)
    with pytest.raises((hs.HarmsegError, ValueError, OverflowError, TypeError)):
        s.preview_sizes = (-1, 10)
