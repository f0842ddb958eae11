"""The closed loop as learning environments: Gymnasium (single and vector), PettingZoo and a
Stable-Baselines3 ``VecEnv`` adapter, stepped by the same compiled kernels as runs."""

from quadpayload.envs.registration import ENV_ID, register_envs

register_envs()

__all__ = ["ENV_ID", "register_envs"]
