"""The rigid payload: P2's cables under a rigid body (Lee, "Geometric control of quadrotor UAVs
transporting a cable-suspended rigid body", IEEE TCST 26(1), 2018, eqs. 5-8; RotorTM's rigid
body with cables). docs/model.md, Rigid payload.

The payload is a box of mass m_L and inertia J (body frame, about its centre of mass), with
position x_0, attitude R (body to world) and body angular velocity Omega. Cable i joins quad i to
the attachment point r_i (body frame), at ``a_i = x_0 + R r_i`` moving at
``x_0' + R (Omega x r_i)``; its tension is the cable plant's tension-only law
(:func:`~quadpayload.core.plants.cable.cable_pull`), ``+T_i e_i`` on the quad and ``-T_i e_i`` at
a_i. With the translational and rotational drag, gravity and the ground (the cable plant's
contact law, :func:`~quadpayload.core.plants.cable.ground_reaction`, at each of the box's 8
corners with a quarter of its stiffness, damping and friction, so that the box resting on four
corners sinks as the point mass does):

    m_L x_0'' = -sum_i T_i e_i - c_d x_0' - m_L g e_3 + sum_c f_c + environment
    J Omega'  = R^T sum_i (R r_i) x (-T_i e_i) + R^T sum_c (R c) x f_c - c_w Omega
                - Omega x J Omega
    q'        = q (x) (0, Omega) / 2 + lambda (1 - |q|^2) q

The attitude is a unit quaternion q = (w, x, y, z), body to world: four states, whose
kinematics are polynomial (no trigonometry in the right-hand side) and which need no
re-orthonormalisation step (the engine's integrators have none): RK4 keeps |q| = 1 to round-off
at the package's steps, and the term ``lambda (1 - |q|^2) q`` pulls any drift back (Baumgarte
stabilisation of the constraint), so R(q) stays a rotation. The quads are the quadrotor model of
plants/quadrotor.py under the cable forces.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from quadpayload.config.fields import NonNegFloat, PositiveFloat, Vec3, quantity
from quadpayload.config.parts import PlantConfig
from quadpayload.core import layout as L
from quadpayload.core.dispatch import environment_forces
from quadpayload.core.numerics import kernel
from quadpayload.core.plants.cable import cable_links, cable_pull, ground_reaction
from quadpayload.core.plants.quadrotor import (
    TRIG_WIDTH,
    attitude_trig,
    initial_quad_states,
    quad_params,
    quads_derivative,
)
from quadpayload.core.stages import Diagnostic, Plant, register

QUAT_GAIN = 10.0   # lambda [1/s], the quaternion's norm stabilisation

RigidParams = namedtuple("RigidParams", [
    "n",            # quads
    "quad",         # QuadParams of every quad
    "has_payload",  # True
    "cable",        # CableLinks (plants/cable.py): cables, payload mass, drag, ground
    "inv_ml",       # 1 / payload mass [1/kg]
    "attach",       # (N, 3) attachment points, body frame [m]
    "corners",      # (8, 3) the box's corners, body frame [m] (ground contact)
    "inertia",      # (3, 3) J, body frame [kg m^2]
    "inv_inertia",  # (3, 3) J^-1 [1/(kg m^2)]
    "ang_drag",     # c_w [N m s/rad]
    "kg_c", "cg_c", "mug_c",   # ground stiffness, damping, friction per corner
])
RigidWork = namedtuple("RigidWork", ["trig", "fext", "tension", "pay_force", "torque", "rot"])


@kernel(inline="always")
def quat_rotation(w, x, y, z, rot):
    """R (3, 3), body to world, of the unit quaternion (w, x, y, z) into ``rot``."""
    rot[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    rot[0, 1] = 2.0 * (x * y - w * z)
    rot[0, 2] = 2.0 * (x * z + w * y)
    rot[1, 0] = 2.0 * (x * y + w * z)
    rot[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    rot[1, 2] = 2.0 * (y * z - w * x)
    rot[2, 0] = 2.0 * (x * z - w * y)
    rot[2, 1] = 2.0 * (y * z + w * x)
    rot[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@kernel(inline="always")
def _point(rot, r, k, wx, wy, wz):
    """World offset R r_k and its velocity R (Omega x r_k) of the body point ``r[k]``."""
    rx, ry, rz = r[k, 0], r[k, 1], r[k, 2]
    cx = wy * rz - wz * ry
    cy = wz * rx - wx * rz
    cz = wx * ry - wy * rx
    return (rot[0, 0] * rx + rot[0, 1] * ry + rot[0, 2] * rz,
            rot[1, 0] * rx + rot[1, 1] * ry + rot[1, 2] * rz,
            rot[2, 0] * rx + rot[2, 1] * ry + rot[2, 2] * rz,
            rot[0, 0] * cx + rot[0, 1] * cy + rot[0, 2] * cz,
            rot[1, 0] * cx + rot[1, 1] * cy + rot[1, 2] * cz,
            rot[2, 0] * cx + rot[2, 1] * cy + rot[2, 2] * cz)


@kernel(forceinline=True)
def rigid_forces(t, y, p, fext, tension, force, torque, rot):
    """Cable tensions [N], forces on the quads ``fext`` (N, 3) [N], the total force on the
    payload ``force`` (3,) [N, world] and the torque about its centre of mass ``torque`` (3,)
    [N m, body frame] (cables, gravity, drag, ground) and its attitude ``rot`` (3, 3) at time
    ``t`` [s]; p: :data:`RigidParams`."""
    n = p.n
    c = p.cable
    off = L.NX * n
    qo = off + L.P_QUAT
    wo = off + L.P_OMEGA
    quat_rotation(y[qo], y[qo + 1], y[qo + 2], y[qo + 3], rot)
    px, py, pz = y[off], y[off + 1], y[off + 2]
    vx, vy, vz = y[off + 3], y[off + 4], y[off + 5]
    wx, wy, wz = y[wo], y[wo + 1], y[wo + 2]
    fx = -c.drag * vx
    fy = -c.drag * vy
    fz = -c.drag * vz - c.ml * c.g
    tx = 0.0
    ty = 0.0
    tz = 0.0
    for i in range(n):
        ax, ay, az, avx, avy, avz = _point(rot, p.attach, i, wx, wy, wz)
        _, pull, ex, ey, ez = cable_pull(c, i, t, y, px + ax, py + ay, pz + az,
                                         vx + avx, vy + avy, vz + avz)
        gx, gy, gz = pull * ex, pull * ey, pull * ez
        fext[i, 0] = gx
        fext[i, 1] = gy
        fext[i, 2] = gz
        tension[i] = pull
        fx -= gx
        fy -= gy
        fz -= gz
        tx -= ay * gz - az * gy
        ty -= az * gx - ax * gz
        tz -= ax * gy - ay * gx
    if c.ground:
        for k in range(8):
            ax, ay, az, avx, avy, avz = _point(rot, p.corners, k, wx, wy, wz)
            if pz + az < 0.0:
                gx, gy, gz = ground_reaction(p.kg_c, p.cg_c, p.mug_c, pz + az,
                                             vx + avx, vy + avy, vz + avz)
                fx += gx
                fy += gy
                fz += gz
                tx += ay * gz - az * gy
                ty += az * gx - ax * gz
                tz += ax * gy - ay * gx
    force[0] = fx
    force[1] = fy
    force[2] = fz
    # world torque to the body frame (R^T), then the rotational drag
    for a in range(3):
        torque[a] = rot[0, a] * tx + rot[1, a] * ty + rot[2, a] * tz
    torque[0] -= p.ang_drag * wx
    torque[1] -= p.ang_drag * wy
    torque[2] -= p.ang_drag * wz


@kernel(forceinline=True)
def _prepare(p, y, work):
    attitude_trig(y, p.n, work.trig)


@kernel(forceinline=True)
def _forces(p, t, y, u, work):
    rigid_forces(t, y, p, work.fext, work.tension, work.pay_force, work.torque, work.rot)


@kernel(forceinline=True)
def _derivative(p, env, t, y, u, work, dy):
    n = p.n
    rigid_forces(t, y, p, work.fext, work.tension, work.pay_force, work.torque, work.rot)
    environment_forces(env, t, y, work.fext, work.pay_force)
    quads_derivative(p.quad, y, work.trig, u, work.fext, n, dy)
    off = L.NX * n
    for a in range(3):
        dy[off + a] = y[off + 3 + a]
        dy[off + 3 + a] = work.pay_force[a] * p.inv_ml
    qo = off + L.P_QUAT
    wo = off + L.P_OMEGA
    qw, qx, qy, qz = y[qo], y[qo + 1], y[qo + 2], y[qo + 3]
    wx, wy, wz = y[wo], y[wo + 1], y[wo + 2]
    k = QUAT_GAIN * (1.0 - (qw * qw + qx * qx + qy * qy + qz * qz))
    dy[qo] = 0.5 * (-qx * wx - qy * wy - qz * wz) + k * qw
    dy[qo + 1] = 0.5 * (qw * wx + qy * wz - qz * wy) + k * qx
    dy[qo + 2] = 0.5 * (qw * wy + qz * wx - qx * wz) + k * qy
    dy[qo + 3] = 0.5 * (qw * wz + qx * wy - qy * wx) + k * qz
    # Euler's equations: J Omega' = torque - Omega x J Omega
    j = p.inertia
    hx = j[0, 0] * wx + j[0, 1] * wy + j[0, 2] * wz
    hy = j[1, 0] * wx + j[1, 1] * wy + j[1, 2] * wz
    hz = j[2, 0] * wx + j[2, 1] * wy + j[2, 2] * wz
    mx = work.torque[0] - (wy * hz - wz * hy)
    my = work.torque[1] - (wz * hx - wx * hz)
    mz = work.torque[2] - (wx * hy - wy * hx)
    ji = p.inv_inertia
    dy[wo] = ji[0, 0] * mx + ji[0, 1] * my + ji[0, 2] * mz
    dy[wo + 1] = ji[1, 0] * mx + ji[1, 1] * my + ji[1, 2] * mz
    dy[wo + 2] = ji[2, 0] * mx + ji[2, 1] * my + ji[2, 2] * mz


@kernel(forceinline=True)
def _diagnostics(p, y, u, work, out):
    for i in range(p.n):
        out[i, 0] = work.tension[i]


# --- the body's geometry, shared by the plant, its checks, the figures and the cross-check -------

def box_corners(box) -> np.ndarray:
    """(8, 3) corners of the box ``box`` (length, width, height) [m], body frame; the top face's
    four (z > 0) first, counter-clockwise from (+, +)."""
    a, b, h = (0.5 * float(v) for v in box)
    xy = [(a, b), (-a, b), (-a, -b), (a, -b)]
    return np.array([(x, y, h) for x, y in xy] + [(x, y, -h) for x, y in xy])


def attachment_points(scenario) -> np.ndarray:
    """(N, 3) attachment points [m], body frame: ``plant.attachments`` or, where null, the top
    face's corners for N = 4 and N points on the circle inscribed in the top face otherwise,
    counter-clockwise like the formation's azimuths (eq. 5)."""
    s = scenario
    if s.plant.attachments is not None:
        return np.array(s.plant.attachments, dtype=float).reshape(-1, 3)
    n = s.formation.n
    a, b, h = (0.5 * float(v) for v in s.plant.box)
    if n == 4:
        return box_corners(s.plant.box)[:4]
    phi = 2.0 * np.pi * np.arange(n) / n
    rad = min(a, b)
    return np.stack([rad * np.cos(phi), rad * np.sin(phi), np.full(n, h)], axis=-1)


