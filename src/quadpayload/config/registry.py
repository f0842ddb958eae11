"""The one registry of parts, read by the engine and by the configuration alike: stage -> kind
-> part, and parameter-bundle type -> part; beside them the reference stage's leader
trajectories, kind -> trajectory and bundle type -> trajectory.

``core.stages.register`` checks a part and adds it here; ``core.stages.unregister`` removes it
(``core.trajectories.base.register`` and ``unregister`` for a trajectory). Everything else
derives from it: the kinds a section's ``model`` accepts, the controller sections (each
controller part's ``section``), the ``leader.kind`` sections (each trajectory's ``section``),
the parts a scenario selects. This module
imports nothing of ``core``: the package's own parts are a plug-in of the schema, imported by
name on the first look-up (as an entry point would be), so that imports run one way,
config -> core, and importing the configuration compiles nothing.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

STAGES = ("reference", "sensors", "controller", "actuators", "plant", "environment")
BUILTIN_PARTS = "quadpayload.core.builtin"

_PARTS: dict[str, dict[str, Any]] = {stage: {} for stage in STAGES}
_BY_TYPE: dict[type, Any] = {}
# the reference stage's leader trajectories (``core.trajectories.base.register``): kind ->
# trajectory, and parameter-bundle type -> trajectory; their sections are ``leader.kind``'s
_TRAJECTORIES: dict[str, Any] = {}
_TRAJECTORY_BY_TYPE: dict[type, Any] = {}


def load_builtin() -> None:
    """Import the package's own parts and the installed plugins (they register themselves)."""
    import_module(BUILTIN_PARTS)


def add(part) -> None:
    """Put ``part`` under its stage and kind, replacing a part of the same kind (checked by
    ``core.stages.register``)."""
    old = _PARTS[part.stage].get(part.kind)
    if old is not None:
        _BY_TYPE.pop(old.params_type, None)
    _PARTS[part.stage][part.kind] = part
    _BY_TYPE[part.params_type] = part


def remove(stage: str, kind: str):
    """Take the part ``kind`` of ``stage`` out; returns it (``KeyError`` if none)."""
    part = _PARTS[stage].pop(kind)
    _BY_TYPE.pop(part.params_type, None)
    return part


def owner_of(params_type: type):
    """The registered part whose parameter bundle is ``params_type``, or None."""
    return _BY_TYPE.get(params_type)


def lookup(stage: str, kind: str):
    """The registered part of ``stage`` named ``kind`` (``KeyError`` naming the known ones)."""
    load_builtin()
    if stage not in _PARTS:
        raise KeyError(f"unknown stage {stage!r}; stages: {', '.join(STAGES)}")
    try:
        return _PARTS[stage][kind]
    except KeyError:
        known = ", ".join(sorted(_PARTS[stage]))
        raise KeyError(f"no {stage} part named {kind!r}; registered: {known}") from None


def kinds(stage: str) -> tuple[str, ...]:
    """The kinds registered for ``stage``, in registration order (the package's own first)."""
    load_builtin()
    return tuple(_PARTS[stage])


def parts(stage: str) -> dict[str, Any]:
    """The registered parts of ``stage`` by kind, in registration order."""
    load_builtin()
    return dict(_PARTS[stage])


def registered(stage: str) -> dict[str, Any]:
    """The parts of ``stage`` registered so far, without loading the package's own (for the
    checks that run while they register)."""
    return dict(_PARTS[stage])


def add_trajectory(trajectory) -> None:
    """Put ``trajectory`` under its kind, replacing one of the same kind (checked by
    ``core.trajectories.base.register``)."""
    remove_trajectory(trajectory.kind)
    _TRAJECTORIES[trajectory.kind] = trajectory
    _TRAJECTORY_BY_TYPE[trajectory.params_type] = trajectory


def remove_trajectory(kind: str):
    """Take the trajectory ``kind`` out; returns it (None if none is registered)."""
    old = _TRAJECTORIES.pop(kind, None)
    if old is not None:
        _TRAJECTORY_BY_TYPE.pop(old.params_type, None)
    return old


def trajectories() -> dict[str, Any]:
    """The registered leader trajectories by kind, in registration order (the package's own
    first)."""
    load_builtin()
    return dict(_TRAJECTORIES)


def trajectory_owner(params_type: type):
    """The registered trajectory whose parameter bundle is ``params_type``, or None."""
    return _TRAJECTORY_BY_TYPE.get(params_type)


def selection(scenario) -> dict[str, str]:
    """The kind of every stage that ``scenario`` selects (its keys name them)."""
    return {"reference": scenario.reference.kind,
            "sensors": scenario.sensors.model,
            "controller": scenario.controller.kind,
            "actuators": scenario.actuators.model,
            "plant": scenario.plant.model,
            "environment": scenario.environment.model}


def selected_parts(scenario) -> dict[str, Any]:
    """The registered part of every stage that ``scenario`` selects."""
    return {stage: lookup(stage, kind) for stage, kind in selection(scenario).items()}
