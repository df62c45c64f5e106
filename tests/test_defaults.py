"""One set of defaults: every function that computes a step of the method takes the measured
best configuration unless told otherwise, and the paper's stays one argument away."""
import numpy as np
import pytest

import harmseg_rs as hs
from test_session import FIRST, SECOND, necked_tube

import reference as ref


@pytest.mark.parametrize("preset", ["default", "paper"])
def test_harmonic_field_is_the_field_of_segment_and_the_segmenter(preset):
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    for stroke in (FIRST, SECOND):
        kw = {} if preset == "default" else {"preset": "paper"}
        u = np.asarray(hs.harmonic_field(mesh, [stroke], **kw))
        seg = hs.segment(mesh, [stroke], **kw)
        prop = hs.Segmenter(mesh, **kw).propose([stroke])
        scale = np.abs(u).max()
        assert np.abs(u - np.asarray(seg.field)).max() <= 1e-8 * scale
        assert np.abs(u - np.asarray(prop.field)).max() <= 1e-8 * scale


def test_the_paper_preset_is_the_reference_field_and_the_default_differs_from_it():
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    want = ref.harmonic_field(V, F, [FIRST], "least_squares")  # concavity weights, ends only
    paper = np.asarray(hs.harmonic_field(mesh, [FIRST], preset="paper"))
    assert np.abs(paper - want).max() <= 1e-8 * np.abs(want).max()
    default = np.asarray(hs.harmonic_field(mesh, [FIRST]))
    assert np.abs(default - want).max() > 1e-3, "the default is the paper's: the presets do not differ"
    # Arguments override the preset: the default's constraints with the paper's weights.
    mixed = np.asarray(hs.harmonic_field(mesh, [FIRST], kind="concavity", end_fraction=0.0))
    assert np.abs(mixed - want).max() <= 1e-8 * np.abs(want).max()
    with pytest.raises(hs.HarmsegError, match="end_fraction"):
        hs.harmonic_field(mesh, [FIRST], end_fraction=0.7)
    with pytest.raises(hs.HarmsegError, match="preset"):
        hs.harmonic_field(mesh, [FIRST], preset="best")
