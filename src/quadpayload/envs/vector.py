"""The vector environment of ``quadpayload/Transport-v0`` (``gymnasium.make_vec``): its worlds
stepped by the compiled integrator on threads, no Python environment per world, autoreset
``NEXT_STEP``."""

from __future__ import annotations

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from quadpayload.envs.episodes import DEFAULT_ACTION, DEFAULT_SCENARIO, Episodes
from quadpayload.envs.transport import action_space, next_seed, observation_space


class TransportVectorEnv(VectorEnv):
    """``num_envs`` worlds of one scenario (the keys of :class:`TransportEnv`), stepped on
    ``threads`` threads. World w equals a :class:`TransportEnv` reset with world w's seed and
    given world w's actions, bit for bit: ``reset(seed=s)`` seeds world w with s + w, a list
    seeds each world; without a seed, the first reset seeds world w with ``sim.seed`` + w and
    each later episode of a world draws its seed from that world's generator, as the single
    environment does. A world whose episode ended is reset at the next ``step`` (its action is
    then ignored, its reward 0)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs=1, scenario=DEFAULT_SCENARIO, overrides=None, *,
                 action=DEFAULT_ACTION, control_rate=None, residual_scale=0.1, reward=None,
                 termination=None, threads=None, render_mode=None):
        from quadpayload.sim.batch import default_threads

        self.num_envs = int(num_envs)
        self.episodes = Episodes(scenario, overrides, action=action, control_rate=control_rate,
                                 residual_scale=residual_scale, reward=reward,
                                 termination=termination, n_worlds=self.num_envs,
                                 threads=default_threads() if threads is None else threads)
        self.scenario = self.episodes.scenario
        n = self.episodes.n
        self.single_observation_space = observation_space(n)
        self.single_action_space = action_space(n)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = render_mode
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def _seeds(self, seed) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, (int, np.integer)):
            return [int(seed) + w for w in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed: one per world ({self.num_envs}), got {len(seeds)}")
        return seeds

    def _reset_world(self, w: int, seed) -> int:
        """Reset world w as TransportEnv.reset(seed=seed) would; the seed its episode used."""
        if seed is not None:
            self._rngs[w], _ = seeding.np_random(int(seed))
            world_seed = int(seed)
        elif self._rngs[w] is None:
            self._rngs[w], _ = seeding.np_random(None)
            world_seed = int(self.scenario.sim.seed) + w
        else:
            world_seed = next_seed(self._rngs[w])
        self.episodes.reset(w, world_seed)
        return world_seed

    def reset(self, *, seed=None, options=None):
        seeds = [self._reset_world(w, s) for w, s in enumerate(self._seeds(seed))]
        self._autoreset[:] = False
        return self.episodes.obs.copy(), {"seed": np.array(seeds)}

    def step(self, actions):
        obs, reward, terminated, truncated, ends = self.step_worlds(actions)
        infos: dict = {}
        for w, info in ends.items():
            infos = self._add_info(infos, info, w)
        return obs, reward, terminated, truncated, infos

    def step_worlds(self, actions):
        """(obs, reward, terminated, truncated, ends) of one step: ``ends`` maps each world
        whose episode ended at this step to its end-of-episode info."""
        ep = self.episodes
        restart = self._autoreset.copy()
        for w in np.flatnonzero(restart):
            self._reset_world(w, None)
        active = ~restart
        reward, terminated, truncated, why = ep.step(actions, active)
        ends = {int(w): ep.end_info(w, why[w])
                for w in np.flatnonzero(active & (terminated | truncated))}
        self._autoreset = terminated | truncated
        return (ep.obs.copy(), reward.astype(np.float64), terminated.copy(), truncated.copy(),
                ends)

    def close_extras(self, **kwargs):
        self.episodes.worlds.close()
