"""A Dask worker process killed mid-study: the study completes, and its tables are those of an
undisturbed run (the engine resubmits a chunk that Dask gives up on as ``KilledWorker``)."""

from __future__ import annotations

import os
import re
import signal
from pathlib import Path

import pandas as pd
import pytest
from distributed.diagnostics.plugin import WorkerPlugin

from quadpayload.study.field.plan import plan_field
from quadpayload.study.field.study import run_field_study

# the field study's end-to-end check's tiny study (tests/test_field_study.py), with the hand-set
# gains only: 8 runs, 4 chunks of 2
TINY = {"controllers": ("smc-unknown", "smc-unknown-st"),
        "axes_kept": ("nominal", "rotor_fault"), "repetitions": 2, "t_final": 3.0,
        "gains": "default"}


class KillOnChunk(WorkerPlugin):
    """SIGKILL the worker's own process (as the kernel's OOM killer would) when it starts the
    task of chunk ``chunk``, ``times`` times in all; the kills are counted in files of
    ``marks``, which every worker process (the nanny restarts a killed one) sees."""

    name = "kill-on-chunk"

    def __init__(self, marks: str, chunk: int, times: int):
        self.marks, self.chunk, self.times = marks, chunk, times

    def transition(self, key, start, finish, **kwargs):
        found = re.search(r"-chunk-(\d{5})", str(key))
        if finish != "executing" or found is None or int(found.group(1)) != self.chunk:
            return
        for k in range(self.times):
            try:
                os.close(os.open(Path(self.marks) / f"kill-{k}", os.O_CREAT | os.O_EXCL))
            except FileExistsError:
                continue
            os.kill(os.getpid(), signal.SIGKILL)


@pytest.mark.slow   # a Dask LocalCluster of two worker processes, three of them killed
def test_a_study_whose_worker_is_killed_gives_the_undisturbed_leaderboard(tmp_path):
    """Kills: the worker process running chunk 1 of the tiny study, three times (SIGKILL from
    a worker plugin as the task starts), with ``allowed-failures`` 1, so that Dask reschedules
    the chunk once by itself, then gives up on it (``KilledWorker``) and the engine resubmits
    it. Compares: leaderboard.csv and overall.csv (text) and runs.parquet with those of the
    same study run in-process, undisturbed."""
    import dask
    from dask.distributed import Client, LocalCluster

    plan = plan_field("small", **TINY)
    run_field_study(plan, tmp_path / "local", chunk_size=2, progress=False)
    marks = tmp_path / "kills"
    marks.mkdir()
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}), \
            LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                         dashboard_address=None) as cluster, Client(cluster) as client:
        client.register_plugin(KillOnChunk(str(marks), chunk=1, times=3))
        outcome = run_field_study(plan, tmp_path / "dask", scheduler=client, workers=1,
                                  chunk_size=2, progress=False)
    assert sorted(p.name for p in marks.iterdir()) == ["kill-0", "kill-1", "kill-2"]
    assert outcome.complete and outcome.chunks_run == 4
    for name in ("leaderboard.csv", "overall.csv"):
        assert (tmp_path / "dask" / name).read_text() == (tmp_path / "local" / name).read_text()
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "dask" / "runs.parquet"),
                                  pd.read_parquet(tmp_path / "local" / "runs.parquet"))
