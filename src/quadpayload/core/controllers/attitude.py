"""The thrust-vector and attitude pieces that the baseline controllers (geometric.py, pid.py)
share: from a desired force on a quad (world frame) to u1 and a desired attitude, and from
desired angular accelerations to u2..u4 through eq. 1.

Eq. 1 writes the rotational dynamics in the Euler angles themselves: ``phi'' = f_phi + (l/I_x)
u2``, ``theta'' = f_theta + (l/I_y) u3``, ``psi'' = f_psi + u4/I_z`` (affine form, eqs. 10-11),
and the thrust acts along ``b3 = R e3`` with ``R = Rz(psi) Ry(theta) Rx(phi)`` (ZYX, R2's
rotation sign). :func:`attitude_inputs` inverts the first three; :func:`body_thrust` projects a
desired force on b3 (Lee et al.'s ``f = F . R e3``).
"""

from __future__ import annotations

import math

from quadpayload.core.numerics import kernel
from quadpayload.core.plants.quadrotor import (
    C_PHI,
    C_PSI,
    C_THETA,
    S_PHI,
    S_PSI,
    S_THETA,
    affine_terms,
)


@kernel(inline="always")
def body_thrust(q, cs, fx, fy, fz, qp):
    """u1 [N]: the desired force (fx, fy, fz) [N, world] projected on the quad's thrust axis
    b3, as eq. 1 has it (``(m r_x, m r_y, cos phi cos theta)`` of :func:`affine_terms`)."""
    _, _, _, _, _, _, g1, _, _, _, r_x, r_y = affine_terms(q, cs, 0.0, 0.0, 0.0, 0.0, 0.0, qp)
    return qp.m * (r_x * fx + r_y * fy + g1 * fz)


@kernel(inline="always")
def tilt_from_force(fx, fy, fz, psi):
    """Roll and pitch [rad] that point b3 along the force (fx, fy, fz) at yaw ``psi`` [rad]:
    with ``b3 = (c_phi s_theta c_psi + s_phi s_psi, c_phi s_theta s_psi - s_phi c_psi,
    c_phi c_theta)``, ``sin phi = (fx s_psi - fy c_psi) / |f|`` and
    ``tan theta = (fx c_psi + fy s_psi) / fz``."""
    norm = math.sqrt(fx * fx + fy * fy + fz * fz)
    if norm <= 0.0:
        return 0.0, 0.0
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    s = (fx * spsi - fy * cpsi) / norm
    phi = math.asin(max(-1.0, min(1.0, s)))
    theta = math.atan2(fx * cpsi + fy * spsi, fz)
    return phi, theta


@kernel(inline="always")
def so3_attitude_error(cs, fx, fy, fz, psi_d):
    """Lee's attitude error ``e_R = (R_d^T R - R^T R_d)^v / 2`` (3 components, rad at small
    errors, body frame) between the quad's R (from its trig row ``cs``) and the desired frame
    R_d = [b1d, b2d, b3d]: b3d along the desired force, b1d the projection of the heading
    (cos psi_d, sin psi_d, 0) on the plane normal to b3d (Lee, Leok, McClamroch 2010)."""
    norm = math.sqrt(fx * fx + fy * fy + fz * fz)
    if norm <= 0.0:
        b3x, b3y, b3z = 0.0, 0.0, 1.0
    else:
        b3x, b3y, b3z = fx / norm, fy / norm, fz / norm
    hx, hy = math.cos(psi_d), math.sin(psi_d)
    # b2d = b3d x heading, normalised; b1d = b2d x b3d
    b2x, b2y, b2z = -b3z * hy, b3z * hx, b3x * hy - b3y * hx
    n2 = math.sqrt(b2x * b2x + b2y * b2y + b2z * b2z)
    b2x, b2y, b2z = b2x / n2, b2y / n2, b2z / n2
    b1x, b1y, b1z = b2y * b3z - b2z * b3y, b2z * b3x - b2x * b3z, b2x * b3y - b2y * b3x
    cph, sph = cs[C_PHI], cs[S_PHI]
    cth, sth = cs[C_THETA], cs[S_THETA]
    cps, sps = cs[C_PSI], cs[S_PSI]
    # columns of R = Rz Ry Rx
    r1x, r1y, r1z = cps * cth, sps * cth, -sth
    r2x, r2y, r2z = cps * sth * sph - sps * cph, sps * sth * sph + cps * cph, cth * sph
    r3x, r3y, r3z = cps * sth * cph + sps * sph, sps * sth * cph - cps * sph, cth * cph
    # M = R_d^T R: M[j, k] = b_j . r_k; e_R = (M[2,1] - M[1,2], M[0,2] - M[2,0],
    # M[1,0] - M[0,1]) / 2
    m21 = b3x * r2x + b3y * r2y + b3z * r2z
    m12 = b2x * r3x + b2y * r3y + b2z * r3z
    m02 = b1x * r3x + b1y * r3y + b1z * r3z
    m20 = b3x * r1x + b3y * r1y + b3z * r1z
    m10 = b2x * r1x + b2y * r1y + b2z * r1z
    m01 = b1x * r2x + b1y * r2y + b1z * r2z
    return 0.5 * (m21 - m12), 0.5 * (m02 - m20), 0.5 * (m10 - m01)


@kernel(inline="always")
def attitude_inputs(q, cs, acc_phi, acc_theta, acc_psi, qp, cancel_drift):
    """u2, u3, u4 that give the Euler-angle accelerations (acc_phi, acc_theta, acc_psi)
    [rad/s^2] under eq. 1: ``u2 = (I_x/l)(acc_phi - f_phi)``, ``u3 = (I_y/l)(acc_theta -
    f_theta)``, ``u4 = I_z (acc_psi - f_psi)``; without ``cancel_drift`` the drift terms f
    (gyroscopic coupling and rotational drag) are left to the feedback (f = 0 in the
    formulas)."""
    f_phi = 0.0
    f_theta = 0.0
    f_psi = 0.0
    if cancel_drift:
        _, _, f_phi, _, f_theta, f_psi, _, _, _, _, _, _ = affine_terms(
            q, cs, 0.0, 0.0, 0.0, 0.0, 0.0, qp)
    return ((acc_phi - f_phi) * qp.ix / qp.arm, (acc_theta - f_theta) * qp.iy / qp.arm,
            (acc_psi - f_psi) * qp.iz)
