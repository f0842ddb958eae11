"""Cooperative geometric control of a cable-suspended point-mass payload by N quadrotors, in the
line of Lee, Sreenath and Kumar, "Geometric control of cooperating multiple quadrotor UAVs
with a suspended payload" (IEEE CDC 2013), as the udaan and RotorTM projects implement it; the
field's baseline beside the paper's controllers (docs/baselines.md has the equations, the
mapping to u1..u4 and the gain design).

Three loops, each faster than the one it serves:

1. **payload** (PD on R^3): the net cable force ``F = m_L (a_d + k_x e_x + k_v e_v + g e3)``
   (+ the payload's drag at its desired velocity), on the payload's row of the reference
   stage (core/reference.py: the leader moved by the formation's payload offset and cable drop,
   blended by the smooth start), the row the dataset's ``payload_position_d`` comes from;
2. **tension split**: ``mu_i = F/N + t_d (q_i^d - mean_j q_j^d)``, the minimum-norm share plus
   internal forces in the null space of ``sum_i mu_i`` (:func:`tension_split`) that hold the
   design cable directions ``q_i^d`` (angle alpha from the vertical, azimuth beta_i);
3. **cable direction** on S^2 (per quad): the desired direction ``mu_i / |mu_i|`` (blended from
   the initial one over the smooth start), an angular-acceleration PD ``w'_d = k_q q x q_d +
   k_w (w_d - w)``, a radial PD that takes up slack, and the thrust vector of the quad's own
   translational dynamics;
4. **attitude** on SO(3) (per quad): u1 = the thrust vector on b3, Lee's error e_R to the frame
   whose b3 is the thrust vector, and u2..u4 through eq. 1 (attitude.py).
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
from quadpayload.core.controllers.attitude import (
    attitude_inputs,
    body_thrust,
    so3_attitude_error,
)
from quadpayload.core.controllers.tracking import rotor_command_saturated
from quadpayload.core.formation import _min_jerk
from quadpayload.core.numerics import kernel
from quadpayload.core.reference import payload_start
from quadpayload.core.stages import Controller, Diagnostic, get, register

# a cable shorter than its rest length by more than this is slack: no tension feed-forward
SLACK_BAND = 0.02  # m
# the cable-length loop closes a slack cable at most this fast (its PD's set-point speed), a
# limit that ramps up from zero over SLACK_RAMP from the start (no step in the commanded tilt)
SLACK_SPEED = 1.5  # m/s
SLACK_RAMP = 1.0  # s


class GeometricConfig(ControllerSection):
    """``controller.kind: geometric`` (cable plant only)."""

    kind: Literal["geometric"] = "geometric"
    payload_bandwidth: PositiveFloat = quantity(
        1.0, "rad/s", "omega_x of the payload PD: k_x = omega_x^2, k_v = 2 zeta omega_x")
    cable_bandwidth: PositiveFloat = quantity(
        3.0, "rad/s", "omega_q of the cable-direction and cable-length loops (> omega_x)")
    attitude_bandwidth: PositiveFloat = quantity(
        12.0, "rad/s", "omega_R of the attitude loop on SO(3) (> omega_q)")
    damping: PositiveFloat = quantity(1.0, "1", "zeta of every loop")
    quad_drag_feedforward: bool = Field(
        True, description="add each quad's drag K1..K3 at its desired velocity to its thrust")
    payload_drag_feedforward: bool = Field(
        True, description="add the payload's drag at its desired velocity to the net force")
    payload_integral: bool = Field(
        False, description="an integral of the payload's position error in the payload loop: "
                           "k_x = 3 omega_x^2, k_v = 3 omega_x, k_i = omega_x^3 (a triple pole); "
                           "it stops while a rotor command saturates (rotor actuators)")
    nominal: NominalParams = NominalParams()

    # the loops' bandwidths and damping (config/tunable.py); the ranges do not overlap, so
    # every sample keeps payload < cable < attitude bandwidth
    tunable: ClassVar[tuple[Tunable, ...]] = (
        Tunable("payload_bandwidth", 0.3, 2.0, log=True),
        Tunable("cable_bandwidth", 2.0, 8.0, log=True),
        Tunable("attitude_bandwidth", 8.0, 40.0, log=True),
        Tunable("damping", 0.5, 2.0),
    )

    @classmethod
    def check_scenario(cls, scenario) -> None:
        check_payload_plant(scenario.plant.model)
        c = scenario.controller
        if not c.payload_bandwidth < c.cable_bandwidth < c.attitude_bandwidth:
            raise ValueError(
                "controller.payload_bandwidth < cable_bandwidth < attitude_bandwidth is "
                f"required (each loop faster than the one it serves); got "
                f"{c.payload_bandwidth:g} < {c.cable_bandwidth:g} < {c.attitude_bandwidth:g}")


def check_payload_plant(model: str) -> None:
    """Refuse a plant without payload states: the geometric controller tracks the payload."""
    if not get("plant", model).has_payload:
        raise ValueError(f"controller.kind: geometric needs a plant with a payload state "
                         f"(plant.model: cable); plant.model {model!r} has none")


# quad: nominal QuadParams; n: quads; smooth_start [s]: the cable directions' blend from
# q_start (N, 3), the initial cable directions; qd (N, 3): design cable directions (payload ->
# quad); qd_mean_z: mean of their z components; ml [kg],
# g [m/s^2], length [m], kc: cable stiffness [N/m]; payload_drag [N s/m] (0: no feed-forward);
# quad_drag: 1.0 / 0.0; kx, kv [1/s^2, 1/s]; kq, kw [1/s^2, 1/s]; kR, kOm [1/s^2, 1/s]; ki
# [1/s^3] and integral: the payload loop's integral (3 controller states); anti_windup, f_max,
# b_over_d: it stops while a quad's rotor command leaves [0, f_max] (tracking.py)
GeometricParams = namedtuple("GeometricParams", [
    "quad", "n", "smooth_start", "q_start", "qd", "qd_mean_z", "ml", "g", "length", "kc",
    "payload_drag", "quad_drag", "kx", "kv", "kq", "kw", "kR", "kOm", "ki", "integral",
    "anti_windup", "f_max", "b_over_d"])
# force: net cable force F (3,); mu (N, 3): the split; direction_error (N,): angle between the
# cable and its desired direction [rad]
GeometricWork = namedtuple("GeometricWork", ["force", "mu", "direction_error"])


def design_directions(alpha: float, beta: np.ndarray) -> np.ndarray:
    """Unit cable directions from the payload to each quad at the design formation, (N, 3):
    ``(sin alpha cos beta_i, sin alpha sin beta_i, cos alpha)`` (eqs. 3, 7)."""
    beta = np.asarray(beta, dtype=float)
    return np.stack([math.sin(alpha) * np.cos(beta), math.sin(alpha) * np.sin(beta),
                     np.full(beta.shape, math.cos(alpha))], axis=-1)


@kernel(inline="always")
def tension_split(force, qd, qd_mean_z, mu):
    """Split the net cable force ``force`` (3,) [N] over the N cables into ``mu`` (N, 3) [N]:
    ``mu_i = F/N + t_d (q_i^d - mean_j q_j^d)`` with ``t_d = max(F_z, 0) / (N mean_j
    q_{j,z}^d)``. The first term is the minimum-norm solution of ``sum_i mu_i = F``; the second
    sums to zero (the null space of the sum), and at ``F = F_z e3`` makes ``mu_i = t_d q_i^d``
    for equally spaced azimuths: every cable at its design angle with the same tension."""
    n = mu.shape[0]
    mean_x = 0.0
    mean_y = 0.0
    for i in range(n):
        mean_x += qd[i, 0]
        mean_y += qd[i, 1]
    mean_x /= n
    mean_y /= n
    t_d = max(force[2], 0.0) / (n * qd_mean_z)
    for i in range(n):
        mu[i, 0] = force[0] / n + t_d * (qd[i, 0] - mean_x)
        mu[i, 1] = force[1] / n + t_d * (qd[i, 1] - mean_y)
        mu[i, 2] = force[2] / n + t_d * (qd[i, 2] - qd_mean_z)


@kernel(inline="always")
def _desired_direction(p, t, i, cx, cy, cz):
    """The desired cable direction of quad i and its rate: the split's direction (cx, cy, cz),
    blended from the initial direction over the smooth start (its own rate analytic, the
    split's rate neglected: the payload loop is the slowest)."""
    duration = p.smooth_start
    if duration <= 0.0 or t >= duration:
        return cx, cy, cz, 0.0, 0.0, 0.0
    b, db, _ = _min_jerk(max(t, 0.0) / duration)
    db /= duration
    q0 = p.q_start[i]
    vx = (1.0 - b) * q0[0] + b * cx
    vy = (1.0 - b) * q0[1] + b * cy
    vz = (1.0 - b) * q0[2] + b * cz
    nv = math.sqrt(vx * vx + vy * vy + vz * vz)
    if nv < 1e-6:  # opposite directions: no blend through the origin
        return cx, cy, cz, 0.0, 0.0, 0.0
    qx, qy, qz = vx / nv, vy / nv, vz / nv
    wx, wy, wz = db * (cx - q0[0]), db * (cy - q0[1]), db * (cz - q0[2])
    along = qx * wx + qy * wy + qz * wz
    return qx, qy, qz, (wx - along * qx) / nv, (wy - along * qy) / nv, (wz - along * qz) / nv


@kernel(inline="always")
def cable_quad_inputs(p, t, i, meas, trig, ref, work, x0, y0, z0, vx0, vy0, vz0, ax, ay, az,
                      u):
    """Loops 3 and 4 for quad i: its cable, from the payload's end at (x0, y0, z0) [m] moving at
    (vx0, vy0, vz0) [m/s], towards the split's force ``work.mu[i]``, with the payload end's
    commanded acceleration (ax, ay, az) [m/s^2] fed forward; writes ``u[i]`` and
    ``work.direction_error[i]``. The point-mass payload's end is its centre; a rigid payload's
    is the attachment point (controllers/rigid_geometric.py)."""
    qp = p.quad
    m = qp.m
    length = p.length
    b = L.NX * i
    q = meas[b: b + L.NX]
    rx, ry, rz = q[L.X] - x0, q[L.Y] - y0, q[L.Z] - z0
    d = math.sqrt(rx * rx + ry * ry + rz * rz)
    d = max(d, 1e-6)
    nx, ny, nz = rx / d, ry / d, rz / d
    wrx, wry, wrz = q[L.XD] - vx0, q[L.YD] - vy0, q[L.ZD] - vz0
    d_dot = nx * wrx + ny * wry + nz * wrz
    # q' = (r' - d' q) / d and the cable's angular velocity w = q x q'
    qdx, qdy, qdz = (wrx - d_dot * nx) / d, (wry - d_dot * ny) / d, (wrz - d_dot * nz) / d
    wx, wy, wz = ny * qdz - nz * qdy, nz * qdx - nx * qdz, nx * qdy - ny * qdx
    mu = work.mu[i]
    mu_norm = math.sqrt(mu[0] * mu[0] + mu[1] * mu[1] + mu[2] * mu[2])
    if mu_norm > 1e-9:
        cx, cy, cz = mu[0] / mu_norm, mu[1] / mu_norm, mu[2] / mu_norm
    else:
        cx, cy, cz = p.qd[i, 0], p.qd[i, 1], p.qd[i, 2]
    sx, sy, sz, sdx, sdy, sdz = _desired_direction(p, t, i, cx, cy, cz)
    work.direction_error[i] = math.acos(max(-1.0, min(1.0, nx * sx + ny * sy + nz * sz)))
    # desired cable rate w_d = q_d x q_d'; the PD on S^2: w'_d = k_q q x q_d + k_w (w_d - w)
    wdx, wdy, wdz = sy * sdz - sz * sdy, sz * sdx - sx * sdz, sx * sdy - sy * sdx
    ex, ey, ez = ny * sz - nz * sy, nz * sx - nx * sz, nx * sy - ny * sx
    alx = p.kq * ex + p.kw * (wdx - wx)
    aly = p.kq * ey + p.kw * (wdy - wy)
    alz = p.kq * ez + p.kw * (wdz - wz)
    # the quad's acceleration relative to the payload: d (w' x q) - d |w|^2 q + 2 d' q'
    # plus the radial PD towards the rest length (taut cable)
    w2 = wx * wx + wy * wy + wz * wz
    # the length loop: the rest length plus the stretch under the split's tension (Hooke),
    # approached at most at SLACK_SPEED: kw (clip(kq/kw (l_d - d)) - d'), the PD
    # kq (l_d - d) - kw d' where the clip is inactive
    pull = max(0.0, mu[0] * nx + mu[1] * ny + mu[2] * nz)
    v_max = SLACK_SPEED * min(1.0, max(t, 0.0) / SLACK_RAMP)
    d_set = min(v_max, max(-v_max, p.kq / p.kw * (length + pull / p.kc - d)))
    radial = p.kw * (d_set - d_dot) - d * w2
    rel_x = d * (aly * nz - alz * ny) + radial * nx + 2.0 * d_dot * qdx
    rel_y = d * (alz * nx - alx * nz) + radial * ny + 2.0 * d_dot * qdy
    rel_z = d * (alx * ny - aly * nx) + radial * nz + 2.0 * d_dot * qdz
    # the cable pulls the quad with -T q: the thrust carries the split's tension along the
    # cable while it is taut (a slack cable pulls nothing)
    taut = min(1.0, max(0.0, (d - length + SLACK_BAND) / SLACK_BAND))
    tension = taut * pull
    fx = m * (ax + rel_x) + tension * nx + p.quad_drag * qp.k1 * ref[i, L.R_VEL + 0]
    fy = m * (ay + rel_y) + tension * ny + p.quad_drag * qp.k2 * ref[i, L.R_VEL + 1]
    fz = m * (az + qp.g + rel_z) + tension * nz + p.quad_drag * qp.k3 * ref[i, L.R_VEL + 2]
    cs = trig[i]
    u[i, 0] = body_thrust(q, cs, fx, fy, fz, qp)
    psi_d = ref[i, L.R_PSI]
    er0, er1, er2 = so3_attitude_error(cs, fx, fy, fz, psi_d)
    # eq. 1's Euler rates stand for the body rates (exact at zero roll and pitch)
    acc_phi = -p.kR * er0 - p.kOm * q[L.PHID]
    acc_theta = -p.kR * er1 - p.kOm * q[L.THETAD]
    acc_psi = (ref[i, L.R_PSIDD] - p.kR * er2
               - p.kOm * (q[L.PSID] - ref[i, L.R_PSID]))
    u[i, 1], u[i, 2], u[i, 3] = attitude_inputs(q, cs, acc_phi, acc_theta, acc_psi, qp,
                                                True)


@kernel(inline="always")
def payload_loop(p, pref, xl, vl, z, z_rate, force):
    """Loop 1: the net cable force ``force`` (3,) [N] on the payload at ``xl`` [m] moving at
    ``vl`` [m/s] towards its desired row ``pref`` (and the integral's rates ``z_rate``);
    returns the payload's commanded acceleration [m/s^2], which every quad shares."""
    for a in range(3):
        acc = (pref[L.R_ACC + a] + p.kx * (pref[L.R_POS + a] - xl[a])
               + p.kv * (pref[L.R_VEL + a] - vl[a]))
        if p.integral:
            acc += p.ki * z[a]
            z_rate[a] = pref[L.R_POS + a] - xl[a]
        force[a] = p.ml * acc + p.payload_drag * pref[L.R_VEL + a]
    force[2] += p.ml * p.g
    return ((force[0] - p.payload_drag * pref[L.R_VEL + 0]) / p.ml,
            (force[1] - p.payload_drag * pref[L.R_VEL + 1]) / p.ml,
            (force[2] - p.payload_drag * pref[L.R_VEL + 2]) / p.ml - p.g)


@kernel(forceinline=True)
def _control(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
    n = p.n
    off = L.NX * n
    xl = meas[off: off + 3]
    vl = meas[off + 3: off + 6]
    # the payload's desired state is the reference's row n (stages.Reference)
    ax, ay, az = payload_loop(p, ref[n], xl, vl, z, z_rate, work.force)
    tension_split(work.force, p.qd, p.qd_mean_z, work.mu)
    for i in range(n):
        cable_quad_inputs(p, t, i, meas, trig, ref, work, xl[0], xl[1], xl[2], vl[0], vl[1],
                          vl[2], ax, ay, az, u)
    hold_integral_when_saturated(p, u, z_rate)


@kernel(forceinline=True)
def hold_integral_when_saturated(p, u, z_rate):
    """Anti-windup of the payload integral: its rate is zero while any quad's rotor command
    saturates."""
    if p.integral and p.anti_windup:
        for i in range(u.shape[0]):
            if rotor_command_saturated(u[i], p):
                for a in range(3):
                    z_rate[a] = 0.0
                break


@kernel(forceinline=True)
def _diagnostics(p, t, meas, trig, ref, z, work, plant, plant_work, u, out):
    for i in range(p.n):
        for a in range(3):
            out[i, a] = work.mu[i, a]
        out[i, 3] = work.direction_error[i]


class Geometric(Controller):
    """Cooperative geometric payload control (Lee, Sreenath, Kumar 2013) on eq. 1's quads."""

    kind = "geometric"
    reads_plant = False
    label = "cooperative geometric payload control (Lee, Sreenath, Kumar 2013)"
    section = GeometricConfig
    params_type = GeometricParams
    diagnostics = (
        Diagnostic("cable_force_d", 3, units="N", long_name="the split's cable force mu_i on "
                                                             "the payload", dim="axis",
                   coords=("x", "y", "z")),
        Diagnostic("cable_direction_error", units="rad",
                   long_name="angle between the cable and its desired direction"),
    )

    def check_plant(self, plant) -> None:
        if not plant.has_payload:
            raise ValueError(f"controller.kind: geometric needs a plant with a payload state "
                             f"(plant.model: cable); plant.model {plant.kind!r} has none")

    def params(self, scenario, context):
        from quadpayload.core.controllers.surfaces import nominal_quad

        s = scenario
        c = s.controller
        n = s.formation.n
        qd = design_directions(s.formation.alpha, context["beta"])
        start = payload_start(s, context)
        rel = np.asarray(context["start_positions"], dtype=float) - start
        dist = np.linalg.norm(rel, axis=1)
        q_start = np.where(dist[:, None] > 1e-9, rel / np.maximum(dist, 1e-9)[:, None], qd)
        zeta = float(c.damping)
        wx, wq, wr = (float(c.payload_bandwidth), float(c.cable_bandwidth),
                      float(c.attitude_bandwidth))
        integral = bool(c.payload_integral)
        kx, kv = (3.0 * wx * wx, 3.0 * wx) if integral else (wx * wx, 2.0 * zeta * wx)
        f_max = get("actuators", s.actuators.model).force_limit(s)
        q = s.quadrotor
        return GeometricParams(
            quad=nominal_quad(s), n=n, smooth_start=float(s.reference.smooth_start),
            q_start=np.ascontiguousarray(q_start), qd=np.ascontiguousarray(qd),
            qd_mean_z=float(qd[:, 2].mean()), ml=float(s.payload.mass),
            g=float(s.quadrotor.gravity), length=float(s.cable.length),
            kc=float(s.cable.stiffness),
            payload_drag=float(s.payload.drag) if c.payload_drag_feedforward else 0.0,
            quad_drag=1.0 if c.quad_drag_feedforward else 0.0,
            kx=kx, kv=kv, kq=wq * wq, kw=2.0 * zeta * wq,
            kR=wr * wr, kOm=2.0 * zeta * wr, ki=wx**3 if integral else 0.0, integral=integral,
            anti_windup=math.isfinite(f_max), f_max=float(f_max),
            b_over_d=float(q.lift_coefficient / q.moment_factor))

    def n_states(self, scenario):
        return 3 if scenario.controller.payload_integral else 0

    def work(self, scenario, context):
        n = scenario.formation.n
        return GeometricWork(force=np.zeros(3), mu=np.zeros((n, 3)),
                             direction_error=np.zeros(n))

    def control_kernel(self, plant):
        return _control

    def diagnostics_kernel(self, plant):
        return _diagnostics


GEOMETRIC = register(Geometric())
