"""The paper's leader (section 4): a straight line at constant velocity."""

from __future__ import annotations

from collections import namedtuple
from typing import Literal

import numpy as np

from quadpayload.config.fields import Vec3, quantity
from quadpayload.config.leader import YawAtRate
from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel
from quadpayload.core.trajectories.base import Trajectory, register, yaw_at_rate


class RampLeader(YawAtRate):
    """The paper's leader: x = x0 + vx t, y = y0 + vy t, z = z0 + vz t."""

    kind: Literal["ramp"] = "ramp"
    start: Vec3 = quantity((0.0, 0.0, 8.0), "m", "leader position at t = 0 (x0, y0, z0)")
    velocity: Vec3 = quantity((1.0, 1.0, 0.0), "m/s", "leader velocity (vx, vy, vz)")


# start (3,) [m]; velocity (3,) [m/s]; yaw [rad], yaw_rate [rad/s]
RampParams = namedtuple("RampParams", ["start", "velocity", "yaw", "yaw_rate"])


@kernel(forceinline=True)
def _ramp(p, t, out):
    yaw_at_rate(p.yaw, p.yaw_rate, t, out)
    for a in range(3):
        out[L.R_POS + a] = p.start[a] + p.velocity[a] * t
        out[L.R_VEL + a] = p.velocity[a]


class Ramp(Trajectory):
    kind = "ramp"
    label = "straight line at constant velocity (the paper's section 4)"
    section = RampLeader
    params_type = RampParams

    def params(self, section):
        return RampParams(start=np.array(section.start, dtype=float),
                          velocity=np.array(section.velocity, dtype=float),
                          yaw=float(section.yaw), yaw_rate=float(section.yaw_rate))

    def kernel(self):
        return _ramp


RAMP = register(Ramp())
