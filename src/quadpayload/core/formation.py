"""Formation geometry (paper eqs. 3-7, errata R0a, R0b) and the smooth start; the leader's
trajectories are in :mod:`quadpayload.core.trajectories`.

The formation is rigid: every quad's desired x-y position is the leader's plus a constant offset,
so every desired velocity and acceleration is the leader's, analytically (errata, formation). The
offsets come from :func:`formation_offsets`, the one implementation of eqs. 3, 5, 6 and 7 that both
the public vectorised API and the compiled kernels use.
"""

from __future__ import annotations

import math

import numpy as np

from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel
from quadpayload.core.trajectories.base import leader_state


def formation_angles(n: int, beta_leader: float) -> np.ndarray:
    """Desired azimuths beta_i^d of the quads, eq. 5 with errata R0a (radians throughout).

    Parameters
    ----------
    n : int
        Number of quads, ``n >= 2``.
    beta_leader : float
        Azimuth beta_L^d of the leader seen from the payload, rad.

    Returns
    -------
    (n,) array, rad. ``beta[0] == beta_leader``; ``beta_i = beta_L + 2 pi (i-1)/N``.
    """
    return beta_leader + 2.0 * np.pi * np.arange(n) / n


def formation_offsets(n: int, cable_length: float, alpha: float, beta_leader: float):
    """Constant x-y offsets of the payload and of every quad from the leader.

    Eq. 3: ``L_xy = L sin(alpha)``; eq. 6 with the sign resolved by errata R0b:
    ``p_P = p_L - L_xy (cos beta_L, sin beta_L)``;
    eq. 7: ``p_i = p_P + L_xy (cos beta_i, sin beta_i)``.

    Returns
    -------
    payload_offset : (2,) array, m
    quad_offsets : (n, 2) array, m; row 0 (the leader) is exactly zero.
    """
    l_xy = cable_length * math.sin(alpha)
    beta = formation_angles(n, beta_leader)
    payload_offset = -l_xy * np.array([math.cos(beta_leader), math.sin(beta_leader)])
    quad_offsets = payload_offset + l_xy * np.stack([np.cos(beta), np.sin(beta)], axis=-1)
    quad_offsets[0] = 0.0  # eq. 7 at i = 1 returns the leader; remove round-off
    return payload_offset, quad_offsets


def formation_positions(leader_xy, *, n: int, cable_length: float, alpha: float,
                        beta_leader: float):
    """Desired x-y positions of the payload and of every quad (eqs. 3-7, errata R0a, R0b).

    Parameters
    ----------
    leader_xy : (..., 2) array_like, m
        Leader's desired x-y position; any leading axes (e.g. time).
    n : int
        Number of quads, ``n >= 2``.
    cable_length : float
        Cable length L, m.
    alpha : float
        Design cable angle from the vertical, rad, in (0, pi/2).
    beta_leader : float
        Leader azimuth beta_L^d, rad.

    Returns
    -------
    payload_xy : (..., 2) array, m
    quads_xy : (..., n, 2) array, m; ``quads_xy[..., 0, :] == leader_xy``.
    """
    if n < 2:
        raise ValueError(f"n: need at least 2 quads, got {n}")
    if not 0.0 < alpha < 0.5 * np.pi:
        raise ValueError(f"alpha: must lie in (0, pi/2) rad, got {alpha}")
    if cable_length <= 0.0:
        raise ValueError(f"cable_length: must be > 0 m, got {cable_length}")
    leader_xy = np.asarray(leader_xy, dtype=float)
    if leader_xy.shape[-1:] != (2,):
        raise ValueError(f"leader_xy: last axis must have length 2, got shape {leader_xy.shape}")
    payload_offset, quad_offsets = formation_offsets(n, cable_length, alpha, beta_leader)
    return leader_xy + payload_offset, leader_xy[..., None, :] + quad_offsets


@kernel(inline="always")
def _min_jerk(tau):
    """Minimum-jerk blend s(tau) on [0, 1] and its first two derivatives in tau."""
    t2 = tau * tau
    s = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2)
    ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2)
    dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2)
    return s, ds, dds


