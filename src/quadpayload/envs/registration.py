"""``quadpayload/Transport-v0`` in Gymnasium's registry, with its vector entry point."""

from __future__ import annotations

ENV_ID = "quadpayload/Transport-v0"


def register_envs() -> None:
    """Register the environment once (a second call keeps the first registration)."""
    import gymnasium

    if ENV_ID in gymnasium.registry:
        return
    gymnasium.register(id=ENV_ID, entry_point="quadpayload.envs.transport:TransportEnv",
                       vector_entry_point="quadpayload.envs.vector:TransportVectorEnv")
