"""Small hand-made result datasets for the figure tests: the variables and attributes a figure
reads, with values chosen so that what a figure must show is known in advance (a held square
wave, a formation that shrinks to a known distance, a payload error that decays), and no
simulation (no compilation)."""

from __future__ import annotations

import numpy as np
import xarray as xr

from quadpayload import load_scenario
from quadpayload.config.scenario import scenario_yaml

SIDE = 3.0          # m, the side of the design triangle
CLOSEST = 1.2       # m, the distance quads 1 and 2 come to at the closest approach
CLOSEST_AT = 4.0    # s


def synthetic_run(name: str = "synthetic", *, source: str = "cable-nsmc",
                  controller: str | None = None, sampled: bool = False, t_final: float = 30.0,
                  log_interval: float = 0.01, scale: float = 1.0,
                  overrides: dict | None = None) -> xr.Dataset:
    """A three-quad run on the cable plant: a triangle of side :data:`SIDE` that moves along
    x, whose quads 1 and 2 close to :data:`CLOSEST` m at :data:`CLOSEST_AT` s; payload errors
    that decay as ``scale * exp(-t / 2)``; tensions about 5 N, one cable slack in [3, 4) s;
    inputs ``u1 = 10 + 50 (-1)^k`` at sample k (a square wave held by a 100 Hz zero-order hold
    when ``sampled``, logged at every control instant); network weights ``1e-3 .. 1`` apart."""
    over = {"sim.t_final": t_final, "sim.log_interval": log_interval, **(overrides or {})}
    if controller is not None:
        over["controller.kind"] = controller
    if sampled:
        over.update({"sim.control": "sampled", "sim.control_rate": 1.0 / log_interval})
    scenario = load_scenario(source, over).model_copy(update={"name": name})
    t = np.arange(0.0, t_final + 0.5 * log_interval, log_interval)
    n_t = t.size
    corners = SIDE * np.array([[0.0, 0.0], [1.0, 0.0], [0.5, np.sqrt(3.0) / 2.0]])
    design = np.zeros((n_t, 3, 3))
    design[:, :, :2] = corners[None] + np.stack([t, np.zeros(n_t)], axis=1)[:, None, :]
    design[:, :, 2] = 5.0
    position = design.copy()
    # quads 1 and 2 move towards each other by (SIDE - CLOSEST) at CLOSEST_AT, then back
    squeeze = 0.5 * (SIDE - CLOSEST) * np.exp(-(((t - CLOSEST_AT) / 1.0) ** 2))
    position[:, 0, 0] += squeeze
    position[:, 1, 0] -= squeeze
    payload_d = design.mean(axis=1) - np.array([0.0, 0.0, 2.0])
    decay = scale * np.exp(-t / 2.0)
    payload = payload_d + np.stack([decay, 0.5 * decay, 0.2 * decay], axis=1)
    k = np.arange(n_t)
    u = np.zeros((n_t, 3, 4))
    u[:, :, 0] = (10.0 + 50.0 * (-1.0) ** k)[:, None]
    u[:, :, 1] = (5.0 * np.sin(2.0 * np.pi * 0.3 * t))[:, None]
    tension = 5.0 + np.sin(t)[:, None] * np.array([0.5, 1.0, 1.5])[None]
    slack = np.zeros((n_t, 3), dtype=np.int8)
    slack[(t >= 3.0) & (t < 4.0), 2] = 1
    tension[slack > 0] = 0.0
    theta = np.ones((n_t, 3, 6)) * (1.0 - np.exp(-t))[:, None, None]
    theta *= 10.0 ** -np.arange(6.0)[None, None, :] * 0.6   # 0.6 .. 6e-6: one line per decade
    ds = xr.Dataset(
        {"position": (("time", "quad", "axis"), position),
         "position_d": (("time", "quad", "axis"), design),
         "position_error": (("time", "quad", "axis"), design - position),
         "attitude_error": (("time", "quad", "axis"), np.zeros((n_t, 3, 3))),
         "u": (("time", "quad", "input"), u),
         "payload_position": (("time", "axis"), payload),
         "payload_position_d": (("time", "axis"), payload_d),
         "tension": (("time", "quad"), tension),
         "slack": (("time", "quad"), slack),
         "theta_hat_norm": (("time", "quad", "output"), theta)},
        coords={"time": t, "quad": [1, 2, 3], "axis": ["x", "y", "z"],
                "input": ["u1", "u2", "u3", "u4"], "output": [f"f{i}" for i in range(1, 7)]})
    ds.attrs = {"scenario_name": name, "controller": scenario.controller.kind,
                "plant": scenario.plant.model, "status": "completed",
                "status_message": "completed", "status_time_s": float("nan"),
                "scenario": scenario_yaml(scenario)}
    return ds
