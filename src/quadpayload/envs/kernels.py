"""One control period of many worlds: the run's integrator and the sampled controller's
evaluation (sim/engine.py), called for every active world."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadpayload.core import layout as L
from quadpayload.sim.engine import compiled, integrator


@dataclass(frozen=True)
class WorldTable:
    """The arguments of every world's integrator call, gathered once per reset."""

    rows: tuple

    @classmethod
    def of(cls, runs) -> WorldTable:
        rows = []
        for r in runs:
            a, s = r.assembly, r.scenario
            rows.append((r.y, s.sim.dt, s.sim.log_every, a.loop, r.work, a.sizes, *r.logs,
                         r.log_idx))
        return cls(tuple(rows))


def step_worlds(table: WorldTable, steps: np.ndarray, codes: np.ndarray, active: np.ndarray,
                sample_every: int, n_steps: int, threads: int, cacheable: bool) -> None:
    """Advance each active world w from ``steps[w]`` by one control period (to ``n_steps`` at
    most), then evaluate its controller at the new step unless it ended there or diverged;
    ``steps`` and ``codes`` (W, 3: status, quad, state) are updated in place."""
    rk4 = integrator(cacheable)
    evaluate = compiled("evaluate_sample", cacheable)
    for w in np.flatnonzero(active):
        y, dt, log_every, loop, work, sizes, log_t, log_y, log_diag, log_idx = table.rows[w]
        begin = int(steps[w])
        end = min(begin + sample_every, n_steps)
        code, quad, state, at = rk4(y, 0.0, dt, begin, end, sample_every, log_every, loop, work,
                                    sizes, log_t, log_y, log_diag, log_idx, end == n_steps)
        steps[w] = at
        codes[w, 0], codes[w, 1], codes[w, 2] = code, quad, state
        if code == L.ST_COMPLETED and end < n_steps:
            evaluate(y, 0.0, dt, end, loop, work, sizes)
