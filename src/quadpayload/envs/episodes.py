"""Episodes of W worlds of one scenario: actions in, observations, rewards and ends out. The
single environment is W = 1, the vector environment W = num_envs: one code path, so the two
agree bit for bit on the same seeds and actions."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from quadpayload.config.scenario import ScenarioError, load_scenario, parse_overrides
from quadpayload.envs.actions import (
    ACTION_WIDTH,
    DEFAULT_RESIDUAL_SCALE,
    ActionMap,
    apply,
    check_residual_plant,
    checked,
    residual_controller,
)
from quadpayload.envs.observations import OBS_WIDTH, observe
from quadpayload.envs.rewards import (
    WHY,
    RewardWeights,
    Terminations,
    configured,
    separation_limit,
    weight_vector,
)
from quadpayload.envs.step import DIVERGED, after_step
from quadpayload.envs.worlds import Worlds

DEFAULT_SCENARIO = "field-nsmc"
DEFAULT_ACTION = "residual:nsmc"
DEFAULT_CONTROL_RATE = 100.0
# the termination codes (rewards.WHY, step.DIVERGED) as their reasons; a divergence's is the
# run's status message
WHY_TEXT = np.array(WHY + ("diverged",), dtype=object)


def environment_scenario(scenario, overrides, action: str, control_rate: float | None):
    """The validated scenario of an environment: ``scenario`` (a shipped id, a YAML path or a
    mapping) with the residual's controller, then ``overrides`` (a mapping of dotted keys or
    ``key=value`` strings, as ``--set``), loaded by the config loader of ``quadpayload run``
    (ScenarioError on a bad key). Control is sampled at ``control_rate`` [Hz]; None keeps a
    sampled scenario's own rate and samples a continuous one at 100 Hz."""
    if overrides is None:
        given = {}
    elif isinstance(overrides, Mapping):
        given = dict(overrides)
    elif isinstance(overrides, Sequence) and not isinstance(overrides, str):
        given = parse_overrides(list(overrides))
    else:
        raise ScenarioError("overrides: a mapping of dotted keys to values or a list of "
                            "'key=value' strings")
    controller = residual_controller(action)
    base = {}
    if control_rate is not None:
        base = {"sim.control": "sampled", "sim.control_rate": float(control_rate)}
    if controller is not None:
        if given.get("controller.kind", controller) != controller:
            raise ValueError(f"action: residual:{controller} runs controller {controller}, the "
                             f"overrides select controller.kind {given['controller.kind']}")
        base["controller.kind"] = controller
    try:
        s = load_scenario(scenario, {**base, **given})
    except ScenarioError:
        if controller is None:
            raise
        plain = load_scenario(scenario, {**{k: v for k, v in base.items()
                                             if k != "controller.kind"}, **given})
        check_residual_plant(plain, controller)
        raise
    if s.sim.control == "continuous":
        if control_rate is not None or "sim.control" in given:
            raise ValueError("sim.control: an environment steps sampled control (sim.control = "
                             "sampled), one step per control period")
        s = load_scenario(scenario, {**base, "sim.control": "sampled",
                                     "sim.control_rate": DEFAULT_CONTROL_RATE, **given})
    if s.sim.control_delay > 0:   # the policy's action is applied at once (engine.evaluate_sample)
        raise ValueError(f"sim.control_delay: an environment applies each action in its own "
                         f"control period; allowed: 0, got {s.sim.control_delay:g} s")
    return s


class Episodes:
    """W worlds stepped together, each with its own episode."""

    def __init__(self, scenario=DEFAULT_SCENARIO, overrides=None, *, action=DEFAULT_ACTION,
                 control_rate=None, residual_scale=DEFAULT_RESIDUAL_SCALE,
                 reward=None, termination=None, n_worlds=1, threads=1):
        self.scenario = environment_scenario(scenario, overrides, action, control_rate)
        self.action_key = action
        self.actions = ActionMap.of(action, self.scenario, residual_scale)
        self.weights = configured(RewardWeights, reward, "reward")
        self.terminations = configured(Terminations, termination, "termination")
        self.d_safe = separation_limit(self.terminations, self.scenario)
        self.weight_vector = weight_vector(self.weights)
        self.half_ranges = self.actions.half_ranges
        self.worlds = Worlds(self.scenario, n_worlds, threads)
        self.n = self.worlds.n
        W = self.worlds.n_worlds
        self.command = np.zeros((W, self.n, ACTION_WIDTH))    # the controller's own, normalised
        self.a_before = np.zeros((W, self.n, ACTION_WIDTH))
        self.a_clipped = np.zeros((W, self.n, ACTION_WIDTH))
        self.obs = np.zeros((W, self.n, OBS_WIDTH), dtype=np.float32)

    @property
    def n_worlds(self) -> int:
        return self.worlds.n_worlds

    def reset(self, w: int, seed: int) -> None:
        """World ``w``'s new episode under ``seed``: its observation in ``obs[w]``."""
        self.worlds.reset(w, seed)
        self.a_before[w] = 0.0
        self._observe(np.array([w]))

    def _observe(self, ws: np.ndarray) -> None:
        """The observations of the worlds ``ws`` just sampled: what their sensors measured,
        with their controllers' new commands."""
        wd = self.worlds
        observe(ws, wd.measured_rows(), wd.ref, wd.u_held, self.half_ranges, True, self.n,
                wd.has_payload, self.command, self.obs)

    def step(self, actions: np.ndarray, active: np.ndarray):
        """Apply ``actions`` (W, N, 4) to the active worlds and advance them one control period.
        Returns (reward, terminated, truncated, why) (W,) each; the observations are in
        ``obs``."""
        wd = self.worlds
        W = self.n_worlds
        a = checked(actions, (W, self.n, ACTION_WIDTH), self.action_key)
        ws = np.flatnonzero(active)
        m = self.actions
        apply(ws, a, m.code, self.half_ranges, m.residual_scale, m.f_max, m.quad,
              self.a_clipped, wd.u_held)
        wd.step(active)
        reward = np.zeros(W)
        code = np.zeros(W, dtype=np.int64)
        truncated = np.zeros(W, dtype=bool)
        t = self.terminations
        after_step(ws, wd.y, wd.measured_rows(), wd.ref, wd.u_held, self.half_ranges, self.n,
                   wd.has_payload, self.weight_vector, t.ground_tolerance_m,
                   t.payload_error_bound_m, self.d_safe, self.a_clipped, self.a_before,
                   wd.codes, wd.steps, wd.n_steps, reward, code, truncated, self.command,
                   self.obs)
        why = WHY_TEXT[code]
        for w in np.flatnonzero(code == DIVERGED):
            why[w] = wd.status(w).message(wd.has_payload)
        return reward, code != 0, truncated, why

    def end_info(self, w: int, why: str) -> dict:
        """What ``info`` carries at the end of world ``w``'s episode: the field study's outcome
        measures (sim/outcomes.py), the run's status and the termination's reason."""
        result = self.worlds.result(w)
        return {"outcomes": self.worlds.outcomes(w, result), "status": result.message,
                "termination": why, "t_end_s": float(self.worlds.steps[w]
                                                     * self.scenario.sim.dt)}

    def time(self, w: int) -> float:
        return float(self.worlds.steps[w] * self.scenario.sim.dt)
