"""The leader's trajectory (``leader:`` in a scenario): the section of whichever trajectory its
``kind`` names (a mapping without it is the ramp). Each trajectory module declares its own
section, a subclass of :class:`LeaderSection`, and registers it with its compiled function
(``core.trajectories.base.register``); this module holds only the registry and the selection,
so that imports run one way, config -> core.
"""

from __future__ import annotations

from importlib import import_module
from typing import Annotated

from pydantic import BeforeValidator, SerializeAsAny

from quadpayload.config.fields import Angle, Number, Section, quantity

DEFAULT_LEADER = "ramp"
# the package's own trajectories register on the first look-up (as a plug-in would)
_BUILTIN_TRAJECTORIES = "quadpayload.core.builtin"
_LEADER_SECTIONS: dict[str, type[LeaderSection]] = {}


class LeaderSection(Section):
    """Base of every trajectory's section: ``kind`` names the registered trajectory."""

    kind: str


class YawAtRate(LeaderSection):
    """A trajectory whose yaw turns at a constant rate: psi_d = yaw + yaw_rate t."""

    yaw: Angle = quantity(0.5, "rad", "desired yaw psi_d at t = 0")
    yaw_rate: Number = quantity(0.0, "rad/s", "desired yaw rate")


def register_leader_section(kind: str, section: type[LeaderSection]) -> None:
    """Make ``leader.kind: <kind>`` validate with ``section`` (called when a trajectory is
    registered); a later registration of the same kind replaces the earlier one."""
    if not (isinstance(section, type) and issubclass(section, LeaderSection)):
        raise TypeError(f"trajectory {kind!r}: its section must subclass LeaderSection")
    _LEADER_SECTIONS[kind] = section


def unregister_leader_section(kind: str) -> None:
    """Forget ``leader.kind: <kind>`` (a trajectory registered for a while, e.g. by a test)."""
    _LEADER_SECTIONS.pop(kind, None)


def leader_sections() -> dict[str, type[LeaderSection]]:
    """Registered trajectory kinds and their sections, the package's own first."""
    import_module(_BUILTIN_TRAJECTORIES)
    return dict(_LEADER_SECTIONS)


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
