"""Running a sweep: chunks of consecutive run ids, each simulated by :func:`run_chunk` on the
batch kernel, in this process or on a Dask cluster (the same function on a worker); finished
chunks go to the store as they come, so an interrupted sweep continues where it stopped."""

from __future__ import annotations

import time as _time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from quadpayload.config.scenario import ScenarioError, validate
from quadpayload.sim.lock import folder_lock
from quadpayload.sim.metrics import headline
from quadpayload.sweep.plan import SweepPlan
from quadpayload.sweep.spec import SweepError
from quadpayload.sweep.store import (
    METRIC_COLUMNS,
    STATUS_COMPLETED,
    STATUS_DIVERGED,
    STATUS_INVALID,
    cell,
    check_manifest,
    chunk_path,
    read_table,
    set_aside_corrupt,
    table_columns,
    write_chunk,
    write_finished,
)
from quadpayload.sweep.summary import summarize

DEFAULT_CHUNK = 32


def _row(plan: SweepPlan, k: int, values: dict, seed: int, controller: str, plant: str) -> dict:
    row: dict[str, Any] = {"run_id": k, "sample": k // len(plan.controllers),
                           "controller": controller, "plant": plant}
    for key, value in values.items():
        row[key] = cell(value, key in plan.text_keys)
    row["seed"] = seed
    return row


def metric_row(result) -> dict[str, float]:
    """Headline metrics of one result (the numbers of ``quadpayload run``'s metrics.json), plus
    the worst axis of the steady and RMS position errors."""
    h = headline(result.metrics())
    out = {}
    for name in METRIC_COLUMNS[2:]:
        v = h.get(name)
        out[name] = float("nan") if v is None else float(v)
    out["steady_e_m"] = max(out[f"steady_e{a}_m"] for a in "xyz")
    out["rms_e_m"] = max(out[f"rms_e{a}_m"] for a in "xyz")
    return {name: out[name] for name in METRIC_COLUMNS}


def simulate_rows(rows: list[dict], build, measure, threads: int | None = None) -> list[dict]:
    """Complete one table row per run: ``build(i)`` gives row i's validated scenario or raises
    ScenarioError (the row is then ``invalid`` with the message); the valid ones run on the
    batch kernel, and each gets its status, message, ``t_end_s`` and ``measure(result)`` (a
    mapping of columns). Shared by the sweep's and the field study's chunks."""
    from quadpayload.sim.batch import simulate_batch

    scenarios, where = [], []
    for i, row in enumerate(rows):
        try:
            scenarios.append(build(i))
            where.append(i)
        except ScenarioError as exc:
            invalid_row(row, exc)
    for i, result in zip(where, simulate_batch(scenarios, threads=threads), strict=True):
        complete_row(rows[i], result, measure)
    return rows


def invalid_row(row: dict, exc: Exception) -> dict:
    """Row of a run whose scenario was refused: status invalid, the refusal as its message."""
    row.update(status=STATUS_INVALID, message=" ".join(str(exc).split()),
               t_end_s=float("nan"))
    return row


def complete_row(row: dict, result, measure) -> dict:
    """Row of a finished run: its status, message, ``t_end_s`` and ``measure(result)``."""
    row.update(status=STATUS_COMPLETED if result.completed else STATUS_DIVERGED,
               message=result.message,
               t_end_s=float(result.time[-1]) if result.time.size else 0.0, **measure(result))
    return row


def run_chunk(plan: SweepPlan, run_ids: list[int], threads: int | None = None) -> pd.DataFrame:
    """Simulate runs ``run_ids`` of ``plan`` on the batch kernel; one table row per run.

    Invalid draws and diverged runs are rows with their status and message."""
    rows, data = [], []
    for k in run_ids:
        scenario_data, values, seed, controller = plan.scenario_data(k)
        rows.append(_row(plan, k, values, seed, controller, scenario_data["plant"]["model"]))
        data.append(scenario_data)
    simulate_rows(rows, lambda i: validate(data[i], f"run {run_ids[i]}"), metric_row, threads)
    df = pd.DataFrame(rows)
    for name in METRIC_COLUMNS:
        df[name] = df[name].astype(float) if name in df else float("nan")
    return df[table_columns(plan)]


@dataclass
class SweepOutcome:
    table: pd.DataFrame
    summary: pd.DataFrame
    files: dict[str, Path]
    chunks_run: int
    chunks_skipped: int
    wall_time_s: float
    complete: bool
    figures: list[Path] = field(default_factory=list)


def run_sweep(plan: SweepPlan, out: str | Path, *, scheduler: Any = None,
              workers: int | None = None, chunk_size: int | None = None,
              max_chunks: int | None = None, progress: bool = True,
              plots: bool = True) -> SweepOutcome:
    """Run (or continue) a sweep into folder ``out`` (:func:`run_chunks` with
    :func:`run_chunk`). When every chunk is done, writes ``runs.parquet`` (sorted by run id),
    ``summary.csv`` and, with ``plots``, ``figures/*.png``."""
    start = _time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):   # held over the chunks and the finished files
        done = run_chunks(plan, run_chunk, table_columns(plan), out, scheduler=scheduler,
                          workers=workers, chunk_size=chunk_size, max_chunks=max_chunks,
                          progress=progress)
        files: dict[str, Path] = {}
        summary = summarize(done.table)
        figures: list[Path] = []
        if done.complete:
            files = write_finished(out, done.table, summary)
            if plots:
                from quadpayload.viz.sweep_plots import write_sweep_figures

                figures = write_sweep_figures(done.table, plan, out / "figures")
    return SweepOutcome(table=done.table, summary=summary, files=files,
                        chunks_run=done.chunks_run, chunks_skipped=done.chunks_skipped,
                        wall_time_s=_time.perf_counter() - start, complete=done.complete,
                        figures=figures)


