"""A PD hover controller with the payload's weight fed forward (``controller.kind: pd_hover``)."""

from collections import namedtuple
from typing import Literal

import numpy as np

from quadpayload.config.parts import ControllerSection, quantity
from quadpayload.core import layout as L
from quadpayload.core.stages import Controller, kernel, register


class PDHoverConfig(ControllerSection):
    kind: Literal["pd_hover"] = "pd_hover"
    kp: float = quantity(2.0, "1/s^2", "position gain", gt=0)
    kd: float = quantity(2.5, "1/s", "velocity gain", gt=0)
    bandwidth: float = quantity(4.0, "rad/s", "attitude loop, critically damped", gt=0)


# each field by its name: a key of the section above, or <section>_<key> of the scenario
PDHoverParams = namedtuple("PDHoverParams", "kp kd bandwidth quadrotor_mass quadrotor_gravity "
                           "quadrotor_arm_length quadrotor_ix quadrotor_iy quadrotor_iz "
                           "payload_mass formation_n")


@kernel(forceinline=True)
def _accel(p, r, q, k):   # the desired acceleration along axis k: a_d = p''_d + kp e + kd e'
    return r[L.R_ACC + k] + p.kp * (r[L.R_POS + k] - q[k]) + p.kd * (r[L.R_VEL + k] - q[L.XD + k])


@kernel(forceinline=True)
def _control(p, t, y, trig, ref, z, work, plant, plant_work, u, z_rate):
    g, w = p.quadrotor_gravity, p.bandwidth
    for i in range(u.shape[0]):
        r, q = ref[i], y[L.NX * i:L.NX * (i + 1)]
        ax, ay, az = _accel(p, r, q, 0), _accel(p, r, q, 1), _accel(p, r, q, 2)
        c, s, lean = np.cos(q[L.PSI]), np.sin(q[L.PSI]), np.cos(q[L.PHI]) * np.cos(q[L.THETA])
        u[i, 0] = (p.quadrotor_mass * (g + az) + p.payload_mass * g / p.formation_n) / lean
        for k in range(2):   # roll, pitch: eq. 1 inverted at small angles (ZYX), <= 0.5 rad
            d = min(max(((ax * s - ay * c) if k == 0 else (ax * c + ay * s)) / g, -0.5), 0.5)
            u[i, 1 + k] = (p.quadrotor_ix, p.quadrotor_iy)[k] / p.quadrotor_arm_length * w * (
                w * (d - q[L.PHI + k]) - 2.0 * q[L.PHID + k])
        u[i, 3] = p.quadrotor_iz * w * (w * (r[L.R_PSI] - q[L.PSI]) - 2.0 * q[L.PSID])


class PDHover(Controller):
    kind, section, params_type, control_kernel = "pd_hover", PDHoverConfig, PDHoverParams, _control


PD_HOVER = register(PDHover())
