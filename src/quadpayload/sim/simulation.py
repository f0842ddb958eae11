"""Run one scenario: assemble the arrays, integrate (compiled RK4 or scipy RK45), collect."""

from __future__ import annotations

import os
import time as _time

import numpy as np

from quadpayload.config.schema import Scenario
from quadpayload.core import layout as L
from quadpayload.sim.assemble import Assembly, assemble
from quadpayload.sim.engine import compiled, divergence_margin, integrator, rhs_function
from quadpayload.sim.results import Result, RunStatus

# metrics.json's mapping of one quad and its text while the text is built (about 5.5 kB
# measured; tests/test_resources.py holds the estimate to it)
METRICS_BYTES_PER_QUAD = 8 * 1024


def memory_estimate(s: Scenario) -> int:
    """Bytes a run needs at its peak, without allocating: the log buffers, the dataset and
    metrics built from them (about twice the logs again), metrics.json's per-quad mapping and
    text (what a short run of many quads needs most) and the work arrays."""
    from quadpayload.sim.assemble import D_STAGES, parts_of

    parts = parts_of(s)
    n = s.formation.n
    n_plant = parts["plant"].n_states(s)
    ny = n_plant + parts["controller"].n_states(s) + parts["actuators"].n_states(s)
    width = D_STAGES + sum(parts[k].diagnostic_width for k in ("plant", "controller",
                                                               "actuators", "sensors"))
    logs = 8 * n_log_rows(s) * (1 + n_plant + n * width)
    dense = 8 * (2 * n) ** 2 if parts["plant"].dense_input_coupling(s) else 0
    return (3 * logs + METRICS_BYTES_PER_QUAD * n + 8 * 8 * ny + dense
            + sum(p.memory(s) for p in parts.values()))


