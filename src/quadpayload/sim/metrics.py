"""Metrics (errata, metrics), pure functions of a run's arrays (time, positions, errors, inputs,
tensions); :func:`compute_metrics` gives the whole ``metrics.json`` mapping of a run.

Per quad and axis: steady error (mean e over the last ``steady_window`` s), RMS error over the
whole run and after ``transient`` s; per input: peak |u|, steady |u| (mean over the last window),
chattering as total variation per second after ``transient`` s and as the share of the input's
variance above ``hf_cutoff`` Hz. Plus two safety figures the paper never reports: the smallest
distance between two quads (over the whole run and after ``transient`` s, for the team and for
each quad to its nearest neighbour) and between a quad and the payload. With a payload, its
steady and RMS position errors (the ``payload`` block). With rotor-level actuators, per
quad: the share of the logged samples at which any rotor is at a limit, and the peak rotor force.
"""

from __future__ import annotations

import math

import numpy as np

AXES = ("x", "y", "z")
INPUTS = ("u1", "u2", "u3", "u4")


def sample_window(time: np.ndarray, start: float) -> tuple[np.ndarray, bool]:
    """The samples at or after ``start`` [s] of ``time`` (T,) [s] as a boolean mask (T,), and
    whether the run was too short for the window (fewer than 2 samples in it: then the mask
    takes every sample, and the metrics say so)."""
    mask = time >= start
    if mask.sum() < 2:  # a short or truncated run: use what there is
        return np.ones_like(time, dtype=bool), True
    return mask, False


def rms(signal: np.ndarray) -> float:
    """Root mean square of ``signal`` (T,), in its own unit."""
    return float(np.sqrt((signal ** 2).mean()))


def high_frequency_share(signal: np.ndarray, dt: float, cutoff_hz: float) -> float:
    """Share of the variance of ``signal`` (T,), sampled every ``dt`` s, above ``cutoff_hz``
    (periodogram, mean removed); 0 for a constant signal."""
    x = np.asarray(signal, dtype=float) - np.mean(signal)
    power = np.abs(np.fft.rfft(x)) ** 2
    freq = np.fft.rfftfreq(x.size, dt)
    total = power[1:].sum()
    return float(power[freq > cutoff_hz].sum() / total) if total > 0.0 else 0.0


def total_variation_rate(signal: np.ndarray, time: np.ndarray) -> float:
    """Total variation of ``signal`` (T,) per second of ``time`` (T,) [s]: sum |Δsignal| over
    the time span, in the signal's unit per second; 0 for a span of zero."""
    span = time[-1] - time[0]
    return float(np.abs(np.diff(signal)).sum() / span) if span > 0.0 else 0.0


