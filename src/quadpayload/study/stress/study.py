"""Running a stress test: one :class:`~quadpayload.study.stress.bisection.Search` per controller
and condition, advanced in lockstep rounds; each round's runs (one level per unfinished search,
every paired draw) go through the chunked runner into ``DIR/rounds/NN/`` (in this process or
on Dask, resumable), and once every search is done the test's files are written
(:mod:`.files`). docs/field-study.md, "Pushed until it fails".
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from quadpayload.sim.lock import folder_lock
from quadpayload.sim.outcomes import outcomes
from quadpayload.study.stress.bisection import Search
from quadpayload.study.stress.plan import StressPlan, StressRound
from quadpayload.sweep.execute import run_chunks, simulate_rows

COLUMNS = ["run_id", "controller", "condition", "level", "draw", "seed", "status", "message",
           "t_end_s", "success", "payload_rms_m"]


def run_stress_chunk(job: StressRound, run_ids: list[int], threads: int | None = None
                     ) -> pd.DataFrame:
    """Simulate runs ``run_ids`` of round ``job`` on the batch kernel; one row each (success by
    the field study's criterion, ``sim.outcomes``)."""
    rows, where = [], []
    for k in run_ids:
        controller, condition, level, rep = job.locate(k)
        where.append((controller, condition, level, rep))
        rows.append({"run_id": k, "controller": controller.label, "condition": condition.name,
                     "level": level, "draw": rep, "seed": job.plan.draw_seed(rep),
                     "success": False, "payload_rms_m": math.nan})
    simulate_rows(rows, lambda i: job.plan.scenario(*where[i]),
                  lambda r: {key: outcomes(r)[key] for key in ("success", "payload_rms_m")},
                  threads)
    df = pd.DataFrame(rows, columns=COLUMNS)
    df["success"] = df["success"].astype(bool)
    return df


def searches_of(plan: StressPlan) -> dict[tuple[str, str], Search]:
    return {(c.label, cond.name): Search(cond.lo, cond.hi, plan.steps, quantum=cond.quantum,
                                         log=cond.log)
            for c in plan.controllers for cond in plan.conditions}


@dataclass
class StressOutcome:
    searches: dict[tuple[str, str], Search]
    runs: pd.DataFrame
    rounds: int
    files: dict[str, Path] = field(default_factory=dict)
    wall_time_s: float = 0.0


def run_stress(plan: StressPlan, out: str | Path, *, scheduler: Any = None,
               workers: int | None = None, progress: bool = True) -> StressOutcome:
    """Run (or continue) the stress test ``plan`` into ``out``; then write its files."""
    start = _time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    searches = searches_of(plan)
    tables = []
    with folder_lock(out):
        index = 0
        while True:
            pending = [(key, s.next_level()) for key, s in searches.items()]
            evaluations = tuple((*key, level) for key, level in pending if level is not None)
            if not evaluations:
                break
            job = StressRound(plan, index, evaluations)
            folder = out / "rounds" / f"{index:02d}"
            done = run_chunks(job, run_stress_chunk, COLUMNS, folder, scheduler=scheduler,
                              workers=workers, progress=progress)
            table = done.table
            for label, condition, level in evaluations:
                own = table[(table["controller"] == label) & (table["condition"] == condition)]
                searches[label, condition].record(level, int(own["success"].sum()), len(own))
            tables.append(table.assign(round=index))
            index += 1
        runs = pd.concat(tables, ignore_index=True) if tables else pd.DataFrame(columns=COLUMNS)
        from quadpayload.study.stress.files import write_stress_files

        files = write_stress_files(out, plan, searches)
    return StressOutcome(searches=searches, runs=runs, rounds=index, files=files,
                         wall_time_s=_time.perf_counter() - start)
