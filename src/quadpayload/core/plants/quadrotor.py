"""Quadrotor rigid-body model, paper eq. 1 / eq. 9, in the affine form of eqs. 10-11.

One implementation serves the plant and every controller's model: the plant's accelerations are
``f + g u`` with the terms of :func:`affine_terms`, and the controllers call the same function with
their own parameter vector (true or nominal) and their own idea of the external force.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel, sincos
from quadpayload.core.simd import load4, store4

# quadrotor parameters, one bundle for the plant and one for a controller's nominal model [SI]
QuadParams = namedtuple("QuadParams", [
    "m",        # mass [kg]
    "g",        # gravity [m/s^2]
    "jr",       # rotor inertia J_r [N s^2/rad]
    "arm",      # arm length l [m]
    "ix", "iy", "iz",    # inertia [N s^2/rad]
    "k1", "k2", "k3",    # translational drag [N s/m]
    "k4", "k5", "k6",    # rotational drag [N s/rad] (K4, K5 multiplied by l in eq. 1; K6 not)
    "b",        # lift coefficient [N s^2]
    "d",        # force-to-moment factor
    "b_over_d", "d_over_b",   # eq. 2's yaw factor and its inverse [1/m, m]
    "s_y",      # R2: sign of the sin(phi)cos(psi) term in y-acceleration (-1 rotation, +1 printed)
    "rotor_speeds",      # R3: False -> Omega_r = 0, True -> Omega_r from rotor speeds
    "inv_m", "inv_ix", "inv_iy", "inv_iz",   # reciprocals: the hot path multiplies
])


def quad_params(p, plant) -> QuadParams:
    """The bundle of a :class:`~quadpayload.config.schema.QuadrotorParams` under the plant options
    ``plant`` (:class:`~quadpayload.config.parts.PlantConfig`: R2 ``y_sign``, R3 ``omega_r``)."""
    k1, k2, k3 = (float(v) for v in p.drag_translational)
    k4, k5, k6 = (float(v) for v in p.drag_rotational)
    return QuadParams(
        m=float(p.mass), g=float(p.gravity), jr=float(p.rotor_inertia),
        arm=float(p.arm_length), ix=float(p.ix), iy=float(p.iy), iz=float(p.iz),
        k1=k1, k2=k2, k3=k3, k4=k4, k5=k5, k6=k6, b=float(p.lift_coefficient),
        d=float(p.moment_factor), b_over_d=float(p.lift_coefficient / p.moment_factor),
        d_over_b=float(p.moment_factor / p.lift_coefficient),
        s_y=-1.0 if plant.y_sign == "rotation" else 1.0, rotor_speeds=plant.omega_r != "zero",
        inv_m=1.0 / p.mass, inv_ix=1.0 / p.ix, inv_iy=1.0 / p.iy, inv_iz=1.0 / p.iz)


@kernel(inline="always")
def rotor_forces(u, qp):
    """Invert eq. 2: rotor thrusts F1..F4 [N] from u1 (N), u2, u3 (N), u4 (N m); ``qp`` has
    ``b_over_d`` = b/d (a QuadParams or an actuators bundle)."""
    d_sum = u[3] * qp.b_over_d      # -F1 + F2 - F3 + F4
    f13 = 0.5 * (u[0] - d_sum)
    f24 = 0.5 * (u[0] + d_sum)
    return (0.5 * (f13 - u[2]), 0.5 * (f24 - u[1]), 0.5 * (f13 + u[2]), 0.5 * (f24 + u[1]))


@kernel(inline="always")
def rotor_inputs(f1, f2, f3, f4, qp):
    """Eq. 2: (u1, u2, u3, u4) of the rotor thrusts F1..F4 [N]; ``qp`` has ``d_over_b`` = d/b
    [m]."""
    return (f1 + f2 + f3 + f4, f4 - f2, f3 - f1, qp.d_over_b * (-f1 + f2 - f3 + f4))


@kernel(inline="always")
def omega_r(u, qp):
    """Residual rotor speed Omega_r [rad/s] (errata R3).

    Mode 0 (default): 0, the paper's statement that gyroscopic effects cancel. Mode 1:
    ``-w1 + w2 - w3 + w4`` with ``w_k = sqrt(F_k / b)`` and F_k from inverting eq. 2 (negative
    thrusts clipped at 0).
    """
    if not qp.rotor_speeds:
        return 0.0
    f1, f2, f3, f4 = rotor_forces(u, qp)
    b = qp.b
    return (-math.sqrt(max(f1, 0.0) / b) + math.sqrt(max(f2, 0.0) / b)
            - math.sqrt(max(f3, 0.0) / b) + math.sqrt(max(f4, 0.0) / b))


# attitude trig row of one quad (work.trig[i]): cosines in lanes 0-2, sines in lanes 4-6 (lanes
# 3 and 7 hold the trig of xdot, a by-product of the four-lane evaluation, and are never read)
TRIG_WIDTH = 8
C_PHI, C_THETA, C_PSI = 0, 1, 2
S_PHI, S_THETA, S_PSI = 4, 5, 6


@kernel(forceinline=True)
def attitude_trig(y, n, trig):
    """cos and sin of every quad's roll, pitch and yaw into ``trig[i]`` (layout ``C_*``,
    ``S_*``). Computed once per right-hand-side evaluation and shared by the plant and the
    controller, which see the same state.

    One four-lane :func:`~quadpayload.core.numerics.sincos` per quad on ``(phi, theta, psi, xdot)``,
    loaded straight from the state (the y slice must be contiguous). Three scalar sincos per
    quad would cost as much as the rest of the rigid-body model, and gathering the 3N angles
    into a padded buffer for one vectorised loop costs more than this direct load.
    """
    for i in range(n):
        s, c = sincos(load4(y, L.NX * i + L.PHI))
        row = trig[i]
        store4(row, C_PHI, c)
        store4(row, S_PHI, s)


@kernel(inline="always")
def affine_terms(q, cs, u1, fx_ext, fy_ext, fz_ext, om, qp):
    """Drift terms and input gains of eqs. 10-11 for one quad (errata, affine form, R2, R7).

    Parameters
    ----------
    q : (12,) state of the quad (layout ``X..PSID``).
    cs : (8,) its attitude trig row from :func:`attitude_trig`.
    u1 : total thrust [N]; the horizontal accelerations contain it (so u1 comes first).
    fx_ext, fy_ext, fz_ext : external force on the quad, world frame [N]
        (P1: (-F_x, -F_y, +F_z) of eq. 8; P2: the cable force).
    om : Omega_r [rad/s] (R3).
    qp : :data:`QuadParams` (true or nominal).

    Returns
    -------
    (f_z, f_y, f_phi, f_x, f_theta, f_psi, g1, g3, g5, g6, r_x, r_y) with
    ``zddot = f_z + g1 u1``, ``yddot = f_y``, ``phiddot = f_phi + g3 u2``, ``xddot = f_x``,
    ``thetaddot = f_theta + g5 u3``, ``psiddot = f_psi + g6 u4``. In the standard pairing (R7)
    these are f1..f6 in order (errata, affine form). f_x and f_y contain u1 (eq. 11);
    ``r_x = df_x/du1`` and ``r_y = df_y/du1`` let a controller evaluate them before it knows u1.
    """
    inv_m = qp.inv_m
    arm = qp.arm
    ix = qp.ix
    iy = qp.iy
    iz = qp.iz
    inv_ix = qp.inv_ix
    inv_iy = qp.inv_iy
    inv_iz = qp.inv_iz
    cphi = cs[C_PHI]
    sphi = cs[S_PHI]
    cth = cs[C_THETA]
    sth = cs[S_THETA]
    cpsi = cs[C_PSI]
    spsi = cs[S_PSI]
    phid = q[L.PHID]
    thd = q[L.THETAD]
    psid = q[L.PSID]
    f_z = -qp.g + (fz_ext - qp.k3 * q[L.ZD]) * inv_m
    r_x = (cphi * sth * cpsi + sphi * spsi) * inv_m
    # R2: s_y = -1 is the ZYX rotation; the paper prints +1
    r_y = (cphi * sth * spsi + qp.s_y * sphi * cpsi) * inv_m
    f_x = r_x * u1 + (fx_ext - qp.k1 * q[L.XD]) * inv_m
    f_y = r_y * u1 + (fy_ext - qp.k2 * q[L.YD]) * inv_m
    f_phi = (thd * psid * (iy - iz) + qp.jr * thd * om - qp.k4 * arm * phid) * inv_ix
    f_theta = (psid * phid * (iz - ix) + qp.jr * phid * om
               - qp.k5 * arm * thd) * inv_iy
    f_psi = (phid * thd * (ix - iy) - qp.k6 * psid) * inv_iz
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


@kernel(inline="always")
def quads_derivative(qp, y, trig, u, fext, n, dy):
    """Rates of the N quads' states (``dy[:12 N]``) under inputs u (N, 4) and the external
    forces fext (N, 3) [N, world frame]; trig: the attitude trig rows of y."""
    for i in range(n):
        b = L.NX * i
        quad_derivative(y[b: b + L.NX], trig[i], u[i], fext[i, 0], fext[i, 1], fext[i, 2], qp,
                        dy[b: b + L.NX])


def initial_quad_states(scenario, context):
    """(12 N,) initial quad states: ``initial.quad_positions`` or, where null, at rest on the
    ground under the formation positions at t = 0 (``context["start_positions"]``); yaw
    ``initial.quad_yaw``, everything else zero."""
    n = scenario.formation.n
    y0 = np.zeros(L.NX * n)
    quads = y0.reshape(n, L.NX)   # a view: one row per quad
    quads[:, 0:3] = context["start_positions"]
    quads[:, L.PSI] = scenario.initial.quad_yaw
    return y0
