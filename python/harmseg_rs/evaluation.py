"""The benchmark evaluation (docs/EVALUATION.md), on this machine or on a Dask cluster.

``eval_benchmark`` runs the library's evaluation (the code of ``harmseg eval``): locally on
``jobs`` threads, or with ``client=dask.distributed.Client(...)`` one task per model on the
cluster. Each model's result is computed by the same Rust function and the tables are made from
the results alone, so both give identical files.
"""

from __future__ import annotations

import csv
import io
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence, Union

from . import _core

__all__ = ["EvalResult", "eval_benchmark", "eval_variants"]


@dataclass
class EvalResult:
    """What an evaluation gives: ``files`` maps results.csv, models.csv, categories.csv and
    summary.md to their text; ``models`` holds each model's raw result (JSON, exact floats);
    ``rows``/``model_rows``/``category_rows`` are the CSV tables parsed (numbers as float, empty
    cells as None)."""

    files: dict[str, str]
    models: list[str] = field(repr=False)

    @property
    def summary(self) -> str:
        return self.files["summary.md"]

    def _table(self, name: str) -> list[dict[str, Any]]:
        out = []
        for r in csv.DictReader(io.StringIO(self.files[name])):
            d: dict[str, Any] = {}
            for k, v in r.items():
                if v == "":
                    d[k] = None
                else:
                    try:
                        d[k] = float(v) if k not in ("model", "seg") else int(v)
                    except ValueError:
                        d[k] = v
            out.append(d)
        return out

    @property
    def rows(self) -> list[dict[str, Any]]:
        return self._table("results.csv")

    @property
    def model_rows(self) -> list[dict[str, Any]]:
        return self._table("models.csv")

    @property
    def category_rows(self) -> list[dict[str, Any]]:
        return self._table("categories.csv")


def eval_variants() -> list[str]:
    """The named variants (``BASE:key=value:...`` specs are accepted too)."""
    return list(_core.eval_variants())


def _default_psb() -> Path:
    env = os.environ.get("HARMSEG_PSB")
    if env:
        return Path(env)
    raise ValueError("give the benchmark folder (psb=...) or set HARMSEG_PSB")


def _model_ids(psb: Path) -> list[int]:
    return sorted(int(p.stem) for p in (psb / "off").glob("*.off") if p.stem.isdigit())


#: The simulated users ``eval_benchmark`` plays (``harmseg eval --protocol``).
PROTOCOLS = ("one-stroke", "corrective", "corrective-marks")


def _eval_task(model: int, psb: str, variants: list[str], protocol: str, max_segs: int) -> str:
    """One Dask task: one model, in the worker's process."""
    from harmseg_rs import _core as core

    return core.eval_model(psb, model, variants, protocol, max_segs)


def eval_benchmark(
    psb: Union[str, Path, None] = None,
    ids: Optional[Sequence[int]] = None,
    variants: Sequence[str] = ("default",),
    protocol: str = "one-stroke",
    jobs: int = 1,
    max_segs: int = 0,
    out: Union[str, Path, None] = None,
    client: Any = None,
    progress: bool = True,
) -> EvalResult:
    """Score harmseg on the Princeton Segmentation Benchmark with the simulated user.

    psb: the folder with ``off/<id>.off`` and ``seg/<id>/<id>_<k>.seg`` (default
    ``$HARMSEG_PSB``); ids: model ids (default: all in the folder); variants: named variants
    or ``BASE:key=value:...``; protocol: ``"one-stroke"``, ``"corrective"`` (up to 5 strokes per
    segment until IoU 0.9) or ``"corrective-marks"`` (the first stroke, then one side-mark click
    per correction, each click one input, up to 5 inputs; docs/EVALUATION.md); jobs: threads
    for a local run; max_segs: at most this many human segmentations per model (0: all);
    out: folder to write the four files to; client: a ``dask.distributed.Client`` to run one
    task per model on its cluster (results identical to the local run).
    """
    psb = Path(psb) if psb is not None else _default_psb()
    variants = list(variants)
    known = set(_core.eval_variants())
    for v in variants:
        # Fail early, before anything is sent to a cluster.
        if v.split(":")[0] not in known:
            raise _core.HarmsegError(f"invalid parameter: unknown variant '{v}' (known: {', '.join(sorted(known))})")
    if protocol not in PROTOCOLS:
        raise _core.HarmsegError(
            f"invalid parameter: unknown protocol '{protocol}' (expected 'one-stroke', 'corrective' or 'corrective-marks')"
        )
    if client is None:
        models, files = _core.eval_benchmark(
            str(psb), list(ids) if ids is not None else None, variants, protocol, jobs, max_segs,
            str(out) if out is not None else None, progress,
        )
        return EvalResult(files=dict(files), models=list(models))
    try:
        from dask.distributed import as_completed
    except ImportError as e:  # pragma: no cover
        raise ImportError("client= needs dask: pip install 'harmseg_rs[dask]'") from e
    ids = list(ids) if ids is not None else _model_ids(psb)
    if not ids:
        raise ValueError(f"no model to evaluate in {psb}")
    futures = client.map(_eval_task, ids, psb=str(psb), variants=variants, protocol=protocol,
                         max_segs=max_segs, pure=False)
    by_future = {f.key: i for i, f in enumerate(futures)}
    results: list[Optional[str]] = [None] * len(ids)
    t0 = time.perf_counter()
    for done, fut in enumerate(as_completed(futures), 1):
        results[by_future[fut.key]] = fut.result()
        if progress:
            el = time.perf_counter() - t0
            bar = "#" * (30 * done // len(ids))
            print(f"\r[{bar:<30}] {done}/{len(ids)} models, {el:.0f}s elapsed, "
                  f"~{el / done * (len(ids) - done):.0f}s left", end="", file=sys.stderr, flush=True)
    if progress:
        print(file=sys.stderr)
    files = _core.eval_report([r for r in results if r is not None], protocol,
                              str(out) if out is not None else None)
    return EvalResult(files=dict(files), models=[r for r in results if r is not None])


def parse_model(result: str) -> dict[str, Any]:
    """A model result (JSON with exact float bits) as plain numbers."""
    import struct

    d = json.loads(result)

    def f(bits: Optional[int]) -> Optional[float]:
        return None if bits is None else struct.unpack("<d", struct.pack("<Q", bits))[0]

    for r in d["rows"]:
        r["values"] = [f(x) for x in r["values"]]
    d["human_consistency"] = f(d["human_consistency"])
    return d
