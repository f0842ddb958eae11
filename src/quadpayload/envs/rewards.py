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

from dataclasses import dataclass, fields, replace

import numpy as np

from quadpayload.core import layout as L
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


def pair_distances(q: np.ndarray) -> np.ndarray:
    """(W, P) distances of every pair i < j of quad positions ``q`` (W, N, 3)."""
    i, j = np.triu_indices(q.shape[1], 1)
    return np.linalg.norm(q[:, i] - q[:, j], axis=-1)


def evaluate(plant: np.ndarray, ref: np.ndarray, a: np.ndarray, a_before: np.ndarray, n: int,
             has_payload: bool, w: RewardWeights, t: Terminations, d_safe: float):
    """(reward (W,), terminated (W,), why (W,) str) of the true plant states (W, n_plant),
    reference rows (W, N + 1, NREF) and normalised actions (W, N, 4)."""
    q = plant[:, :L.NX * n].reshape(plant.shape[0], n, L.NX)[..., 0:3]
    slot = np.linalg.norm(q - ref[:, :n, L.R_POS:L.R_POS + 3], axis=-1).mean(axis=1)
    if has_payload:
        payload = np.linalg.norm(plant[:, L.NX * n: L.NX * n + 3]
                                 - ref[:, n, L.R_POS:L.R_POS + 3], axis=-1)
    else:
        payload = np.zeros(plant.shape[0])
    d = pair_distances(q)
    spaced = d.shape[1] and d_safe > 0.0   # a limit of 0 turns the separation terms off
    crowding = np.maximum(0.0, 1.0 - d / d_safe).sum(axis=1) if spaced else 0.0
    reward = (w.alive + w.payload * np.exp(-payload / ERROR_SCALE_M)
              + w.formation * np.exp(-slot / ERROR_SCALE_M) - w.separation * crowding
              - w.effort * (a ** 2).mean(axis=(1, 2))
              - w.smoothness * ((a - a_before) ** 2).mean(axis=(1, 2)))
    why = np.full(plant.shape[0], "", dtype=object)
    too_close = (d < d_safe).any(axis=1) if spaced else np.zeros(plant.shape[0], bool)
    why[payload > t.payload_error_bound_m] = "payload error beyond its bound"
    why[too_close] = "quads closer than the safety distance"
    why[(q[..., 2] < -t.ground_tolerance_m).any(axis=1)] = "ground contact"
    return reward, why != "", why
