"""The measurement errors of the ``noisy`` sensors, generated before a run (plain numpy) and
read by its kernel: per channel group a table of held samples, white noise plus the bias.

Sample k of a group holds from t = k / rate to (k + 1) / rate (zero-order hold): every
evaluation within it, every RK4 stage included, sees the same error. Row k of a group's table
is ``sigma * z_k + bias`` (N, 3), z_k standard normals of the group's stream
``sensors.<group>`` of the scenario seed, the bias ``bias_sigma * z`` from the stream
``sensors.bias`` (N, 12: the four groups in state order) unless given. One stream per group:
a group's rate or sigma changes its own table and no other. A group without white noise holds
one row, its bias.

The neighbours' channel (``sensors.neighbours``) draws one error per sample, quad i and
neighbour j, sigma * z from the stream ``sensors.neighbours``, and holds their mean over j per
quad: the error of the mean offset its formation terms read, of standard deviation
sigma / sqrt(N - 1).

A table holds floor(t_final rate) + 1 rows of N x 3 float64: 24 N bytes per sample and group,
and the attitude group's cos and sin tables twice that again (mocap, 3 quads, 120 s: 6 tables
x 12001 rows x 72 B = 5.2 MB).
"""

from __future__ import annotations

import math

import numpy as np

from quadpayload.config.sensing import GROUPS, ChannelLevels, NeighbourLevels
from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel
from quadpayload.core.streams import NormalStream

# first state of each group in a quad's 12 (layout.py)
OFFSETS = {"position": L.X, "attitude": L.PHI, "velocity": L.XD, "rates": L.PHID}
BIAS_STREAM = "sensors.bias"
NEIGHBOUR_STREAM = "sensors.neighbours"
# the sample index is floor(t * rate * (1 + ROUND_UP)): a time on a sample boundary that
# rounding puts a few ulps below it (k dt of a float step) falls in the sample it starts
ROUND_UP = 1e-12
BYTES_PER_VALUE = 8


def sample_scale(levels: ChannelLevels) -> float:
    """Samples per second as the index multiplies them; 0 for a group without white noise
    (its one row holds for the whole run)."""
    return levels.rate * (1.0 + ROUND_UP) if max(levels.sigma) > 0.0 else 0.0


def n_samples(t_final: float, scale: float) -> int:
    """Rows of a group's table for a run of ``t_final`` seconds."""
    return int(math.floor(t_final * scale)) + 1


@kernel(inline="always")
def sample_index(t, scale, rows):
    """The held sample of time ``t`` [s]: floor(t scale), within [0, rows - 1]."""
    k = math.floor(t * scale)
    if k < 0:
        return 0
    if k >= rows:
        return rows - 1
    return k


def sample_indices(times: np.ndarray, scale: float, rows: int) -> np.ndarray:
    """:func:`sample_index` of every time of ``times`` (the same float operations)."""
    return np.clip(np.floor(np.asarray(times) * scale), 0, rows - 1).astype(np.int64)


def biases(seed: int, n: int, levels: dict[str, ChannelLevels]) -> dict[str, np.ndarray]:
    """Each group's bias (N, 3): given (one row broadcast to every quad, or one per quad) or
    drawn from the ``sensors.bias`` stream scaled by bias_sigma."""
    z = NormalStream(seed, BIAS_STREAM, L.NX).take(n)
    out = {}
    for group in GROUPS:
        lv = levels[group]
        if lv.bias is not None:
            out[group] = np.broadcast_to(np.asarray(lv.bias, dtype=float), (n, 3)).copy()
        else:
            off = OFFSETS[group]
            out[group] = z[:, off:off + 3] * np.asarray(lv.bias_sigma, dtype=float)
    return out


def noise_table(seed: int, group: str, levels: ChannelLevels, bias: np.ndarray,
                t_final: float) -> np.ndarray:
    """A group's held errors (rows, N, 3): white noise plus ``bias`` (N, 3)."""
    n = bias.shape[0]
    scale = sample_scale(levels)
    if scale == 0.0:
        return bias[np.newaxis].copy()
    rows = n_samples(t_final, scale)
    table = NormalStream(seed, f"sensors.{group}", 3 * n).take(rows).reshape(rows, n, 3)
    table *= np.asarray(levels.sigma, dtype=float)
    table += bias
    return table


def trig_tables(attitude: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of every held attitude error (rows, N, 3): the measured angles' trig is the
    true angles' rotated by them (cos(a + e) = cos a cos e - sin a sin e, ...), four products
    per angle where a sincos of the measured angle would cost as much as the rest of the
    sensors (core/plants/quadrotor.py, attitude_trig)."""
    return np.cos(attitude), np.sin(attitude)


def table_bytes(levels: dict[str, ChannelLevels], n: int, t_final: float) -> int:
    """Memory of a run's tables [bytes] (for the run-size check): every group's errors, and
    the cos and sin of the attitude errors."""
    rows = {g: n_samples(t_final, sample_scale(lv)) for g, lv in levels.items()}
    return BYTES_PER_VALUE * 3 * n * (sum(rows.values()) + 2 * rows["attitude"])


def neighbour_scale(levels: NeighbourLevels | None) -> float:
    """The neighbours' samples per second as the index multiplies them (0: one row)."""
    if levels is None or levels.sigma == 0.0:
        return 0.0
    return levels.rate * (1.0 + ROUND_UP)


def neighbour_table(seed: int, n: int, levels: NeighbourLevels | None,
                    t_final: float) -> np.ndarray:
    """The held errors of each quad's measured mean neighbour offset (rows, N, 3): the mean
    over its N - 1 neighbours of sigma z, z standard normals (one row of zeros without the
    channel or its noise)."""
    scale = neighbour_scale(levels)
    if scale == 0.0:
        return np.zeros((1, n, 3))
    rows = n_samples(t_final, scale)
    z = NormalStream(seed, NEIGHBOUR_STREAM, 3 * n * (n - 1)).take(rows)
    return z.reshape(rows, n, n - 1, 3).mean(axis=2) * levels.sigma


def neighbour_bytes(levels: NeighbourLevels | None, n: int, t_final: float) -> int:
    """Memory of the neighbours' table and of its draws [bytes] (for the run-size check)."""
    scale = neighbour_scale(levels)
    rows = n_samples(t_final, scale) if scale else 1
    return BYTES_PER_VALUE * 3 * n * rows * n
