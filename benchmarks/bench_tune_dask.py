"""Throughput of ``quadpayload tune`` on a Dask ``LocalCluster``: two worker processes against
one, measured side by side in one run, and the best trial of each against the in-process one.

Usage::

    python benchmarks/bench_tune_dask.py                          # geometric, 8 trials, batch 4
    python benchmarks/bench_tune_dask.py --controller nsmc-tilt-integral --rounds 3

Each side is a fresh ``LocalCluster`` (worker processes of one thread each) running the same
tune (``--trials`` trials asked ``--batch`` at a time, each scored on the shipped training set
of 24 runs of 60 s) into a fresh folder. A warm-up tune in this process first fills numba's disk
cache, which the workers share, and every worker runs one run of the contestant before the
clock starts. Reported: trials per second of each side, best of the rounds, the ratio
2 workers / 1 and whether each side found the in-process tune's best trial and score (it must:
a trial's score does not depend on where its runs ran).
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

from quadpayload.study.field.study import run_field_chunk  # noqa: E402
from quadpayload.study.tune.setup import make_setup  # noqa: E402
from quadpayload.study.tune.tuner import run_tune  # noqa: E402


def tune(setup, out: Path, **options) -> tuple[tuple, float]:
    """The best trial (number, score) of ``setup`` run into ``out`` and the seconds it took."""
    start = time.perf_counter()
    done = run_tune(setup, out, progress=False, files=False, **options)
    seconds = time.perf_counter() - start
    return (done.best["number"], done.best["score"]), seconds


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controller", default="geometric")
    p.add_argument("--trials", type=int, default=8)
    p.add_argument("--batch", type=int, default=4)
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--chunk-size", type=int, default=8)
    p.add_argument("--json", default=None, help="write the rows here")
    args = p.parse_args()
    import dask
    from dask.distributed import Client, LocalCluster

    dask.config.set({"distributed.worker.profile.enabled": False})
    setup = make_setup(args.controller, args.trials, batch=args.batch, held_out=0)
    runs = args.trials * setup.training.n_runs
    print(f"tune {args.controller}: {args.trials} trials x {setup.training.n_runs} runs "
          f"of {setup.training.t_final:g} s, batches of {args.batch}, chunks of "
          f"{args.chunk_size}")
    with tempfile.TemporaryDirectory() as tmp:
        reference, local_s = tune(setup, Path(tmp) / "local", workers=1,
                                  chunk_size=args.chunk_size)
        print(f"in-process, 1 thread: {args.trials / local_s:.3f} trials/s (warm-up); best "
              f"trial {reference[0]}, score {reference[1]:.4f}")
        best: dict[int, float] = {}
        same: dict[int, bool] = {}
        per_round = []
        probe = make_setup(args.controller, 1, held_out=0).batch_plan([(0, setup.defaults)])
        for r in range(args.rounds):
            rates = {}
            for n in ((1, 2) if r % 2 == 0 else (2, 1)):
                with LocalCluster(n_workers=n, threads_per_worker=1, processes=True) as cluster, \
                        Client(cluster) as client:
                    client.run(run_field_chunk, probe, [0], 1)
                    found, seconds = tune(setup, Path(tmp) / f"dask-{n}-{r}", scheduler=client,
                                          workers=1, chunk_size=args.chunk_size)
                rate = rates[n] = args.trials / seconds
                best[n] = max(best.get(n, 0.0), rate)
                same[n] = same.get(n, True) and found == reference
                print(f"round {r + 1}: {n} worker(s): {rate:.3f} trials/s")
            per_round.append(rates[2] / rates[1])
    ratio = best[2] / best[1]
    print(f"best: 1 worker {best[1]:.3f} trials/s, 2 workers {best[2]:.3f} trials/s: "
          f"{ratio:.2f}x; best trial equal to the in-process one: 1 worker {same[1]}, "
          f"2 workers {same[2]}")
    shown = ", ".join(f"{x:.2f}" for x in per_round)
    print(f"per round, 2 workers / 1: {shown}x (median {statistics.median(per_round):.2f})")
    if args.json:
        write_results(args.json, [{"workers": n, "trials_per_s": best[n], "same": same[n]}
                                  for n in (1, 2)], ratio=ratio, per_round=per_round,
                      runs=runs, controller=args.controller)


if __name__ == "__main__":
    main()
