"""The score of one trial from its training runs (docs/tuning.md, "Objective").

``score = (successes + q) / runs`` with ``q = 1 - mean_i c_i``, ``c_i = rms_i / (rms_i +
RMS_SCALE_M)``: the success rate first, since one more success (1 / runs) always outweighs any
change of ``q`` (at most 1 / runs), and then the payload's RMS position error after the
transient, softly capped (``c`` rises from 0 through 1/2 at ``RMS_SCALE_M`` towards 1), so the
score neither plateaus while the successes do not change nor lets one far-off run dominate.
A run that diverged or was refused (gains outside what the controller accepts) counts as
``c = 1``: worst. The score lies in [0, 1 + 1 / runs].
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from quadpayload.sim.outcomes import SUCCESS_PAYLOAD_RMS_M

RMS_SCALE_M = SUCCESS_PAYLOAD_RMS_M     # where the continuous term is half its cap [m]


def score(runs: pd.DataFrame) -> dict[str, float]:
    """The score of one trial and its parts, from its rows of a field-study runs table
    (``success``, ``status``, ``payload_rms_m``)."""
    n = len(runs)
    if n == 0:
        raise ValueError("a trial without runs has no score")
    rms = runs["payload_rms_m"].to_numpy(dtype=float)
    completed = (runs["status"] == "completed").to_numpy()
    ok = completed & np.isfinite(rms)
    capped = np.ones(n)
    capped[ok] = rms[ok] / (rms[ok] + RMS_SCALE_M)
    successes = int(runs["success"].astype(bool).sum())
    q = 1.0 - float(capped.mean())
    return {"score": (successes + q) / n, "successes": successes, "runs": n,
            "success_rate": successes / n, "capped_rms_mean": float(capped.mean()),
            "payload_rms_median_m": float(np.median(rms[ok])) if ok.any() else math.nan,
            "not_completed": int((~completed).sum())}
