"""Evaluate harmseg on the Princeton Segmentation Benchmark with the simulated user.

    python benchmarks/eval.py [--psb DIR] [--models 1,2,161] [--variants paper,cotangent]
                              [--jobs 2] [--out docs/eval] [--max-segs N]

For every model and every human segmentation, the simulated user of docs/EVALUATION.md draws
the strokes that reproduce it (``Segmenter.reproduce``) and the result is scored with the
benchmark's metrics (``hs.metrics.evaluate``). Scores are averaged the benchmark's way: over a
model's human segmentations, then over the models of a category, then over all models. Also
computed on the same data: human-vs-human consistency (mean 1 - RI between the human
segmentations of a model).

Writes OUT/results.csv (one row per model, segmentation and variant), OUT/models.csv,
OUT/categories.csv, OUT/summary.md and OUT/<metric>.png (per category, if matplotlib is
installed). Deterministic: the same numbers on every run.
"""

from __future__ import annotations

import argparse
import csv
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

import numpy as np

import harmseg_rs as hs

ROOT = Path(__file__).resolve().parent.parent

CATEGORIES = [
    "Human", "Cup", "Glasses", "Airplane", "Ant", "Chair", "Octopus", "Table", "Teddy", "Hand",
    "Plier", "Fish", "Bird", "Spring", "Armadillo", "Bust", "Mech", "Bearing", "Vase", "FourLeg",
]

# Each variant: keyword arguments of hs.Segmenter.
VARIANTS = {
    "paper": {},
    "cotangent": {"kind": "cotangent"},
    "dirichlet": {"formulation": "dirichlet"},
    "isolines30": {"n_isolines": 30},
    "optimized": {"boundary": "optimize", "levels": 1},
    "exact": {"boundary": "exact"},
    "interior": {"exclude_ends": True},
    "cotangent_interior": {"kind": "cotangent", "exclude_ends": True},
}
METRICS = ["rand_index_error", "hd", "rm", "rf", "cd", "gce", "lce", "gce_area", "lce_area"]


