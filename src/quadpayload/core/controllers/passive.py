"""``controller.kind: none``: every input zero (open loop; the plants' invariants are tested
with it)."""

from __future__ import annotations

from collections import namedtuple
from typing import Literal

from quadpayload.config.parts import ControllerSection
from quadpayload.core.numerics import kernel
from quadpayload.core.stages import Controller, register

NoControlParams = namedtuple("NoControlParams", [])


class NoControlConfig(ControllerSection):
    kind: Literal["none"] = "none"


@kernel(forceinline=True)
def _control(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
    for i in range(u.shape[0]):
        for k in range(4):
            u[i, k] = 0.0


@kernel(forceinline=True)
def _diagnostics(p, t, meas, trig, ref, z, work, plant, plant_work, u, out):
    pass


class NoControl(Controller):
    kind = "none"
    reads_plant = False
    label = "no controller"
    section = NoControlConfig
    params_type = NoControlParams

    def params(self, scenario, context):
        return NoControlParams()

    def control_kernel(self, plant):
        return _control

    def diagnostics_kernel(self, plant):
        return _diagnostics


NONE = register(NoControl())
