"""Throughput of the field study on a Dask ``LocalCluster``: two worker processes against one,
measured side by side in one run, and the leaderboard of each against the in-process one.

Usage::

    python benchmarks/bench_field_dask.py                       # nominal + wind axes, 450 runs
    python benchmarks/bench_field_dask.py --axes all --rounds 1 # the whole small study
    python benchmarks/bench_field_dask.py --axes nominal --rounds 3 --json out.json

Each side is a fresh ``LocalCluster`` (worker processes of one thread each, as ``dask worker
--nthreads 1`` gives them) running the same runs of the small study in chunks of
``--chunk-size``. A warm-up in this process first fills numba's disk cache, which the workers
share, and every worker runs one run of each controller before the clock starts, so neither
side compiles or loads code while it is timed. Reported: runs per second of each side, best of
the rounds, the ratio 2 workers / 1, and whether each side's leaderboard equals the in-process
one (it must: a run does not depend on where it runs); and the ratio of each round.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from _results import write_results  # noqa: E402

from quadpayload.study.field.files import tables  # noqa: E402
from quadpayload.study.field.plan import plan_field  # noqa: E402
from quadpayload.study.field.study import COLUMNS, run_field_chunk  # noqa: E402
from quadpayload.sweep.execute import run_chunks  # noqa: E402


def leaderboard_csv(plan, out: Path, **options) -> tuple[str, float]:
    """The leaderboard of ``plan`` run into ``out`` and the seconds the runs took."""
    start = time.perf_counter()
    done = run_chunks(plan, run_field_chunk, COLUMNS, out, progress=False, **options)
    seconds = time.perf_counter() - start
    return tables(done.table, "nsmc")["leaderboard"].to_csv(index=False), seconds


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--axes", default="nominal,wind",
                   help="condition axes, or 'all' for the whole small study (default %(default)s)")
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--chunk-size", type=int, default=15)
    p.add_argument("--json", default=None, help="write the rows here")
    args = p.parse_args()
    import dask
    from dask.distributed import Client, LocalCluster

    # the workers' statistical profiler samples every 10 ms: on a machine with as many cores as
    # workers it takes its time from the runs (both sides run without it)
    dask.config.set({"distributed.worker.profile.enabled": False})

    axes = None if args.axes == "all" else tuple(args.axes.split(","))
    plan = plan_field("small", axes_kept=axes, gains="default")
    print(f"{plan.n_runs} runs of {plan.t_final:g} s ({args.axes}), chunks of {args.chunk_size}")
    with tempfile.TemporaryDirectory() as tmp:
        reference, local_s = leaderboard_csv(plan, Path(tmp) / "local", workers=1,
                                             chunk_size=args.chunk_size)
        print(f"in-process, 1 thread: {plan.n_runs / local_s:.2f} runs/s (warm-up)")
        best: dict[int, float] = {}
        same: dict[int, bool] = {}
        per_round = []
        for r in range(args.rounds):
            rates = {}
            for n in ((1, 2) if r % 2 == 0 else (2, 1)):
                with LocalCluster(n_workers=n, threads_per_worker=1, processes=True) as cluster, \
                        Client(cluster) as client:
                    # every worker loads each controller's compiled loop before the clock runs
                    client.run(run_field_chunk, plan, list(range(len(plan.controllers))), 1)
                    csv, seconds = leaderboard_csv(plan, Path(tmp) / f"dask-{n}-{r}",
                                                   scheduler=client, workers=1,
                                                   chunk_size=args.chunk_size)
                rate = rates[n] = plan.n_runs / seconds
                best[n] = max(best.get(n, 0.0), rate)
                same[n] = same.get(n, True) and csv == reference
                print(f"round {r + 1}: {n} worker(s): {rate:.2f} runs/s")
            per_round.append(rates[2] / rates[1])
    ratio = best[2] / best[1]
    print(f"best: 1 worker {best[1]:.2f} runs/s, 2 workers {best[2]:.2f} runs/s: {ratio:.2f}x; "
          f"leaderboards equal to the in-process one: 1 worker {same[1]}, 2 workers {same[2]}")
    shown = ", ".join(f"{r:.2f}" for r in per_round)
    print(f"per round, 2 workers / 1: {shown}x (median {statistics.median(per_round):.2f})")
    if args.json:
        write_results(args.json, [{"workers": n, "runs_per_s": best[n], "same": same[n]}
                                  for n in (1, 2)], ratio=ratio, per_round=per_round,
                      runs=plan.n_runs)


if __name__ == "__main__":
    main()