def min_pairwise_distance(positions: np.ndarray, max_elements: int = 1 << 21) -> float:
    """Smallest distance [m] between two of the points over time; positions (T, N, 3) [m];
    infinite for fewer than two points.

    Streamed over time, so memory stays O(N^2) at most (never T N^2): for up to 64 points the
    pairs of a block of samples at once (at most ``max_elements`` pairs), for more a k-d tree
    per sample (O(N log N))."""
    n_t, n = positions.shape[:2]
    if n < 2 or n_t == 0:
        return math.inf
    best = math.inf
    if n > 64:
        from scipy.spatial import cKDTree

        for p in positions:
            d, _ = cKDTree(p).query(p, k=2)
            best = min(best, float(d[:, 1].min()))
        return best
    i, j = np.triu_indices(n, 1)
    block = max(1, max_elements // i.size)
    for start in range(0, n_t, block):
        p = positions[start:start + block]
        diff = p[:, i, :] - p[:, j, :]
        best = min(best, float(np.sqrt((diff**2).sum(-1)).min()))
    return best


def nearest_quad_distance(positions: np.ndarray) -> np.ndarray:
    """Each point's smallest distance [m] to any other point over time: (N,) from positions
    (T, N, 3) [m]; infinite for fewer than two points or no samples."""
    n_t, n = positions.shape[:2]
    best = np.full(n, math.inf)
    if n < 2 or n_t == 0:
        return best
    for i in range(n):
        others = np.delete(positions, i, axis=1) - positions[:, i:i + 1, :]
        best[i] = float(np.sqrt((others ** 2).sum(-1)).min())
    return best


def payload_metrics(position_error: np.ndarray, steady: np.ndarray) -> dict:
    """The payload's ``steady_error_m`` (mean over the ``steady`` mask) and ``rms_error_m``
    (whole run) per axis, from its ``position_error`` (T, 3) [m], desired - actual."""
    return {"steady_error_m": {a: float(position_error[steady, k].mean())
                               for k, a in enumerate(AXES)},
            "rms_error_m": {a: rms(position_error[:, k]) for k, a in enumerate(AXES)}}


def min_distance_to(positions: np.ndarray, point: np.ndarray) -> float:
    """Smallest distance [m] between any of the points ``positions`` (T, N, 3) [m] and the
    moving ``point`` (T, 3) [m] at the same sample (a quad and the payload)."""
    rel = positions - point[:, None, :]
    return float(np.sqrt((rel**2).sum(-1)).min())


def quad_metrics(time: np.ndarray, error: np.ndarray, u: np.ndarray, steady: np.ndarray,
                 after: np.ndarray, dt: float, hf_cutoff: float) -> dict:
    """The metrics of one quad: ``error`` (T, 3) [m] desired - actual position, ``u`` (T, 4)
    its inputs (u1 [N], u2..u4 [N m]), on ``time`` (T,) [s]; ``steady`` and ``after`` are the
    sample masks of the steady window and of the time after the transient, ``dt`` [s] the
    sample interval, ``hf_cutoff`` [Hz]."""
    return {
        "steady_error_m": {a: float(error[steady, k].mean()) for k, a in enumerate(AXES)},
        "rms_error_m": {a: rms(error[:, k]) for k, a in enumerate(AXES)},
        "rms_error_after_transient_m": {a: rms(error[after, k]) for k, a in enumerate(AXES)},
        "peak_abs_u": {n: float(np.abs(u[:, k]).max()) for k, n in enumerate(INPUTS)},
        "steady_abs_u": {n: float(np.abs(u[steady, k]).mean()) for k, n in enumerate(INPUTS)},
        "chattering_tv_per_s": {n: total_variation_rate(u[after, k], time[after])
                                for k, n in enumerate(INPUTS)},
        "chattering_hf_share": {n: high_frequency_share(u[after, k], dt, hf_cutoff)
                                for k, n in enumerate(INPUTS)},
    }


def rotor_metrics(rotor_force: np.ndarray, rotor_saturated: np.ndarray) -> dict:
    """The rotor metrics of one quad: ``rotor_force`` (T, 4) [N] its produced rotor forces,
    ``rotor_saturated`` (T, 4) 1 where a commanded force is at a limit."""
    return {"rotor_saturation_fraction": float(np.any(rotor_saturated > 0, axis=1).mean()),
            "peak_rotor_force_n": float(rotor_force.max())}


def compute_metrics(time: np.ndarray, position: np.ndarray, position_error: np.ndarray,
                    u: np.ndarray, *, payload_position: np.ndarray | None = None,
                    payload_position_d: np.ndarray | None = None,
                    tension: np.ndarray | None = None, rotor_force: np.ndarray | None = None,
                    rotor_saturated: np.ndarray | None = None, status: str = "completed",
                    message: str = "completed", steady_window: float = 20.0,
                    transient: float = 20.0, hf_cutoff: float = 5.0) -> dict:
    """The ``metrics.json`` mapping of a run (see the module docstring); JSON-ready.

    Parameters
    ----------
    time : (T,) array, s.
    position : (T, N, 3) array, m, world frame: the quads' positions.
    position_error : (T, N, 3) array, m: desired - actual position of each quad.
    u : (T, N, 4) array: each quad's inputs u1 [N], u2..u4 [N m].
    payload_position : (T, 3) array, m, or None for a run without a payload.
    payload_position_d : (T, 3) array, m, the desired payload position (with a payload): the
        ``payload`` block gets its steady and RMS errors.
    tension : (T, N) array, N, the cables' tensions (with a payload).
    rotor_force, rotor_saturated : (T, N, 4) arrays, N and 0/1, with rotor-level actuators
        (each quad then gets ``rotor_saturation_fraction`` and ``peak_rotor_force_n``).
    status, message : the run's status word (``completed`` / ``diverged``) and its one line.
    steady_window, transient : s; hf_cutoff : Hz.

    A run of fewer than two samples has no metrics: only its status and an empty ``quads``.
    """
    if time.size < 2:
        return {"status": status, "message": message, "quads": []}
    t_end = float(time[-1])
    steady, short_steady = sample_window(time, t_end - steady_window)
    after, short_transient = sample_window(time, transient)
    short = short_steady or short_transient or t_end < steady_window
    dt = float(np.median(np.diff(time)))
    quads = [{"quad": i + 1, **quad_metrics(time, position_error[:, i], u[:, i], steady, after,
                                             dt, hf_cutoff)}
             for i in range(position_error.shape[1])]
    nearest = nearest_quad_distance(position)
    nearest_after = nearest_quad_distance(position[after])
    for i, q in enumerate(quads):
        q["min_quad_distance_m"] = float(nearest[i])
        q["min_quad_distance_after_transient_m"] = float(nearest_after[i])
    if rotor_force is not None and rotor_saturated is not None:
        for i, q in enumerate(quads):
            q.update(rotor_metrics(rotor_force[:, i], rotor_saturated[:, i]))
    out = {
        "status": status,
        "message": message,
        "t_end_s": t_end,
        "windows_s": {"steady": steady_window, "transient": transient, "hf_cutoff_hz": hf_cutoff},
        # the windows actually used: a run shorter than a window uses all of its samples
        "windows_used_s": {"steady": [float(time[steady][0]), t_end],
                           "after_transient": [float(time[after][0]), t_end]},
        "short_run": bool(short),
        "quads": quads,
        "min_quad_distance_m": min_pairwise_distance(position),
        "min_quad_distance_after_transient_m": min_pairwise_distance(position[after]),
        "min_quad_payload_distance_m": None,
        "max_tension_n": None,
    }
    if payload_position is not None:
        out["min_quad_payload_distance_m"] = min_distance_to(position, payload_position)
        out["max_tension_n"] = None if tension is None else float(tension.max())
        if payload_position_d is not None:
            out["payload"] = payload_metrics(payload_position_d - payload_position, steady)
    return out


def headline(metrics: dict) -> dict:
    """A flat row of the headline numbers (worst quad per quantity) for tables."""
    q = metrics["quads"]
    if not q:
        return {"status": metrics["status"]}
    row = {"status": metrics["status"]}
    for a in AXES:
        row[f"steady_e{a}_m"] = max(abs(d["steady_error_m"][a]) for d in q)
        row[f"rms_e{a}_m"] = max(d["rms_error_m"][a] for d in q)
    for n in INPUTS:
        row[f"peak_{n}"] = max(d["peak_abs_u"][n] for d in q)
        row[f"steady_{n}"] = max(d["steady_abs_u"][n] for d in q)
        row[f"tv_{n}_per_s"] = max(d["chattering_tv_per_s"][n] for d in q)
    row["min_quad_distance_m"] = metrics["min_quad_distance_m"]
    row["min_quad_distance_after_transient_m"] = metrics.get(
        "min_quad_distance_after_transient_m")
    payload = metrics.get("payload")
    for a in AXES:
        row[f"payload_steady_e{a}_m"] = (abs(payload["steady_error_m"][a]) if payload
                                         else None)
    row["min_quad_payload_distance_m"] = metrics["min_quad_payload_distance_m"]
    return row
