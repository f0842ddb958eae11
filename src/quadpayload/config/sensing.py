"""The sensors section (``sensors``): what the controller measures of each quad, as presets
(``sensors.preset: perfect | mocap | gps``) and per channel group keys that override them.
docs/sensors.md gives the model, the presets' levels and their sources.

A channel group is three states of a quad (layout.py): ``position`` (x, y, z), ``velocity``
(xdot, ydot, zdot), ``attitude`` (phi, theta, psi) and ``rates`` (the Euler rates phidot,
thetadot, psidot, which the state holds). Each has a white-noise standard deviation ``sigma``
of one measurement, a constant ``bias`` (given, or drawn once per run and quad from
``bias_sigma``), a measurement ``rate`` and an optional first-order digital filter
(``filter_time_constant``). ``neighbours`` sets a separate noise level for the relative positions
of the neighbours that the formation terms read (the paper's future work); without it they come
from the quads' own measured positions. Every key is SI; ``null`` takes the preset's value.

This module checks what one section can check; :func:`check_scenario` checks what needs the
rest of the scenario (the integration step, the control mode, the number of quads).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, NamedTuple

from pydantic import BaseModel, Field, create_model, model_validator

from quadpayload.config import registry
from quadpayload.config.fields import NonNegFloat, Number, PositiveFloat, Section, quantity

DEG = math.pi / 180.0
GROUPS = ("position", "velocity", "attitude", "rates")
UNITS = {"position": "m", "velocity": "m/s", "attitude": "rad", "rates": "rad/s"}
# a bound on every sigma and bias of a group: a larger value is a unit mistake, not a sensor
# (the position limit of a run is 1 km; an angle error beyond pi is no measurement)
LIMITS = {"position": 100.0, "velocity": 100.0, "attitude": math.pi, "rates": 100.0}
PRESET_NAMES = ("perfect", "mocap", "gps")
SensorPreset = Literal["perfect", "mocap", "gps"]
# relative tolerance of the whole-multiple checks between rates and steps
RATE_TOLERANCE = 1e-9


class Level(NamedTuple):
    """One group's level in a preset: sigma and bias_sigma per axis, rate [Hz] (None: one
    sample per integration step)."""

    sigma: tuple[float, float, float]
    bias_sigma: tuple[float, float, float]
    rate: float | None


def _axes(value: float) -> tuple[float, float, float]:
    return (value, value, value)


_NONE = Level(_axes(0.0), _axes(0.0), None)
# docs/sensors.md, "Presets", gives the source of every number
PRESETS: dict[str, dict[str, Level]] = {
    "perfect": dict.fromkeys(GROUPS, _NONE),
    # marker motion capture (Vicon, OptiTrack) at 100 Hz
    "mocap": {
        "position": Level(_axes(1.0e-3), _axes(0.5e-3), 100.0),
        "velocity": Level(_axes(0.035), _axes(0.0), 100.0),
        "attitude": Level(_axes(0.0035), _axes(0.0035), 100.0),
        "rates": Level(_axes(0.0035), _axes(0.0), 100.0),
    },
    # decimetre-class GNSS/INS: position and velocity at 10 Hz, attitude and rates from the
    # inertial unit at 200 Hz
    "gps": {
        "position": Level((0.05, 0.05, 0.1), (0.1, 0.1, 0.2), 10.0),
        "velocity": Level(_axes(0.05), _axes(0.0), 10.0),
        "attitude": Level((0.3 * DEG, 0.3 * DEG, 1.0 * DEG), (0.2 * DEG, 0.2 * DEG, 0.5 * DEG),
                          200.0),
        "rates": Level(_axes(0.015), _axes(0.0), 200.0),
    },
}


class _Channel(Section):
    """One channel group's keys (the fields are declared per group, with its unit)."""

    @model_validator(mode="after")
    def _one_bias(self):
        if self.bias is not None and self.bias_sigma is not None:
            raise ValueError("give bias or bias_sigma, not both (a given bias is not drawn)")
        return self


def _channel(group: str, what: str) -> type[Section]:
    unit, limit = UNITS[group], LIMITS[group]
    sigma = Annotated[NonNegFloat, Field(le=limit)]
    spread = sigma | tuple[sigma, sigma, sigma]
    offset = Annotated[Number, Field(ge=-limit, le=limit)]
    bias = tuple[offset, offset, offset]
    return create_model(
        f"{group.capitalize()}Channel", __base__=_Channel,
        __doc__=f"Noise, bias and rate of the {what} measurement of every quad.",
        sigma=(spread | None, quantity(
            None, unit, f"white-noise standard deviation of one {what} measurement: one value "
                        f"for the three axes or one each; null: the preset's")),
        bias=(bias | list[bias] | None, quantity(
            None, unit, f"constant {what} bias: one vector for every quad or one per quad; "
                        f"null: drawn once per run and quad from bias_sigma")),
        bias_sigma=(spread | None, quantity(
            None, unit, f"standard deviation of the drawn {what} bias: one value for the three "
                        f"axes or one each; null: the preset's")),
        rate=(PositiveFloat | None, quantity(
            None, "Hz", f"{what} measurement rate; null: sensors.rate")),
        filter_time_constant=(PositiveFloat | None, quantity(
            None, "s", f"time constant of a first-order digital filter on the {what} "
                       f"measurement; null: sensors.filter_time_constant (null there: "
                       f"unfiltered)")),
    )


