"""Sliding surfaces, eqs. 12-13, with the channel pairing of SPEC R7 and the gains of R8.

Channel pairing (R7): by default s2 <-> (y, phi, u2) and s3 <-> (x, theta, u3), keeping the
paper's input numbering; the printed pairing s2 <-> (x, phi, u2), s3 <-> (y, theta, u3) is a
switch. The angle of s2 is always phi (driven by u2), that of s3 always theta (u3); only the
position axes swap.
"""

from __future__ import annotations

import math

from .. import layout as L
from ..numerics import kernel


def coupled_surface_gains(lam: float, k: float) -> tuple[float, float, float, float]:
    """Gains (a1, a2, a3, a4) of a coupled surface ``s = a1 e' + a2 e + a3 z' + a4 z`` (SPEC R8).

    For a channel with ``p'' ~ k zeta`` at hover, on s = 0 the position error obeys
    ``a3 E''' + a4 E'' + k a1 E' + k a2 E = 0``; a triple pole at -lam with a3 = 1 gives

        a3 = 1,  a4 = 3 lam,  a1 = 3 lam^2 / k,  a2 = lam^3 / k.
    """
    if lam <= 0.0:
        raise ValueError(f"lambda: must be > 0, got {lam}")
    if k == 0.0:
        raise ValueError("the channel's hover coupling k is zero: no surface gains exist")
    return 3.0 * lam**2 / k, lam**3 / k, 1.0, 3.0 * lam


def hover_couplings(g: float, psi: float, s_y: float, pairing: str) -> tuple[float, float]:
    """k = d(p'')/d(zeta) at hover for the s2 and s3 channels (SPEC §5 linearisation).

    ``x'' ~ g (cos psi theta + sin psi phi)``, ``y'' ~ g (sin psi theta + s_y cos psi phi)``.
    Standard pairing: s2 = (y, phi) -> s_y g cos psi; s3 = (x, theta) -> g cos psi.
    Paper pairing: s2 = (x, phi) -> g sin psi; s3 = (y, theta) -> g sin psi (zero at psi = 0,
    which is why no gains stabilise it there, R7).
    """
    if pairing == "standard":
        return s_y * g * math.cos(psi), g * math.cos(psi)
    return g * math.sin(psi), g * math.sin(psi)


@kernel(inline="always")
def position_axis(channel, pairing):
    """World axis (0 = x, 1 = y) of the position in surface s2 (channel 0) or s3 (channel 1)."""
    if pairing == 0:
        return 1 if channel == 0 else 0
    return 0 if channel == 0 else 1


@kernel(inline="always")
def tracking_errors(y, refs, n, e_pos, e_vel):
    """Position and velocity errors, desired - actual (SPEC convention), for every quad [m, m/s]."""
    for i in range(n):
        b = L.NX * i
        for a in range(3):
            e_pos[i, a] = refs[i, L.R_POS + a] - y[b + a]
            e_vel[i, a] = refs[i, L.R_VEL + a] - y[b + 6 + a]


@kernel(inline="always")
def surfaces_and_brackets(q, ref, e_pos, e_vel, cp, out_s, out_b):
    """Surfaces s1..s4 (eq. 13) of one quad and the f-free parts of the brackets of eq. 15.

    ``out_b[k]`` holds everything inside the brace of u_k except the terms with f:
    ``b1 = a11 z''_d + a12 e_z' + eta1 s1``,
    ``b2 = a21 p''_d + a22 e_p' + a23 zeta''_d + a24 e_zeta' + eta2 s2`` (likewise b3),
    ``b4 = a41 psi''_d + a42 e_psi' + eta4 s4`` (a41 restored, SPEC §7). Desired roll and pitch
    are zero with zero derivatives; errors are desired - actual.
    """
    a = L.CP_A
    pairing = int(cp[L.CP_PAIRING])
    e_psi = ref[L.R_PSI] - q[L.PSI]
    e_psi_dot = ref[L.R_PSID] - q[L.PSID]
    out_s[0] = cp[a + 0] * e_vel[2] + cp[a + 1] * e_pos[2]
    out_b[0] = cp[a + 0] * ref[L.R_ACC + 2] + cp[a + 1] * e_vel[2] + cp[L.CP_ETA] * out_s[0]
    for ch in range(2):
        ax = position_axis(ch, pairing)
        ang = L.PHI if ch == 0 else L.THETA
        e_ang = -q[ang]
        e_ang_dot = -q[ang + 6]
        base = a + 4 * (ch + 1)
        s = (cp[base] * e_vel[ax] + cp[base + 1] * e_pos[ax] + cp[base + 2] * e_ang_dot
             + cp[base + 3] * e_ang)
        out_s[ch + 1] = s
        out_b[ch + 1] = (cp[base] * ref[L.R_ACC + ax] + cp[base + 1] * e_vel[ax]
                         + cp[base + 3] * e_ang_dot + cp[L.CP_ETA + ch + 1] * s)
    out_s[3] = cp[a + 12] * e_psi_dot + cp[a + 13] * e_psi
    out_b[3] = cp[a + 12] * ref[L.R_PSIDD] + cp[a + 13] * e_psi_dot + cp[L.CP_ETA + 3] * out_s[3]


@kernel(inline="always")
def lumped(f, cp, k):
    """Lumped dynamics seen by surface k (0-based): a11 f1, a21 f2 + a23 f3, a31 f4 + a33 f5,
    a41 f6 (SPEC R12 "Identifiability")."""
    a = L.CP_A
    if k == 0:
        return cp[a] * f[0]
    if k == 1:
        return cp[a + 4] * f[1] + cp[a + 6] * f[2]
    if k == 2:
        return cp[a + 8] * f[3] + cp[a + 10] * f[4]
    return cp[a + 12] * f[5]
