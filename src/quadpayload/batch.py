"""Batch kernel: many independent closed-loop runs in parallel, one compiled code path.

:func:`simulate_batch` takes validated scenarios, assembles each one (``assemble``), groups the
runs whose arrays have the same shapes, stacks their parameter rows and initial states, and calls
:func:`batch_rk4`, a ``numba.njit(parallel=True)`` kernel that ``prange``-s over the runs. Each run
builds its own :class:`layout.Model` and :class:`layout.Work` from its rows of the stacked arrays
and calls :func:`quadpayload.engine.integrate_rk4`, the same compiled function that
``quadpayload run`` calls, so one run of a batch and one :func:`quadpayload.simulate` of the same
scenario give the same logs to rounding (tested at 1e-12; usually bit for bit, but the batch
links its own copy of the kernel, which LLVM optimises separately). Logs are kept at each scenario's
``sim.log_interval`` (sweeps default to 0.1 s), so memory stays bounded; per-run metrics come from
the usual :class:`~quadpayload.results.Result` path.

Only the fixed-step RK4 integrator runs in a batch (``sim.integrator = rk45`` is refused).
"""

from __future__ import annotations

import threading
import time as _time
from collections.abc import Sequence

import numba
import numpy as np
from numba import prange

from . import layout as L
from .assemble import Assembly, assemble
from .config import Scenario
from .engine import integrate_rk4, make_work
from .results import Result, RunStatus

MODEL_FIELDS = L.Model._fields
# numba's default (workqueue) threading layer must not be entered by two threads at once, as
# happens on a Dask worker with several threads: batches of one process take turns, each on all
# of its numba threads
_KERNEL_LOCK = threading.Lock()
WORK_FIELDS = L.Work._fields


@numba.njit(parallel=True, cache=True)
def batch_rk4(models, works, y, dt, n_steps, sample_every, log_every, u_held, rate_held, stages,
              ytmp, log_t, log_y, log_diag, log_idx, out_status, out_time):
    """Integrate run ``r = 0 .. R-1`` of stacked arrays (leading axis: run) from t = 0 to
    ``n_steps[r] * dt[r]``; ``models``/``works`` are a :class:`layout.Model` / :class:`layout.Work`
    whose fields carry the runs along their first axis. Writes each run's (status, quad, state) in
    ``out_status[r]`` and the step it stopped at, times dt, in ``out_time[r]``. The final state is
    logged as in :func:`quadpayload.simulation.simulate`."""
    n_runs = y.shape[0]
    for r in prange(n_runs):
        model = L.Model(models.qp[r], models.qn[r], models.sy[r], models.cp[r], models.traj[r],
                        models.offsets[r], models.beta_cs[r], models.H[r])
        work = L.Work(works.ref[r], works.u[r], works.fext[r], works.tension[r],
                      works.pay_force[r], works.e_pos[r], works.e_vel[r], works.e_sum[r],
                      works.s[r], works.brk[r], works.fmodel[r], works.gmodel[r],
                      works.varpi[r], works.sigma[r], works.col_a[r], works.col_b[r],
                      works.col_c[r], works.u_scratch[r], works.rate_scratch[r], works.dense[r],
                      works.dense_rhs[r], works.trig[r])
        code, quad, state, at = integrate_rk4(
            y[r], 0.0, dt[r], 0, n_steps[r], sample_every[r], log_every[r], model, work,
            u_held[r], rate_held[r], stages[r], ytmp[r], log_t[r], log_y[r], log_diag[r],
            log_idx[r], True)
        out_status[r, 0] = code
        out_status[r, 1] = quad
        out_status[r, 2] = state
        out_time[r] = at * dt[r]


def n_log_rows(s: Scenario) -> int:
    """Rows of the log buffer of one run (as :func:`quadpayload.simulation._run_rk4` sizes it)."""
    n_steps, log_every = s.sim.n_steps, s.sim.log_every
    return n_steps // log_every + 1 + (1 if n_steps % log_every else 0)


def _signature(a: Assembly, n_log: int) -> tuple:
    return (tuple(getattr(a.model, f).shape for f in MODEL_FIELDS), a.y0.shape, a.n,
            a.hidden_units, a.n_theta, n_log)