def inertia_tensor(scenario) -> np.ndarray:
    """(3, 3) J [kg m^2]: ``plant.inertia`` or, where null, the solid box of ``payload.mass``,
    J = m/12 diag(b^2 + h^2, a^2 + h^2, a^2 + b^2)."""
    s = scenario
    if s.plant.inertia is not None:
        return np.array(s.plant.inertia, dtype=float)
    a, b, h = (float(v) for v in s.plant.box)
    m = float(s.payload.mass)
    return m / 12.0 * np.diag([b * b + h * h, a * a + h * h, a * a + b * b])


def euler_quaternion(phi: float, theta: float, psi: float) -> np.ndarray:
    """(4,) unit quaternion (w, x, y, z) of the ZYX Euler angles [rad], R = Rz(psi) Ry(theta)
    Rx(phi) (docs/conventions.md)."""
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return np.array([cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr,
                     cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr])


def design_attitude(scenario) -> np.ndarray:
    """(4,) the payload's design quaternion: level, yawed so that quad 1's attachment point lies
    at the leader's azimuth beta_L^d (the formation is placed about the attachment points at
    this attitude, and the rigid geometric controller holds it)."""
    r0 = attachment_points(scenario)[0]
    yaw = 0.0 if math.hypot(r0[0], r0[1]) == 0.0 else math.atan2(r0[1], r0[0])
    return euler_quaternion(0.0, 0.0, float(scenario.formation.beta_leader) - yaw)


