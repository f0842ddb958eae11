"""From a wind section and its scenario to the arrays the wind kernels read (assembly time,
plain numpy and scipy): the flight conditions that set the Dryden filters, the turbulence
sampled once per step of the run, and :data:`WindParams`.

The turbulence of a run is generated before it starts, by the exact discretisation driven by
the run's ``turbulence`` stream (``core.streams``): (n_steps + 1) x 3 float64, 24 bytes per step
(2.9 MB for 120 s at dt = 1 ms). The normal numbers are drawn in blocks, so they add at most
``block`` x 4 x 8 bytes while the samples are made.
"""

from __future__ import annotations

from collections import namedtuple
from typing import NamedTuple

import numpy as np

from quadpayload.config.wind import LOW_ALTITUDE_RANGE, WindConfig
from quadpayload.core import layout as L
from quadpayload.core.streams import NormalStream
from quadpayload.core.trajectories.base import leader_state, trajectory_params
from quadpayload.core.wind.dryden import (
    N_STATES,
    DrydenDiscrete,
    DrydenModel,
    discretise,
    dryden_model,
    dryden_sequence,
    initial_state,
    low_altitude_turbulence,
    w20,
)
from quadpayload.core.wind.field import GUST_COLUMNS

TURBULENCE_STREAM = "turbulence"
BYTES_PER_STEP = 3 * 8  # the turbulence samples of one step

# mean: (3,) [m/s]; gusts: (G, 5) rows (A_x, A_y, A_z, t0, d); samples: (K, 3) turbulence at
# t = k dt [m/s]; dt [s]; drag: (3,) K1..K3 [N s/m]; payload_drag: c_L [N s/m]
WindParams = namedtuple("WindParams", ["mean", "gusts", "samples", "dt", "drag", "payload_drag"])


class FlightConditions(NamedTuple):
    """What the Dryden filters are set from, as resolved for one run."""

    altitude: float           # h of the low-altitude formulas [m] (after clipping)
    leader_altitude: float    # the leader's mean altitude over the run [m]
    airspeed: float           # V of the filters [m/s] (after the floor)
    relative_speed: float     # the leader's mean speed relative to the mean wind [m/s]
    frame: np.ndarray         # (3, 3) columns: the turbulence axes u, v, w (world frame)


def leader_path(scenario, samples: int = 513) -> tuple[np.ndarray, np.ndarray]:
    """The leader's positions and velocities (samples, 3) at evenly spaced times over the run."""
    trajectory = trajectory_params(scenario)
    out = np.empty((samples, L.NREF))
    for k, t in enumerate(np.linspace(0.0, scenario.sim.t_final, samples)):
        leader_state(trajectory, t, out[k])
    return out[:, L.R_POS:L.R_POS + 3].copy(), out[:, L.R_VEL:L.R_VEL + 3].copy()


def turbulence_frame(relative_wind) -> np.ndarray:
    """The turbulence axes as columns: u along the horizontal part of the mean wind relative
    to the vehicle, v horizontal to its left, w up (MIL-F-8785C's low-altitude axes); u along
    world x when that horizontal wind is below 1 mm/s."""
    horizontal = np.array([relative_wind[0], relative_wind[1], 0.0], dtype=float)
    norm = float(np.hypot(horizontal[0], horizontal[1]))
    e_u = horizontal / norm if norm > 1e-3 else np.array([1.0, 0.0, 0.0])
    e_w = np.array([0.0, 0.0, 1.0])
    return np.column_stack([e_u, np.cross(e_w, e_u), e_w])


