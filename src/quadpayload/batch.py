"""Batch runs: many independent closed-loop runs in parallel through one compiled integrator.

:func:`simulate_batch` assembles each scenario and integrates it with the same compiled function
that :func:`quadpayload.simulate` calls (:func:`quadpayload.engine.integrator`), from a pool of
threads: the integrator releases the GIL, so the runs proceed in parallel on the machine's cores.
One run of a batch and one ``simulate`` of the same scenario execute the same machine code and
give the same logs bit for bit. Logs are kept at each scenario's ``sim.log_interval`` (sweeps
default to 0.1 s), so memory stays bounded; per-run metrics come from the usual
:class:`~quadpayload.results.Result` path.

Only the fixed-step RK4 integrator runs in a batch (``sim.integrator = rk45`` is refused).
"""

from __future__ import annotations

import os
import time as _time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from . import layout as L
from .assemble import assemble
from .config import Scenario
from .engine import integrator
from .results import Result, RunStatus
from .simulation import log_buffers, n_log_rows, preflight


def default_threads() -> int:
    """Threads of a batch when none are asked for: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class BatchRun:
    """One run of a batch: its bundles and buffers (built under the GIL), then one integrator
    call (which releases it), then its result."""

    def __init__(self, s: Scenario, steps: int | None = None):
        self.scenario = s
        self.assembly = a = assemble(s)
        self.logs = log_buffers(a, n_log_rows(s))
        self.work = a.make_work()
        self.y = a.y0.copy()
        self.log_idx = np.zeros(1, dtype=np.int64)
        self.n_steps = s.sim.n_steps if steps is None else steps
        self.outcome = None

    def integrate(self) -> None:
        s, a = self.scenario, self.assembly
        log_t, log_y, log_diag = self.logs
        self.outcome = integrator(a.cacheable)(
            self.y, 0.0, s.sim.dt, 0, self.n_steps, s.sim.sample_every, s.sim.log_every,
            a.loop, self.work, a.sizes, log_t, log_y, log_diag, self.log_idx, True)

    def result(self, wall_time_s: float) -> Result:
        s, a = self.scenario, self.assembly
        code, quad, state, at = self.outcome
        status = RunStatus() if code == L.ST_COMPLETED else \
            RunStatus(int(code), int(quad), int(state), at * s.sim.dt)
        k = int(self.log_idx[0])
        log_t, log_y, log_diag = self.logs
        return Result(scenario=s, time=log_t[:k], states=log_y[:k], diag=log_diag[:k],
                      status=status, wall_time_s=wall_time_s,
                      theta_final=np.array(self.y[a.n_plant:]), columns=a.columns)


def simulate_batch(scenarios: Sequence[Scenario], *, threads: int | None = None) -> list[Result]:
    """Simulate validated RK4 scenarios in parallel on ``threads`` threads (default: one per
    core this process may use).

    Returns one :class:`~quadpayload.results.Result` per scenario, in order; a diverged run is a
    result with its status, as with :func:`quadpayload.simulate`. ``wall_time_s`` of each result
    is the batch's wall time divided by the number of runs.
    """
    start = _time.perf_counter()
    wrong = [i for i, s in enumerate(scenarios) if not isinstance(s, Scenario)]
    if wrong:
        raise TypeError(f"simulate_batch takes validated Scenarios; item {wrong[0]} is a "
                        f"{type(scenarios[wrong[0]]).__name__}")
    bad = [i for i, s in enumerate(scenarios) if s.sim.integrator != "rk4"]
    if bad:
        raise ValueError(f"batch runs need sim.integrator = rk4 (scenario {bad[0]} has "
                         f"{scenarios[bad[0]].sim.integrator})")
    threads = default_threads() if threads is None else max(1, int(threads))
    if not scenarios:
        return []
    preflight(scenarios, f"this batch of {len(scenarios)} runs")
    # compile (or load) the integrator of every combination of parts before the threads start
    warmed = set()
    for s in scenarios:
        if _combination(s) not in warmed:
            warmed.add(_combination(s))
            BatchRun(s, steps=0).integrate()
    runs = [BatchRun(s) for s in scenarios]
    integrate_all(runs, threads)
    share = (_time.perf_counter() - start) / len(scenarios)
    return [r.result(share) for r in runs]


def integrate_all(runs: Sequence[BatchRun], threads: int) -> None:
    """Integrate prepared runs on ``threads`` threads. Only the integrator calls run on the
    threads (they release the GIL); the Python around them holds it, so it happens before
    (:class:`BatchRun`) and after (:meth:`BatchRun.result`)."""
    threads = max(1, min(threads, len(runs)))
    if threads == 1:
        for r in runs:
            r.integrate()
        return
    # one contiguous share of the runs per thread (a static schedule, as numba's prange)
    shares = [runs[k * len(runs) // threads:(k + 1) * len(runs) // threads]
              for k in range(threads)]
    with ThreadPoolExecutor(max_workers=threads) as pool:
        list(pool.map(_integrate_share, shares))


def _integrate_share(share: Sequence[BatchRun]) -> None:
    for r in share:
        r.integrate()


def _combination(s: Scenario) -> tuple:
    return (s.plant.model, s.controller.kind, s.sensors.model, s.actuators.model,
            s.environment.model)
