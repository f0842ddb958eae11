"""Cooperative geometric control of a cable-suspended rigid body: the payload's position and
attitude (Lee, "Geometric control of quadrotor UAVs transporting a cable-suspended rigid
body", IEEE TCST 26(1), 2018, sections III-IV), on the rigid plant (plants/rigid.py).

The geometric controller's loops (controllers/geometric.py, docs/baselines.md), with the payload
loop extended to its attitude and the split to the attachment points:

1. **payload position**: the net cable force F of :func:`~.geometric.payload_loop`;
2. **payload attitude** on SO(3): the moment ``M = J (-k_R e_R - k_W Omega) + Omega x J Omega``
   (body frame) towards the design attitude R_d (level, quad 1's attachment point at the
   leader's azimuth), ``e_R = vee(R_d^T R - R^T R_d) / 2`` (Lee 2018, eq. 21);
3. **tension split** over the attachment points r_i: in the body frame the cable forces
   ``nu_i = R^T mu_i`` must give ``sum nu_i = R^T F`` and ``sum r_i x nu_i = M``, a 6 x 3N
   system P nu = (R^T F, M) with constant P: ``nu = P^+ (R^T F, M) + (I - P^+ P) t_d R^T q^d``,
   the minimum-norm solution plus the internal forces of the null space that hold the design
   cable directions q_i^d (Lee 2018, eq. 29);
4. **cable direction** and **attitude** per quad, as the geometric controller's
   (:func:`~.geometric.cable_quad_inputs`), the cable measured from its attachment point
   x_0 + R r_i, moving at x_0' + R (Omega x r_i).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Literal

import numpy as np

from quadpayload.config.fields import PositiveFloat, quantity
from quadpayload.core import layout as L
from quadpayload.core.controllers.geometric import (
    Geometric,
    GeometricConfig,
    GeometricParams,
    cable_quad_inputs,
    hold_integral_when_saturated,
    payload_loop,
)
from quadpayload.core.numerics import kernel
from quadpayload.core.plants.rigid import (
    attachment_points,
    design_attitude,
    inertia_tensor,
    initial_attitude,
    quat_rotation,
    rotations,
)
from quadpayload.core.reference import payload_start
from quadpayload.core.stages import get, register


class RigidGeometricConfig(GeometricConfig):
    """``controller.kind: rigid_geometric`` (rigid plant only)."""

    kind: Literal["rigid_geometric"] = "rigid_geometric"
    payload_attitude_bandwidth: PositiveFloat = quantity(
        1.5, "rad/s", "omega_P of the payload's attitude PD on SO(3): k_R = omega_P^2, "
                      "k_W = 2 zeta omega_P")

    @classmethod
    def check_scenario(cls, scenario) -> None:
        plant = get("plant", scenario.plant.model)
        if not plant.rigid_payload:
            raise ValueError(f"controller.kind: rigid_geometric needs a plant with a rigid "
                             f"payload (plant.model: rigid); plant.model "
                             f"{scenario.plant.model!r} has none")
        GeometricConfig.check_scenario(scenario)


# the geometric controller's bundle (cable_quad_inputs reads it) and: attach (N, 3) [m];
# pinv (3N, 6): P^+; null (3N, 3N): I - P^+ P; rd (3, 3): R_d; inertia (3, 3) [kg m^2]; kRp,
# kWp [1/s^2, 1/s]
RigidGeometricParams = namedtuple(
    "RigidGeometricParams",
    [*GeometricParams._fields, "attach", "pinv", "null", "rd", "inertia", "kRp", "kWp"])
# the geometric controller's work and: rot (3, 3) R; wrench (6,): (R^T F, M); nu (3N,), the
# body-frame split; internal (3N,): t_d R^T q_i^d
RigidGeometricWork = namedtuple("RigidGeometricWork", [
    "force", "mu", "direction_error", "rot", "wrench", "nu", "internal"])


def split_matrices(attach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """P^+ (3N, 6) and I - P^+ P (3N, 3N) of the body-frame wrench map
    ``P = [I ... I; hat(r_1) ... hat(r_N)]`` of the attachment points ``attach`` (N, 3) [m]."""
    n = attach.shape[0]
    p = np.zeros((6, 3 * n))
    for i, (x, y, z) in enumerate(attach):
        p[0:3, 3 * i:3 * i + 3] = np.eye(3)
        p[3:6, 3 * i:3 * i + 3] = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]]
    pinv = np.linalg.pinv(p)
    return pinv, np.eye(3 * n) - pinv @ p


@kernel(forceinline=True)
def _control(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
    n = p.n
    off = L.NX * n
    xl = meas[off: off + 3]
    vl = meas[off + 3: off + 6]
    qo = off + L.P_QUAT
    wo = off + L.P_OMEGA
    ax, ay, az = payload_loop(p, ref[n], xl, vl, z, z_rate, work.force)
    rot = work.rot
    quat_rotation(meas[qo], meas[qo + 1], meas[qo + 2], meas[qo + 3], rot)
    wx, wy, wz = meas[wo], meas[wo + 1], meas[wo + 2]
    # e_R = vee(E - E^T) / 2 with E = R_d^T R
    rd = p.rd
    e01 = rd[0, 0] * rot[0, 1] + rd[1, 0] * rot[1, 1] + rd[2, 0] * rot[2, 1]
    e02 = rd[0, 0] * rot[0, 2] + rd[1, 0] * rot[1, 2] + rd[2, 0] * rot[2, 2]
    e10 = rd[0, 1] * rot[0, 0] + rd[1, 1] * rot[1, 0] + rd[2, 1] * rot[2, 0]
    e12 = rd[0, 1] * rot[0, 2] + rd[1, 1] * rot[1, 2] + rd[2, 1] * rot[2, 2]
    e20 = rd[0, 2] * rot[0, 0] + rd[1, 2] * rot[1, 0] + rd[2, 2] * rot[2, 0]
    e21 = rd[0, 2] * rot[0, 1] + rd[1, 2] * rot[1, 1] + rd[2, 2] * rot[2, 1]
    erx, ery, erz = 0.5 * (e21 - e12), 0.5 * (e02 - e20), 0.5 * (e10 - e01)
    j = p.inertia
    hx = j[0, 0] * wx + j[0, 1] * wy + j[0, 2] * wz
    hy = j[1, 0] * wx + j[1, 1] * wy + j[1, 2] * wz
    hz = j[2, 0] * wx + j[2, 1] * wy + j[2, 2] * wz
    bx = -p.kRp * erx - p.kWp * wx
    by = -p.kRp * ery - p.kWp * wy
    bz = -p.kRp * erz - p.kWp * wz
    wrench = work.wrench
    for a in range(3):
        wrench[a] = rot[0, a] * work.force[0] + rot[1, a] * work.force[1] \
            + rot[2, a] * work.force[2]
        wrench[3 + a] = j[a, 0] * bx + j[a, 1] * by + j[a, 2] * bz
    wrench[3] += wy * hz - wz * hy
    wrench[4] += wz * hx - wx * hz
    wrench[5] += wx * hy - wy * hx
    # the internal forces t_d R^T q_i^d, projected on the null space of P
    t_d = max(work.force[2], 0.0) / (n * p.qd_mean_z)
    for i in range(n):
        for a in range(3):
            work.internal[3 * i + a] = t_d * (rot[0, a] * p.qd[i, 0] + rot[1, a] * p.qd[i, 1]
                                              + rot[2, a] * p.qd[i, 2])
    nu = work.nu
    for k in range(3 * n):
        acc = 0.0
        for c in range(6):
            acc += p.pinv[k, c] * wrench[c]
        for c in range(3 * n):
            acc += p.null[k, c] * work.internal[c]
        nu[k] = acc
    for i in range(n):
        for a in range(3):
            work.mu[i, a] = (rot[a, 0] * nu[3 * i] + rot[a, 1] * nu[3 * i + 1]
                             + rot[a, 2] * nu[3 * i + 2])
        rx, ry, rz = p.attach[i, 0], p.attach[i, 1], p.attach[i, 2]
        cx, cy, cz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
        px = xl[0] + rot[0, 0] * rx + rot[0, 1] * ry + rot[0, 2] * rz
        py = xl[1] + rot[1, 0] * rx + rot[1, 1] * ry + rot[1, 2] * rz
        pz = xl[2] + rot[2, 0] * rx + rot[2, 1] * ry + rot[2, 2] * rz
        vx = vl[0] + rot[0, 0] * cx + rot[0, 1] * cy + rot[0, 2] * cz
        vy = vl[1] + rot[1, 0] * cx + rot[1, 1] * cy + rot[1, 2] * cz
        vz = vl[2] + rot[2, 0] * cx + rot[2, 1] * cy + rot[2, 2] * cz
        cable_quad_inputs(p, t, i, meas, trig, ref, work, px, py, pz, vx, vy, vz, ax, ay, az,
                          u)
    hold_integral_when_saturated(p, u, z_rate)


class RigidGeometric(Geometric):
    """Cooperative geometric control of a cable-suspended rigid body (Lee 2018)."""

    kind = "rigid_geometric"
    reads_plant = False
    label = "cooperative geometric control of a rigid payload's pose (Lee 2018)"
    section = RigidGeometricConfig
    params_type = RigidGeometricParams

    def check_plant(self, plant) -> None:
        if not plant.rigid_payload:
            raise ValueError(f"controller.kind: rigid_geometric needs a plant with a rigid "
                             f"payload (plant.model: rigid); plant.model {plant.kind!r} has "
                             f"none")

    def params(self, scenario, context):
        s = scenario
        base = super().params(s, context)
        attach = attachment_points(s)
        # the initial cable directions, from each attachment point to its quad
        ends = payload_start(s, context) + attach @ rotations(initial_attitude(s))[0].T
        rel = np.asarray(context["start_positions"], dtype=float) - ends
        dist = np.linalg.norm(rel, axis=1)
        q_start = np.where(dist[:, None] > 1e-9, rel / np.maximum(dist, 1e-9)[:, None],
                           base.qd)
        pinv, null = split_matrices(attach)
        w = float(s.controller.payload_attitude_bandwidth)
        zeta = float(s.controller.damping)
        return RigidGeometricParams(
            **{**base._asdict(), "q_start": np.ascontiguousarray(q_start)},
            attach=np.ascontiguousarray(attach), pinv=np.ascontiguousarray(pinv),
            null=np.ascontiguousarray(null), rd=rotations(design_attitude(s))[0],
            inertia=inertia_tensor(s), kRp=w * w, kWp=2.0 * zeta * w)

    def work(self, scenario, context):
        n = scenario.formation.n
        return RigidGeometricWork(force=np.zeros(3), mu=np.zeros((n, 3)),
                                  direction_error=np.zeros(n), rot=np.zeros((3, 3)),
                                  wrench=np.zeros(6), nu=np.zeros(3 * n),
                                  internal=np.zeros(3 * n))

    def control_kernel(self, plant):
        return _control


RIGID_GEOMETRIC = register(RigidGeometric())
