"""harmseg_rs: split a triangle mesh into parts from cross-boundary strokes.

A thin, typed layer over the native module ``harmseg_rs._core`` (Rust). Arrays in, arrays out:
vertices are ``(n, 3)`` float64, faces ``(m, 3)`` integers, labels 0-based and contiguous.
Every bad input raises :class:`HarmsegError`, a :class:`ValueError`.

Meshes are repaired on load (``strict=True`` refuses defects instead). Label arrays, stroke
vertex ids and fields address the file (``mesh.vertices``, ``mesh.faces``); the sparse operators
(:func:`edge_weights`, :func:`laplacian`, :func:`vertex_normals`) are those of ``mesh.repaired``.

>>> import harmseg_rs as hs
>>> mesh = hs.Mesh.load("161.off")                      # doctest: +SKIP
>>> seg = hs.segment(mesh, [[head_vertex, body_vertex]])  # doctest: +SKIP
>>> seg.labels                                          # doctest: +SKIP
>>> s = hs.Segmenter(mesh)                              # doctest: +SKIP
>>> seg = s.propose([[a, b]], inside=[v], outside=[[w, x, y]])  # a click, a painted mark  # doctest: +SKIP
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from . import _core
from ._core import (
    Cancel,
    Cancelled,
    HarmsegError,
    Isoline,
    Mesh,
    Refinement,
    Segmentation,
    Segmenter,
    harmonic_field,
    isolines,
    part_palette,
    read_seg,
    score_isolines,
    segment,
    simulate_strokes,
    snap_cut,
    snap_graph,
    stroke_path,
    vertex_normals,
    write_colored_ply,
    write_parts,
    write_seg,
)
from . import metrics
from .evaluation import EvalResult, eval_benchmark, eval_variants

if TYPE_CHECKING:
    import scipy.sparse

__all__ = [
    "Cancel",
    "Cancelled",
    "EvalResult",
    "HarmsegError",
    "Isoline",
    "Mesh",
    "Refinement",
    "Segmentation",
    "Segmenter",
    "edge_weights",
    "eval_benchmark",
    "eval_variants",
    "harmonic_field",
    "isolines",
    "laplacian",
    "metrics",
    "part_palette",
    "read_seg",
    "score_isolines",
    "segment",
    "simulate_strokes",
    "snap_cut",
    "snap_graph",
    "stroke_path",
    "vertex_normals",
    "view",
    "write_colored_ply",
    "write_parts",
    "write_seg",
]

__version__: str = _core.__version__


def view(obj, *, timeout=None, args=(), env=None) -> Segmenter:
    """Opens the native viewer on a Mesh or Segmenter, blocks until its window is closed and
    returns a Segmenter with the cuts made there (undo history included):
    :func:`harmseg_rs.viewer.view`."""
    # Imported here so that ``python -m harmseg_rs.viewer`` does not find the module imported.
    from .viewer import view as _view

    return _view(obj, timeout=timeout, args=args, env=env)


def _interact(self, *, timeout=None, args=(), env=None) -> Segmenter:
    """Opens the native viewer on this Segmenter's mesh and cuts, blocks until its window is
    closed and returns a new Segmenter with the cuts kept and made there: ``hs.view(self)``."""
    return view(self, timeout=timeout, args=args, env=env)


Segmenter.interact = _interact

WeightKind = Literal["uniform", "cotangent", "concavity"]


def _csr(parts: tuple) -> "scipy.sparse.csr_matrix":
    import scipy.sparse

    data, indices, indptr, n = parts
    return scipy.sparse.csr_matrix((data, indices, indptr), shape=(n, n))


def edge_weights(mesh: Mesh, kind: WeightKind = "concavity", sigma: float = 0.5) -> "scipy.sparse.csr_matrix":
    """The weight matrix ``W`` with ``W[i, j] = w_ij`` for every edge (METHOD.md section 2), on
    ``mesh.repaired``.

    ``concavity`` (the default) is not symmetric. ``cotangent`` equals libigl's ``cotmatrix`` off the
    diagonal (so ``D - W`` is minus ``cotmatrix``).
    """
    return _csr(_core.edge_weights_csr(mesh, kind, sigma))


def laplacian(mesh: Mesh, kind: WeightKind = "concavity", sigma: float = 0.5) -> "scipy.sparse.csr_matrix":
    """The row-normalized Laplacian ``L = I - D^-1 W`` (METHOD.md section 3) of ``mesh.repaired``;
    rows sum to 0."""
    return _csr(_core.laplacian_csr(mesh, kind, sigma))

