"""Imports the package's own stage parts, which register themselves (stages.register), then
the installed part plugins (core/plugins.py)."""

from quadpayload.core import (
    environment,  # noqa: F401
    reference,  # noqa: F401
    sensors,  # noqa: F401
)
from quadpayload.core.actuators import ideal, rotors  # noqa: F401
from quadpayload.core.controllers import (  # noqa: F401
    geometric,
    nsmc,
    passive,
    pid,
    smc_known,
    smc_unknown,
)
from quadpayload.core.plants import cable, paper  # noqa: F401
from quadpayload.core.plugins import load_plugins

load_plugins()
