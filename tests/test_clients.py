"""What a client that runs the Segmenter on a worker thread needs (Blender's extension, a
notebook): a Cancel token, configure() for the next cuts, and the parts' palette."""
import threading

import numpy as np
import pytest

import harmseg_rs as hs
from test_session import FIRST, SECOND, necked_tube


def test_a_set_cancel_token_stops_propose_and_prepare_and_changes_nothing():
    V, F = necked_tube()
    s = hs.Segmenter(hs.Mesh(V, F))
    before = s.labels.copy()
    token = hs.Cancel()
    assert not token.cancelled
    token.cancel()
    assert token.cancelled
    with pytest.raises(hs.Cancelled):
        s.propose([FIRST], cancel=token)
    with pytest.raises(hs.Cancelled):
        s.prepare(cancel=token)
    assert issubclass(hs.Cancelled, hs.HarmsegError)
    np.testing.assert_array_equal(s.labels, before)
    # A token left alone changes nothing: the same cut as without one.
    a = s.propose([FIRST], cancel=hs.Cancel())
    b = hs.Segmenter(hs.Mesh(V, F)).propose([FIRST])
    np.testing.assert_array_equal(a.labels, b.labels)


def test_a_token_cancelled_from_another_thread_stops_prepare():
    # A mesh large enough that prepare runs for a while (a fine tube).
    V, F = necked_tube()
    s = hs.Segmenter(hs.Mesh(V, F))
    token = hs.Cancel()
    timer = threading.Timer(0.0, token.cancel)
    timer.start()
    timer.join()
    with pytest.raises(hs.Cancelled):
        s.prepare(cancel=token)
    # Work after a cancel goes on normally.
    s.accept(s.propose([FIRST]))
    assert s.n_parts == 2


def test_configure_sets_the_next_cuts_parameters_and_keeps_the_history(tmp_path):
    V, F = necked_tube()
    s = hs.Segmenter(hs.Mesh(V, F))
    s.accept(s.propose([FIRST]))
    s.configure(preset="paper")
    assert s.boundary == "as_cut"
    assert len(s.cuts) == 1 and s.undo() and s.redo() and s.n_parts == 2
    with pytest.raises(hs.HarmsegError, match="n_isolines"):
        s.configure(n_isolines=-2)
    assert s.boundary == "as_cut"  # a refused configure changes nothing
    s.accept(s.propose([SECOND]))
    # Each cut keeps its own parameters: the first the default's, the second the paper's.
    s.save_session(tmp_path / "s.json")
    cuts = __import__("json").loads((tmp_path / "s.json").read_text())["cuts"]
    assert [c["params"]["boundary"] for c in cuts] == ["snap", "as_cut"]
    assert cuts[0]["params"] != cuts[1]["params"]


def test_configure_gives_the_same_proposal_as_a_new_segmenter_with_those_arguments():
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    for kw in ({"preset": "paper"}, {"kind": "uniform", "n_isolines": 9}, {"boundary": "as_cut", "marks_in_field": True}):
        s = hs.Segmenter(mesh)
        s.configure(**kw)
        a = s.propose([SECOND])
        b = hs.Segmenter(mesh, **kw).propose([SECOND])
        np.testing.assert_array_equal(a.labels, b.labels)
        np.testing.assert_allclose(a.values, b.values)
        assert len(a.values) == len(b.values)


def test_part_palette_is_the_viewers_and_part_colors_are_tuples(tmp_path):
    pal = hs.part_palette(20)
    assert len(pal) == 20 and all(isinstance(c, tuple) and len(c) == 3 for c in pal)
    assert all(0 <= x <= 255 for c in pal for x in c)
    assert len(set(pal)) == 20  # distinct colours, beyond the table too
    # The viewer's table (crates/harmseg-viewer/src/palette.rs): tan for the uncut mesh, then blue.
    assert pal[0] == (204, 179, 140) and pal[1] == (77, 140, 217)
    with pytest.raises(hs.HarmsegError, match="n"):
        hs.part_palette(-1)
    V, F = necked_tube()
    s = hs.Segmenter(hs.Mesh(V, F))
    s.accept(s.propose([FIRST]))
    s.set_part(1, "cap", (10, 200, 30))
    assert s.part_colors == [None, (10, 200, 30)]


def test_a_segmenter_refuses_a_segmentation_of_another_segmenter_or_mesh():
    V, F = necked_tube()
    mesh = hs.Mesh(V, F)
    a, b = hs.Segmenter(mesh), hs.Segmenter(mesh)
    seg = a.propose([FIRST])
    for call in (lambda: b.accept(seg), lambda: b.choose_row(seg, 1)):
        with pytest.raises(hs.HarmsegError, match="another Segmenter"):
            call()
    other = hs.Segmenter(hs.Mesh(V[:, [1, 0, 2]].copy(), F))
    for call in (lambda: other.accept(seg), lambda: other.choose_row(seg, 1)):
        with pytest.raises(hs.HarmsegError, match="another"):
            call()
    assert b.n_parts == 1 and other.n_parts == 1
    a.accept(seg)
    assert a.n_parts == 2
