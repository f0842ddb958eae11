"""One control period of many worlds: the run's compiled integrator and the sampled
controller's evaluation (sim/engine.py) for every active world, on a pool of threads.

As in a batch (sim/batch.py), the compiled calls release the GIL and each thread steps one
contiguous share of the worlds; a world's calls are the same whether it is stepped alone or
beside others, so a world of the vector environment equals the single environment bit for bit.
A thread steps its share in one compiled call (``sim.engine.step_worlds``) over a typed List
of the worlds' arguments; worlds whose parts are outside the disk cache are stepped from a
Python loop over the same two calls.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from quadpayload.core import layout as L
from quadpayload.sim.engine import entry_point, set_world_row, step_worlds, world_rows


def world_row(run) -> tuple:
    """The arguments of a world's integrator call (``Rk4Run``), gathered once per reset."""
    a, s = run.assembly, run.scenario
    return (run.y, s.sim.dt, s.sim.log_every, a.loop, run.work, a.sizes, *run.logs, run.log_idx)


class Stepper:
    """Steps worlds by one control period on ``threads`` threads."""

    def __init__(self, n_worlds: int, threads: int, sample_every: int, n_steps: int,
                 cacheable: bool):
        self.rows: list[tuple | None] = [None] * n_worlds
        self.typed_rows = None  # the rows as a typed List, from the first step
        self.sample_every = sample_every
        self.n_steps = n_steps
        self.cacheable = cacheable
        # a share of worlds in one compiled call, into which LLVM inlines the integrator
        self.compiled_share = cacheable
        self.share = None  # how a share of the worlds is stepped, resolved at the first step
        self.rk4 = self.evaluate = None  # the Python loop's compiled code
        self.threads = max(1, min(int(threads), n_worlds))
        self.pool = ThreadPoolExecutor(self.threads - 1) if self.threads > 1 else None

    def set_row(self, w: int, row: tuple) -> None:
        """World ``w``'s integrator arguments (:func:`world_row`), at each of its resets."""
        self.rows[w] = row
        if self.typed_rows is not None:
            set_world_row(self.typed_rows, w, row)

    def step(self, steps: np.ndarray, codes: np.ndarray, active: np.ndarray) -> None:
        """Advance each active world w from ``steps[w]`` by one control period (to ``n_steps``
        at most), then evaluate its controller at the new step unless it ended there or
        diverged; ``steps`` and ``codes`` (W, 3: status, quad, state) are updated in place."""
        ws = np.flatnonzero(active)
        if self.share is None and ws.size:
            self._resolve(self.rows[ws[0]])
        share = self.share
        if self.pool is None or ws.size < 2:
            share(ws, steps, codes)
            return
        k = min(self.threads, ws.size)
        shares = [ws[i * ws.size // k:(i + 1) * ws.size // k] for i in range(k)]
        # the calling thread steps the first share itself: one hand-over fewer per step
        others = [self.pool.submit(share, part, steps, codes) for part in shares[1:]]
        share(shares[0], steps, codes)
        for f in others:
            f.result()

    def _resolve(self, row) -> None:
        """How a share is stepped: in one compiled call over the worlds' rows as a typed List,
        or from Python through the compiled code of the worlds' integrator and evaluation
        (every world of one scenario has the same argument types)."""
        if self.compiled_share and all(r is not None for r in self.rows):
            self.typed_rows = world_rows(self.rows[0], len(self.rows))
            for w, r in enumerate(self.rows[1:], 1):
                set_world_row(self.typed_rows, w, r)
            self.share = self._share_compiled
            return
        y, dt, log_every, loop, work, sizes, log_t, log_y, log_diag, log_idx = row
        every = self.sample_every
        self.rk4 = entry_point("integrate_rk4", self.cacheable, (
            y, 0.0, dt, 0, every, every, 0, log_every, loop, work, sizes, log_t, log_y,
            log_diag, log_idx, False))
        self.evaluate = entry_point("evaluate_sample", self.cacheable,
                                    (y, 0.0, dt, 0, loop, work, sizes))
        self.share = self._share

    def _share_compiled(self, ws, steps, codes) -> None:
        step_worlds(self.typed_rows, ws, steps, codes, self.sample_every, self.n_steps)

    def _share(self, ws, steps, codes) -> None:
        rk4, evaluate, every, n_steps = self.rk4, self.evaluate, self.sample_every, self.n_steps
        for w in ws:
            y, dt, log_every, loop, work, sizes, log_t, log_y, log_diag, log_idx = self.rows[w]
            begin = int(steps[w])
            end = min(begin + every, n_steps)
            # no control delay: environments refuse one (episodes.environment_scenario)
            code, quad, state, at = rk4(y, 0.0, dt, begin, end, every, 0, log_every, loop, work,
                                        sizes, log_t, log_y, log_diag, log_idx, end == n_steps)
            steps[w] = at
            codes[w, 0], codes[w, 1], codes[w, 2] = code, quad, state
            if code == L.ST_COMPLETED and end < n_steps:
                evaluate(y, 0.0, dt, end, loop, work, sizes)

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)
            self.pool = None
