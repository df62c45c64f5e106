"""Evaluation metrics of a segmentation against a human one (METHOD.md section 9).

The definitions are the Princeton Segmentation Benchmark's own (``segEval``): Cut Discrepancy,
Hamming distance by area with its parts Rm and Rf, Rand index reported as ``1 - RI``, and the
global / local consistency errors by face counts and by areas. The computation is in Rust
(``harmseg::eval::metrics``); these are thin wrappers.

Labels are one integer per face, **0-based and contiguous** (a segmentation with ``k`` segments
uses every label ``0..k-1``), as in the benchmark's ``.seg`` files: the benchmark's tools require
it, and anything else raises :class:`harmseg_rs.HarmsegError` (nothing is relabelled for you).
``test`` is the segmentation being evaluated (S1), ``human`` the reference (S2).

>>> import harmseg_rs as hs, harmseg_rs.metrics
>>> mesh = hs.Mesh.load("161.off")                                    # doctest: +SKIP
>>> scores = hs.metrics.evaluate(mesh, mine, hs.read_seg("seg/161/161_0.seg"))  # doctest: +SKIP
>>> scores["hd"], scores["rand_index_error"], scores["cd"]              # doctest: +SKIP
"""

from __future__ import annotations

from typing import Optional, TypedDict

import numpy.typing as npt

from . import _core
from ._core import Mesh

__all__ = ["Scores", "consistency_error", "cut_discrepancy", "evaluate", "hamming", "rand_index_error"]


class Scores(TypedDict):
    """The dict :func:`evaluate` returns."""

    cd: Optional[float]
    hd: float
    rm: float
    rf: float
    rand_index_error: float
    gce: float
    lce: float
    gce_area: float
    lce_area: float


def cut_discrepancy(mesh: Mesh, a: npt.ArrayLike, b: npt.ArrayLike) -> Optional[float]:
    """Cut Discrepancy of two segmentations of ``mesh``; ``None`` when either has no cut.

    ``CD = (sum_{v in C1} d(v, C2) + sum_{v in C2} d(v, C1)) / (|C1| + |C2|) / avgRadius``: ``C``
    are the cut vertices (both ends of every edge whose two faces differ), ``d`` the shortest path
    along mesh edges, ``avgRadius`` the area-weighted mean distance from face centroids to the
    area-weighted centroid. Symmetric. ``inf`` when a cut vertex lies on a component that the other
    segmentation's cut does not reach.
    """
    return _core.metrics_cut_discrepancy(mesh, a, b)


def hamming(mesh: Mesh, test: npt.ArrayLike, human: npt.ArrayLike) -> tuple[float, float, float]:
    """Hamming distance by area: ``(hd, rm, rf)``.

    ``rm = sum_j (area(S2_j) - max_i area(S2_j & S1_i)) / total area`` over the segments of
    ``human`` (S2), ``rf`` the same with the roles swapped, ``hd = (rm + rf) / 2``.
    """
    return _core.metrics_hamming(mesh, test, human)


def rand_index_error(a: npt.ArrayLike, b: npt.ArrayLike) -> float:
    """``1 - RI``: the fraction of unordered face pairs on which ``a`` and ``b`` disagree
    (together in one, apart in the other). Face counts, not areas. Symmetric."""
    return _core.metrics_rand_index_error(a, b)


def consistency_error(
    a: npt.ArrayLike, b: npt.ArrayLike, areas: Optional[npt.ArrayLike] = None
) -> tuple[float, float]:
    """Global and local consistency errors ``(gce, lce)``.

    ``E12(f) = |R1(f) \\ R2(f)| / |R1(f)|``; ``gce = min(sum E12, sum E21) / m``,
    ``lce = sum min(E12, E21) / m``. Set sizes are face counts, or areas when ``areas`` (one
    finite positive value per face) is given; the average is per face either way.
    """
    return _core.metrics_consistency_error(a, b, areas)


def evaluate(mesh: Mesh, test: npt.ArrayLike, human: npt.ArrayLike) -> Scores:
    """Every score of ``test`` against ``human``: a dict with keys ``cd`` (``None`` when
    undefined), ``hd``, ``rm``, ``rf``, ``rand_index_error``, ``gce``, ``lce`` (face counts) and
    ``gce_area``, ``lce_area`` (areas: the benchmark's published GCE/LCE)."""
    return _core.metrics_evaluate(mesh, test, human)