# position and velocity in the world frame, attitude as ZYX Euler angles, rates as their rates
PositionChannel = _channel("position", "position")
VelocityChannel = _channel("velocity", "velocity")
AttitudeChannel = _channel("attitude", "attitude")
RatesChannel = _channel("rates", "Euler-rate")


class NeighboursChannel(Section):
    """The relative positions p_j - p_i of its neighbours that each quad measures (the
    formation terms' input), with a noise level of their own."""

    sigma: (Annotated[NonNegFloat, Field(le=LIMITS["position"])] | None) = quantity(
        None, "m", "white-noise standard deviation of one relative position measurement, per "
                   "axis and neighbour; null: the formation terms read the quads' own measured "
                   "positions")
    rate: PositiveFloat | None = quantity(
        None, "Hz", "relative measurement rate; null: the position rate")

    @model_validator(mode="after")
    def _rate_needs_sigma(self):
        if self.rate is not None and self.sigma is None:
            raise ValueError("sensors.neighbours.rate needs sensors.neighbours.sigma (without "
                             "it the formation terms read the measured positions)")
        return self


def _given(value: Any) -> bool:
    """Whether a channel's value (a mapping or a section) sets any key."""
    if isinstance(value, BaseModel):
        value = value.model_dump()
    return isinstance(value, dict) and any(v is not None for v in value.values())


def noise_keys_given(data: dict) -> list[str]:
    """The dotted keys of a sensors mapping that set a level (a rate or a channel key)."""
    keys = [f"sensors.{k}" for k in ("rate", "filter_time_constant")
            if data.get(k) is not None]
    for group in (*GROUPS, "neighbours"):
        value = data.get(group)
        if isinstance(value, BaseModel):
            value = value.model_dump()
        if isinstance(value, dict):
            keys += [f"sensors.{group}.{k}" for k, v in value.items() if v is not None]
    return keys


def _derived_model(data: dict) -> str:
    """The part a sensors mapping selects without ``model``: ``ideal`` for the ``perfect``
    preset without a level key, else ``noisy``."""
    noisy = data.get("preset", "perfect") != "perfect" or noise_keys_given(data)
    return "noisy" if noisy else "ideal"


def model_from_preset(data: Any) -> Any:
    """A sensors mapping with its ``model`` filled in when it is absent or null."""
    if not isinstance(data, dict) or data.get("model") is not None:
        return data
    return {**data, "model": _derived_model(data)}


def model_as_null(dumped: Any) -> Any:
    """A dumped sensors section with ``model`` null where the preset and the level keys select
    it: so a resolved scenario (``quadpayload show``, a sweep's base) takes another preset by
    one key, while a model set against them stays set."""
    if isinstance(dumped, dict) and dumped.get("model") == _derived_model(dumped):
        return {**dumped, "model": None}
    return dumped


def check_section(sensors) -> None:
    """Refuse levels on a pass-through part (``ideal``), which hands the true state on."""
    if not registry.lookup("sensors", sensors.model).passthrough:
        return
    given = noise_keys_given(sensors.model_dump())
    if sensors.preset != "perfect":
        given.insert(0, f"sensors.preset: {sensors.preset}")
    if given:
        raise ValueError(f"sensors.model: {sensors.model} passes the true state on; "
                         f"{', '.join(given)} "
                         f"need sensors.model: noisy (or leave sensors.model out)")


class ChannelLevels(NamedTuple):
    """One group's resolved levels for a run."""

    sigma: tuple[float, float, float]           # white noise per axis
    bias: tuple[tuple[float, float, float], ...] | None   # given: one row, or one per quad
    bias_sigma: tuple[float, float, float]      # of the drawn bias (when bias is None)
    rate: float                                 # Hz
    rate_key: str                               # the key the rate comes from (for messages)
    filter_time_constant: float = 0.0           # s; 0: unfiltered


def _three(value) -> tuple[float, float, float]:
    if isinstance(value, (int, float)):
        return _axes(float(value))
    return tuple(float(v) for v in value)


def resolve(sensors, dt: float) -> dict[str, ChannelLevels]:
    """Every group's levels: its own keys, then ``sensors.rate`` for the rate, then the
    preset's; a preset without a rate (``perfect``) samples once per integration step
    ``dt``."""
    out = {}
    for group in GROUPS:
        channel, preset = getattr(sensors, group), PRESETS[sensors.preset][group]
        sigma = preset.sigma if channel.sigma is None else _three(channel.sigma)
        bias_sigma = preset.bias_sigma if channel.bias_sigma is None else _three(
            channel.bias_sigma)
        bias = None
        if channel.bias is not None:
            rows = [channel.bias] if isinstance(channel.bias[0], (int, float)) else channel.bias
            bias = tuple(_three(row) for row in rows)
            bias_sigma = _axes(0.0)
        if channel.rate is not None:
            rate, key = float(channel.rate), f"sensors.{group}.rate"
        elif sensors.rate is not None:
            rate, key = float(sensors.rate), "sensors.rate"
        elif preset.rate is not None:
            rate, key = preset.rate, f"sensors.preset ({sensors.preset})"
        else:
            rate, key = 1.0 / dt, "sim.dt (one sample per step)"
        tau = channel.filter_time_constant
        if tau is None:
            tau = sensors.filter_time_constant
        out[group] = ChannelLevels(sigma, bias, bias_sigma, rate, key, float(tau or 0.0))
    return out


