"""The environment as a PettingZoo ``ParallelEnv``: one agent per quad (``quad_1`` ...
``quad_N``), each with its own row of the observation and action, the team's reward;
``state()`` is the payload's state and every quad's (a centralised critic's input)."""

from __future__ import annotations

import functools

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from quadpayload.core import layout as L
from quadpayload.envs.actions import ACTION_WIDTH
from quadpayload.envs.observations import OBS_WIDTH
from quadpayload.envs.transport import TransportEnv


class TransportParallelEnv(ParallelEnv):
    """:class:`~quadpayload.envs.transport.TransportEnv`'s world with an agent per quad (the
    same keys). Agents leave together when the episode ends."""

    metadata = {"name": "quadpayload_transport_v0", "render_modes": []}

    def __init__(self, scenario="field-nsmc", overrides=None, **keys):
        self.env = TransportEnv(scenario, overrides, **keys)
        self.n = self.env.n
        self.possible_agents = [f"quad_{i + 1}" for i in range(self.n)]
        self.agents: list[str] = []
        self.render_mode = None
        n_plant = self.env.episodes.worlds.n_plant
        self.state_space = spaces.Box(-np.inf, np.inf, (self._state_width(n_plant),),
                                      dtype=np.float32)

    def _state_width(self, n_plant: int) -> int:
        return L.NPAY + L.NX * self.n if self.env.episodes.worlds.has_payload else L.NX * self.n

    @functools.cache  # noqa: B019 (one space per agent, as PettingZoo asks)
    def observation_space(self, agent):
        return spaces.Box(-np.inf, np.inf, (OBS_WIDTH,), dtype=np.float32)

    @functools.cache  # noqa: B019
    def action_space(self, agent):
        return spaces.Box(-1.0, 1.0, (ACTION_WIDTH,), dtype=np.float32)

    def _split(self, obs):
        return {a: obs[i] for i, a in enumerate(self.agents)}

    def reset(self, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        return self._split(obs), {a: dict(info) for a in self.agents}

    def step(self, actions):
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: one per agent ({', '.join(self.agents)}); missing "
                             f"{', '.join(missing)}")
        joint = np.stack([np.asarray(actions[a], dtype=np.float64) for a in self.agents])
        obs, reward, terminated, truncated, info = self.env.step(joint)
        agents = self.agents
        out = ({a: obs[i] for i, a in enumerate(agents)}, dict.fromkeys(agents, reward),
               dict.fromkeys(agents, terminated), dict.fromkeys(agents, truncated),
               {a: dict(info) for a in agents})
        if terminated or truncated:
            self.agents = []
        return out

    def state(self) -> np.ndarray:
        """The payload's true state [x, y, z, xdot, ydot, zdot] (with a payload), then every
        quad's 12 states, as float32."""
        wd = self.env.episodes.worlds
        plant = wd.true_plant()[0]
        quads = plant[:L.NX * self.n]
        if wd.has_payload:
            return np.concatenate([plant[L.NX * self.n: L.NX * self.n + L.NPAY],
                                   quads]).astype(np.float32)
        return quads.astype(np.float32)

    def close(self):
        self.env.close()
