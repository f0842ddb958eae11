"""A figure eight: the lemniscate of Gerono, stretched along y, at constant angular rate."""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Literal

from quadpayload.config.fields import Angle, Number, PositiveFloat, quantity
from quadpayload.config.leader import YawAtRate
from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel
from quadpayload.core.trajectories.base import Trajectory, register, yaw_at_rate


class LemniscateLeader(YawAtRate):
    """x = cx + a cos(theta), y = cy + b sin(2 theta), z = altitude, theta = w t + phase: a
    figure eight through the centre, with lobes at x = cx +- a. With b = a / 2 it is the
    lemniscate of Gerono, x^4 = a^2 (x^2 - y^2) about the centre."""

    kind: Literal["lemniscate"] = "lemniscate"
    center: tuple[Number, Number] = quantity((0.0, 0.0), "m", "centre of the figure eight "
                                                              "(x, y), where it crosses itself")
    altitude: Number = quantity(8.0, "m", "height of the figure eight")
    half_width: PositiveFloat = quantity(5.0, "m", "a: half its extent along x (the lobes' tips)")
    half_height: PositiveFloat = quantity(2.5, "m", "b: half its extent along y (a / 2: Gerono's "
                                                    "lemniscate)")
    angular_rate: Number = quantity(0.2, "rad/s", "w: the rate of theta, one figure eight per "
                                                  "2 pi / w")
    phase: Angle = quantity(0.0, "rad", "theta at t = 0 (0: the tip of the lobe at x > cx)")


# cx, cy [m]; z: altitude [m]; a, b: half-width, half-height [m]; w [rad/s]; phase [rad];
# yaw [rad], yaw_rate [rad/s]
LemniscateParams = namedtuple("LemniscateParams", ["cx", "cy", "z", "a", "b", "w", "phase",
                                                   "yaw", "yaw_rate"])


@kernel(forceinline=True)
def _lemniscate(p, t, out):
    # theta = w t + phase; x = cx + a cos(theta), y = cy + b sin(2 theta), differentiated twice
    yaw_at_rate(p.yaw, p.yaw_rate, t, out)
    a, b, w = p.a, p.b, p.w
    theta = w * t + p.phase
    c, s = math.cos(theta), math.sin(theta)
    c2, s2 = math.cos(2.0 * theta), math.sin(2.0 * theta)
    out[L.R_POS + 0] = p.cx + a * c
    out[L.R_POS + 1] = p.cy + b * s2
    out[L.R_POS + 2] = p.z
    out[L.R_VEL + 0] = -a * w * s
    out[L.R_VEL + 1] = 2.0 * b * w * c2
    out[L.R_ACC + 0] = -a * w * w * c
    out[L.R_ACC + 1] = -4.0 * b * w * w * s2


class Lemniscate(Trajectory):
    kind = "lemniscate"
    label = "figure eight (lemniscate of Gerono)"
    section = LemniscateLeader
    params_type = LemniscateParams

    def params(self, section):
        return LemniscateParams(cx=float(section.center[0]), cy=float(section.center[1]),
                                z=float(section.altitude), a=float(section.half_width),
                                b=float(section.half_height), w=float(section.angular_rate),
                                phase=float(section.phase), yaw=float(section.yaw),
                                yaw_rate=float(section.yaw_rate))

    def kernel(self):
        return _lemniscate


LEMNISCATE = register(Lemniscate())
