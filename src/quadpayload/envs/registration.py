"""``quadpayload/Transport-v0`` in Gymnasium's registry, with its vector entry point."""

from __future__ import annotations

ENV_ID = "quadpayload/Transport-v0"


def register_envs() -> None:
    """Register the environment once (a second call keeps the first registration)."""
    # the registry's own module: complete even while ``import gymnasium`` is under way
    from gymnasium.envs.registration import register, registry

    if ENV_ID in registry:
        return
    register(id=ENV_ID, entry_point="quadpayload.envs.transport:TransportEnv",
             vector_entry_point="quadpayload.envs.vector:TransportVectorEnv")
