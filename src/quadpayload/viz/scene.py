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
FINEST_STEP = 0.05   # s, the densest frames of an adaptive schedule (20 per simulated second)
SPARSEST_STEP = 2.0  # s, the sparsest, where nothing moves
SMOOTHING_S = 0.25   # s, the moving average that keeps chatter from counting as motion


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
    anchors : (T, N, 3) m, each cable's end on the payload: its centre for a point mass, the
        attachment points x_0 + R r_i of a rigid payload; None without a payload
    rigid : whether the payload is a rigid body (its anchors outline it)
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
    anchors: np.ndarray | None = None
    rigid: bool = False

    def cable_end(self, i: int, k: int) -> np.ndarray:
        """(3,) m, cable ``k``'s end on the payload at sample ``i``."""
        return self.payload[i] if self.anchors is None else self.anchors[i, k]

    @property
    def n(self) -> int:
        return self.quads.shape[1]

    @property
    def ground(self) -> np.ndarray:
        """(T,) m, the height of the ground (world z = 0) in the leader's frame."""
        return -self.origin[:, 2]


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


def _anchors(ds, payload: np.ndarray | None, n: int) -> tuple[np.ndarray | None, bool]:
    """Each cable's end on the payload (T, N, 3) [m, world] and whether it is a rigid body:
    the attachment points x_0 + R r_i of the run's scenario (plants/rigid.py) where the dataset
    has the payload's attitude, else the payload's centre."""
    if payload is None:
        return None, False
    centre = np.repeat(payload[:, None, :], n, axis=1)
    if "payload_attitude" not in ds or "scenario" not in ds.attrs:
        return centre, False
    from quadpayload.config.scenario import scenario_from_yaml
    from quadpayload.core.plants.rigid import attachment_points, rotations

    try:
        s = scenario_from_yaml(ds.attrs["scenario"])
    except Exception:   # a result written by another version: the cables end at the centre
        return centre, False
    rot = rotations(np.asarray(ds["payload_attitude"].values, dtype=float))
    return centre + np.einsum("tij,kj->tki", rot, attachment_points(s)), True


def run_scene(ds) -> Scene:
    """The :class:`Scene` of a result dataset (``quadpayload.sim.store.load_result``)."""
    position = _values(ds, "position")
    position_d = _values(ds, "position_d")
    origin = position_d[:, LEADER, :]
    payload = _values(ds, "payload_position")
    payload_d = _values(ds, "payload_position_d")
    slack = ds["slack"].values.astype(bool) if "slack" in ds else None
    anchors, rigid = _anchors(ds, payload, position.shape[1])
    return Scene(
        time=np.asarray(ds["time"].values, dtype=float), origin=origin,
        quads=position - origin[:, None, :], desired=position_d - origin[:, None, :],
        payload=None if payload is None else payload - origin,
        payload_d=None if payload_d is None else payload_d - origin,
        tension=_values(ds, "tension"), slack=slack,
        error=np.linalg.norm(_values(ds, "position_error"), axis=-1), u=_values(ds, "u"),
        static_tension=_static_tension(ds), name=str(ds.attrs.get("scenario_name", "run")),
        plant=str(ds.attrs.get("plant", "")), controller=str(ds.attrs.get("controller", "")),
        anchors=None if anchors is None else anchors - origin[:, None, :], rigid=rigid)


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


def _averaged(values: np.ndarray, at: np.ndarray, half: int) -> np.ndarray:
    """``values`` (T, ...) averaged over the samples ``at - half .. at + half`` (clipped to the
    run; NaN counts as 0, which a diverged run's last samples are the only place to have)."""
    total = np.cumsum(np.nan_to_num(np.concatenate([np.zeros_like(values[:1]), values])),
                      axis=0)
    lo = np.clip(at - half, 0, values.shape[0] - 1)
    hi = np.clip(at + half + 1, 1, values.shape[0])
    count = (hi - lo).reshape((-1,) + (1,) * (values.ndim - 1))
    return (total[hi] - total[lo]) / count


def scene_change(scene: Scene, at: np.ndarray) -> np.ndarray:
    """(len(at) - 1,) how much the scene changes between the samples ``at``: the largest
    displacement of a quad or the payload in the leader's frame (m) plus, on the cable plant,
    the largest change of a cable's tension in hover tensions, both after a moving average
    over :data:`SMOOTHING_S` (chatter at the control rate is not motion a reader follows)."""
    s = scene
    bodies = s.quads if s.payload is None else np.concatenate([s.quads, s.payload[:, None]], 1)
    dt = float(np.median(np.diff(s.time))) if s.time.size > 1 else 1.0
    half = max(0, int(round(SMOOTHING_S / dt / 2)))
    change = np.linalg.norm(np.diff(_averaged(bodies, at, half), axis=0), axis=-1).max(axis=1)
    if s.tension is not None and s.static_tension:
        tension = _averaged(s.tension / s.static_tension, at, half)
        change = change + np.abs(np.diff(tension, axis=0)).max(axis=1)
    return np.where(np.isfinite(change), change, 0.0)


def adaptive_frame_indices(scene: Scene, max_frames: int) -> np.ndarray:
    """At most ``max_frames`` logged samples to show, dense where the scene changes fast (the
    transient, the slack of the cables) and sparse where it rests.

    The candidates are instants :data:`FINEST_STEP` apart (closer on a run short enough for
    the budget). Each step between two costs ``weight * change + dt / sparsest``
    (:func:`scene_change`; ``sparsest`` is :data:`SPARSEST_STEP`, or longer where half the
    budget would not cover the run at that step) and a frame is kept each time the cumulative
    cost passes a whole number: the frames are at least a frame per ``sparsest`` seconds and
    as dense as the budget allows where things move. ``weight`` is the largest that keeps
    the count within ``max_frames`` (bisection). The first and the last sample are frames.
    """
    time = scene.time
    if time.size <= 2 or max_frames <= 2:
        return np.unique([0, time.size - 1])[:max(max_frames, 1)]
    duration = float(time[-1] - time[0])
    logged = float(np.median(np.diff(time)))
    grid_step = max(logged, min(FINEST_STEP, duration / (max_frames - 1)))
    grid = frame_indices(time, start=float(time[0]), step=grid_step)
    grid = np.unique(np.append(grid, time.size - 1))
    if grid.size <= max_frames:
        return grid
    change = scene_change(scene, grid)
    rest = np.diff(time[grid]) / max(SPARSEST_STEP, 2.0 * duration / max_frames)

    def frames(weight: float) -> np.ndarray:
        whole = np.floor(np.concatenate([[0.0], np.cumsum(weight * change + rest)]))
        keep = np.concatenate([[True], whole[1:] != whole[:-1]])
        keep[-1] = True
        return grid[keep]

    low, high = 0.0, 1.0
    while frames(high).size <= max_frames and high < 1e12:
        low, high = high, 2.0 * high
    for _ in range(50):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if frames(mid).size <= max_frames else (low, mid)
    return frames(low)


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
