"""A run's scene in the frame that follows the leader, for the animation
(:mod:`quadpayload.viz.animate`) and the interactive viewer (:mod:`quadpayload.viz.viewer`).

The leader's desired position (quad 1's ``position_d``) is the origin at every instant and the
axes stay parallel to the world's: the design formation then stands still, and the quads, the
payload and the cables move about it on the scale of metres, where in the world frame they are
a dot on a path of a hundred metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

LEADER = 0   # quad 1 leads (the result's ``conventions`` attribute)


@dataclass(frozen=True)
class Scene:
    """The arrays of one run that a view draws; positions in the leader's frame.

    time : (T,) s
    origin : (T, 3) m, the leader's desired position, world frame
    quads, desired : (T, N, 3) m, actual and desired quad positions
    payload, payload_d : (T, 3) m, or None on a plant without a payload state (P1)
    tension : (T, N) N, or None; slack : (T, N) bool, or None
    error : (T, N) m, the norm of the position error
    u : (T, N, 4), the inputs u1..u4 (N, N, N, N m)
    static_tension : N, the tension of each cable at hover, m_L g / (N cos alpha), or None
    name, plant, controller : the run's scenario name, plant and controller kind
    """

    time: np.ndarray
    origin: np.ndarray
    quads: np.ndarray
    desired: np.ndarray
    payload: np.ndarray | None
    payload_d: np.ndarray | None
    tension: np.ndarray | None
    slack: np.ndarray | None
    error: np.ndarray
    u: np.ndarray
    static_tension: float | None
    name: str
    plant: str
    controller: str

    @property
    def n(self) -> int:
        return self.quads.shape[1]


def _values(ds, name: str) -> np.ndarray | None:
    return np.asarray(ds[name].values, dtype=float) if name in ds else None


def _static_tension(ds) -> float | None:
    """m_L g / (N cos alpha) from the run's scenario (None without a payload)."""
    if "payload_position" not in ds or "scenario" not in ds.attrs:
        return None
    from quadpayload.config.scenario import scenario_from_yaml

    try:
        s = scenario_from_yaml(ds.attrs["scenario"])
    except Exception:   # a result written by another version: draw without the reference
        return None
    if s is None:
        return None
    return s.payload.mass * s.quadrotor.gravity / (s.formation.n * math.cos(s.formation.alpha))


def run_scene(ds) -> Scene:
    """The :class:`Scene` of a result dataset (``quadpayload.sim.store.load_result``)."""
    position = _values(ds, "position")
    position_d = _values(ds, "position_d")
    origin = position_d[:, LEADER, :]
    payload = _values(ds, "payload_position")
    payload_d = _values(ds, "payload_position_d")
    slack = ds["slack"].values.astype(bool) if "slack" in ds else None
    return Scene(
        time=np.asarray(ds["time"].values, dtype=float), origin=origin,
        quads=position - origin[:, None, :], desired=position_d - origin[:, None, :],
        payload=None if payload is None else payload - origin,
        payload_d=None if payload_d is None else payload_d - origin,
        tension=_values(ds, "tension"), slack=slack,
        error=np.linalg.norm(_values(ds, "position_error"), axis=-1), u=_values(ds, "u"),
        static_tension=_static_tension(ds), name=str(ds.attrs.get("scenario_name", "run")),
        plant=str(ds.attrs.get("plant", "")), controller=str(ds.attrs.get("controller", "")))


def frame_indices(time: np.ndarray, *, start: float = 0.0, end: float | None = None,
                  step: float) -> np.ndarray:
    """The logged samples nearest to ``start, start + step, ...`` up to ``end`` (default: the
    run's end), without repeats; ``step`` in seconds of simulated time."""
    if time.size == 0:
        return np.zeros(0, dtype=int)
    end = float(time[-1]) if end is None else min(float(end), float(time[-1]))
    start = max(float(start), float(time[0]))
    if end < start:
        return np.zeros(0, dtype=int)
    wanted = start + step * np.arange(int(math.floor((end - start) / step + 1e-9)) + 1)
    idx = np.clip(np.searchsorted(time, wanted), 0, time.size - 1)
    before = np.clip(idx - 1, 0, time.size - 1)
    nearer = np.abs(time[before] - wanted) <= np.abs(time[idx] - wanted)
    return np.unique(np.where(nearer, before, idx))


def min_quad_distance(quads: np.ndarray) -> np.ndarray:
    """(T,) m, the smallest distance between two quads at each sample (``quads`` (T, N, 3))."""
    diff = quads[:, :, None, :] - quads[:, None, :, :]
    dist = np.linalg.norm(diff, axis=-1)
    n = quads.shape[1]
    dist[:, np.arange(n), np.arange(n)] = np.inf
    return dist.min(axis=(1, 2))


def view_box(points: list[np.ndarray], margin: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) corners, m, of a box around every point of ``points`` (arrays ending in 3),
    grown by ``margin``; NaN samples (after a divergence) are left out."""
    flat = np.concatenate([p.reshape(-1, 3) for p in points if p is not None])
    flat = flat[np.isfinite(flat).all(axis=1)]
    if flat.size == 0:
        return np.full(3, -1.0), np.full(3, 1.0)
    return flat.min(axis=0) - margin, flat.max(axis=0) + margin
