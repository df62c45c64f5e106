"""Time one stroke on a benchmark mesh: harmseg (from Python) against the numpy/scipy reference.

    python benchmarks/bench_stroke.py [--psb DIR] [--mesh 161] [--runs 5]

First stroke = everything a new mesh needs: assembly (weights, Laplacian, L^T L), factorization,
solve, isolines, selection and the cut (``hs.segment``, which builds a fresh solver every call).
Later stroke = another stroke on the same mesh, where harmseg reuses the assembled system and
the symbolic factorization (``Segmenter.propose``). The scipy side runs ``tests/reference.py``,
the project's independent implementation of the same system: ``reference.segment`` for the first
stroke; for the later stroke the Laplacian is reused and only the field solve (SuperLU on the
same normal equations), isolines and selection are redone. Medians of ``--runs`` runs.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import harmseg_rs as hs  # noqa: E402
import reference  # noqa: E402


def median_time(fn, runs):
    times = []
    out = None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--psb", default=os.environ.get("HARMSEG_PSB", str(ROOT.parent / "shared" / "data" / "psb")))
    ap.add_argument("--mesh", default="161")
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()

    path = Path(args.psb) / "off" / f"{args.mesh}.off"
    if not path.exists():
        print(f"benchmark mesh not found: {path} (set HARMSEG_PSB)", file=sys.stderr)
        return 2
    mesh = hs.Mesh.load(path)
    V, F = mesh.vertices.copy(), mesh.faces.copy()
    # Strokes chosen from the geometry, reproducibly: top-most vertex to the vertex nearest the
    # centroid (on the teddy: head to body), and the +x-most vertex to the centroid (an arm).
    c = V.mean(axis=0)
    centre = int(np.argmin(np.linalg.norm(V - c, axis=1)))
    s1 = [int(np.argmax(V[:, 1])), centre]
    s2 = [int(np.argmax(V[:, 0])), centre]

    rows = []
    t_hs1, seg = median_time(lambda: hs.segment(mesh, [s1]), args.runs)
    t_ref1, ref = median_time(lambda: reference.segment(V, F, [s1]), args.runs)
    assert np.array_equal(seg.labels, ref["labels"]), "harmseg and the reference disagree"
    rows.append(("first stroke (assembly, factorization, solve, isolines, selection)", t_hs1, t_ref1))

    s = hs.Segmenter(mesh)
    s.propose([s1])  # warms the cache: assembly and symbolic analysis
    t_hs2, _ = median_time(lambda: s.propose([s2]), args.runs)
    L = reference.laplacian(V, F, "concavity", 0.5)
    t_ref_solve, _ = median_time(lambda: reference.field_least_squares(V, F, [s2], L=L, refine=0), args.runs)

    def ref_later():
        u = reference.field_least_squares(V, F, [s2], L=L, refine=0)
        top = reference.Topology(F, len(V))
        paths = [reference.stroke_path(V, F, s2).tolist()]
        return reference._candidates(V, F, u, paths, reference.isoline_values(15), top)

    t_ref2, _ = median_time(ref_later, args.runs)
    rows.append(("later stroke, same mesh (refactor, solve, isolines, selection)", t_hs2, t_ref2))
    t_field, _ = median_time(lambda: hs.harmonic_field(mesh, [s2]), args.runs)
    rows.append(("later field solve only (cached symbolic; scipy: SuperLU of the same matrix)", t_field, t_ref_solve))

    print(f"mesh {args.mesh}: {mesh.n_vertices} vertices, {mesh.n_faces} faces; median of {args.runs} runs")
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_implementation()} {platform.python_version()}")
    print()
    print("| step | harmseg (ms) | scipy reference (ms) | scipy / harmseg |")
    print("|---|---:|---:|---:|")
    for name, a, b in rows:
        print(f"| {name} | {a * 1e3:.1f} | {b * 1e3:.1f} | {b / a:.1f}x |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
