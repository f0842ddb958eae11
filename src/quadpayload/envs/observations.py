"""Each quad's observation (docs/learning.md, "Observations"): what its sensors measured at the
control sample, in its heading frame (its yaw about z), relative to its formation slot and the
payload, with the controller's own command.

Per quad i, 25 values: position error to its slot (3), velocity error (3), roll, pitch and yaw
error (3), Euler-angle rates (3), the payload's position relative to quad i (3), the payload's
position error (3) and velocity error (3) to its reference, and the controller's command u1..u4
as a ``thrust_torques`` action (4). Without a payload state, its 9 values are 0.
"""

from __future__ import annotations

import numpy as np

from quadpayload.core import layout as L

OBS_WIDTH = 25
OBS_NAMES = ("ex", "ey", "ez", "evx", "evy", "evz", "phi", "theta", "epsi",
             "phidot", "thetadot", "psidot", "payload_dx", "payload_dy", "payload_dz",
             "payload_ex", "payload_ey", "payload_ez", "payload_evx", "payload_evy",
             "payload_evz", "u1", "u2", "u3", "u4")


def heading_frame(v: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """World vectors ``v`` (..., 3) in the frame turned by yaw ``psi`` (...) about z."""
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1],
                     v[..., 2]], axis=-1)


def observe(plant: np.ndarray, ref: np.ndarray, command: np.ndarray, n: int,
            has_payload: bool) -> np.ndarray:
    """(W, N, OBS_WIDTH) of the measured plant states ``plant`` (W, n_plant), the reference rows
    ``ref`` (W, N + 1, NREF) and the controller's normalised command ``command`` (W, N, 4)."""
    q = plant[:, :L.NX * n].reshape(plant.shape[0], n, L.NX)
    rq = ref[:, :n]
    psi = q[..., L.PSI]
    out = np.zeros((plant.shape[0], n, OBS_WIDTH))
    out[..., 0:3] = heading_frame(q[..., 0:3] - rq[..., L.R_POS:L.R_POS + 3], psi)
    out[..., 3:6] = heading_frame(q[..., 6:9] - rq[..., L.R_VEL:L.R_VEL + 3], psi)
    out[..., 6] = q[..., L.PHI]
    out[..., 7] = q[..., L.THETA]
    out[..., 8] = np.angle(np.exp(1j * (psi - rq[..., L.R_PSI])))
    out[..., 9:12] = q[..., 9:12]
    if has_payload:
        p = plant[:, L.NX * n: L.NX * n + L.NPAY][:, None, :]
        rp = ref[:, n][:, None, :]
        out[..., 12:15] = heading_frame(p[..., 0:3] - q[..., 0:3], psi)
        out[..., 15:18] = heading_frame(np.broadcast_to(
            p[..., 0:3] - rp[..., L.R_POS:L.R_POS + 3], q[..., 0:3].shape), psi)
        out[..., 18:21] = heading_frame(np.broadcast_to(
            p[..., 3:6] - rp[..., L.R_VEL:L.R_VEL + 3], q[..., 0:3].shape), psi)
    out[..., 21:25] = command
    return out
