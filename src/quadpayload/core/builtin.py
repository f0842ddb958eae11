"""Imports the package's own stage parts and leader trajectories, which register themselves
(stages.register, trajectories.base.register), then the installed part plugins
(core/plugins.py)."""

from importlib import import_module

from quadpayload.core import (
    environment,  # noqa: F401
    reference,  # noqa: F401
    sensors,  # noqa: F401
)
from quadpayload.core.actuators import ideal, rotors  # noqa: F401

# isort: off
# the plants before the controllers (some import a plant), in the order the keys list them
from quadpayload.core.plants import paper, cable, rigid  # noqa: F401
# isort: on
from quadpayload.core.controllers import (  # noqa: F401
    geometric,
    nsmc,
    passive,
    pid,
    rigid_geometric,
    smc_known,
    smc_unknown,
)
from quadpayload.core.plugins import load_plugins

# the leader's trajectories, in the order the keys and the messages list them (the default first)
TRAJECTORIES = ("ramp", "hover", "circle", "waypoints", "lemniscate")
for _name in TRAJECTORIES:
    import_module(f"quadpayload.core.trajectories.{_name}")

load_plugins()