def available_memory() -> int:
    """Bytes of memory available to a new allocation (MemAvailable on Linux)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")


def preflight(scenarios, what: str = "this run") -> None:
    """Refuse (ScenarioError) work whose memory estimate exceeds what is available, naming
    the settings that bring it down."""
    from quadpayload.config.scenario import ScenarioError

    need = sum(memory_estimate(s) for s in scenarios)
    have = available_memory()
    if need > have:
        s = scenarios[0]
        label, keys, held = _largest_part_memory(s)
        if held > need // 2:
            # a part's own arrays (e.g. the sensors' noise tables) dominate: name its keys
            raise ScenarioError(
                f"{', '.join(keys)}: {what} needs about {need / 2**30:.1f} GiB of memory "
                f"({label}: {held / 2**30:.1f} GiB), {have / 2**30:.1f} GiB are available; "
                f"lower {' or '.join(keys)}")
        raise ScenarioError(
            f"sim.log_interval, sim.t_final, formation.n: {what} needs about {need / 2**30:.1f} "
            f"GiB of memory ({n_log_rows(s)} log rows x {s.formation.n} quads), "
            f"{have / 2**30:.1f} GiB are available; raise sim.log_interval or lower "
            f"sim.t_final")


def _largest_part_memory(s: Scenario) -> tuple[str, tuple[str, ...], int]:
    """(name, keys, bytes) of the part of ``s`` whose parameters hold the most memory, with
    the keys that bound them (``Part.memory_keys``)."""
    from quadpayload.sim.assemble import parts_of

    held = {part: part.memory(s) for part in parts_of(s).values()}
    part = max(held, key=held.get)
    return (f"the {part.stage} part {part.kind!r}",
            part.memory_keys, held[part])


def n_log_rows(s: Scenario) -> int:
    """Logged samples of one run: every ``sim.log_interval`` from t = 0, and the final state
    when the interval does not divide ``sim.t_final`` (the rows of an RK4 run's log buffer;
    the RK45 path logs at the same times)."""
    n_steps, log_every = s.sim.n_steps, s.sim.log_every
    return n_steps // log_every + 1 + (1 if n_steps % log_every else 0)


def log_times(s: Scenario) -> np.ndarray:
    """The :func:`n_log_rows` logged times [s] of a run: steps 0, ``log_every``, 2
    ``log_every``, ... and the last step, at ``step * dt`` as the RK4 integrator logs them, never
    past ``sim.t_final`` (the times the RK45 path evaluates)."""
    steps = np.minimum(np.arange(n_log_rows(s)) * s.sim.log_every, s.sim.n_steps)
    return np.minimum(steps * s.sim.dt, s.sim.t_final)


def log_buffers(a: Assembly, n_log: int):
    """Time (T,), plant states (T, n_plant) and per-quad rows (T, N, d_width) of a run."""
    return (np.zeros(n_log), np.zeros((n_log, a.n_plant)),
            np.zeros((n_log, a.n, a.sizes.d_width)))


def compile_signature(s: Scenario) -> tuple:
    """What a run of ``s`` compiles: its integrator and the numba types of its closed loop's
    bundles (the parts, their parameter and work types). Runs with equal signatures share one
    compiled loop, so a pool of workers need compile each signature only once."""
    a = assemble(s)
    typeof = integrator(a.cacheable).typeof_pyval
    return (s.sim.integrator, a.cacheable,
            *(typeof(x) for x in (a.loop, a.make_work(), a.sizes)))


class Rk4Run:
    """One RK4 run: its bundles, log buffers and state, integrated in one call or in chunks
    by the compiled integrator (which releases the GIL), then its :class:`Result`."""

    def __init__(self, s: Scenario, a: Assembly | None = None):
        self.scenario = s
        self.assembly = a = assemble(s) if a is None else a
        self.logs = log_buffers(a, n_log_rows(s))
        self.work = a.make_work()
        self.y = a.y0.copy()
        self.log_idx = np.zeros(1, dtype=np.int64)
        self.step = 0
        self.status = RunStatus()

    def advance(self, end: int) -> bool:
        """Integrate up to step ``end`` (the final state is logged when it is the last step);
        False once the run has diverged."""
        s, a = self.scenario, self.assembly
        log_t, log_y, log_diag = self.logs
        code, quad, state, at = integrator(a.cacheable)(
            self.y, 0.0, s.sim.dt, self.step, end, s.sim.sample_every, s.sim.delay_samples,
            s.sim.log_every,
            a.loop, self.work, a.sizes, log_t, log_y, log_diag, self.log_idx,
            end == s.sim.n_steps)
        self.step = int(at)
        if code != L.ST_COMPLETED:
            self.status = RunStatus(int(code), int(quad), int(state), at * s.sim.dt)
            return False
        return True

    def result(self, wall_time_s: float) -> Result:
        a = self.assembly
        k = int(self.log_idx[0])
        log_t, log_y, log_diag = self.logs
        return Result(scenario=self.scenario, time=log_t[:k], states=log_y[:k],
                      diag=log_diag[:k], status=self.status, wall_time_s=wall_time_s,
                      theta_final=np.array(self.y[a.n_plant:a.n_plant + a.n_z]),
                      columns=a.columns, series=a.series(log_t[:k]))


def _run_rk4(s: Scenario, a: Assembly, progress: bool, start: float) -> Result:
    sim = s.sim
    n_steps, log_every = sim.n_steps, sim.log_every
    run = Rk4Run(s, a)
    # chunks of whole log intervals, so progress can be shown and Ctrl-C is honoured
    chunk = max(log_every, (max(1000, n_steps // 200) // log_every) * log_every)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=round(sim.t_final, 6), unit="sim-s", delay=2.0, leave=False,
                   desc=s.name, bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/"
                                           "{total:.1f} s [{elapsed}<{remaining}]")
    try:
        while run.step < n_steps:
            before = run.step
            going = run.advance(min(run.step + chunk, n_steps))
            if bar is not None:
                bar.update(round((run.step - before) * sim.dt, 6))
            if not going:
                break
    finally:
        if bar is not None:
            bar.close()
    return run.result(_time.perf_counter() - start)


def _run_rk45(s: Scenario, a: Assembly):
    """Adaptive reference path: scipy RK45 with a bounded step, on the same compiled rhs."""
    from scipy.integrate import solve_ivp  # imported here: an RK4 run never pays its import

    sim = s.sim
    work = a.make_work()
    fun = rhs_function(a.loop, work, a.sizes, a.cacheable)
    log_sample = compiled("log_sample", a.cacheable)
    t_eval = log_times(s)

    def diverged(t, y):
        return divergence_margin(y, a.n, a.has_payload)[0]

    diverged.terminal = True
    sol = solve_ivp(fun, (0.0, sim.t_final), a.y0, method="RK45", t_eval=t_eval,
                    max_step=sim.max_step, rtol=sim.rtol, atol=sim.atol, events=diverged)
    status = RunStatus()
    if sol.status == 1 and len(sol.t_events[0]):
        # the event root lies on the limit: name the component that reached it
        _, code, quad, state = divergence_margin(sol.y_events[0][0], a.n, a.has_payload)
        status = RunStatus(int(code), int(quad), int(state), float(sol.t_events[0][0]))
    elif not sol.success:
        status = RunStatus(L.ST_NONFINITE, -1, -1, float(sol.t[-1]) if sol.t.size else 0.0)
    T = sol.t.size
    log_t, log_y, log_diag = log_buffers(a, T)
    for k in range(T):
        log_sample(sol.t[k], np.ascontiguousarray(sol.y[:, k]), a.loop, work, a.sizes, log_t,
                   log_y, log_diag, k)
    theta = sol.y[a.n_plant:a.n_plant + a.n_z, -1] if T else np.zeros(a.n_z)
    return log_t, log_y, log_diag, status, theta


def simulate(scenario: Scenario, *, progress: bool = False) -> Result:
    """Simulate a validated scenario (see :func:`quadpayload.load_scenario`).

    Returns a :class:`~quadpayload.sim.results.Result`; a diverged run is a result with its status
    (which quad, which state, when), never an exception and never NaNs.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"simulate takes a validated Scenario (quadpayload.load_scenario), got "
                        f"{type(scenario).__name__}")
    preflight([scenario])
    start = _time.perf_counter()
    a = assemble(scenario)
    if scenario.sim.integrator == "rk4":
        return _run_rk4(scenario, a, progress, start)
    t, y, d, status, theta = _run_rk45(scenario, a)
    return Result(scenario=scenario, time=t, states=y, diag=d, status=status,
                  wall_time_s=_time.perf_counter() - start, theta_final=np.array(theta),
                  columns=a.columns, series=a.series(t))