def category(model_id: int) -> str:
    return CATEGORIES[(model_id - 1) // 20]


def human_consistency(human: list[np.ndarray]) -> float:
    vals = [hs.metrics.rand_index_error(a, b) for i, a in enumerate(human) for b in human[i + 1:]]
    return float(np.mean(vals)) if vals else float("nan")


def run_model(job):
    psb, model_id, variants, max_segs = job
    mesh = hs.Mesh.load(Path(psb) / "off" / f"{model_id}.off")
    seg_paths = sorted((Path(psb) / "seg" / str(model_id)).glob(f"{model_id}_*.seg"),
                       key=lambda p: int(p.stem.split("_")[1]))
    if max_segs:
        seg_paths = seg_paths[:max_segs]
    human = [hs.read_seg(p) for p in seg_paths]
    rows = []
    for name in variants:
        s = hs.Segmenter(mesh, **VARIANTS[name])
        for p, h in zip(seg_paths, human):
            s.reset()
            t0 = time.perf_counter()
            labels, strokes, failed, skipped = s.reproduce(h)
            dt = time.perf_counter() - t0
            sc = hs.metrics.evaluate(mesh, labels, h)
            rows.append({"model": model_id, "category": category(model_id), "seg": p.stem, "variant": name,
                         **{m: sc[m] for m in METRICS}, "strokes": len(strokes), "failed": failed,
                         "skipped": skipped, "parts": int(labels.max()) + 1,
                         "human_parts": int(h.max()) + 1, "seconds": dt})
    return model_id, rows, human_consistency(human)


def mean(xs):
    xs = [x for x in xs if x is not None and not (isinstance(x, float) and np.isnan(x))]
    return float(np.mean(xs)) if xs else float("nan")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--psb", default=os.environ.get("HARMSEG_PSB", str(ROOT.parent / "shared" / "data" / "psb")))
    ap.add_argument("--models", default="", help="comma-separated ids (default: every model in the folder)")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default=str(ROOT / "docs" / "eval"))
    ap.add_argument("--max-segs", type=int, default=0, help="at most N human segmentations per model")
    args = ap.parse_args()

    psb = Path(args.psb)
    if not (psb / "off").is_dir():
        print(f"benchmark data not found at {psb} (set HARMSEG_PSB)", file=sys.stderr)
        return 2
    models = ([int(x) for x in args.models.split(",") if x] if args.models
              else sorted(int(p.stem) for p in (psb / "off").glob("*.off")))
    variants = [v for v in args.variants.split(",") if v]
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        print(f"unknown variant(s) {unknown}; known: {list(VARIANTS)}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    jobs = [(str(psb), m, variants, args.max_segs) for m in models]
    results, consistency = {}, {}
    t0 = time.perf_counter()
    with mp.Pool(max(1, args.jobs)) as pool:
        for done, (mid, rows, cons) in enumerate(pool.imap_unordered(run_model, jobs), 1):
            results[mid], consistency[mid] = rows, cons
            el = time.perf_counter() - t0
            bar = "#" * (30 * done // len(jobs))
            print(f"\r[{bar:<30}] {done}/{len(jobs)} models, {el:.0f}s elapsed, "
                  f"~{el / done * (len(jobs) - done):.0f}s left", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)

    rows = [r for m in models for r in results[m]]
    with open(out / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    # Model means (over its human segmentations), category means (over models), overall (over models).
    model_rows = []
    for v in variants:
        for m in models:
            rs = [r for r in results[m] if r["variant"] == v]
            model_rows.append({"model": m, "category": category(m), "variant": v,
                               **{k: mean([r[k] for r in rs]) for k in METRICS},
                               "failed": sum(r["failed"] for r in rs), "skipped": sum(r["skipped"] for r in rs),
                               "human_consistency": consistency[m]})
    with open(out / "models.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(model_rows[0]))
        w.writeheader()
        w.writerows(model_rows)
    cats = [c for c in CATEGORIES if any(category(m) == c for m in models)]
    cat_rows = []
    for v in variants:
        for c in cats:
            rs = [r for r in model_rows if r["variant"] == v and r["category"] == c]
            cat_rows.append({"category": c, "variant": v, **{k: mean([r[k] for r in rs]) for k in METRICS},
                             "human_consistency": mean([r["human_consistency"] for r in rs])})
    with open(out / "categories.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(cat_rows[0]))
        w.writeheader()
        w.writerows(cat_rows)

    overall = {v: {k: mean([r[k] for r in model_rows if r["variant"] == v]) for k in METRICS} for v in variants}
    fails = {v: (sum(r["failed"] for r in rows if r["variant"] == v), sum(r["skipped"] for r in rows if r["variant"] == v),
                 sum(r["strokes"] for r in rows if r["variant"] == v)) for v in variants}
    human = mean(list(consistency.values()))
    lines = [f"{len(models)} models, {sum(1 for r in rows if r['variant'] == variants[0])} human segmentations; "
             f"means over models (each the mean over its human segmentations).", "",
             "| variant | 1 - RI | HD | Rm | Rf | CD | GCE | LCE | GCE (area) | LCE (area) | strokes | failed | skipped |",
             "|---|" + "---:|" * 12]
    for v in variants:
        o = overall[v]
        lines.append(f"| {v} | " + " | ".join(f"{o[k]:.4f}" for k in
                     ["rand_index_error", "hd", "rm", "rf", "cd", "gce", "lce", "gce_area", "lce_area"])
                     + f" | {fails[v][2]} | {fails[v][0]} | {fails[v][1]} |")
    lines += ["", f"Human vs human (mean 1 - RI between a model's human segmentations): {human:.4f}", "",
              "1 - RI by category:", "", "| category | " + " | ".join(variants) + " | human |",
              "|---|" + "---:|" * (len(variants) + 1)]
    for c in cats:
        vals = [next(r["rand_index_error"] for r in cat_rows if r["category"] == c and r["variant"] == v) for v in variants]
        hc = next(r["human_consistency"] for r in cat_rows if r["category"] == c)
        lines.append(f"| {c} | " + " | ".join(f"{x:.4f}" for x in vals) + f" | {hc:.4f} |")
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no charts", file=sys.stderr)
        return 0
    for k in ["rand_index_error", "hd", "cd", "gce", "lce"]:
        fig, ax = plt.subplots(figsize=(12, 4))
        width = 0.8 / len(variants)
        x = np.arange(len(cats))
        for i, v in enumerate(variants):
            ax.bar(x + i * width, [next(r[k] for r in cat_rows if r["category"] == c and r["variant"] == v) for c in cats],
                   width, label=v)
        ax.set_xticks(x + 0.4 - width / 2, cats, rotation=45, ha="right")
        ax.set_ylabel(k)
        ax.set_title(f"{k} by category (lower is better)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / f"{k}.png", dpi=90)
        plt.close(fig)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
