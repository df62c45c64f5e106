"""The stroke simulator and the evaluation harness (docs/EVALUATION.md)."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import harmseg_rs as hs

ROOT = Path(__file__).resolve().parent.parent


def test_simulator_is_deterministic_and_places_strokes_inside_segments(psb):
    mesh = hs.Mesh.load(psb / "off" / "161.off")
    human = hs.read_seg(psb / "seg" / "161" / "161_0.seg")
    a = hs.simulate_strokes(mesh, human)
    b = hs.simulate_strokes(mesh, human)
    assert a == b
    assert len(a) == human.max()  # one stroke per segment but the largest
    F = mesh.faces
    for seg, nb, (start, end) in a:
        # The start is inside its segment (every face around it has that label), the end inside
        # the neighbour.
        assert set(human[np.any(F == start, axis=1)]) == {seg}
        assert set(human[np.any(F == end, axis=1)]) == {nb}
    areas = [np.linalg.norm(np.cross(*(mesh.vertices[F[human == s]][:, 1:] - mesh.vertices[F[human == s]][:, :1]).transpose(1, 0, 2)), axis=1).sum() for s, _, _ in a]
    assert areas == sorted(areas), "smallest segment first"


def test_reproduce_is_deterministic_and_close_on_the_teddy(psb):
    mesh = hs.Mesh.load(psb / "off" / "161.off")
    human = hs.read_seg(psb / "seg" / "161" / "161_0.seg")
    s = hs.Segmenter(mesh)
    l1, st1, f1, k1 = s.reproduce(human)
    s.reset()
    assert s.n_parts == 1
    l2, st2, f2, k2 = s.reproduce(human)
    np.testing.assert_array_equal(l1, l2)
    assert st1 == st2 and (f1, k1) == (f2, k2)
    assert s.n_parts == l1.max() + 1 == len(st1) - f1 + 1
    # The teddy's parts come out close to the humans' (their own mean 1 - RI is 0.04): on average
    # over four human segmentations (one alone can lose a cut to a neighbouring level: 161_0
    # gives 0.11 with the snapping cut, 0.037 with the isoline; docs/EVALUATION.md).
    errors = [hs.metrics.rand_index_error(hs.Segmenter(mesh).reproduce(h)[0], h)
              for h in (hs.read_seg(psb / "seg" / "161" / f"161_{i}.seg") for i in range(4))]
    assert np.mean(errors) < 0.07, errors


def test_eval_end_to_end_on_two_models(tmp_path, psb):
    cmd = [sys.executable, str(ROOT / "benchmarks" / "eval.py"), "--psb", str(psb), "--models", "341,161",
           "--variants", "paper,default", "--max-segs", "2", "--jobs", "2", "--protocol", "corrective"]
    outs = []
    for run in ("a", "b"):
        out = tmp_path / run
        p = subprocess.run(cmd + ["--out", str(out)], capture_output=True, text=True, timeout=600)
        assert p.returncode == 0, p.stderr
        outs.append(out)
    for name in ("results.csv", "models.csv", "categories.csv", "summary.md"):
        assert (outs[0] / name).read_text() != ""
        # The same numbers on every run.
        assert (outs[0] / name).read_text() == (outs[1] / name).read_text()
    rows = list(csv.DictReader(open(outs[0] / "results.csv")))
    assert len(rows) == 2 * 2 * 2  # models x segmentations x variants
    assert {r["variant"] for r in rows} == {"paper", "default"}
    for r in rows:
        assert 0.0 <= float(r["rand_index_error"]) <= 1.0
        assert 1.0 <= float(r["nos90"]) <= 5.0
        assert 0.0 <= float(r["iou1"]) <= float(r["iou3"]) + 1e-12 <= 1.0 + 1e-12
    # The model score is the mean over its human segmentations.
    models = list(csv.DictReader(open(outs[0] / "models.csv")))
    m161 = next(r for r in models if r["model"] == "161" and r["variant"] == "paper")
    ri = [float(r["rand_index_error"]) for r in rows if r["model"] == "161" and r["variant"] == "paper"]
    assert float(m161["rand_index_error"]) == pytest.approx(np.mean(ri), abs=1e-6)


def test_eval_benchmark_is_the_library_evaluation(psb):
    res = hs.eval_benchmark(psb, ids=[161], variants=["paper"], max_segs=1, progress=False)
    assert set(res.files) == {"results.csv", "models.csv", "categories.csv", "summary.md"}
    (row,) = res.rows
    assert (row["model"], row["seg"], row["variant"], row["protocol"]) == (161, 0, "paper", "one-stroke")
    # One stroke per segment: the same labels as the simulated user played by hand.
    mesh = hs.Mesh.load(psb / "off" / "161.off")
    human = hs.read_seg(psb / "seg" / "161" / "161_0.seg")
    assert row["targets"] == human.max()
    assert row["nos90"] is None and row["ri2"] is None
    with pytest.raises(hs.HarmsegError, match="unknown variant"):
        hs.eval_benchmark(psb, ids=[161], variants=["nonsense"])
    with pytest.raises(hs.HarmsegError, match="unknown protocol"):
        hs.eval_benchmark(psb, ids=[161], protocol="twice")


def test_presets(psb):
    mesh = hs.Mesh.load(psb / "off" / "161.off")
    stroke = [[8732, 13695]]
    paper = hs.segment(mesh, stroke, preset="paper")
    explicit = hs.segment(mesh, stroke, kind="concavity", exclude_ends=False, n_isolines=15, preset="paper")
    np.testing.assert_array_equal(paper.labels, explicit.labels)
    default = hs.segment(mesh, stroke)
    np.testing.assert_array_equal(default.labels, hs.Segmenter(mesh).add_stroke(stroke[0]).labels)
    # The boundary mode is the preset's: the snapping cut measured best, the paper's isoline.
    assert hs.Segmenter(mesh).boundary == "snap"
    assert hs.Segmenter(mesh, preset="paper").boundary == "as_cut"
    assert hs.Segmenter(mesh, preset="paper", boundary="snap").boundary == "snap"
    isoline = hs.segment(mesh, stroke, boundary="as_cut")
    np.testing.assert_array_equal(isoline.labels, hs.Segmenter(mesh, boundary="as_cut").add_stroke(stroke[0]).labels)
    assert (isoline.labels != default.labels).any(), "the snapping cut moved nothing on the teddy"
    np.testing.assert_array_equal(paper.labels, hs.segment(mesh, stroke, preset="paper", boundary="as_cut").labels)
    # The default is the best measured configuration of docs/EVALUATION.md.
    documented = hs.segment(mesh, stroke, preset="paper", kind="cotangent", exclude_ends=True, end_fraction=0.1,
                            boundary="snap")
    np.testing.assert_array_equal(default.labels, documented.labels)
    np.testing.assert_array_equal(default.field, documented.field)
    assert not np.array_equal(default.field, paper.field)
    with pytest.raises(hs.HarmsegError, match="unknown preset"):
        hs.Segmenter(mesh, preset="fast")
