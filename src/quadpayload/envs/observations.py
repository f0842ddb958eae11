"""Each quad's observation (docs/learning.md, "Observations"): what its sensors measured at the
control sample, in its heading frame (its yaw about z), relative to its formation slot and the
payload, with the controller's own command.

Per quad i, 25 values: position error to its slot (3), velocity error (3), roll, pitch and yaw
error (3), Euler-angle rates (3), the payload's position relative to quad i (3), the payload's
position error (3) and velocity error (3) to its reference, and the controller's command u1..u4
as a ``thrust_torques`` action (4). Without a payload state, its 9 values are 0.

A compiled kernel over the worlds (one call per step for all of them, no numpy temporaries); its
source is a kernel source of the disk cache (core/compile_cache.py).
"""

from __future__ import annotations

import math

from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel

OBS_WIDTH = 25
OBS_NAMES = ("ex", "ey", "ez", "evx", "evy", "evz", "phi", "theta", "epsi",
             "phidot", "thetadot", "psidot", "payload_dx", "payload_dy", "payload_dz",
             "payload_ex", "payload_ey", "payload_ez", "payload_evx", "payload_evy",
             "payload_evz", "u1", "u2", "u3", "u4")


@kernel(forceinline=True)
def _heading(dx, dy, dz, c, s, out, at):
    """The world vector (dx, dy, dz) in the frame turned by the yaw (cos c, sin s) about z,
    into ``out[at:at + 3]``."""
    out[at] = c * dx + s * dy
    out[at + 1] = -s * dx + c * dy
    out[at + 2] = dz


@kernel(forceinline=True)
def observe_world(w, plant, ref, u, half_ranges, sampled, n, has_payload, command, out):
    """World w's observation ``out[w]`` (N, OBS_WIDTH) of the plant state ``plant[w]`` (its
    first n_plant values), the reference rows ``ref[w]`` (N + 1, NREF) and the controller's
    command ``command[w]`` (N, 4). With ``sampled`` (the controller has just been evaluated),
    that command is first formed from its held inputs ``u[w]`` as normalised
    ``thrust_torques`` actions (u / half-range, minus 1 on u1); else (an episode's end, where
    no sample is taken) the last one is kept."""
    for i in range(n):
        if sampled:
            for j in range(4):
                command[w, i, j] = u[w, i, j] / half_ranges[j] - (1.0 if j == 0 else 0.0)
        q = plant[w, L.NX * i: L.NX * i + L.NX]
        r = ref[w, i]
        o = out[w, i]
        psi = q[L.PSI]
        c, s = math.cos(psi), math.sin(psi)
        _heading(q[0] - r[L.R_POS], q[1] - r[L.R_POS + 1], q[2] - r[L.R_POS + 2], c, s, o, 0)
        _heading(q[6] - r[L.R_VEL], q[7] - r[L.R_VEL + 1], q[8] - r[L.R_VEL + 2], c, s, o, 3)
        o[6] = q[L.PHI]
        o[7] = q[L.THETA]
        e = psi - r[L.R_PSI]
        o[8] = math.atan2(math.sin(e), math.cos(e))   # wrapped to (-pi, pi]
        for j in range(3):
            o[9 + j] = q[9 + j]
        if has_payload:
            p = plant[w, L.NX * n: L.NX * n + L.NPAY]
            rp = ref[w, n]
            _heading(p[0] - q[0], p[1] - q[1], p[2] - q[2], c, s, o, 12)
            _heading(p[0] - rp[L.R_POS], p[1] - rp[L.R_POS + 1], p[2] - rp[L.R_POS + 2], c, s,
                     o, 15)
            _heading(p[3] - rp[L.R_VEL], p[4] - rp[L.R_VEL + 1], p[5] - rp[L.R_VEL + 2], c, s,
                     o, 18)
        else:
            for j in range(12, 21):
                o[j] = 0.0
        for j in range(4):
            o[21 + j] = command[w, i, j]


@kernel(forceinline=False)
def observe(ws, plant, ref, u, half_ranges, sampled, n, has_payload, command, out):
    """:func:`observe_world` of each world of ``ws`` (a reset's observation)."""
    for k in range(ws.shape[0]):
        observe_world(ws[k], plant, ref, u, half_ranges, sampled, n, has_payload, command, out)