def initial_attitude(scenario) -> np.ndarray:
    """(4,) the payload's initial quaternion: ``initial.payload_attitude`` or, where null, the
    design attitude (:func:`design_attitude`)."""
    s = scenario
    if s.initial.payload_attitude is not None:
        return euler_quaternion(*s.initial.payload_attitude)
    return design_attitude(s)


def rotations(quaternions: np.ndarray) -> np.ndarray:
    """(T, 3, 3) R of (T, 4) quaternions, by the plant's own :func:`quat_rotation`."""
    q = np.asarray(quaternions, dtype=float).reshape(-1, 4)
    out = np.empty((q.shape[0], 3, 3))
    for k in range(q.shape[0]):
        quat_rotation(q[k, 0], q[k, 1], q[k, 2], q[k, 3], out[k])
    return out


def _check_body(s) -> None:
    """The rigid payload's refusals: attachment points off the box or not one per quad, an
    inertia that is not symmetric positive definite (``ValueError`` naming the key)."""
    n = s.formation.n
    if s.plant.attachments is not None:
        pts = attachment_points(s)
        if len(pts) != n:
            raise ValueError(f"plant.attachments: {len(pts)} points for formation.n = {n} "
                             f"quads; allowed: one attachment point per quad")
        half = 0.5 * np.asarray(s.plant.box, dtype=float)
        for k, r in enumerate(pts):
            if (np.abs(r) > half * (1.0 + 1e-12)).any():
                raise ValueError(
                    f"plant.attachments.{k}: {tuple(float(v) for v in r)} m lies off the body; "
                    f"allowed: on the box plant.box = {tuple(float(v) for v in s.plant.box)} m, "
                    f"|r| <= {tuple(float(v) for v in half)} m along body x, y, z")
    if s.plant.inertia is not None:
        j = np.array(s.plant.inertia, dtype=float)
        eig = np.linalg.eigvalsh(0.5 * (j + j.T))
        if not np.allclose(j, j.T, rtol=1e-12, atol=0.0) or eig.min() <= 0.0:
            raise ValueError(
                f"plant.inertia: {j.tolist()} kg m^2 is not symmetric positive definite "
                f"(eigenvalues {', '.join(f'{e:.3g}' for e in eig)}); allowed: a symmetric "
                f"3 x 3 tensor with positive eigenvalues")


