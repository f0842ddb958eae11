"""The environment stage: forces of the surroundings on the quads and the payload.
``none``: still air, no force; ``wind``: mean wind, gusts and turbulence (docs/wind.md)."""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from quadpayload.core.numerics import kernel
from quadpayload.core.stages import Environment, get, register
from quadpayload.core.wind.build import WindParams, turbulence_bytes, wind_params
from quadpayload.core.wind.field import add_wind_drag, wind_series, wind_velocity

StillAirParams = namedtuple("StillAirParams", [])


@kernel(forceinline=True)
def _forces(p, t, y, fext, payload_force):
    pass


class StillAir(Environment):
    """No environment force."""

    kind = "none"
    label = "still air"
    params_type = StillAirParams

    def params(self, scenario, context):
        return StillAirParams()

    def forces_kernel(self):
        return _forces


NONE = register(StillAir())


@kernel(forceinline=True)
def _wind_forces(p, t, y, fext, payload_force):
    # air-relative linear drag, -K (v - w) = -K v + K w: the plants already apply -K v, so the
    # wind adds K w to each quad and c_L w to the payload (docs/wind.md)
    wx, wy, wz = wind_velocity(t, p.mean, p.gusts, p.samples, p.dt)
    add_wind_drag(wx, wy, wz, p.drag, p.payload_drag, fext, payload_force)


class Wind(Environment):
    """Mean wind, 1 - cos gusts and Dryden turbulence (``environment.wind``, docs/wind.md): one
    wind field for the team, acting through the quads' and the payload's linear drag."""

    kind = "wind"
    label = "wind"
    params_type = WindParams

    def check_scenario(self, scenario):
        if scenario.sim.integrator == "rk45" and scenario.environment.wind.turbulence != "none":
            raise ValueError("sim.integrator: rk45 cannot integrate turbulence (sampled once per "
                             "step, only continuous in time; its step collapses); use rk4")

    def params(self, scenario, context):
        has_payload = get("plant", scenario.plant.model).has_payload
        return wind_params(scenario.environment.wind, scenario, has_payload=has_payload)

    def forces_kernel(self):
        return _wind_forces

    def memory(self, scenario):
        # the turbulence samples and, once per series, the logged wind
        return turbulence_bytes(scenario.environment.wind, scenario.sim.n_steps)

    def series(self, params, times):
        out = np.empty((times.shape[0], 3))
        wind_series(times, params.mean, params.gusts, params.samples, params.dt, out)
        return {"wind_velocity": (("time", "axis"), out, {
            "units": "m/s", "long_name": "wind velocity, world frame (one field for the team)"})}


WIND = register(Wind())
