"""hs.eval_benchmark on a Dask cluster (one task per model) gives the local run's results."""

from __future__ import annotations

import pytest

import harmseg_rs as hs
from conftest import require

distributed = require("dask.distributed", "dask[distributed] is not installed (pip install 'harmseg_rs[dask]')")


def test_dask_run_equals_local_run(psb, tmp_path):
    kw = dict(ids=[161, 341], variants=["default", "paper"], protocol="corrective", max_segs=2, progress=False)
    local = hs.eval_benchmark(psb, jobs=2, out=tmp_path / "local", **kw)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = hs.eval_benchmark(psb, client=client, out=tmp_path / "dask", **kw)
        # The tasks ran on the workers, one per model.
        assert len(client.scheduler_info()["workers"]) == 2
    assert remote.models == local.models  # each model's result, exact floats (JSON of the bits)
    assert remote.files == local.files
    for name in local.files:
        assert (tmp_path / "dask" / name).read_text() == (tmp_path / "local" / name).read_text()
    assert len(local.rows) == 2 * 2 * 2