def flight_conditions(wind: WindConfig, scenario) -> FlightConditions:
    """The altitude, reference airspeed and turbulence axes of ``scenario``'s run.

    Altitude: ``wind.altitude``, else the leader's mean altitude over the run clipped to the
    low-altitude model's range (3.05-304.8 m). Airspeed: ``wind.airspeed``, else the mean over
    the run of |mean wind - leader velocity| (the speed at which the frozen field passes the
    team), raised to ``wind.airspeed_floor``.
    """
    positions, velocities = leader_path(scenario)
    leader_altitude = float(positions[:, 2].mean())
    low, high = LOW_ALTITUDE_RANGE
    altitude = wind.altitude if wind.altitude is not None else min(max(leader_altitude, low),
                                                                  high)
    relative = np.asarray(wind.mean, dtype=float) - velocities
    relative_speed = float(np.linalg.norm(relative, axis=1).mean())
    airspeed = wind.airspeed if wind.airspeed is not None else max(relative_speed,
                                                                   wind.airspeed_floor)
    return FlightConditions(float(altitude), leader_altitude, float(airspeed), relative_speed,
                            turbulence_frame(relative.mean(axis=0)))


def turbulence_model(wind: WindConfig, scenario) -> DrydenModel | None:
    """The Dryden shaping filters of the run (None without turbulence)."""
    if wind.turbulence == "none":
        return None
    cond = flight_conditions(wind, scenario)
    wind_20ft = wind.w20 if wind.w20 is not None else w20(wind.intensity)
    sigma, length = low_altitude_turbulence(wind_20ft, cond.altitude)
    if wind.sigma is not None:
        sigma = np.asarray(wind.sigma, dtype=float)
    if wind.length_scale is not None:
        length = np.asarray(wind.length_scale, dtype=float)
    return dryden_model(sigma, length, cond.airspeed, cond.frame)


def turbulence_samples(disc: DrydenDiscrete, n_steps: int, seed: int,
                       stream: str = TURBULENCE_STREAM, block: int = 65536) -> np.ndarray:
    """The turbulence velocity at t = 0, dt, ..., n_steps dt: (n_steps + 1, 3) [m/s].

    Row 0 of the stream's noise draws the stationary first state; row k the step to t = k dt.
    The result does not depend on ``block`` (the stream is the same however it is cut)."""
    if n_steps < 0 or block < 1:
        raise ValueError(f"n_steps must be >= 0 and block >= 1, got {n_steps}, {block}")
    normals = NormalStream(seed, stream, N_STATES)
    state = initial_state(disc, normals.take(1)[0])
    out = np.empty((n_steps + 1, 3))
    out[0] = disc.C @ state
    noise = np.empty((min(block, max(n_steps, 1)), N_STATES))
    k = 1
    while k <= n_steps:
        m = min(noise.shape[0], n_steps + 1 - k)
        rows = normals.fill(noise[:m])
        dryden_sequence(state, disc.A, disc.L_chol, disc.C, rows, out[k:k + m])
        k += m
    return out


def gust_rows(wind: WindConfig) -> np.ndarray:
    """The gusts as the (G, 5) array that ``field.wind_velocity`` reads."""
    rows = np.zeros((len(wind.gusts), GUST_COLUMNS))
    for g, gust in enumerate(wind.gusts):
        rows[g] = (*gust.amplitude, gust.start, gust.duration)
    return rows


def wind_params(wind: WindConfig, scenario, *, has_payload: bool) -> WindParams:
    """The wind of ``scenario``'s run for the kernels: the turbulence is generated here.

    ``has_payload``: whether the plant has a payload, which then feels ``payload.drag`` w.
    """
    dt = float(scenario.sim.dt)
    model = turbulence_model(wind, scenario)
    if model is None:
        samples = np.zeros((1, 3))
    else:
        samples = turbulence_samples(discretise(model, dt), scenario.sim.n_steps,
                                     scenario.sim.seed)
    drag = np.asarray(scenario.quadrotor.drag_translational, dtype=float)
    payload_drag = float(scenario.payload.drag) if has_payload else 0.0
    return WindParams(np.asarray(wind.mean, dtype=float), gust_rows(wind), samples, dt, drag,
                      payload_drag)


def turbulence_bytes(wind: WindConfig, n_steps: int) -> int:
    """Memory the run's turbulence samples hold [bytes] (for the run-size check)."""
    return BYTES_PER_STEP * (n_steps + 1) if wind.turbulence != "none" else BYTES_PER_STEP