class RigidPlantConfig(PlantConfig):
    """``plant`` with ``model: rigid``: the payload box, its inertia, its cables' attachment
    points and its rotational drag."""

    box: tuple[PositiveFloat, PositiveFloat, PositiveFloat] = quantity(
        (0.6, 0.6, 0.1), "m", "rigid: the payload box's length, width and height along its body "
                              "x, y, z, centred on its centre of mass; its 8 corners meet the "
                              "ground")
    inertia: tuple[Vec3, Vec3, Vec3] | None = quantity(
        None, "kg m^2", "rigid: the payload's inertia tensor about its centre of mass, body "
                        "frame, symmetric positive definite; null: a solid box of payload.mass "
                        "and plant.box")
    attachments: list[Vec3] | None = quantity(
        None, "m", "rigid: the cables' attachment points in the body frame, one per quad, on "
                   "the box (|r_k| <= box_k / 2); null: the top face's corners for N = 4, else "
                   "N points on the circle inscribed in the top face")
    angular_drag: NonNegFloat = quantity(
        0.01, "N m s/rad", "rigid: rotational air drag on the payload, torque -c_w Omega")


class RigidPlant(Plant):
    """N quadrotors and a rigid-body payload on P2's tension-only cables."""

    kind = "rigid"
    section = RigidPlantConfig
    label = "the rigid payload plant"
    params_type = RigidParams
    has_payload = True
    rigid_payload = True
    faults = ("cable",)
    forces_depend_on_inputs = False
    diagnostics = (Diagnostic("tension", units="N", long_name="cable tension"),)

    def check_scenario(self, scenario):
        _check_body(scenario)

    def cable_anchors(self, scenario):
        """The attachment points at the design attitude, R_d r_i (N, 3) [m, world frame]."""
        return attachment_points(scenario) @ rotations(design_attitude(scenario))[0].T

    def params(self, scenario, context):
        s = scenario
        j = inertia_tensor(s)
        quarter = 0.25
        return RigidParams(
            n=s.formation.n, quad=quad_params(s.quadrotor, s.plant), has_payload=True,
            cable=cable_links(s), inv_ml=1.0 / s.payload.mass,
            attach=np.ascontiguousarray(attachment_points(s)),
            corners=box_corners(s.plant.box), inertia=j, inv_inertia=np.linalg.inv(j),
            ang_drag=float(s.plant.angular_drag), kg_c=quarter * float(s.ground.stiffness),
            cg_c=quarter * float(s.ground.damping), mug_c=quarter * float(s.ground.friction))

    def work(self, scenario, context):
        n = scenario.formation.n
        return RigidWork(trig=np.zeros((n, TRIG_WIDTH)), fext=np.zeros((n, 3)),
                         tension=np.zeros(n), pay_force=np.zeros(3), torque=np.zeros(3),
                         rot=np.zeros((3, 3)))

    def n_states(self, scenario):
        return L.NX * scenario.formation.n + L.NPAY_RIGID

    def initial_states(self, scenario, context):
        """Quads as :func:`initial_quad_states`; the payload at ``initial.payload_position``
        or, where null, resting on its lowest corners on the ground (the contact's static sink,
        m_L g / k_g) under the quads' centroid; attitude :func:`initial_attitude`, at rest."""
        s = scenario
        y0 = np.zeros(self.n_states(s))
        y0[:L.NX * s.formation.n] = initial_quad_states(s, context)
        off = L.NX * s.formation.n
        q = initial_attitude(s)
        y0[off + L.P_QUAT:off + L.P_QUAT + 4] = q
        if s.initial.payload_position is not None:
            y0[off:off + 3] = s.initial.payload_position
        else:
            y0[off:off + 2] = np.asarray(context["start_positions"])[:, :2].mean(axis=0)
            if s.ground.enabled:
                lowest = (rotations(q)[0] @ box_corners(s.plant.box).T)[2].min()
                y0[off + 2] = -lowest - s.payload.mass * s.quadrotor.gravity / s.ground.stiffness
        return y0

    def prepare_kernel(self):
        return _prepare

    def forces_kernel(self):
        return _forces

    def derivative_kernel(self):
        return _derivative

    def diagnostics_kernel(self):
        return _diagnostics


RIGID = register(RigidPlant())