class NeighbourLevels(NamedTuple):
    """The resolved relative-position channel: sigma per axis and neighbour, rate [Hz]."""

    sigma: float
    rate: float
    rate_key: str


def resolve_neighbours(sensors, dt: float) -> NeighbourLevels | None:
    """The relative-position channel, or None when the formation terms read the measured
    positions (``sensors.neighbours.sigma`` null, or a sensors part that does not measure the
    neighbours). Its rate: its own, else the position group's."""
    nb = sensors.neighbours
    if nb.sigma is None or not registry.lookup("sensors", sensors.model).measures_neighbours:
        return None
    if nb.rate is not None:
        return NeighbourLevels(float(nb.sigma), float(nb.rate), "sensors.neighbours.rate")
    position = resolve(sensors, dt)["position"]
    return NeighbourLevels(float(nb.sigma), position.rate, position.rate_key)


def _whole(ratio: float) -> bool:
    return round(ratio) >= 1 and abs(ratio - round(ratio)) <= RATE_TOLERANCE * ratio


def check_scenario(scenario) -> None:
    """Refuse (ValueError, naming the keys) sensor levels that this scenario cannot run (the
    ``noisy`` part's check).

    - a rate above 1/sim.dt: a measurement faster than the integration step is never seen;
    - with ``sim.control: sampled``, a rate and the control rate of which neither is a whole
      multiple of the other: then every new measurement reaches the controller at a control
      sample (sensor slower) or every control sample reads a measurement taken at that instant
      (sensor faster), and the held noise changes on the control grid;
    - with sampled control, a filtered group faster than the controller: the digital filter
      runs on the samples the controller reads;
    - a per-quad bias list whose length is not ``formation.n``;
    - white noise, a filter or a dropout with ``sim.integrator: rk45`` (piecewise constant in
      time, or state kept between evaluations: its step collapses or replays them).
    """
    sensors, sim = scenario.sensors, scenario.sim
    levels = resolve(sensors, sim.dt)
    rates = [(group, lv.rate, lv.rate_key) for group, lv in levels.items()]
    neighbours = resolve_neighbours(sensors, sim.dt)
    if neighbours is not None:
        rates.append(("neighbours", neighbours.rate, neighbours.rate_key))
    step_rate = 1.0 / sim.dt
    for group, rate, rate_key in rates:
        if rate > step_rate * (1.0 + RATE_TOLERANCE):
            raise ValueError(f"{rate_key}: the {group} rate ({rate:g} Hz) must not exceed "
                             f"1/sim.dt = {step_rate:g} Hz (a measurement faster than the "
                             f"integration step is never seen)")
        if sim.control == "sampled":
            fast, slow = max(rate, sim.control_rate), min(rate, sim.control_rate)
            if not _whole(fast / slow):
                raise ValueError(
                    f"{rate_key}, sim.control_rate: with sampled control one of the {group} "
                    f"rate ({rate:g} Hz) and the control rate ({sim.control_rate:g} Hz) must "
                    f"be a whole multiple of the other")
    for group, lv in levels.items():
        if (sim.control == "sampled" and lv.filter_time_constant > 0.0
                and lv.rate > sim.control_rate * (1.0 + RATE_TOLERANCE)):
            raise ValueError(f"{lv.rate_key}, sensors.{group}.filter_time_constant: with sampled "
                             f"control a filtered group's rate ({lv.rate:g} Hz) must not exceed "
                             f"sim.control_rate ({sim.control_rate:g} Hz): the digital filter "
                             f"runs on the samples the controller reads")
        if lv.bias is not None and len(lv.bias) not in (1, scenario.formation.n):
            raise ValueError(f"sensors.{group}.bias: {len(lv.bias)} vectors given for "
                             f"formation.n = {scenario.formation.n} quads (give one vector for "
                             f"every quad or one per quad)")
    if sim.integrator == "rk45":
        if any(max(lv.sigma) > 0.0 for lv in levels.values()) or (
                neighbours is not None and neighbours.sigma > 0.0):
            raise ValueError("sim.integrator: rk45 cannot integrate sensor noise (held samples, "
                             "piecewise constant in time: its step collapses); use rk4")
        if any(lv.filter_time_constant > 0.0 for lv in levels.values()):
            raise ValueError("sim.integrator: rk45 cannot run a sensor filter (a digital filter "
                             "keeps state between evaluations, which rk45 repeats); use rk4")
        if any(f.kind == "sensor" for f in scenario.faults):
            raise ValueError("sim.integrator: rk45 cannot run a sensor dropout (the held "
                             "measurement is state kept between evaluations); use rk4")
