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
from .simulation import log_buffers, n_log_rows


def default_threads() -> int:
    """Threads of a batch when none are asked for: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def run_one(s: Scenario, steps: int | None = None) -> Result:
    """One whole run (or its first ``steps`` steps) in a single integrator call."""
    start = _time.perf_counter()
    a = assemble(s)
    log_t, log_y, log_diag = log_buffers(a, n_log_rows(s))
    work = a.make_work()
    y = a.y0.copy()
    log_idx = np.zeros(1, dtype=np.int64)
    n_steps = s.sim.n_steps if steps is None else steps
    code, quad, state, at = integrator(a.cacheable)(
        y, 0.0, s.sim.dt, 0, n_steps, s.sim.sample_every, s.sim.log_every, a.loop, work,
        a.sizes, log_t, log_y, log_diag, log_idx, True)
    status = RunStatus() if code == L.ST_COMPLETED else \
        RunStatus(int(code), int(quad), int(state), at * s.sim.dt)
    k = int(log_idx[0])
    return Result(scenario=s, time=log_t[:k], states=log_y[:k], diag=log_diag[:k],
                  status=status, wall_time_s=_time.perf_counter() - start,
                  theta_final=np.array(y[a.n_plant:]), columns=a.columns)


def simulate_batch(scenarios: Sequence[Scenario], *, threads: int | None = None) -> list[Result]:
    """Simulate validated RK4 scenarios in parallel on ``threads`` threads (default: one per
    core this process may use).

    Returns one :class:`~quadpayload.results.Result` per scenario, in order; a diverged run is a
    result with its status, as with :func:`quadpayload.simulate`. ``wall_time_s`` of each result
    is the batch's wall time divided by the number of runs.
    """
    start = _time.perf_counter()
    bad = [i for i, s in enumerate(scenarios) if s.sim.integrator != "rk4"]
    if bad:
        raise ValueError(f"batch runs need sim.integrator = rk4 (scenario {bad[0]} has "
                         f"{scenarios[bad[0]].sim.integrator})")
    threads = default_threads() if threads is None else max(1, int(threads))
    if not scenarios:
        return []
    # compile (or load) the integrator of every combination of parts before the threads start
    warmed = set()
    for s in scenarios:
        if _combination(s) not in warmed:
            warmed.add(_combination(s))
            run_one(s, steps=0)
    with ThreadPoolExecutor(max_workers=min(threads, len(scenarios))) as pool:
        results = list(pool.map(run_one, scenarios))
    share = (_time.perf_counter() - start) / len(scenarios)
    for r in results:
        r.wall_time_s = share
    return results


def _combination(s: Scenario) -> tuple:
    return (s.plant.model, s.controller.kind, s.sensors.model, s.actuators.model,
            s.environment.model)
