"""Evaluate harmseg on the Princeton Segmentation Benchmark with the simulated user.

    python benchmarks/eval.py [--psb DIR] [--models 1,2,161] [--variants default,paper]
                              [--protocol one-stroke|corrective] [--jobs 2] [--out docs/eval]
                              [--max-segs N] [--scheduler ADDRESS]

The evaluation itself is the library's (``hs.eval_benchmark``, the code of ``harmseg eval``):
for every model and human segmentation the simulated user of docs/EVALUATION.md draws the
strokes, and the result is scored with the benchmark's metrics, averaged over a model's human
segmentations, then over the models of a category, then over all models. With ``--scheduler``
one task per model runs on that Dask cluster (identical results).

Writes OUT/results.csv, OUT/models.csv, OUT/categories.csv, OUT/summary.md and, if matplotlib
is installed, the charts OUT/<metric>.png (per category and variant). Deterministic.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

import harmseg_rs as hs

ROOT = Path(__file__).resolve().parent.parent
CHARTS = ["rand_index_error", "hd", "cd", "gce", "lce", "nos90", "iou1"]


def charts(res: "hs.EvalResult", out: Path) -> None:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no charts", file=sys.stderr)
        return
    rows = res.category_rows
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    cats = list(dict.fromkeys(r["category"] for r in rows))
    for k in CHARTS:
        if all(r[k] is None for r in rows):
            continue
        fig, ax = plt.subplots(figsize=(12, 4))
        width = 0.8 / len(variants)
        x = np.arange(len(cats))
        for i, v in enumerate(variants):
            vals = [next((r[k] for r in rows if r["category"] == c and r["variant"] == v), None) for c in cats]
            ax.bar(x + i * width, [np.nan if y is None else y for y in vals], width, label=v)
        ax.set_xticks(x + 0.4 - width / 2, cats, rotation=45, ha="right")
        ax.set_ylabel(k)
        better = "higher" if k.startswith("iou") else "lower"
        ax.set_title(f"{k} by category ({better} is better)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / f"{k}.png", dpi=90)
        plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--psb", default=os.environ.get("HARMSEG_PSB", str(ROOT.parent / "shared" / "data" / "psb")))
    ap.add_argument("--models", default="", help="comma-separated ids (default: every model in the folder)")
    ap.add_argument("--variants", default="default,paper",
                    help=f"comma-separated: {', '.join(hs.eval_variants())} or BASE:key=value:...")
    ap.add_argument("--protocol", default="one-stroke", choices=["one-stroke", "corrective"])
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default=str(ROOT / "docs" / "eval"))
    ap.add_argument("--max-segs", type=int, default=0, help="at most N human segmentations per model")
    ap.add_argument("--scheduler", default="", help="a Dask scheduler address: one task per model there")
    args = ap.parse_args()

    psb = Path(args.psb)
    if not (psb / "off").is_dir():
        print(f"benchmark data not found at {psb} (set HARMSEG_PSB)", file=sys.stderr)
        return 2
    ids = [int(x) for x in args.models.split(",") if x] or None
    variants = [v for v in args.variants.split(",") if v]
    out = Path(args.out)
    client = None
    if args.scheduler:
        from dask.distributed import Client
        client = Client(args.scheduler)
    try:
        res = hs.eval_benchmark(psb, ids=ids, variants=variants, protocol=args.protocol, jobs=args.jobs,
                                max_segs=args.max_segs, out=out, client=client)
    except hs.HarmsegError as e:
        print(f"eval.py: {e}", file=sys.stderr)
        return 2
    finally:
        if client is not None:
            client.close()
    print(res.summary)
    charts(res, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