@kernel(inline="always")
def smooth_start_blend(t, duration, start, start_yaw, row):
    """Blend one reference ``row`` (layout ``R_*``, position, velocity, acceleration, yaw, its
    rate and acceleration at time ``t``) from the constant ``start`` (3,) [m] and ``start_yaw``
    [rad] with the quintic :func:`_min_jerk` over ``duration`` [s] (the smooth start), in place.

    With ``b = s(t / T)`` the blend of a trajectory r is ``p0 + b (r - p0)``, so its rate is
    ``b' (r - p0) + b r'`` and its acceleration ``b'' (r - p0) + 2 b' r' + b r''``: at t = 0
    the start at rest, at t = T the trajectory with its derivatives (b = 1, b' = b'' = 0). A
    zero ``duration`` or ``t >= duration`` leaves the row unchanged (the paper's step start).
    """
    if duration <= 0.0 or t >= duration:
        return
    tau = max(t, 0.0) / duration
    b, db, ddb = _min_jerk(tau)
    db /= duration
    ddb /= duration * duration
    for a in range(3):
        d = row[L.R_POS + a] - start[a]
        v = row[L.R_VEL + a]
        row[L.R_ACC + a] = ddb * d + 2.0 * db * v + b * row[L.R_ACC + a]
        row[L.R_VEL + a] = db * d + b * v
        row[L.R_POS + a] = start[a] + b * d
    d = row[L.R_PSI] - start_yaw
    v = row[L.R_PSID]
    row[L.R_PSIDD] = ddb * d + 2.0 * db * v + b * row[L.R_PSIDD]
    row[L.R_PSID] = db * d + b * v
    row[L.R_PSI] = start_yaw + b * d


@kernel(inline="always")
def formation_rows(quad_offsets, out):
    """Rows 1..N-1 of ``out`` (at least N, NREF) from the leader's row 0: position = leader +
    the constant formation offset ``quad_offsets`` (N, 2) [m] (eq. 7); velocity, acceleration
    and yaw are the leader's (rigid formation, errata, formation); all quads fly at the
    leader's altitude."""
    for i in range(1, quad_offsets.shape[0]):
        for k in range(L.NREF):
            out[i, k] = out[0, k]
        out[i, L.R_POS + 0] += quad_offsets[i, 0]
        out[i, L.R_POS + 1] += quad_offsets[i, 1]


@kernel(inline="always")
def payload_row(leader, payload_offset, drop, row):
    """The formation's desired payload state into ``row`` (NREF,) from the leader's row
    ``leader`` (NREF,): moved by the constant ``payload_offset`` (2,) [m] (eq. 6) and ``drop``
    [m] down (``L cos alpha``, eq. 3); its yaw rows are the leader's (unused by the payload)."""
    for k in range(L.NREF):
        row[k] = leader[k]
    row[L.R_POS + 0] += payload_offset[0]
    row[L.R_POS + 1] += payload_offset[1]
    row[L.R_POS + 2] -= drop


def desired_states(times, trajectory, quad_offsets, *, smooth_start: float = 0.0, start=None,
                   start_yaw: float = 0.0) -> np.ndarray:
    """Every quad's desired state over ``times`` (s) for the leader ``trajectory`` (a
    trajectory's parameter bundle, core/trajectories) and the formation offsets
    ``quad_offsets`` (N, 2) [m] (:func:`formation_rows`): returns (T, N, NREF); with a
    ``smooth_start`` [s], blended from ``start`` (N, 3) [m] and ``start_yaw`` [rad]
    (:func:`smooth_start_blend`)."""
    times = np.atleast_1d(np.asarray(times, dtype=float))
    out = np.empty((times.size, quad_offsets.shape[0], L.NREF))
    for k, t in enumerate(times):
        leader_state(trajectory, t, out[k, 0])
        formation_rows(quad_offsets, out[k])
        if smooth_start > 0.0:
            for i in range(quad_offsets.shape[0]):
                smooth_start_blend(t, smooth_start, start[i], start_yaw, out[k, i])
    return out