@dataclass
class ChunksDone:
    table: pd.DataFrame     # the rows of every chunk on disk, by run id
    complete: bool          # every chunk is on disk
    chunks_run: int
    chunks_skipped: int


def run_chunks(job, chunk_fn, columns: list[str], out: str | Path, *, scheduler: Any = None,
               workers: int | None = None, chunk_size: int | None = None,
               max_chunks: int | None = None, progress: bool = True) -> ChunksDone:
    """Run (or continue) the runs of ``job`` (a sweep or a study plan: ``name``, ``n_runs``,
    ``fingerprint()``, ``description()``) into folder ``out``, in chunks.

    Chunks of ``chunk_size`` consecutive run ids are simulated by ``chunk_fn(job, run_ids,
    threads)`` (a module-level function, so that it travels to Dask workers), in this process
    on ``workers`` threads (default: all cores), or, with ``scheduler`` (an address such as
    ``tcp://host:8786``, or a ``dask.distributed.Client``), on a Dask cluster via
    ``client.map``; each finished chunk is written atomically to ``out/chunks/``. Chunks already
    there are skipped, so an interrupted job continues where it stopped. ``max_chunks`` stops
    after that many new chunks (the table is then partial). The folder's writer lock
    (:mod:`quadpayload.sim.lock`) is held throughout: a second writer is refused
    (:class:`~quadpayload.sim.lock.FolderBusy`).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):
        return _run_chunks(job, chunk_fn, columns, out, scheduler, workers, chunk_size,
                           max_chunks, progress)


def _run_chunks(job, chunk_fn, columns, out: Path, scheduler, workers, chunk_size, max_chunks,
                progress) -> ChunksDone:
    chunk_size = chunk_size or DEFAULT_CHUNK
    if chunk_size < 1:
        raise SweepError(f"chunk size must be >= 1, got {chunk_size}")
    check_manifest(out, job, chunk_size)
    n = job.n_runs
    chunks = [list(range(i, min(i + chunk_size, n))) for i in range(0, n, chunk_size)]
    set_aside_corrupt(out, chunks)
    todo = [i for i in range(len(chunks)) if not chunk_path(out, i).is_file()]
    skipped = len(chunks) - len(todo)
    if max_chunks is not None:
        todo = todo[:max_chunks]
    done_before = sum(len(c) for i, c in enumerate(chunks) if chunk_path(out, i).is_file())
    bar = None
    failed = 0
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n, initial=done_before, unit="run", desc=job.name, dynamic_ncols=True)
        bar.set_postfix(failed=0)

    def finished(index: int, df: pd.DataFrame) -> None:
        nonlocal failed
        write_chunk(out, index, df)
        failed += int((df["status"] != STATUS_COMPLETED).sum())
        if bar is not None:
            bar.update(len(df))
            bar.set_postfix(failed=failed)

    try:
        if scheduler is None:
            for i in todo:
                finished(i, chunk_fn(job, chunks[i], threads=workers))
        else:
            _run_dask(job, chunk_fn, chunks, todo, scheduler, workers, finished)
    finally:
        if bar is not None:
            bar.close()
    table = read_table(out, columns, len(chunks))
    complete = all(chunk_path(out, i).is_file() for i in range(len(chunks)))
    return ChunksDone(table=table, complete=complete, chunks_run=len(todo),
                      chunks_skipped=skipped)


# a chunk whose task Dask gives up on (its workers died running it) is submitted again, this
# many times at most; Dask itself already retries a task on
# "distributed.scheduler.allowed-failures" workers each time
RESUBMITS = 3


def _run_dask(job, chunk_fn, chunks, todo, scheduler, workers, finished) -> None:
    from dask.distributed import Client, KilledWorker, as_completed

    own = not isinstance(scheduler, Client)
    try:
        client = Client(scheduler, timeout="30s") if own else scheduler
    except OSError as exc:
        raise SweepError(f"--scheduler {scheduler}: cannot connect: {exc}") from None
    try:
        tag = f"quadpayload-{job.kind}-{job.fingerprint()}-{_time.time_ns()}"
        # the job (a few kB pickled) travels inside every task, not scattered once: scattered
        # data dies with the workers holding it, and every chunk not yet run with it
        futures = client.map(chunk_fn, [job] * len(todo), [chunks[i] for i in todo],
                             threads=workers, pure=False,
                             key=[f"{tag}-chunk-{i:05d}" for i in todo])
        index = {fut.key: i for fut, i in zip(futures, todo, strict=True)}
        tries = dict.fromkeys(todo, 0)
        running = as_completed(futures)
        for fut in running:
            i = index.pop(fut.key)
            try:
                df = fut.result()
            except KilledWorker as exc:
                tries[i] += 1
                if tries[i] > RESUBMITS:
                    raise SweepError(f"chunk {i} (runs {chunks[i][0]}-{chunks[i][-1]}) killed "
                                     f"its Dask workers {tries[i]} times (out of memory?): "
                                     f"{exc}; the chunks done are kept, run the command again "
                                     f"to continue") from None
                again = client.submit(chunk_fn, job, chunks[i], threads=workers, pure=False,
                                      key=f"{tag}-chunk-{i:05d}-again-{tries[i]}")
                index[again.key] = i
                running.add(again)
                continue
            finished(i, df)
    finally:
        if own:
            client.close()
