"""The continuous conditions of the stress test: each a scalar level with a documented range
[lo, hi] and the scenario keys it sets on the field conditions (``field-nsmc``, whose control is
sampled at 200 Hz). docs/field-study.md, "Pushed until it fails", lists them."""

from __future__ import annotations

from dataclasses import dataclass

from quadpayload.config.sensing import GROUPS, PRESETS

FIELD_MEAN_WIND = 2.0           # m/s along x: the field conditions' mean wind
FIELD_SENSORS = "mocap"         # the field conditions' sensors preset
CONTROL_PERIOD = 1.0 / 200.0    # s: the field conditions' control period


@dataclass(frozen=True)
class Condition:
    """One condition: its name, unit, range, the scale of its bisection (``log``), the quantum
    its levels snap to (0: none) and what a level means."""

    name: str
    unit: str
    lo: float
    hi: float
    meaning: str
    log: bool = False
    quantum: float = 0.0

    def overrides(self, level: float, nominal) -> dict:
        """The scenario overrides of ``level`` on the field scenario ``nominal``."""
        return _OVERRIDES[self.name](float(level), nominal)


def _turbulence(w20: float, nominal) -> dict:
    # the whole wind section, so that W20 replaces the field's intensity (one of the two)
    return {"environment.wind": {"mean": [FIELD_MEAN_WIND, 0.0, 0.0], "turbulence": "dryden",
                                 "w20": w20}}


def _wind(speed: float, nominal) -> dict:
    return {"environment.wind.mean": [speed, 0.0, 0.0]}


def _payload_mass(mass: float, nominal) -> dict:
    return {"payload.mass": mass}


def _mismatch(error: float, nominal) -> dict:
    # the controllers' nominal mass and inertias fall short of the frame's by ``error``, as the
    # field study's mismatch axis scales them (study.field.plan.axes)
    q, factor = nominal.quadrotor, 1.0 - error
    return {"controller.nominal.mass": q.mass * factor, "controller.nominal.ix": q.ix * factor,
            "controller.nominal.iy": q.iy * factor, "controller.nominal.iz": q.iz * factor}


def _noise(scale: float, nominal) -> dict:
    out = {}
    for group in GROUPS:
        level = PRESETS[FIELD_SENSORS][group]
        out[f"sensors.{group}.sigma"] = [scale * v for v in level.sigma]
        out[f"sensors.{group}.bias_sigma"] = [scale * v for v in level.bias_sigma]
    return out


def _delay(delay: float, nominal) -> dict:
    return {"sim.control_delay": delay}


_OVERRIDES = {"turbulence": _turbulence, "wind": _wind, "payload_mass": _payload_mass,
              "mismatch": _mismatch, "noise": _noise, "delay": _delay}

CONDITIONS: dict[str, Condition] = {c.name: c for c in (
    Condition("turbulence", "m/s", 1.0, 40.0,
              "Dryden W20 (the field's moderate is 15.4 m/s), over the 2 m/s mean wind"),
    Condition("wind", "m/s", 0.0, 15.0, "mean wind speed along x, under moderate turbulence"),
    Condition("payload_mass", "kg", 0.5, 3.0,
              "the payload's mass, from the field's 0.5 kg up (a lighter one is not a stress: "
              "success need not fall with it)"),
    Condition("mismatch", "1", 0.0, 0.9,
              "the controllers' nominal mass and inertias are (1 - level) times the frame's"),
    Condition("noise", "x", 1.0, 300.0,
              "the mocap preset's noise and bias sigmas times the level", log=True),
    Condition("delay", "s", 0.0, 0.1, "sim.control_delay, whole 5 ms control periods",
              quantum=CONTROL_PERIOD),
)}
