"""A horizontal circle at constant angular rate."""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Literal

from quadpayload.config.fields import Angle, Number, PositiveFloat, quantity
from quadpayload.config.leader import YawAtRate
from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel
from quadpayload.core.trajectories.base import Trajectory, register, yaw_at_rate


class CircleLeader(YawAtRate):
    """x = cx + r cos(w t + phase), y = cy + r sin(w t + phase), z = altitude."""

    kind: Literal["circle"] = "circle"
    center: tuple[Number, Number] = quantity((0.0, 0.0), "m", "centre of the circle (x, y)")
    altitude: Number = quantity(8.0, "m", "height of the circle")
    radius: PositiveFloat = quantity(5.0, "m", "radius of the circle")
    angular_rate: Number = quantity(0.2, "rad/s", "angular rate around the centre")
    phase: Angle = quantity(0.0, "rad", "angle on the circle at t = 0")


# cx, cy [m]; z: altitude [m]; radius [m]; w: angular rate [rad/s]; phase [rad]; yaw [rad],
# yaw_rate [rad/s]
CircleParams = namedtuple("CircleParams", ["cx", "cy", "z", "radius", "w", "phase", "yaw",
                                           "yaw_rate"])


@kernel(forceinline=True)
def _circle(p, t, out):
    yaw_at_rate(p.yaw, p.yaw_rate, t, out)
    r, w = p.radius, p.w
    c = math.cos(w * t + p.phase)
    s = math.sin(w * t + p.phase)
    out[L.R_POS + 0] = p.cx + r * c
    out[L.R_POS + 1] = p.cy + r * s
    out[L.R_POS + 2] = p.z
    out[L.R_VEL + 0] = -r * w * s
    out[L.R_VEL + 1] = r * w * c
    out[L.R_ACC + 0] = -r * w * w * c
    out[L.R_ACC + 1] = -r * w * w * s


class Circle(Trajectory):
    kind = "circle"
    label = "horizontal circle at constant angular rate"
    section = CircleLeader
    params_type = CircleParams

    def params(self, section):
        return CircleParams(cx=float(section.center[0]), cy=float(section.center[1]),
                            z=float(section.altitude), radius=float(section.radius),
                            w=float(section.angular_rate), phase=float(section.phase),
                            yaw=float(section.yaw), yaw_rate=float(section.yaw_rate))

    def kernel(self):
        return _circle


CIRCLE = register(Circle())
