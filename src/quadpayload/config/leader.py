"""The leader's trajectory (``leader:`` in a scenario): the section of whichever trajectory its
``kind`` names (a mapping without it is the ramp). Each trajectory module declares its own
section, a subclass of :class:`LeaderSection`, and registers it with its compiled function
(``core.trajectories.base.register``) in the one registry of parts (``config.registry``); this
module holds the base section and the selection, so that imports run one way, config -> core.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BeforeValidator, SerializeAsAny

from quadpayload.config import registry
from quadpayload.config.fields import Angle, Number, Section, quantity

DEFAULT_LEADER = "ramp"


class LeaderSection(Section):
    """Base of every trajectory's section: ``kind`` names the registered trajectory."""

    kind: str


class YawAtRate(LeaderSection):
    """A trajectory whose yaw turns at a constant rate: psi_d = yaw + yaw_rate t."""

    yaw: Angle = quantity(0.5, "rad", "desired yaw psi_d at t = 0")
    yaw_rate: Number = quantity(0.0, "rad/s", "desired yaw rate")


def leader_sections() -> dict[str, type[LeaderSection]]:
    """Registered trajectory kinds and their sections, the package's own first."""
    return {kind: t.section for kind, t in registry.trajectories().items()}


def _leader_section(value):
    if isinstance(value, LeaderSection):
        return value
    if not isinstance(value, dict):
        raise ValueError("must be a mapping with a 'kind'")
    sections = leader_sections()
    # a leader mapping without ``kind`` is the default ramp leader, so that e.g.
    # ``--set leader.velocity=[1, 0, 0]`` works on a scenario that names no leader
    kind = value.get("kind", DEFAULT_LEADER)
    if not isinstance(kind, str) or kind not in sections:
        raise ValueError(f"leader.kind: must be one of "
                         f"{', '.join(repr(k) for k in sections)} (got {kind!r})")
    return sections[kind].model_validate({**value, "kind": kind})


def default_leader() -> LeaderSection:
    """The leader of a scenario that names none: the paper's ramp."""
    return _leader_section({"kind": DEFAULT_LEADER})


Leader = Annotated[SerializeAsAny[LeaderSection], BeforeValidator(_leader_section)]
