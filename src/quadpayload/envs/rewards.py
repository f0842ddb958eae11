"""The environments' reward and terminations (docs/learning.md, "Rewards and terminations"),
from the true states at each control sample.

reward = alive + payload exp(-|payload error| / 1 m) + formation exp(-mean_i |slot error_i| / 1 m)
         - separation sum_{i<j} max(0, 1 - d_ij / d_safe) - effort mean(a^2)
         - smoothness mean((a - a_before)^2)

The tracking terms are bounded bonuses, so that ending an episode early never pays.

An episode terminates when the loop diverges (the run's divergence tests), a quad's centre is
below the ground (z < -ground_tolerance_m), two quads are closer than the safety distance, or
the payload's error exceeds ``payload_error_bound_m``; it is truncated at ``sim.t_final``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel
from quadpayload.sim.metrics import safety_distance

ERROR_SCALE_M = 1.0   # the tracking bonuses' length scale [m]


@dataclass(frozen=True)
class RewardWeights:
    alive: float = 1.0
    payload: float = 1.0
    formation: float = 0.5
    separation: float = 10.0
    effort: float = 0.01
    smoothness: float = 0.01


@dataclass(frozen=True)
class Terminations:
    ground_tolerance_m: float = 0.05
    separation_m: float | None = None    # None: sim.metrics.safety_distance of the arm length
    payload_error_bound_m: float = 20.0


def configured(cls, given: dict | None, what: str):
    """``cls`` with the fields of ``given`` (a mapping) replaced; an unknown key is refused
    naming the known ones."""
    base = cls()
    if not given:
        return base
    known = [f.name for f in fields(cls)]
    wrong = sorted(set(given) - set(known))
    if wrong:
        raise ValueError(f"{what}: unknown key {wrong[0]!r}; known: {', '.join(known)}")
    return replace(base, **{k: (None if v is None else float(v)) for k, v in given.items()})


def separation_limit(t: Terminations, scenario) -> float:
    return (safety_distance(scenario.quadrotor.arm_length) if t.separation_m is None
            else t.separation_m)


# why an episode terminated (reward's ``why`` codes), by rising precedence: a later test
# overrides an earlier one
WHY = ("", "payload error beyond its bound", "quads closer than the safety distance",
       "ground contact")
WHY_PAYLOAD, WHY_CLOSE, WHY_GROUND = 1, 2, 3


def weight_vector(w: RewardWeights) -> np.ndarray:
    """The weights as the kernel's array (alive, payload, formation, separation, effort,
    smoothness)."""
    return np.array([getattr(w, f.name) for f in fields(RewardWeights)])


@kernel(forceinline=True)
def reward_world(w, plant, ref, a, a_before, n, has_payload, weights, ground_tolerance,
                 payload_bound, d_safe):
    """(reward, termination code: 0 for none, else an index into :data:`WHY`) of world w: its
    true plant state ``plant[w]`` (its first n_plant values), reference rows ``ref[w]``
    (N + 1, NREF) and clipped normalised actions ``a[w]`` (N, 4) after ``a_before[w]``.
    ``weights``: :func:`weight_vector`; a ``d_safe`` of 0 turns the separation terms off."""
    y = plant[w]
    slot = 0.0
    grounded = False
    for i in range(n):
        r = ref[w, i]
        e2 = 0.0
        for j in range(3):
            e2 += (y[L.NX * i + j] - r[L.R_POS + j]) ** 2
        slot += math.sqrt(e2)
        grounded = grounded or y[L.NX * i + 2] < -ground_tolerance
    slot /= n
    payload = 0.0
    if has_payload:
        e2 = 0.0
        for j in range(3):
            e2 += (y[L.NX * n + j] - ref[w, n, L.R_POS + j]) ** 2
        payload = math.sqrt(e2)
    crowding = 0.0
    close = False
    if d_safe > 0.0:
        for i in range(n):
            for m in range(i + 1, n):
                d2 = 0.0
                for j in range(3):
                    d2 += (y[L.NX * i + j] - y[L.NX * m + j]) ** 2
                d = math.sqrt(d2)
                crowding += max(0.0, 1.0 - d / d_safe)
                close = close or d < d_safe
    effort = 0.0
    change = 0.0
    for i in range(n):
        for j in range(4):
            effort += a[w, i, j] ** 2
            change += (a[w, i, j] - a_before[w, i, j]) ** 2
    reward = (weights[0] + weights[1] * math.exp(-payload / ERROR_SCALE_M)
              + weights[2] * math.exp(-slot / ERROR_SCALE_M) - weights[3] * crowding
              - weights[4] * effort / (4 * n) - weights[5] * change / (4 * n))
    code = 0
    if payload > payload_bound:
        code = WHY_PAYLOAD
    if close:
        code = WHY_CLOSE
    if grounded:
        code = WHY_GROUND
    return reward, code