def set_threads(threads: int | None) -> int:
    """Use ``threads`` numba threads (None: all that numba has); returns the number used."""
    top = numba.config.NUMBA_NUM_THREADS
    threads = top if threads is None else max(1, min(int(threads), top))
    numba.set_num_threads(threads)
    return threads


def stack_group(items: list[tuple[int, Scenario, Assembly]], n_log: int) -> tuple:
    """The arguments of :func:`batch_rk4` for one group of same-shaped runs."""
    R = len(items)
    a0 = items[0][2]
    models = L.Model(*(np.ascontiguousarray(np.stack([getattr(a.model, f) for _, _, a in items]),
                                            dtype=np.float64) for f in MODEL_FIELDS))
    w0 = make_work(a0.n, a0.hidden_units, a0.n_theta)
    works = L.Work(*(np.zeros((R,) + getattr(w0, f).shape) for f in WORK_FIELDS))
    y = np.ascontiguousarray(np.stack([a.y0 for _, _, a in items]))
    ny = y.shape[1]
    dt = np.array([s.sim.dt for _, s, _ in items], dtype=np.float64)
    n_steps = np.array([s.sim.n_steps for _, s, _ in items], dtype=np.int64)
    sample_every = np.array([s.sim.sample_every for _, s, _ in items], dtype=np.int64)
    log_every = np.array([s.sim.log_every for _, s, _ in items], dtype=np.int64)
    u_held = np.zeros((R, a0.n, 4))
    rate_held = np.zeros((R, a0.n_theta))
    stages = np.zeros((R, 4, ny))
    ytmp = np.zeros((R, ny))
    log_t = np.zeros((R, n_log))
    log_y = np.zeros((R, n_log, a0.n_plant))
    log_diag = np.zeros((R, n_log, a0.n, L.NDIAG + L.NREF))
    log_idx = np.zeros((R, 1), dtype=np.int64)
    out_status = np.zeros((R, 3), dtype=np.int64)
    out_time = np.zeros(R)
    return (models, works, y, dt, n_steps, sample_every, log_every, u_held, rate_held, stages,
            ytmp, log_t, log_y, log_diag, log_idx, out_status, out_time)


def _run_group(items: list[tuple[int, Scenario, Assembly]], n_log: int):
    """Stack one group of same-shaped runs, run the kernel, return per-run log slices."""
    args = stack_group(items, n_log)
    with _KERNEL_LOCK:
        batch_rk4(*args)
    y, log_t, log_y, log_diag, log_idx, out_status, out_time = (args[2], *args[11:])
    out = []
    for r, (_, _, a) in enumerate(items):
        k = int(log_idx[r, 0])
        code, quad, state = (int(v) for v in out_status[r])
        status = RunStatus() if code == L.ST_COMPLETED else \
            RunStatus(code, quad, state, float(out_time[r]))
        out.append((log_t[r, :k], log_y[r, :k], log_diag[r, :k], status, y[r, a.n_plant:]))
    return out


def simulate_batch(scenarios: Sequence[Scenario], *, threads: int | None = None) -> list[Result]:
    """Simulate validated RK4 scenarios in parallel on ``threads`` cores (default: all).

    Returns one :class:`~quadpayload.results.Result` per scenario, in order; a diverged run is a
    result with its status, as with :func:`quadpayload.simulate`. ``wall_time_s`` of each result
    is the batch's wall time divided by the number of runs.
    """
    start = _time.perf_counter()
    bad = [i for i, s in enumerate(scenarios) if s.sim.integrator != "rk4"]
    if bad:
        raise ValueError(f"batch runs need sim.integrator = rk4 (scenario {bad[0]} has "
                         f"{scenarios[bad[0]].sim.integrator})")
    set_threads(threads)
    groups: dict[tuple, list[tuple[int, Scenario, Assembly]]] = {}
    for i, s in enumerate(scenarios):
        a = assemble(s)
        n_log = n_log_rows(s)
        groups.setdefault(_signature(a, n_log), []).append((i, s, a))
    raw: list = [None] * len(scenarios)
    for key, items in groups.items():
        for (i, _, _), out in zip(items, _run_group(items, key[-1]), strict=True):
            raw[i] = out
    share = (_time.perf_counter() - start) / max(1, len(scenarios))
    return [Result(scenario=s, time=t, states=y, diag=d, status=st, wall_time_s=share,
                   theta_final=np.array(th))
            for s, (t, y, d, st, th) in zip(scenarios, raw, strict=True)]
