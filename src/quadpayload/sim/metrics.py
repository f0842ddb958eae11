"""Metrics (errata, metrics), pure functions of a run's arrays (time, positions, errors, inputs,
tensions); :func:`compute_metrics` gives the whole ``metrics.json`` mapping of a run.

Per quad and axis: steady error (the signed mean of e over the last ``steady_window`` s), RMS
error over the whole run and after ``transient`` s; per input: peak |u| and, over the last
window, the signed mean of u, the mean of |u|, the RMS of u and its standard deviation (how far
it swings about its mean; a chattering input's mean |u| is far above its mean), chattering as
total variation per second after ``transient`` s and as the share of the input's variance above
``hf_cutoff`` Hz. Plus two safety figures the paper never reports: the smallest distance
between two quads (over the whole run and after ``transient`` s, for the team and for each quad
to its nearest neighbour) and between a quad and the payload. With a payload, its steady and RMS
position errors (the ``payload`` block). With rotor-level actuators, per quad: the share of the
logged samples at which any rotor is at a limit, and the peak rotor force.

Two verdicts on every run: ``feasibility`` (what the commanded inputs ask of the rotors: the
share of samples with negative thrust or a rotor force outside [0, f_max], whatever the
actuators do with it) and, for a completed run, ``settling`` (whether its errors settle: no
limit cycle, no growth, no two quads inside the safety distance after the transient).
"""

from __future__ import annotations

import gc
import math
from contextlib import contextmanager

import numpy as np

from quadpayload.sim.neighbours import MAX_ELEMENTS, nearest_distances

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


def rms(signal: np.ndarray) -> float | np.ndarray:
    """Root mean square over the last axis of ``signal`` (..., T), in its own unit: a float for
    one signal (T,), an array (...,) for several."""
    return np.sqrt((signal ** 2).mean(axis=-1))[()]


def high_frequency_share(signal: np.ndarray, dt: float, cutoff_hz: float) -> float | np.ndarray:
    """Share of the variance of ``signal`` (..., T), sampled every ``dt`` s along its last
    axis, above ``cutoff_hz`` (periodogram, mean removed); 0 for a constant signal. A float for
    one signal (T,), an array (...,) for several."""
    x = np.asarray(signal, dtype=float)
    x = x - x.mean(axis=-1, keepdims=True)
    power = np.abs(np.fft.rfft(x, axis=-1)) ** 2
    # the frequencies rise, so those above the cutoff are the last bins: a slice keeps each
    # row contiguous and so summed in the order of one signal's own array (a mask would not)
    first = int(np.searchsorted(np.fft.rfftfreq(x.shape[-1], dt), cutoff_hz, side="right"))
    total = power[..., 1:].sum(axis=-1)
    high = power[..., first:].sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(total > 0.0, high / total, 0.0)[()]


def total_variation_rate(signal: np.ndarray, time: np.ndarray) -> float | np.ndarray:
    """Total variation of ``signal`` (..., T) along its last axis per second of ``time``
    (T,) [s]: sum |delta signal| over the time span, in the signal's unit per second; 0 for a
    span of zero. A float for one signal (T,), an array (...,) for several."""
    span = time[-1] - time[0]
    tv = np.abs(np.diff(signal, axis=-1)).sum(axis=-1)
    return (tv / span if span > 0.0 else np.zeros_like(tv))[()]


def min_pairwise_distance(positions: np.ndarray, max_elements: int = MAX_ELEMENTS) -> float:
    """Smallest distance [m] between two of the points over time; positions (T, N, 3) [m];
    infinite for fewer than two points or no samples. Memory: about ``max_elements``
    positions at a time (:func:`quadpayload.sim.neighbours.nearest_distances`)."""
    n_t, n = positions.shape[:2]
    if n < 2 or n_t == 0:
        return math.inf
    return float(nearest_quad_distance(positions, max_elements).min())


def nearest_quad_distance(positions: np.ndarray, max_elements: int = MAX_ELEMENTS
                          ) -> np.ndarray:
    """Each point's smallest distance [m] to any other point over time: (N,) from positions
    (T, N, 3) [m]; infinite for fewer than two points or no samples."""
    everywhere = np.ones(positions.shape[0], dtype=bool)
    return nearest_distances(positions, [everywhere], max_elements)[0]


