"""A cascaded PID baseline, the controller a practitioner tries first (docs/baselines.md):

1. **position PID** per quad: ``a = p''_d + k_p e + k_d e' + k_i int(e)``, e = desired - actual;
2. **thrust and desired attitude**: the force ``f = m (a + g e3) + (w_share - m g) e3`` with the
   plant's hover load per quad ``w_share`` (Plant.hover_thrust: the quad's weight plus its share
   of the payload's) fed forward; u1 = f on the thrust axis, limited to [0, thrust_to_weight
   w_share]; roll and pitch that point the thrust along f at the desired yaw, limited to
   ``max_tilt``;
3. **attitude PID** on eq. 1's Euler angles: ``zeta'' = k_p e + k_d e' + k_i int(e)`` (+ the
   yaw's feed-forward), limited to ``max_angular_acceleration``, and u2..u4 by the nominal
   inertia and arm (attitude.py).

Gains from a triple pole per loop (``s^3 + k_d s^2 + k_p s + k_i = (s + omega)^3``: k_d = 3
omega, k_p = 3 omega^2, k_i = omega^3), the attitude's omega above the position's.

Anti-windup (conditional integration with clamping): an integrator stops while the output it
feeds is at its limit and its error would drive it further (the thrust for z, the tilt for x
and y, the angular acceleration for the attitude), and it never leaves ``[-limit, limit]``.
The integrators are the controller's states (6 per quad: x, y, z, phi, theta, psi).
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from quadpayload.config.fields import PositiveFloat, quantity
from quadpayload.config.parts import ControllerSection
from quadpayload.config.schema import NominalParams
from quadpayload.config.tunable import Tunable
from quadpayload.core import layout as L
from quadpayload.core.controllers.attitude import attitude_inputs, body_thrust, tilt_from_force
from quadpayload.core.numerics import kernel
from quadpayload.core.stages import Controller, Diagnostic, get, register

N_INT = 6  # integrator states per quad: x, y, z, phi, theta, psi


class PIDConfig(ControllerSection):
    """``controller.kind: pid``."""

    kind: Literal["pid"] = "pid"
    position_bandwidth: PositiveFloat = quantity(
        0.8, "rad/s", "omega_p: the position loop's triple pole at -omega_p")
    attitude_bandwidth: PositiveFloat = quantity(
        6.0, "rad/s", "omega_a: the attitude loop's triple pole at -omega_a (> omega_p)")
    payload_feedforward: bool = Field(
        True, description="feed the plant's hover load per quad forward (the payload's weight "
                          "share on P2); false: the quad's own weight only")
    max_tilt: PositiveFloat = quantity(0.6, "rad", "limit of the desired roll and pitch",
                                       lt=math.pi / 2)
    thrust_to_weight: PositiveFloat = quantity(
        2.0, "1", "u1 limit over the hover load per quad", gt=1.0)
    max_angular_acceleration: PositiveFloat = quantity(
        20.0, "rad/s^2", "limit of the attitude loop's commanded Euler accelerations")
    position_integral_limit: PositiveFloat = quantity(
        10.0, "m s", "bound of each position integrator")
    attitude_integral_limit: PositiveFloat = quantity(
        0.2, "rad s", "bound of each attitude integrator")
    nominal: NominalParams = NominalParams()

    # the loops' bandwidths (ranges that do not overlap: position < attitude always) and the
    # limits (config/tunable.py)
    tunable: ClassVar[tuple[Tunable, ...]] = (
        Tunable("position_bandwidth", 0.2, 2.0, log=True),
        Tunable("attitude_bandwidth", 2.5, 20.0, log=True),
        Tunable("max_tilt", 0.2, 1.2),
        Tunable("max_angular_acceleration", 5.0, 80.0, log=True),
        Tunable("position_integral_limit", 1.0, 30.0, log=True),
        Tunable("attitude_integral_limit", 0.05, 1.0, log=True),
    )

    @classmethod
    def check_scenario(cls, scenario) -> None:
        c = scenario.controller
        if not c.position_bandwidth < c.attitude_bandwidth:
            raise ValueError(
                "controller.position_bandwidth < attitude_bandwidth is required (the attitude "
                f"loop faster than the position loop); got {c.position_bandwidth:g} and "
                f"{c.attitude_bandwidth:g}")


# quad: nominal QuadParams; share: the hover load per quad fed forward [N]; u1_max [N];
# max_tilt [rad]; max_acc [rad/s^2]; kp, kd, ki: position gains [1/s^2, 1/s, 1/s^3]; kpa, kda,
# kia: attitude gains; int_pos, int_att: integrator bounds [m s, rad s]
PIDParams = namedtuple("PIDParams", [
    "quad", "share", "u1_max", "max_tilt", "max_acc", "kp", "kd", "ki", "kpa", "kda", "kia",
    "int_pos", "int_att"])
# attitude_d (N, 2): desired roll and pitch; saturated (N,): 1 while a limit holds
PIDWork = namedtuple("PIDWork", ["attitude_d", "saturated"])


@kernel(inline="always")
def integrator_rate(value, error, bound, saturated, drives_further):
    """The rate of one anti-windup integrator: ``error``, except 0 while the output it feeds is
    ``saturated`` and the error ``drives_further`` into the limit, or while the state is at its
    ``bound`` and the error pushes it out (conditional integration with clamping)."""
    if saturated and drives_further:
        return 0.0
    if (value >= bound and error > 0.0) or (value <= -bound and error < 0.0):
        return 0.0
    return error


@kernel(inline="always")
def _clip(x, limit):
    return min(limit, max(-limit, x))


@kernel(forceinline=True)
def _control(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
    qp = p.quad
    m = qp.m
    for i in range(u.shape[0]):
        q = meas[L.NX * i: L.NX * i + L.NX]
        cs = trig[i]
        r = ref[i]
        zi = z[N_INT * i: N_INT * i + N_INT]
        ri = z_rate[N_INT * i: N_INT * i + N_INT]
        e0 = r[L.R_POS + 0] - q[L.X]
        e1 = r[L.R_POS + 1] - q[L.Y]
        e2 = r[L.R_POS + 2] - q[L.Z]
        fx = m * (r[L.R_ACC + 0] + p.kp * e0 + p.kd * (r[L.R_VEL + 0] - q[L.XD]) + p.ki * zi[0])
        fy = m * (r[L.R_ACC + 1] + p.kp * e1 + p.kd * (r[L.R_VEL + 1] - q[L.YD]) + p.ki * zi[1])
        fz = (m * (r[L.R_ACC + 2] + p.kp * e2 + p.kd * (r[L.R_VEL + 2] - q[L.ZD]) + p.ki * zi[2])
              + p.share)
        psi_d = r[L.R_PSI]
        phi_d, theta_d = tilt_from_force(fx, fy, fz, psi_d)
        tilt_sat = abs(phi_d) > p.max_tilt or abs(theta_d) > p.max_tilt
        phi_d = _clip(phi_d, p.max_tilt)
        theta_d = _clip(theta_d, p.max_tilt)
        u1 = body_thrust(q, cs, fx, fy, fz, qp)
        thrust_high = u1 > p.u1_max
        thrust_low = u1 < 0.0
        u[i, 0] = min(p.u1_max, max(0.0, u1))
        # the position integrators: z stops while the thrust is at a limit its error pushes
        # towards; x and y while the tilt is limited and their error adds to the horizontal force
        ri[0] = integrator_rate(zi[0], e0, p.int_pos, tilt_sat, e0 * fx > 0.0)
        ri[1] = integrator_rate(zi[1], e1, p.int_pos, tilt_sat, e1 * fy > 0.0)
        ri[2] = integrator_rate(zi[2], e2, p.int_pos, thrust_high or thrust_low,
                                (thrust_high and e2 > 0.0) or (thrust_low and e2 < 0.0))
        ep = phi_d - q[L.PHI]
        et = theta_d - q[L.THETA]
        ey = psi_d - q[L.PSI]
        acc_phi = p.kpa * ep - p.kda * q[L.PHID] + p.kia * zi[3]
        acc_theta = p.kpa * et - p.kda * q[L.THETAD] + p.kia * zi[4]
        acc_psi = (r[L.R_PSIDD] + p.kpa * ey + p.kda * (r[L.R_PSID] - q[L.PSID])
                   + p.kia * zi[5])
        sat_phi = abs(acc_phi) > p.max_acc
        sat_theta = abs(acc_theta) > p.max_acc
        sat_psi = abs(acc_psi) > p.max_acc
        ri[3] = integrator_rate(zi[3], ep, p.int_att, sat_phi, ep * acc_phi > 0.0)
        ri[4] = integrator_rate(zi[4], et, p.int_att, sat_theta, et * acc_theta > 0.0)
        ri[5] = integrator_rate(zi[5], ey, p.int_att, sat_psi, ey * acc_psi > 0.0)
        u[i, 1], u[i, 2], u[i, 3] = attitude_inputs(
            q, cs, _clip(acc_phi, p.max_acc), _clip(acc_theta, p.max_acc),
            _clip(acc_psi, p.max_acc), qp, False)
        work.attitude_d[i, 0] = phi_d
        work.attitude_d[i, 1] = theta_d
        sat = tilt_sat or thrust_high or thrust_low or sat_phi or sat_theta or sat_psi
        work.saturated[i] = 1.0 if sat else 0.0


@kernel(forceinline=True)
def _diagnostics(p, t, meas, trig, ref, z, work, plant, plant_work, u, out):
    for i in range(u.shape[0]):
        out[i, 0] = work.attitude_d[i, 0]
        out[i, 1] = work.attitude_d[i, 1]
        for k in range(N_INT):
            out[i, 2 + k] = z[N_INT * i + k]
        out[i, 2 + N_INT] = work.saturated[i]


class PID(Controller):
    """Cascaded PID: position -> thrust and attitude -> attitude, with anti-windup."""

    kind = "pid"
    reads_plant = False
    label = "cascaded PID with anti-windup"
    section = PIDConfig
    params_type = PIDParams
    diagnostics = (
        Diagnostic("attitude_d", 2, units="rad", long_name="desired roll and pitch",
                   dim="tilt", coords=("phi", "theta")),
        Diagnostic("integral", N_INT, units="m s, rad s", long_name="the PID's integrator "
                                                                    "states",
                   dim="integrator", coords=("x", "y", "z", "phi", "theta", "psi")),
        Diagnostic("saturated", long_name="1 while a limit of the PID holds (thrust, tilt, "
                                          "angular acceleration)", flag=True),
    )

    def params(self, scenario, context):
        from quadpayload.core.controllers.surfaces import nominal_quad

        s = scenario
        c = s.controller
        qp = nominal_quad(s)
        load = get("plant", s.plant.model).hover_thrust(s)
        share = load if c.payload_feedforward else qp.m * qp.g
        wp, wa = float(c.position_bandwidth), float(c.attitude_bandwidth)
        return PIDParams(
            quad=qp, share=float(share), u1_max=float(c.thrust_to_weight * load),
            max_tilt=float(c.max_tilt), max_acc=float(c.max_angular_acceleration),
            kp=3.0 * wp * wp, kd=3.0 * wp, ki=wp ** 3, kpa=3.0 * wa * wa, kda=3.0 * wa,
            kia=wa ** 3, int_pos=float(c.position_integral_limit),
            int_att=float(c.attitude_integral_limit))

    def work(self, scenario, context):
        n = scenario.formation.n
        return PIDWork(attitude_d=np.zeros((n, 2)), saturated=np.zeros(n))

    def n_states(self, scenario):
        return N_INT * scenario.formation.n

    def control_kernel(self, plant):
        return _control

    def diagnostics_kernel(self, plant):
        return _diagnostics


PID_CONTROLLER = register(PID())
