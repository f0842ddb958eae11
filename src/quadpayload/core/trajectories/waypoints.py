"""Waypoints joined by minimum-jerk segments, at rest at each one, held outside their span."""

from __future__ import annotations

from collections import namedtuple
from typing import Literal

import numpy as np
from pydantic import Field, field_validator

from quadpayload.config.fields import Angle, NonNegFloat, Section, Vec3, quantity
from quadpayload.config.leader import LeaderSection
from quadpayload.core import layout as L
from quadpayload.core.formation import _min_jerk
from quadpayload.core.numerics import kernel
from quadpayload.core.trajectories.base import Trajectory, clear, register


class Waypoint(Section):
    t: NonNegFloat = quantity(unit="s", description="arrival time")
    position: Vec3 = quantity(unit="m", description="position at the waypoint")
    yaw: Angle = quantity(0.5, "rad", "yaw at the waypoint")


class WaypointsLeader(LeaderSection):
    """Minimum-jerk segments between waypoints (rest at each one), held after the last."""

    kind: Literal["waypoints"] = "waypoints"
    points: list[Waypoint] = Field(min_length=1, description="the waypoints (at least one), "
                                                             "in increasing time")

    @field_validator("points")
    @classmethod
    def _increasing(cls, points):
        times = [p.t for p in points]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise ValueError(f"waypoint times must increase strictly, got {times}")
        return points


# times (K,) [s], increasing; states (K, 4): x, y, z [m] and yaw [rad] at each waypoint
WaypointsParams = namedtuple("WaypointsParams", ["times", "states"])


@kernel(forceinline=True)
def _waypoints(p, t, out):
    clear(out)
    times, states = p.times, p.states
    count = times.shape[0]
    if t <= times[0] or count == 1:
        for a in range(3):
            out[L.R_POS + a] = states[0, a]
        out[L.R_PSI] = states[0, 3]
        return
    if t >= times[count - 1]:
        for a in range(3):
            out[L.R_POS + a] = states[count - 1, a]
        out[L.R_PSI] = states[count - 1, 3]
        return
    k = 0
    while times[k + 1] < t:
        k += 1
    duration = times[k + 1] - times[k]
    s, ds, dds = _min_jerk((t - times[k]) / duration)
    ds /= duration
    dds /= duration * duration
    for a in range(4):  # x, y, z, yaw
        delta = states[k + 1, a] - states[k, a]
        if a < 3:
            out[L.R_POS + a] = states[k, a] + delta * s
            out[L.R_VEL + a] = delta * ds
            out[L.R_ACC + a] = delta * dds
        else:
            out[L.R_PSI] = states[k, 3] + delta * s
            out[L.R_PSID] = delta * ds
            out[L.R_PSIDD] = delta * dds


class Waypoints(Trajectory):
    kind = "waypoints"
    label = "minimum-jerk segments through waypoints"
    section = WaypointsLeader
    params_type = WaypointsParams

    def params(self, section):
        return WaypointsParams(
            times=np.array([w.t for w in section.points], dtype=float),
            states=np.array([(*w.position, w.yaw) for w in section.points], dtype=float))

    def kernel(self):
        return _waypoints


WAYPOINTS = register(Waypoints())
