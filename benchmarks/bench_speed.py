"""Speed of one stroke: harmseg (from Python) against the scipy reference, libigl and CHOLMOD.

    python benchmarks/bench_speed.py [--psb DIR] [--runs 5] [--max-subdiv 3] [--out docs/speed.md]

Meshes: benchmark mesh 161 (13,826 vertices) and the same mesh loop-subdivided (igl.loop) 1, 2
and 3 times (about 55k, 220k and 880k vertices). Subdivision keeps the original vertices first,
so the same strokes are used on every size: head to body (8732 -> 13695) first, then an arm.

Each (tool, mesh) runs in its own process, so its peak memory (ru_maxrss, minus what the process
held after loading the mesh) is its own. Times are medians of --runs runs; a tool whose first
run takes longer than --budget seconds is run once (marked "1 run").

* harmseg, the method (least squares, concavity weights): first stroke = ``hs.segment`` (weights,
  Laplacian, L^T L, AMD + symbolic and numeric Cholesky, solve, isolines, selection, cut); later
  stroke = ``Segmenter.propose`` of a second stroke on the same mesh (numeric refactor, solve,
  isolines, selection, cut).
* harmseg, the issue's cold first stroke: ``hs.Mesh(V, F)`` from the arrays, a ``Segmenter``
  with ``preset="paper"`` (the reference's configuration) and ``propose``; later stroke = a second
  ``propose`` on that Segmenter.
* scipy reference, the same: ``tests/reference.py`` (``reference.segment``; later: the field
  solve with the Laplacian reused, plus isolines and selection).
* harmseg field only, least squares: ``hs.harmonic_field`` on a fresh mesh (first) and again with
  the mesh's cached analysis (later); CHOLMOD (scikit-sparse, if installed) on the same L^T L +
  W^2 P^T P: analyze + factor + solve (first), refactor + solve (later).
* harmseg field only, dirichlet with cotangent weights, against ``igl.harmonic(V, F, b, bc, 1)``
  (the same system; libigl has no cache, so first = later).
* interactive (issue 8), the Segmenter as the viewer drives it, with its default parameters
  (least squares, cotangent weights, ``end_fraction`` 0.1) and its default ``solve_method =
  "auto"`` (the one-ring route from 200,000 vertices, the two-ring update below): cold first
  stroke = a new ``Segmenter`` and ``propose`` (weights, assembly, ordering, the base factor, the
  update, isolines, cut); prepare = ``Segmenter.prepare()`` on a new Segmenter; prepared first
  stroke = ``propose`` after ``prepare``; later stroke = a second ``propose`` (another stroke,
  same part: a low-rank update of the kept factor); re-score = ``rescore`` of that proposal with
  N = 9 isolines (no solve). ``interactive_update``, ``interactive_onering`` and
  ``interactive_fresh`` force ``solve_method`` to "update" (two-ring), "onering" or "fresh"
  (refactor every stroke: the exact direct path). For every path but "fresh" the field and the
  cut are compared with the fresh path's (``max|u - u_fresh|``, chosen isoline, identical
  labels), up to ``--check-up-to`` vertices (the fresh path at 3.5M vertices would take minutes
  and 10 GiB per stroke).

Threads: ``RAYON_NUM_THREADS`` is left to its default (all cores) in every worker.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
S1 = [8732, 13695]


def rss_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def load(psb, subdiv):
    import numpy as np
    import harmseg_rs as hs
    mesh = hs.Mesh.load(Path(psb) / "off" / "161.off")
    V, F = mesh.vertices.copy(), mesh.faces.copy()
    if subdiv:
        import igl
        V, F = igl.loop(V, F, subdiv)
    V = np.ascontiguousarray(V)
    F = np.ascontiguousarray(F)
    c = V[:13826].mean(axis=0)
    centre = int(np.argmin(np.linalg.norm(V[:13826] - c, axis=1)))
    s2 = [int(np.argmax(V[:13826, 0])), centre]
    return V, F, S1, s2


def timed(fn, runs, budget):
    times = []
    for i in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
        if i == 0 and times[0] > budget:
            break
    return statistics.median(times), len(times)


def later_strokes(seg, s1, s2, runs):
    """The median of `runs` later strokes on `seg`, alternating `s2` and `s1`: the Segmenter
    returns its last proposal again for the same strokes, so one stroke repeated would time that."""
    later = []
    for i in range(runs):
        t0 = time.perf_counter()
        seg.propose([s2] if i % 2 == 0 else [s1])
        later.append(time.perf_counter() - t0)
    return statistics.median(later), runs


def worker(tool, psb, subdiv, runs, budget, check_up_to):
    import numpy as np
    import harmseg_rs as hs
    sys.path.insert(0, str(ROOT / "tests"))
    V, F, s1, s2 = load(psb, subdiv)
    base = rss_mib()
    out = {"n": len(V), "m": len(F)}
    if tool == "harmseg":
        mesh = hs.Mesh(V, F)
        out["first"], out["runs_first"] = timed(lambda: hs.segment(mesh, [s1]), runs, budget)
        seg = hs.Segmenter(mesh)
        seg.propose([s1])
        out["later"], out["runs_later"] = later_strokes(seg, s1, s2, runs)
    elif tool == "harmseg_paper":
        # The cold first stroke: the mesh from arrays, a Segmenter with the paper preset
        # (the scipy reference's configuration), propose.
        def cold():
            hs.Segmenter(hs.Mesh(V, F), preset="paper").propose([s1])

        out["first"], out["runs_first"] = timed(cold, runs, budget)
        seg = hs.Segmenter(hs.Mesh(V, F), preset="paper")
        seg.propose([s1])
        out["later"], out["runs_later"] = later_strokes(seg, s1, s2, runs)
    elif tool == "scipy":
        import reference
        out["first"], out["runs_first"] = timed(lambda: reference.segment(V, F, [s1]), runs, budget)
        L = reference.laplacian(V, F, "concavity", 0.5)
        top = reference.Topology(F, len(V))

        def later():
            u = reference.field_least_squares(V, F, [s2], L=L, refine=0)
            paths = [reference.stroke_path(V, F, s2).tolist()]
            return reference._candidates(V, F, u, paths, reference.isoline_values(15), top)

        out["later"], out["runs_later"] = timed(later, runs, budget)
    elif tool == "harmseg_field":
        meshes = [hs.Mesh(V, F) for _ in range(runs)]
        it = iter(meshes)
        out["first"], out["runs_first"] = timed(lambda: hs.harmonic_field(next(it), [s1], preset="paper"), runs, budget)
        mesh = meshes[0]
        out["later"], out["runs_later"] = timed(lambda: hs.harmonic_field(mesh, [s2], preset="paper"), runs, budget)
    elif tool == "cholmod":
        from sksparse.cholmod import analyze
        import scipy.sparse as sp
        mesh = hs.Mesh(V, F)
        n = len(V)

        def system(stroke):
            L = hs.laplacian(mesh)
            A = (L.T @ L).tocsc()
            d = np.zeros(n)
            d[stroke[0]] += 1e6
            d[stroke[-1]] += 1e6
            b = np.zeros(n)
            b[stroke[0]] = 1e6
            return A, sp.diags(d, format="csc"), b

        A, P1, b1 = system(s1)
        _, P2, b2 = system(s2)
        holder = {}

        def first():
            A, P, b = system(s1)
            f = analyze(A + P)
            f.cholesky_inplace(A + P)
            holder["f"] = f
            return f(b)

        out["first"], out["runs_first"] = timed(first, runs, budget)
        f = holder["f"]

        def later():
            f.cholesky_inplace(A + P2)
            return f(b2)

        out["later"], out["runs_later"] = timed(later, runs, budget)
    elif tool == "harmseg_dirichlet":
        meshes = [hs.Mesh(V, F) for _ in range(runs)]
        it = iter(meshes)
        out["first"], out["runs_first"] = timed(
            lambda: hs.harmonic_field(next(it), [s1], formulation="dirichlet", kind="cotangent"), runs, budget)
        mesh = meshes[0]
        out["later"], out["runs_later"] = timed(
            lambda: hs.harmonic_field(mesh, [s2], formulation="dirichlet", kind="cotangent"), runs, budget)
    elif tool in INTERACTIVE:
        mesh = hs.Mesh(V, F)
        method = INTERACTIVE[tool]

        def new():
            seg = hs.Segmenter(mesh)
            seg.solve_method = method
            return seg

        def cold():
            new().propose([s1])

        out["first"], out["runs_first"] = timed(cold, runs, budget)
        holder = {}

        def prep():
            # The previous run's Segmenter goes first: a user holds one, and two prepared
            # factors at once would count in the peak.
            holder.pop("seg", None)
            seg = new()
            seg.prepare()
            holder["seg"] = seg

        out["prepare"], _ = timed(prep, runs, budget)
        seg = holder["seg"]
        t0 = time.perf_counter()
        a = seg.propose([s1])
        out["prepared"] = time.perf_counter() - t0
        out["later"], out["runs_later"] = later_strokes(seg, s1, s2, runs)
        b = seg.propose([s2])
        out["rescore"], _ = timed(lambda: seg.rescore(b, n_isolines=9), runs, budget)
        out["chosen"] = [int(a.chosen), int(b.chosen)]
        out["route"] = seg.last_route
        out["peak_interactive"] = rss_mib() - base
        if method != "fresh" and len(V) <= check_up_to:
            del seg, holder
            f = hs.Segmenter(mesh)
            f.solve_method = "fresh"
            fa, fb = f.propose([s1]), f.propose([s2])
            out["field_diff"] = max(float(np.max(np.abs(np.asarray(a.field) - np.asarray(fa.field)))),
                                    float(np.max(np.abs(np.asarray(b.field) - np.asarray(fb.field)))))
            out["same_chosen"] = [int(fa.chosen), int(fb.chosen)] == out["chosen"]
            out["labels_same"] = min(float(np.mean(np.asarray(a.labels) == np.asarray(fa.labels))),
                                     float(np.mean(np.asarray(b.labels) == np.asarray(fb.labels))))
    elif tool == "igl":
        import igl
        def go(s):
            b = np.array([s[0], s[-1]], dtype=np.int64)
            bc = np.array([[1.0], [0.0]])
            return igl.harmonic(V, F, b, bc, 1)
        out["first"], out["runs_first"] = timed(lambda: go(s1), runs, budget)
        out["later"], out["runs_later"] = timed(lambda: go(s2), runs, budget)
    out["peak_mib"] = rss_mib() - base
    print(json.dumps(out))


INTERACTIVE = {"interactive": "auto", "interactive_update": "update", "interactive_onering": "onering",
               "interactive_fresh": "fresh"}
TOOLS = ["harmseg", "harmseg_paper", "scipy", "harmseg_field", "cholmod", "harmseg_dirichlet", "igl", *INTERACTIVE]
GROUPS = [
    ("the method, first and later stroke (least squares, concavity)", "harmseg", ["scipy"]),
    ("the method from arrays, paper preset (mesh + Segmenter + propose)", "harmseg_paper", ["scipy"]),
    ("field only, least squares", "harmseg_field", ["cholmod"]),
    ("field only, dirichlet with cotangent weights", "harmseg_dirichlet", ["igl"]),
]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--psb", default=os.environ.get("HARMSEG_PSB", str(ROOT.parent / "shared" / "data" / "psb")))
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--max-subdiv", type=int, default=3)
    ap.add_argument("--min-subdiv", type=int, default=0)
    ap.add_argument("--budget", type=float, default=60.0)
    ap.add_argument("--timeout", type=float, default=1200.0)
    ap.add_argument("--tools", default=",".join(TOOLS))
    ap.add_argument("--out", default="")
    ap.add_argument("--check-up-to", type=int, default=1_000_000,
                    help="compare the interactive paths with the fresh path up to this many vertices")
    ap.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(args.worker[0], args.psb, int(args.worker[1]), args.runs, args.budget, args.check_up_to)
        return 0
    if not (Path(args.psb) / "off" / "161.off").exists():
        print(f"benchmark data not found at {args.psb} (set HARMSEG_PSB)", file=sys.stderr)
        return 2
    tools = args.tools.split(",")
    res = {}
    subdivs = list(range(args.min_subdiv, args.max_subdiv + 1))
    for subdiv in subdivs:
        for tool in tools:
            cmd = [sys.executable, __file__, "--psb", args.psb, "--runs", str(args.runs), "--budget", str(args.budget),
                   "--check-up-to", str(args.check_up_to), "--worker", tool, str(subdiv)]
            try:
                p = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
                line = p.stdout.strip().splitlines()[-1] if p.returncode == 0 and p.stdout.strip() else None
                res[(tool, subdiv)] = json.loads(line) if line else {"error": (p.stderr.strip().splitlines() or ["failed"])[-1]}
            except subprocess.TimeoutExpired:
                res[(tool, subdiv)] = {"error": f"timed out after {args.timeout:.0f} s"}
            print(f"{tool} subdiv {subdiv}: {res[(tool, subdiv)]}", file=sys.stderr, flush=True)

    def cell(r, key):
        if "error" in r:
            return "n/a"
        return f"{r[key] * 1e3:,.0f}" + ("" if r[f"runs_{key}"] > 1 else " (1 run)")

    lines = [f"Machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_implementation()} "
             f"{platform.python_version()}. Median of {args.runs} runs; times in ms, peak memory in MiB.", ""]
    for title, ours, others in GROUPS:
        if ours not in tools:
            continue
        lines += [f"### {title}", "",
                  "| vertices | tool | first stroke (ms) | later stroke (ms) | peak MiB | first: x harmseg | later: x harmseg |",
                  "|---:|---|---:|---:|---:|---:|---:|"]
        for subdiv in subdivs:
            h = res[(ours, subdiv)]
            for tool in [ours] + [o for o in others if o in tools]:
                r = res[(tool, subdiv)]
                n = h.get("n", r.get("n", ""))
                if "error" in r:
                    lines.append(f"| {n:,} | {tool} | n/a | n/a | n/a | | | ({r['error'][:80]})")
                    continue
                rf = "" if tool == ours or "error" in h else f"{r['first'] / h['first']:.1f}x"
                rl = "" if tool == ours or "error" in h else f"{r['later'] / h['later']:.1f}x"
                lines.append(f"| {r['n']:,} | {tool} | {cell(r, 'first')} | {cell(r, 'later')} | "
                             f"{r['peak_mib']:.0f} | {rf} | {rl} |")
        lines.append("")
    if any(t in INTERACTIVE for t in tools):
        lines += ["### interactive: the Segmenter (default parameters: least squares, cotangent), issue 8", "",
                  "| vertices | solve method (route) | cold first stroke (ms) | prepare (ms) | prepared first stroke (ms) | "
                  "later stroke (ms) | re-score (ms) | peak MiB | max abs(u - u_fresh) | same cut |",
                  "|---:|---|---:|---:|---:|---:|---:|---:|---:|---|"]
        for subdiv in subdivs:
            for tool in [t for t in INTERACTIVE if t in tools]:
                r = res[(tool, subdiv)]
                if "error" in r:
                    lines.append(f"| | {INTERACTIVE[tool]} | n/a | | | | | | | ({r['error'][:80]}) |")
                    continue
                fd = f"{r['field_diff']:.1e}" if "field_diff" in r else ""
                same = (f"chosen {'same' if r['same_chosen'] else 'DIFFERENT'}, labels "
                        f"{100 * r['labels_same']:.3f}% identical") if "labels_same" in r else ""
                lines.append(f"| {r['n']:,} | {INTERACTIVE[tool]} ({r['route']}) | "
                             f"{cell(r, 'first')} | {r['prepare'] * 1e3:,.0f} | {r['prepared'] * 1e3:,.1f} | "
                             f"{r['later'] * 1e3:,.1f} | {r['rescore'] * 1e3:,.1f} | {r['peak_interactive']:.0f} | {fd} | {same} |")
            # The alternatives of the same run, for scale (they have no prepare, update or re-score).
            for tool, what in (("scipy", "scipy reference (concavity, SuperLU each stroke)"),
                               ("igl", "igl.harmonic (dirichlet field only)")):
                r = res.get((tool, subdiv))
                if r is not None and "error" not in r:
                    lines.append(f"| {r['n']:,} | {what} | {cell(r, 'first')} | | | {cell(r, 'later')} | | "
                                 f"{r['peak_mib']:.0f} | | |")
        lines.append("")
    text = "\n".join(lines)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
