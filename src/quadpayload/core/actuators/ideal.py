"""``actuators.model: ideal``: the commanded inputs passed through (unbounded, instantaneous
thrust and torques; the paper's setting)."""

from __future__ import annotations

from collections import namedtuple

from quadpayload.core.stages import Actuators, register

IdealActuatorsParams = namedtuple("IdealActuatorsParams", [])


class IdealActuators(Actuators):
    """The commanded inputs act on the plant unchanged."""

    kind = "ideal"
    label = "commanded inputs applied unchanged"
    params_type = IdealActuatorsParams
    passthrough = True

    def params(self, scenario, context):
        return IdealActuatorsParams()


IDEAL = register(IdealActuators())
