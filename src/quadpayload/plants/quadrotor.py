"""Quadrotor rigid-body model, paper eq. 1 / eq. 9, in the affine form of eqs. 10-11.

One implementation serves the plant and every controller's model: the plant's accelerations are
``f + g u`` with the terms of :func:`affine_terms`, and the controllers call the same function with
their own parameter vector (true or nominal) and their own idea of the external force.
"""

from __future__ import annotations

import math

from .. import layout as L
from ..numerics import kernel, sincos
from ..simd import load4, store4


@kernel(inline="always")
def rotor_forces(u, qp):
    """Invert eq. 2: rotor thrusts F1..F4 [N] from u1 (N), u2, u3 (N), u4 (N m)."""
    d_sum = u[3] * qp[L.QP_B] / qp[L.QP_D]      # -F1 + F2 - F3 + F4
    f13 = 0.5 * (u[0] - d_sum)
    f24 = 0.5 * (u[0] + d_sum)
    return (0.5 * (f13 - u[2]), 0.5 * (f24 - u[1]), 0.5 * (f13 + u[2]), 0.5 * (f24 + u[1]))


@kernel(inline="always")
def omega_r(u, qp):
    """Residual rotor speed Omega_r [rad/s] (SPEC R3).

    Mode 0 (default): 0, the paper's statement that gyroscopic effects cancel. Mode 1:
    ``-w1 + w2 - w3 + w4`` with ``w_k = sqrt(F_k / b)`` and F_k from inverting eq. 2 (negative
    thrusts clipped at 0).
    """
    if qp[L.QP_OMEGA] == 0.0:
        return 0.0
    f1, f2, f3, f4 = rotor_forces(u, qp)
    b = qp[L.QP_B]
    return (-math.sqrt(max(f1, 0.0) / b) + math.sqrt(max(f2, 0.0) / b)
            - math.sqrt(max(f3, 0.0) / b) + math.sqrt(max(f4, 0.0) / b))


# attitude trig row of one quad (work.trig[i]): cosines in lanes 0-2, sines in lanes 4-6 (lanes
# 3 and 7 hold the trig of xdot, a by-product of the four-lane evaluation, and are never read)
TRIG_WIDTH = 8
C_PHI, C_THETA, C_PSI = 0, 1, 2
S_PHI, S_THETA, S_PSI = 4, 5, 6


@kernel()
def attitude_trig(y, n, trig):
    """cos and sin of every quad's roll, pitch and yaw into ``trig[i]`` (layout ``C_*``,
    ``S_*``). Computed once per right-hand-side evaluation and shared by the plant and the
    controller, which see the same state.

    One four-lane :func:`~quadpayload.numerics.sincos` per quad on ``(phi, theta, psi, xdot)``,
    loaded straight from the state (the y slice must be contiguous). Three scalar sincos per
    quad would cost as much as the rest of the rigid-body model; gathering the 3N angles into a
    padded buffer for one vectorised loop took 20 ns per quad, this takes 16.
    """
    for i in range(n):
        s, c = sincos(load4(y, L.NX * i + L.PHI))
        row = trig[i]
        store4(row, C_PHI, c)
        store4(row, S_PHI, s)


@kernel(inline="always")
def affine_terms(q, cs, u1, fx_ext, fy_ext, fz_ext, om, qp):
    """Drift terms and input gains of eqs. 10-11 for one quad (SPEC §5, R2, R7).

    Parameters
    ----------
    q : (12,) state of the quad (layout ``X..PSID``).
    cs : (8,) its attitude trig row from :func:`attitude_trig`.
    u1 : total thrust [N]; the horizontal accelerations contain it (so u1 comes first).
    fx_ext, fy_ext, fz_ext : external force on the quad, world frame [N]
        (P1: (-F_x, -F_y, +F_z) of eq. 8; P2: the cable force).
    om : Omega_r [rad/s] (R3).
    qp : quadrotor parameter vector (layout ``QP_*``).

    Returns
    -------
    (f_z, f_y, f_phi, f_x, f_theta, f_psi, g1, g3, g5, g6, r_x, r_y) with
    ``zddot = f_z + g1 u1``, ``yddot = f_y``, ``phiddot = f_phi + g3 u2``, ``xddot = f_x``,
    ``thetaddot = f_theta + g5 u3``, ``psiddot = f_psi + g6 u4``. In the standard pairing (R7)
    these are the SPEC's f1..f6 in order. f_x and f_y contain u1 (eq. 11); ``r_x = df_x/du1``
    and ``r_y = df_y/du1`` let a controller evaluate them before it knows u1.
    """
    inv_m = qp[L.QP_INV_M]
    arm = qp[L.QP_ARM]
    ix = qp[L.QP_IX]
    iy = qp[L.QP_IY]
    iz = qp[L.QP_IZ]
    inv_ix = qp[L.QP_INV_IX]
    inv_iy = qp[L.QP_INV_IY]
    inv_iz = qp[L.QP_INV_IZ]
    cphi = cs[C_PHI]
    sphi = cs[S_PHI]
    cth = cs[C_THETA]
    sth = cs[S_THETA]
    cpsi = cs[C_PSI]
    spsi = cs[S_PSI]
    phid = q[L.PHID]
    thd = q[L.THETAD]
    psid = q[L.PSID]
    f_z = -qp[L.QP_G] + (fz_ext - qp[L.QP_K3] * q[L.ZD]) * inv_m
    r_x = (cphi * sth * cpsi + sphi * spsi) * inv_m
    # R2: s_y = -1 is the ZYX rotation; the paper prints +1
    r_y = (cphi * sth * spsi + qp[L.QP_SY] * sphi * cpsi) * inv_m
    f_x = r_x * u1 + (fx_ext - qp[L.QP_K1] * q[L.XD]) * inv_m
    f_y = r_y * u1 + (fy_ext - qp[L.QP_K2] * q[L.YD]) * inv_m
    f_phi = (thd * psid * (iy - iz) + qp[L.QP_JR] * thd * om - qp[L.QP_K4] * arm * phid) * inv_ix
    f_theta = (psid * phid * (iz - ix) + qp[L.QP_JR] * phid * om
               - qp[L.QP_K5] * arm * thd) * inv_iy
    f_psi = (phid * thd * (ix - iy) - qp[L.QP_K6] * psid) * inv_iz
    return (f_z, f_y, f_phi, f_x, f_theta, f_psi,
            cphi * cth * inv_m, arm * inv_ix, arm * inv_iy, inv_iz, r_x, r_y)


@kernel(inline="always")
def quad_derivative(q, cs, u, fx_ext, fy_ext, fz_ext, qp, dq):
    """Time derivative of one quad's state under eq. 9 (eq. 1 plus an external force)."""
    om = omega_r(u, qp)
    f_z, f_y, f_phi, f_x, f_theta, f_psi, g1, g3, g5, g6, _, _ = affine_terms(
        q, cs, u[0], fx_ext, fy_ext, fz_ext, om, qp)
    for k in range(6):
        dq[k] = q[6 + k]
    dq[L.XD] = f_x
    dq[L.YD] = f_y
    dq[L.ZD] = f_z + g1 * u[0]
    dq[L.PHID] = f_phi + g3 * u[1]
    dq[L.THETAD] = f_theta + g5 * u[2]
    dq[L.PSID] = f_psi + g6 * u[3]
