"""Running the field study: the runs of a :class:`~quadpayload.study.field.plan.FieldPlan` in
resumable chunks (in this process or on Dask, :func:`quadpayload.sweep.execute.run_chunks`),
one row of outcomes per run, and, once every run is done, the study's files: ``runs.parquet``,
``leaderboard.csv`` (per controller and cell), ``overall.csv``, ``figures/`` and the report
(``report.md``, ``report.html``). docs/field-study.md.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from quadpayload.config.scenario import ScenarioError
from quadpayload.sim.lock import folder_lock
from quadpayload.sim.outcomes import MEASURES, outcomes
from quadpayload.study.field.plan import REFERENCE, FieldPlan
from quadpayload.sweep.execute import complete_row, invalid_row, run_chunks, simulate_rows

COLUMNS = ["run_id", "controller", "axis", "condition", "level", "draw", "seed", "status",
           "message", "t_end_s", "success", *MEASURES]


def run_field_chunk(plan: FieldPlan, run_ids: list[int], threads: int | None = None
                    ) -> pd.DataFrame:
    """Simulate runs ``run_ids`` of ``plan``: the controllers' on the batch kernel, a policy's
    as episodes of its environment (:func:`quadpayload.envs.policy.run_episode`); one row of
    outcomes each (an invalid scenario is a row with its message)."""
    rows, policy_runs = [], []
    for k in run_ids:
        controller, cell, rep, over = plan.overrides(k)
        row = {"run_id": k, "controller": controller.label, "axis": cell.axis,
               "condition": cell.level.name, "level": cell.level.value, "draw": rep,
               "seed": over["sim.seed"], "success": False, **dict.fromkeys(MEASURES, math.nan)}
        (rows if controller.policy is None else policy_runs).append(row)
    simulate_rows(rows, lambda i: plan.scenario(rows[i]["run_id"]), outcomes, threads)
    for row in policy_runs:
        _run_policy(plan, row)
    rows = sorted(rows + policy_runs, key=lambda r: r["run_id"])
    df = pd.DataFrame(rows, columns=COLUMNS)
    df["success"] = df["success"].astype(bool)
    for name in ("level", "t_end_s", *MEASURES):
        df[name] = df[name].astype(float)
    return df


def _run_policy(plan: FieldPlan, row: dict) -> None:
    """Row ``row`` of a policy contestant's run, completed."""
    from quadpayload.envs.policy import run_episode

    controller, _, _, over = plan.overrides(row["run_id"])
    try:
        result = run_episode(controller.policy, controller.base, over)
    except ScenarioError as exc:
        invalid_row(row, exc)
        return
    complete_row(row, result, outcomes)


@dataclass
class FieldOutcome:
    runs: pd.DataFrame
    complete: bool
    files: dict[str, Path] = field(default_factory=dict)
    chunks_run: int = 0
    chunks_skipped: int = 0
    wall_time_s: float = 0.0


def run_field_study(plan: FieldPlan, out: str | Path, *, scheduler: Any = None,
                    workers: int | None = None, chunk_size: int | None = None,
                    max_chunks: int | None = None, progress: bool = True,
                    report: bool = True) -> FieldOutcome:
    """Run (or continue) the field study ``plan`` into folder ``out``; once every run is
    done, write its tables, figures and (with ``report``) its report."""
    start = _time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):   # held over the chunks and the finished files
        done = run_chunks(plan, run_field_chunk, COLUMNS, out, scheduler=scheduler,
                          workers=workers, chunk_size=chunk_size, max_chunks=max_chunks,
                          progress=progress)
        files: dict[str, Path] = {}
        if done.complete:
            from quadpayload.study.field.files import write_field_files

            files = write_field_files(out, done.table, plan, report=report)
    return FieldOutcome(runs=done.table, complete=done.complete, files=files,
                        chunks_run=done.chunks_run, chunks_skipped=done.chunks_skipped,
                        wall_time_s=_time.perf_counter() - start)


def reference_of(plan: FieldPlan) -> str | None:
    """The controller the paired differences are against: the paper's NSMC when it runs."""
    labels = [c.label for c in plan.controllers]
    return REFERENCE if REFERENCE in labels else None
