"""The outcome measures of one field-study run (docs/field-study.md, "Outcome measures").

The windows scale with the run: the transient is the first third of ``sim.t_final``, the steady
window the last third. A run *succeeds* when it completes, its payload's RMS position error
after the transient is at most ``SUCCESS_PAYLOAD_RMS_M`` and no two quads come closer than
``SAFETY_DISTANCE_M`` after the transient. Every continuous measure of a run that did not
complete is NaN (its logs stop at the divergence).
"""

from __future__ import annotations

import math

import numpy as np

from quadpayload.sim.metrics import min_pairwise_distance, rms, total_variation_rate
from quadpayload.sim.names import MEASURES

SUCCESS_PAYLOAD_RMS_M = 0.5     # payload RMS position error after the transient [m]
SAFETY_DISTANCE_M = 1.0         # between two quads' centres after the transient [m]

def windows(t_final: float) -> tuple[float, float]:
    """(end of the transient, start of the steady window) [s] of a run of ``t_final`` s."""
    return t_final / 3.0, t_final * 2.0 / 3.0


def settle_time(time: np.ndarray, error: np.ndarray, bound: float) -> float:
    """The first time from which ``error`` (T,) stays at or below ``bound`` to the end; NaN
    when its last sample is above."""
    above = np.flatnonzero(error > bound)
    if above.size == 0:
        return float(time[0])
    if above[-1] == error.size - 1:
        return math.nan
    return float(time[above[-1] + 1])


def failed() -> dict:
    """The outcomes of a run that did not complete: no success, every measure NaN."""
    return {"success": False, **dict.fromkeys(MEASURES, math.nan)}


def outcomes(result) -> dict:
    """Success and every measure of :data:`MEASURES` of one run (a ``Result`` of the cable
    plant, rotor-level actuators)."""
    if not result.completed or result.time.size < 2:
        return failed()
    t = result.time
    transient, steady = windows(float(result.scenario.sim.t_final))
    after, last = t >= transient, t >= steady
    payload_error = result.payload_position_d - result.payload_states[:, 0:3]
    norm = np.linalg.norm(payload_error, axis=1)
    quad_error = np.linalg.norm(result.position_error, axis=2)     # (T, N)
    u = result.logged("u")                                           # (T, N, 4) applied
    saturated = (result.logged("rotor_saturated").any(axis=2).mean(axis=0).max()
                 if any(d.name == "rotor_saturated" for d, _ in result.columns) else 0.0)
    # the roll and pitch moments' total variation per quad (N, 2), each quad's samples in one
    # contiguous row (the sums of one quad's own array)
    tv = total_variation_rate(np.ascontiguousarray(u[after][:, :, 1:3].transpose(1, 2, 0)),
                              t[after])
    out = {
        "payload_rms_m": rms(norm[after]),
        "payload_steady_m": float(np.linalg.norm(payload_error[last].mean(axis=0))),
        "formation_rms_m": float(np.sqrt((quad_error[after] ** 2).mean())),
        "min_separation_m": min_pairwise_distance(result.quad_states[after][:, :, 0:3]),
        "saturation_share": float(saturated),
        "thrust_impulse_ns": float(np.trapezoid(u[:, :, 0].sum(axis=1), t)),
        "chattering": float(np.mean(tv)),
        "settle_time_s": settle_time(t, norm, SUCCESS_PAYLOAD_RMS_M),
    }
    out["success"] = bool(out["payload_rms_m"] <= SUCCESS_PAYLOAD_RMS_M
                          and out["min_separation_m"] >= SAFETY_DISTANCE_M)
    return out
