"""The hovering leader: a fixed position, the yaw at a constant rate."""

from __future__ import annotations

from collections import namedtuple
from typing import Literal

import numpy as np

from quadpayload.config.fields import Vec3, quantity
from quadpayload.config.leader import YawAtRate
from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel
from quadpayload.core.trajectories.base import Trajectory, register, yaw_at_rate


class HoverLeader(YawAtRate):
    kind: Literal["hover"] = "hover"
    position: Vec3 = quantity((0.0, 0.0, 8.0), "m", "where the leader hovers")


# position (3,) [m]; yaw [rad], yaw_rate [rad/s]
HoverParams = namedtuple("HoverParams", ["position", "yaw", "yaw_rate"])


@kernel(forceinline=True)
def _hover(p, t, out):
    yaw_at_rate(p.yaw, p.yaw_rate, t, out)
    for a in range(3):
        out[L.R_POS + a] = p.position[a]


class Hover(Trajectory):
    kind = "hover"
    label = "hover at a fixed position"
    section = HoverLeader
    params_type = HoverParams

    def params(self, section):
        return HoverParams(position=np.array(section.position, dtype=float),
                           yaw=float(section.yaw), yaw_rate=float(section.yaw_rate))

    def kernel(self):
        return _hover


HOVER = register(Hover())
