"""P2, a physically consistent cable plant (SPEC §4; not in the paper).

A point-mass payload with its own six states hangs from N massless cables of rest length L,
each a stiff, tension-only spring-damper attached at the quads' centres of mass:

    T_i = max(0, k_c (d_i - L) + c_c d_i')  if d_i > L, else 0 (slack),

force ``+T_i e_i`` on quad i (``e_i`` the unit vector from the quad to the payload) and
``-sum_i T_i e_i - m_L g z`` on the payload, plus linear air drag and, optionally, a stiff,
damped ground contact at z = 0 with viscous friction, on which the payload starts at rest.
The quads have no ground contact.
"""

from __future__ import annotations

import math

from .. import layout as L
from ..numerics import kernel


@kernel()
def cable_forces(y, sy, fext, tension, payload_force):
    """Cable tensions [N], forces on the quads ``fext`` (N, 3) [N] and the total force on the
    payload ``payload_force`` (3,) [N] (cables, gravity, drag, ground)."""
    n = fext.shape[0]
    off = L.NX * n
    length = sy[L.SY_L]
    kc = sy[L.SY_KC]
    cc = sy[L.SY_CC]
    px, py, pz = y[off], y[off + 1], y[off + 2]
    vx, vy, vz = y[off + 3], y[off + 4], y[off + 5]
    total_x = 0.0
    total_y = 0.0
    total_z = 0.0
    for i in range(n):
        b = L.NX * i
        dx = px - y[b + L.X]
        dy = py - y[b + L.Y]
        dz = pz - y[b + L.Z]
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        t = 0.0
        if d > length:
            ex, ey, ez = dx / d, dy / d, dz / d
            d_dot = (ex * (vx - y[b + L.XD]) + ey * (vy - y[b + L.YD])
                     + ez * (vz - y[b + L.ZD]))
            t = max(0.0, kc * (d - length) + cc * d_dot)
            fext[i, 0] = t * ex
            fext[i, 1] = t * ey
            fext[i, 2] = t * ez
            total_x += fext[i, 0]
            total_y += fext[i, 1]
            total_z += fext[i, 2]
        else:
            fext[i, 0] = 0.0
            fext[i, 1] = 0.0
            fext[i, 2] = 0.0
        tension[i] = t
    drag = sy[L.SY_DRAG]
    payload_force[0] = -total_x - drag * vx
    payload_force[1] = -total_y - drag * vy
    payload_force[2] = -total_z - drag * vz - sy[L.SY_ML] * sy[L.SY_G]
    if sy[L.SY_GROUND] != 0.0 and pz < 0.0:
        payload_force[2] += max(0.0, -sy[L.SY_KG] * pz - sy[L.SY_CG] * vz)
        payload_force[0] -= sy[L.SY_MUG] * vx
        payload_force[1] -= sy[L.SY_MUG] * vy


@kernel()
def cable_potential_energy(y, sy, n):
    """Elastic energy stored in the taut cables, sum of k_c (d_i - L)^2 / 2 [J]."""
    off = L.NX * n
    energy = 0.0
    for i in range(n):
        b = L.NX * i
        d = math.sqrt((y[off] - y[b]) ** 2 + (y[off + 1] - y[b + 1]) ** 2
                      + (y[off + 2] - y[b + 2]) ** 2)
        if d > sy[L.SY_L]:
            energy += 0.5 * sy[L.SY_KC] * (d - sy[L.SY_L]) ** 2
    return energy