def payload_metrics(position_error: np.ndarray, steady: np.ndarray) -> dict:
    """The payload's ``steady_error_m`` (mean over the ``steady`` mask) and ``rms_error_m``
    (whole run) per axis, from its ``position_error`` (T, 3) [m], desired - actual."""
    return {"steady_error_m": {a: float(position_error[steady, k].mean())
                               for k, a in enumerate(AXES)},
            "rms_error_m": {a: float(rms(position_error[:, k])) for k, a in enumerate(AXES)}}


def min_distance_to(positions: np.ndarray, point: np.ndarray,
                    max_elements: int = MAX_ELEMENTS) -> float:
    """Smallest distance [m] between any of the points ``positions`` (T, N, 3) [m] and the
    moving ``point`` (T, 3) [m] at the same sample (a quad and the payload); streamed over
    blocks of samples of about ``max_elements`` distances."""
    n_t, n = positions.shape[:2]
    rows = max(1, max_elements // max(1, n))
    best = math.inf
    for start in range(0, n_t, rows):
        rel = positions[start:start + rows] - point[start:start + rows, None, :]
        best = min(best, float(np.sqrt((rel**2).sum(-1)).min()))
    return best


# the per-quad metrics in the order metrics.json lists them: name, the components of each
# quad's entry (None: one number)
ERROR_METRICS = ("steady_error_m", "rms_error_m", "rms_error_after_transient_m")
INPUT_METRICS = ("peak_abs_u", "steady_mean_u", "steady_mean_abs_u", "steady_rms_u",
                 "steady_std_u", "chattering_tv_per_s", "chattering_hf_share")
DISTANCE_METRICS = ("min_quad_distance_m", "min_quad_distance_after_transient_m")
ROTOR_METRICS = ("rotor_saturation_fraction", "peak_rotor_force_n")
FEASIBILITY_METRICS = ("negative_thrust_share", "min_thrust_n", "rotor_out_of_range_share",
                       "min_rotor_demand_n", "max_rotor_demand_n")
COMPONENTS = {**dict.fromkeys(ERROR_METRICS, AXES), **dict.fromkeys(INPUT_METRICS, INPUTS),
              **dict.fromkeys(DISTANCE_METRICS + ROTOR_METRICS + FEASIBILITY_METRICS)}
# samples x quads of one block of the per-quad metrics: its copies and FFT stay in the cache
QUAD_BLOCK_ELEMENTS = 1 << 16


def _samples(mask: np.ndarray):
    """The samples of a window mask (T,) as an index: a slice where the mask is a run of
    samples to the end (the windows of :func:`sample_window`, on a rising time axis), so that
    no copy is made, else the mask."""
    first = int(np.argmax(mask))
    return slice(first, None) if mask[first:].all() else mask


def quad_metric_arrays(time: np.ndarray, error: np.ndarray, u: np.ndarray, steady: np.ndarray,
                       after: np.ndarray, dt: float, hf_cutoff: float) -> dict[str, np.ndarray]:
    """The metrics of every quad as arrays over the quads: ``error`` (T, N, 3) [m] desired -
    actual position, ``u`` (T, N, 4) the inputs (u1 [N], u2..u4 [N m]), on ``time`` (T,) [s];
    ``steady`` and ``after`` the sample masks of the steady window and of the time after the
    transient, ``dt`` [s] the sample interval, ``hf_cutoff`` [Hz]. Returns each name of
    :data:`ERROR_METRICS` -> (N, 3) and of :data:`INPUT_METRICS` -> (N, 4).

    Each quad's samples are copied to one contiguous row before they are summed, so that every
    sum runs in the order numpy takes over one quad's own array: the numbers are those of one
    quad at a time, bit for bit. Blocks of quads bound the copies."""
    n_t, n = error.shape[:2]
    steady, after = _samples(steady), _samples(after)
    t_after = time[after]
    out = {**{m: np.empty((n, 3)) for m in ERROR_METRICS},
           **{m: np.empty((n, 4)) for m in INPUT_METRICS}}
    step = max(1, QUAD_BLOCK_ELEMENTS // max(1, n_t))
    for a in range(0, n, step):
        b = min(n, a + step)
        for k in range(3):
            e = np.ascontiguousarray(error[:, a:b, k].T)     # (quads, T)
            out["steady_error_m"][a:b, k] = e[:, steady].mean(axis=1)
            out["rms_error_m"][a:b, k] = rms(e)
            out["rms_error_after_transient_m"][a:b, k] = rms(e[:, after])
        for k in range(4):
            x = np.ascontiguousarray(u[:, a:b, k].T)
            out["peak_abs_u"][a:b, k] = np.abs(x).max(axis=1)
            held = x[:, steady]
            out["steady_mean_u"][a:b, k] = held.mean(axis=1)
            out["steady_mean_abs_u"][a:b, k] = np.abs(held).mean(axis=1)
            out["steady_rms_u"][a:b, k] = rms(held)
            out["steady_std_u"][a:b, k] = held.std(axis=1)
            x_after = x[:, after]    # each row still contiguous
            out["chattering_tv_per_s"][a:b, k] = total_variation_rate(x_after, t_after)
            out["chattering_hf_share"][a:b, k] = high_frequency_share(x_after, dt, hf_cutoff)
    return out


def rotor_metric_arrays(rotor_force: np.ndarray, rotor_saturated: np.ndarray
                        ) -> dict[str, np.ndarray]:
    """The rotor metrics of every quad, (N,) each: ``rotor_force`` (T, N, 4) [N] the produced
    rotor forces, ``rotor_saturated`` (T, N, 4) 1 where a commanded force is at a limit."""
    return {"rotor_saturation_fraction": np.any(rotor_saturated > 0, axis=2).mean(axis=0),
            "peak_rotor_force_n": rotor_force.max(axis=(0, 2))}


def demand_outside(rotor_demand: np.ndarray, f_max: float) -> np.ndarray:
    """(T, N): True where a quad's demanded rotor force (T, N, 4) leaves [0, f_max]."""
    return ((rotor_demand < 0.0) | (rotor_demand > f_max)).any(axis=2)


def feasibility_arrays(commanded: np.ndarray, rotor_demand: np.ndarray, f_max: float
                       ) -> dict[str, np.ndarray]:
    """What the controller asks of each quad's rotors, (N,) each: ``commanded`` (T, N, 4) the
    controller's inputs (u1 [N] first), ``rotor_demand`` (T, N, 4) [N] the rotor forces that
    eq. 2 needs for them, ``f_max`` [N] one rotor's limit. The share of samples with u1 < 0 (a
    rotor cannot pull) and the smallest u1; the share with a demanded rotor force outside
    [0, f_max] and the smallest and largest demand."""
    outside = demand_outside(rotor_demand, f_max)
    return {"negative_thrust_share": (commanded[:, :, 0] < 0.0).mean(axis=0),
            "min_thrust_n": commanded[:, :, 0].min(axis=0),
            "rotor_out_of_range_share": outside.mean(axis=0),
            "min_rotor_demand_n": rotor_demand.min(axis=(0, 2)),
            "max_rotor_demand_n": rotor_demand.max(axis=(0, 2))}


def feasibility_block(commanded: np.ndarray, rotor_demand: np.ndarray, f_max: float,
                      actuators: str) -> dict:
    """The team's ``feasibility`` block of metrics.json (see :func:`feasibility_arrays`): a
    sample counts when any quad's demand is outside; ``feasible`` when none is. ``actuators``
    names the run's actuator model: with ``ideal`` the plant takes the inputs as commanded,
    negative thrust included."""
    negative = commanded[:, :, 0] < 0.0
    outside = demand_outside(rotor_demand, f_max)
    return {"actuators": actuators, "f_max_n": float(f_max),
            "negative_thrust_share": float(negative.any(axis=1).mean()),
            "min_thrust_n": float(commanded[:, :, 0].min()),
            "rotor_out_of_range_share": float(outside.any(axis=1).mean()),
            "min_rotor_demand_n": float(rotor_demand.min()),
            "max_rotor_demand_n": float(rotor_demand.max()),
            "feasible": not bool(outside.any() or negative.any())}


def percent(share: float) -> str:
    """A share as a percentage with two significant digits, whole numbers from 10 % (and never
    a rounded 100 for a share below 1)."""
    p = 100.0 * share
    if p < 10.0:
        return f"{p:.2g}"
    return f"{p:.0f}" if p < 99.5 or share == 1.0 else f"{min(p, 99.9):.1f}"


def feasibility_text(row: dict) -> str:
    """A table cell for what the controller asked of the rotors: "ok", or the share of samples
    and the worst value where the thrust is negative or a rotor force leaves [0, f_max]; with
    ``ideal`` actuators, "(applied as asked)" since the plant takes the inputs regardless."""
    share, rotor = row.get("negative_thrust_share"), row.get("rotor_out_of_range_share")
    if share is None or rotor is None:
        return "n/a"
    parts = []
    if share > 0.0:
        parts.append(f"u1 < 0 in {percent(share)} % (min {row['min_thrust_n']:.3g} N)")
    if rotor > 0.0:
        worst = row["min_rotor_demand_n"] if row["min_rotor_demand_n"] < 0.0 \
            else row["max_rotor_demand_n"]
        parts.append(f"rotor outside [0, f_max] in {percent(rotor)} % (worst {worst:.3g} N)")
    if not parts:
        return "ok"
    note = " (applied as asked: ideal actuators)" if row.get("actuators") == "ideal" else ""
    return "; ".join(parts) + note


# a run settles when, over its steady window, no quad's position error moves by more than this
# (peak to peak, any axis), its error RMS has not grown by GROWTH_LIMIT over the window before,
# and no two quads are closer than the safety distance after the transient
SETTLE_BAND_M = 0.2
GROWTH_LIMIT = 1.5
GROWTH_FLOOR_M = 0.01      # an RMS below this is settled whatever its ratio
SAFETY_ARM_LENGTHS = 4.0   # the safety distance in arm lengths: the rotor discs of two quads


def safety_distance(arm_length: float) -> float:
    """The safety distance [m] between two quads' centres: :data:`SAFETY_ARM_LENGTHS` arm
    lengths ``arm_length`` [m] (centre to rotor), so that two rotor discs keep apart."""
    return SAFETY_ARM_LENGTHS * arm_length


def settling(time: np.ndarray, error: np.ndarray, steady: np.ndarray, nearest_after: float,
             safety: float, steady_window: float, short: bool) -> dict:
    """Whether a completed run settles (the ``settling`` block of metrics.json): ``error``
    (T, N, 3) [m] the quads' position errors, ``steady`` the steady window's mask,
    ``nearest_after`` [m] the closest two quads after the transient, ``safety`` [m] the safety
    distance. ``settled`` is None for a run shorter than its windows, else True or False with
    the ``reasons`` it is not."""
    held = error[steady]
    oscillation = float((held.max(axis=0) - held.min(axis=0)).max())
    before = (time >= time[-1] - 2.0 * steady_window) & ~steady
    norm = np.linalg.norm(error, axis=2)
    rms_last = float(rms(norm[steady].ravel()))
    rms_before = float(rms(norm[before].ravel())) if before.sum() >= 2 else math.nan
    growth = rms_last / rms_before if rms_before > 0.0 else math.nan
    reasons = []
    if oscillation > SETTLE_BAND_M:
        reasons.append(f"limit cycle: the errors swing {oscillation:.3g} m peak to peak over "
                       f"the last {steady_window:g} s")
    if growth > GROWTH_LIMIT and rms_last > GROWTH_FLOOR_M:
        reasons.append(f"errors growing: RMS x{growth:.2f} over the last {steady_window:g} s")
    if nearest_after < safety:
        reasons.append(f"quads {nearest_after:.2f} m apart, inside the safety distance "
                       f"{safety:.2f} m")
    return {"band_m": SETTLE_BAND_M, "oscillation_m": oscillation,
            "error_rms_growth": None if math.isnan(growth) else growth,
            "safety_distance_m": safety, "settled": None if short else not reasons,
            "reasons": reasons}


def quad_records(arrays: dict[str, np.ndarray]) -> list[dict]:
    """The ``quads`` list of metrics.json from per-quad arrays (name -> (N,) or (N, k), names
    of :data:`COMPONENTS`): one mapping per quad, ``quad`` (1-based) first, then the names in
    the order given, each a float or a mapping of its components to floats."""
    columns = []
    for name, values in arrays.items():
        rows = values.tolist()   # Python floats, as float() of each element gives
        columns.append(rows if COMPONENTS[name] is None else _mappings(COMPONENTS[name], rows))
    names = ["quad", *arrays]
    n = len(columns[0]) if columns else 0
    return [dict(zip(names, row, strict=True))
            for row in zip(range(1, n + 1), *columns, strict=True)]


def _mappings(keys: tuple[str, ...], rows: list[list[float]]) -> list[dict]:
    """One mapping of ``keys`` to a row's numbers per row; the three axes and four inputs
    spelled out, several times faster than ``dict(zip(...))`` for 10^5 quads."""
    if len(keys) == 3:
        a, b, c = keys
        return [{a: x, b: y, c: z} for x, y, z in rows]
    if len(keys) == 4:
        a, b, c, d = keys
        return [{a: w, b: x, c: y, d: z} for w, x, y, z in rows]
    return [dict(zip(keys, row, strict=True)) for row in rows]


def quad_metrics(time: np.ndarray, error: np.ndarray, u: np.ndarray, steady: np.ndarray,
                 after: np.ndarray, dt: float, hf_cutoff: float) -> dict:
    """The metrics of one quad: ``error`` (T, 3) [m] desired - actual position, ``u`` (T, 4)
    its inputs (u1 [N], u2..u4 [N m]), on ``time`` (T,) [s]; ``steady`` and ``after`` are the
    sample masks of the steady window and of the time after the transient, ``dt`` [s] the
    sample interval, ``hf_cutoff`` [Hz] (:func:`quad_metric_arrays` of one quad)."""
    arrays = quad_metric_arrays(time, error[:, None], u[:, None], steady, after, dt, hf_cutoff)
    record = quad_records(arrays)[0]
    del record["quad"]
    return record


def rotor_metrics(rotor_force: np.ndarray, rotor_saturated: np.ndarray) -> dict:
    """The rotor metrics of one quad: ``rotor_force`` (T, 4) [N] its produced rotor forces,
    ``rotor_saturated`` (T, 4) 1 where a commanded force is at a limit."""
    arrays = rotor_metric_arrays(rotor_force[:, None], rotor_saturated[:, None])
    return {name: float(values[0]) for name, values in arrays.items()}


@contextmanager
def paused_gc():
    """No cyclic garbage collection inside: building or encoding 10^5 quads' mappings (no
    cycles among them) would otherwise run it hundreds of times, each pass over every object
    made so far. Left as it was found (another thread may have paused it too)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def compute_metrics(time: np.ndarray, position: np.ndarray, position_error: np.ndarray,
                    u: np.ndarray, *, payload_position: np.ndarray | None = None,
                    payload_position_d: np.ndarray | None = None,
                    tension: np.ndarray | None = None, rotor_force: np.ndarray | None = None,
                    rotor_saturated: np.ndarray | None = None,
                    commanded: np.ndarray | None = None, rotor_demand: np.ndarray | None = None,
                    f_max: float | None = None, actuators: str = "ideal",
                    payload_rotation: np.ndarray | None = None,
                    payload_rotation_d: np.ndarray | None = None,
                    safety: float = 0.0, status: str = "completed",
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
    commanded, rotor_demand : (T, N, 4) arrays, the controller's inputs and the rotor forces
        [N] eq. 2 needs for them, with ``f_max`` [N] one rotor's limit and ``actuators`` the
        run's actuator model: each quad and the ``feasibility`` block get
        :func:`feasibility_arrays` (None: no feasibility figures).
    payload_rotation : (T, 3, 3) array, a rigid payload's attitude R (body to world), with
        ``payload_rotation_d`` (3, 3) its desired attitude: the ``payload_attitude`` block
        (:func:`payload_attitude_metrics`).
    safety : m, the safety distance between two quads (:func:`safety_distance`) that the
        ``settling`` block judges a completed run by (0: distance not judged).
    status, message : the run's status word (``completed`` / ``diverged``) and its one line.
    steady_window, transient : s; hf_cutoff : Hz.

    A run of fewer than two samples has no metrics: only its status and an empty ``quads``.
    Every per-quad metric is an array operation over the quads; the nearest-neighbour
    distances come from :mod:`quadpayload.sim.neighbours` (O(N log N) per reference sample).
    """
    if time.size < 2:
        return {"status": status, "message": message, "quads": []}
    t_end = float(time[-1])
    steady, short_steady = sample_window(time, t_end - steady_window)
    after, short_transient = sample_window(time, transient)
    short = short_steady or short_transient or t_end < steady_window
    dt = float(np.median(np.diff(time)))
    arrays = quad_metric_arrays(time, position_error, u, steady, after, dt, hf_cutoff)
    everywhere = np.ones(time.size, dtype=bool)
    nearest, nearest_after = nearest_distances(position, [everywhere, after])
    arrays["min_quad_distance_m"] = nearest
    arrays["min_quad_distance_after_transient_m"] = nearest_after
    if rotor_force is not None and rotor_saturated is not None:
        arrays.update(rotor_metric_arrays(rotor_force, rotor_saturated))
    feasible = commanded is not None and rotor_demand is not None and f_max is not None
    if feasible:
        arrays.update(feasibility_arrays(commanded, rotor_demand, f_max))
    n = position.shape[1]
    with paused_gc():
        records = quad_records(arrays)
    out = {
        "status": status,
        "message": message,
        "t_end_s": t_end,
        "windows_s": {"steady": steady_window, "transient": transient, "hf_cutoff_hz": hf_cutoff},
        # the windows actually used: a run shorter than a window uses all of its samples
        "windows_used_s": {"steady": [float(time[steady][0]), t_end],
                           "after_transient": [float(time[after][0]), t_end]},
        "short_run": bool(short),
        "quads": records,
        # the team's smallest distance is the smallest of the quads' nearest neighbours
        "min_quad_distance_m": float(nearest.min()) if n >= 2 else math.inf,
        "min_quad_distance_after_transient_m": float(nearest_after.min()) if n >= 2
        else math.inf,
        "min_quad_payload_distance_m": None,
        "max_tension_n": None,
    }
    if feasible:
        out["feasibility"] = feasibility_block(commanded, rotor_demand, f_max, actuators)
    if status == "completed":
        nearest_team = float(nearest_after.min()) if n >= 2 else math.inf
        out["settling"] = settling(time, position_error, steady, nearest_team, safety,
                                   steady_window, short)
    if payload_position is not None:
        out["min_quad_payload_distance_m"] = min_distance_to(position, payload_position)
        out["max_tension_n"] = None if tension is None else float(tension.max())
        if payload_position_d is not None:
            out["payload"] = payload_metrics(payload_position_d - payload_position, steady)
    if payload_rotation is not None and payload_rotation_d is not None:
        out["payload_attitude"] = payload_attitude_metrics(payload_rotation, payload_rotation_d,
                                                           after, tension)
    return out


def payload_attitude_metrics(rotation: np.ndarray, rotation_d: np.ndarray, after: np.ndarray,
                             tension: np.ndarray | None) -> dict:
    """A rigid payload's attitude after the transient (mask ``after`` (T,)): its tilt, the
    angle between its body z axis and the vertical, arccos R_33 [deg], and its attitude error,
    the angle of R_d^T R, arccos((tr(R_d^T R) - 1) / 2) [deg] (RMS and max), with each cable's
    mean and peak tension [N] after the transient (``tension`` (T, N), or None)."""
    tilt = np.degrees(np.arccos(np.clip(rotation[after, 2, 2], -1.0, 1.0)))
    trace = np.einsum("ij,tij->t", rotation_d, rotation[after])
    error = np.degrees(np.arccos(np.clip(0.5 * (trace - 1.0), -1.0, 1.0)))
    out = {"tilt_rms_after_transient_deg": float(rms(tilt)),
           "tilt_max_after_transient_deg": float(tilt.max()),
           "attitude_error_rms_after_transient_deg": float(rms(error)),
           "attitude_error_max_after_transient_deg": float(error.max())}
    if tension is not None:
        out["tension_mean_after_transient_n"] = tension[after].mean(axis=0).tolist()
        out["tension_max_after_transient_n"] = tension[after].max(axis=0).tolist()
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
        row[f"steady_mean_{n}"] = max((d["steady_mean_u"][n] for d in q), key=abs)
        row[f"steady_mean_abs_{n}"] = max(d["steady_mean_abs_u"][n] for d in q)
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
