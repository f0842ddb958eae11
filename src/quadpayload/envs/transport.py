"""``quadpayload/Transport-v0``: one world of a scenario as a ``gymnasium.Env``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from quadpayload.envs.actions import ACTION_WIDTH, checked
from quadpayload.envs.episodes import DEFAULT_ACTION, DEFAULT_SCENARIO, Episodes
from quadpayload.envs.observations import OBS_WIDTH

SEED_LIMIT = 2**31


def observation_space(n: int) -> spaces.Box:
    return spaces.Box(-np.inf, np.inf, (n, OBS_WIDTH), dtype=np.float32)


def action_space(n: int) -> spaces.Box:
    return spaces.Box(-1.0, 1.0, (n, ACTION_WIDTH), dtype=np.float32)


def next_seed(rng: np.random.Generator) -> int:
    """The seed of a reset without one: the next draw of the environment's generator."""
    return int(rng.integers(SEED_LIMIT))


class TransportEnv(gym.Env):
    """A team of quadrotors carrying a cable-suspended payload (docs/learning.md).

    ``scenario``: a shipped id, a YAML path or a mapping; ``overrides``: dotted keys (a mapping
    or ``key=value`` strings, as ``--set``); ``action``: ``rotor_forces``, ``thrust_torques`` or
    ``residual:<controller>``; ``control_rate`` [Hz]: the sampled control's rate, one step per
    period; ``reward``, ``termination``: mappings of the weights and limits to change.
    Observations (N, 25) and actions (N, 4) per quad. The first ``reset()`` without a seed uses
    the scenario's ``sim.seed`` (the episode is then ``quadpayload run`` of the scenario); a
    later one draws its seed from the environment's generator.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario=DEFAULT_SCENARIO, overrides=None, *, action=DEFAULT_ACTION,
                 control_rate=None, residual_scale=0.1, reward=None, termination=None,
                 render_mode=None):
        self.episodes = Episodes(scenario, overrides, action=action, control_rate=control_rate,
                                 residual_scale=residual_scale, reward=reward,
                                 termination=termination, n_worlds=1)
        self.scenario = self.episodes.scenario
        self.n = self.episodes.n
        self.observation_space = observation_space(self.n)
        self.action_space = action_space(self.n)
        self.render_mode = render_mode
        self._seeded = False
        self._ended = True

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            world_seed = int(seed)
        elif not self._seeded:
            world_seed = int(self.scenario.sim.seed)
        else:
            world_seed = next_seed(self.np_random)
        self._seeded = True
        self.episodes.reset(0, world_seed)
        self._ended = False
        return self.episodes.obs[0].copy(), {"seed": world_seed}

    def step(self, action):
        if self._ended:
            raise RuntimeError("step after the episode ended: call reset()")
        ep = self.episodes
        a = checked(action, (self.n, ACTION_WIDTH), ep.action_key)
        reward, terminated, truncated, why = ep.step(a[None], np.ones(1, bool))
        info = {"t": ep.time(0)}
        if terminated[0] or truncated[0]:
            self._ended = True
            info.update(ep.end_info(0, why[0]))
        return (ep.obs[0].copy(), float(reward[0]), bool(terminated[0]), bool(truncated[0]),
                info)

    def close(self):
        self.episodes.worlds.close()
