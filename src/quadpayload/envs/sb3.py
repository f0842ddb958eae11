"""The vector environment behind Stable-Baselines3's ``VecEnv`` interface, duck-typed (SB3 is
not a dependency): ``reset`` returns the observations only, ``step_async``/``step_wait``
return (obs, rewards, dones, infos) with one info dict per world, an ended world's last
observation in ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]``, and the
world reset at once (SB3's autoreset), the returned observation its next episode's first."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from quadpayload.envs.vector import TransportVectorEnv


class TransportSB3VecEnv:
    """``num_envs`` worlds (the keys of :class:`~quadpayload.envs.vector.TransportVectorEnv`)
    as an SB3 ``VecEnv``: pass it where SB3 takes one (``PPO("MlpPolicy", venv)``)."""

    def __init__(self, num_envs: int = 1, scenario="field-nsmc", overrides=None, **keys):
        self.venv = TransportVectorEnv(num_envs, scenario, overrides, **keys)
        self.num_envs = self.venv.num_envs
        self.observation_space = self.venv.single_observation_space
        self.action_space = self.venv.single_action_space
        self.render_mode = None
        self._actions: np.ndarray | None = None
        self._seeds: list[int | None] = [None] * self.num_envs
        self._options: list[dict] = [{} for _ in range(self.num_envs)]

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seeds for the next ``reset`` (world w gets seed + w), as SB3's ``VecEnv.seed``."""
        self._seeds = [None if seed is None else int(seed) + w for w in range(self.num_envs)]
        return self._seeds

    def set_options(self, options=None) -> None:
        self._options = [dict(options or {}) for _ in range(self.num_envs)]

    def reset(self) -> np.ndarray:
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        obs, _ = self.venv.reset(seed=seeds)
        self._seeds = [None] * self.num_envs
        self.venv._autoreset[:] = False
        return obs

    def step_async(self, actions) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait without step_async")
        v = self.venv
        obs, reward, term, trunc, ends = v.step_worlds(self._actions)
        self._actions = None
        done = term | trunc
        infos = [{} for _ in range(self.num_envs)]
        for w, info in ends.items():
            infos[w] = {**info, "terminal_observation": obs[w].copy(),
                        "TimeLimit.truncated": bool(trunc[w] and not term[w])}
            v._reset_world(w, None)
            obs[w] = v.episodes.obs[w]
        v._autoreset[:] = False   # SB3 resets ended worlds itself, above
        return obs, reward.astype(np.float32), done, infos

    def step(self, actions):
        self.step_async(actions)
        return self.step_wait()

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices=None) -> list:
        return [getattr(self.venv, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list:
        method = getattr(self.venv, method_name)
        return [method(*args, **kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def get_images(self) -> list:
        return [None for _ in range(self.num_envs)]

    def render(self, mode=None):
        return None

    @property
    def unwrapped(self):
        return self
