"""Worlds stepped one control period at a time by the run's own compiled kernels.

A world is one :class:`~quadpayload.sim.simulation.Rk4Run` of a sampled-control scenario. Its
integrator keeps the whole closed loop between calls (plant, controller and actuator states in
``y``; sensors, wind and random streams in the stages' works). A step is the integrator's call
over one control period (:func:`~quadpayload.sim.engine.integrator`), after which
:func:`~quadpayload.sim.engine.evaluate_sample` evaluates the controller at the next sample step
exactly as the integrator would: the policy sees that evaluation's measurement and may change
the held command before the next call applies it. With the hold left unchanged, a stepped
episode is a run, bit for bit.

:class:`Worlds` keeps W worlds of one scenario (one per seed) whose held commands, states and
measurements are views of stacked arrays, so actions and observations are whole-array numpy
operations; the integration runs on threads (:class:`quadpayload.envs.stepping.Stepper`).
"""

from __future__ import annotations

import math

import numpy as np

from quadpayload.config.schema import Scenario
from quadpayload.core import layout as L
from quadpayload.envs.stepping import Stepper, world_row
from quadpayload.sim.assemble import assemble
from quadpayload.sim.engine import compiled
from quadpayload.sim.outcomes import failed, outcomes
from quadpayload.sim.results import Result, RunStatus
from quadpayload.sim.simulation import Rk4Run


def seeded(scenario: Scenario, seed: int) -> Scenario:
    """``scenario`` with ``sim.seed = seed`` (its random streams, sim.seed in docs/keys.md)."""
    seed = int(seed)
    if seed < 0:
        raise ValueError(f"seed: a non-negative integer, got {seed}")
    return scenario.model_copy(update={"sim": scenario.sim.model_copy(update={"seed": seed})})


class Worlds:
    """W worlds of ``scenario`` (sampled control), each reset with its own seed."""

    def __init__(self, scenario: Scenario, n_worlds: int, threads: int = 1):
        if scenario.sim.integrator != "rk4" or scenario.sim.sample_every <= 0:
            raise ValueError("an environment steps sampled control on the RK4 integrator: "
                             "sim.control = sampled, sim.integrator = rk4")
        self.scenario = scenario
        self.n_worlds = int(n_worlds)
        self.threads = max(1, int(threads))
        self.runs: list[Rk4Run | None] = [None] * self.n_worlds
        a = assemble(scenario)
        self.n = a.n
        self.n_plant = a.n_plant
        self.has_payload = a.has_payload
        self.parts = a.parts
        self.cacheable = a.cacheable
        self.sense_passthrough = bool(a.parts["sensors"].passthrough)
        W, ny = self.n_worlds, a.y0.size
        # the stacked arrays each world's run works in (views, rows of these)
        self.y = np.zeros((W, ny))
        self.u_held = np.zeros((W, self.n, 4))
        self.meas = np.zeros((W, self.n_plant + 3 * self.n))
        self.ref = np.zeros((W, self.n + 1, L.NREF))
        self.steps = np.zeros(W, dtype=np.int64)
        self.codes = np.zeros((W, 3), dtype=np.int64)
        self.stepper = Stepper(W, self.threads, scenario.sim.sample_every, scenario.sim.n_steps,
                               self.cacheable)

    @property
    def sample_every(self) -> int:
        return self.scenario.sim.sample_every

    @property
    def n_steps(self) -> int:
        return self.scenario.sim.n_steps

    def reset(self, w: int, seed: int) -> None:
        """World ``w`` from its initial state under ``seed``, its controller evaluated at t = 0."""
        s = seeded(self.scenario, seed)
        run = Rk4Run(s)
        work = run.work._replace(u_held=self.u_held[w], meas=self.meas[w], ref=self.ref[w])
        run.work = work
        self.y[w] = run.y
        run.y = self.y[w]
        self.runs[w] = run
        self.steps[w] = 0
        self.codes[w] = (L.ST_COMPLETED, -1, -1)
        compiled("evaluate_sample", self.cacheable)(run.y, 0.0, s.sim.dt, 0, run.assembly.loop,
                                                    run.work, run.assembly.sizes)
        self.stepper.set_row(w, world_row(run))

    def step(self, active: np.ndarray) -> None:
        """Advance the ``active`` worlds (W,) bool by one control period (on the stepper's
        threads), their controllers evaluated at the next sample step unless the episode
        ended."""
        self.stepper.step(self.steps, self.codes, active)

    def status(self, w: int) -> RunStatus:
        code, quad, state = (int(v) for v in self.codes[w])
        if code == L.ST_COMPLETED:
            return RunStatus()
        return RunStatus(code, quad, state, int(self.steps[w]) * self.scenario.sim.dt)

    def measured_rows(self) -> np.ndarray:
        """(W, >= n_plant) rows that begin with the plant state each world's controller
        measured at its last sample (the true state where the sensors pass it through)."""
        return self.y if self.sense_passthrough else self.meas

    def close(self) -> None:
        self.stepper.close()

    def true_plant(self) -> np.ndarray:
        return self.y[:, :self.n_plant]

    def result(self, w: int) -> Result:
        """World ``w``'s episode so far as a run's result (its logs, its status)."""
        run = self.runs[w]
        run.step, run.status = int(self.steps[w]), self.status(w)
        return run.result(math.nan)

    def outcomes(self, w: int, result: Result) -> dict:
        """The field study's outcome measures of world ``w``'s episode (sim/outcomes.py), whose
        result is ``result`` (:meth:`result`): an episode ended before ``sim.t_final`` fails as
        a diverged run does; empty for a plant without a payload."""
        if not self.has_payload:
            return {}
        return outcomes(result) if self.steps[w] >= self.n_steps else failed()
