"""Imports the package's own stage parts, which register themselves (stages.register)."""

from . import actuators, environment, reference, sensors  # noqa: F401
from .controllers import nsmc, passive, smc_known, smc_unknown  # noqa: F401
from .plants import cable, paper  # noqa: F401
