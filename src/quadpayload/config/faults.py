"""Faults (``faults:`` in a scenario, a list): events that change the plant from a time on.

- ``{kind: cable, quad, at}``: quad ``quad``'s cable breaks at ``at`` and carries nothing from
  then on (the cable plant only);
- ``{kind: rotor, quad, rotor, efficiency, at}``: from ``at`` on, rotor ``rotor`` (1..4, eq. 2's
  F1..F4) of quad ``quad`` makes ``efficiency`` times the force it would (0: the motor is off;
  ``actuators.model: rotors`` only);
- ``{kind: sensor, quad, at, duration}``: quad ``quad``'s measurements drop out from ``at`` for
  ``duration`` seconds: its controller keeps the last measurement it got (``sensors.model:
  noisy`` only; docs/sensors.md).

Quads are numbered 1..N, as in the run status and the figures (docs/conventions.md).
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Discriminator, Field

from quadpayload.config.fields import Integer, NonNegFloat, PositiveFloat, Section, quantity


class CableBreak(Section):
    """A cable breaks: no tension from ``at`` on."""

    kind: Literal["cable"] = Field("cable", description="cable: a cable breaks")
    quad: Integer = Field(..., ge=1, description="the quad whose cable breaks, 1..N")
    at: NonNegFloat = quantity(..., "s", "when the cable breaks")


class RotorFault(Section):
    """A rotor loses efficiency: it makes ``efficiency`` times its force from ``at`` on."""

    kind: Literal["rotor"] = Field("rotor", description="rotor: a rotor loses efficiency")
    quad: Integer = Field(..., ge=1, description="the quad of the rotor, 1..N")
    rotor: Integer = Field(..., ge=1, le=4, description="the rotor, 1..4 (F1..F4 of eq. 2)")
    efficiency: NonNegFloat = quantity(..., "1", "share of its force the rotor still makes "
                                                 "(0: the motor is off)", le=1.0)
    at: NonNegFloat = quantity(..., "s", "when the rotor loses efficiency")


class SensorDropout(Section):
    """A quad's measurements drop out: its controller holds the last one it got."""

    kind: Literal["sensor"] = Field("sensor", description="sensor: a quad's measurements drop "
                                                          "out")
    quad: Integer = Field(..., ge=1, description="the quad whose measurements drop out, 1..N")
    at: NonNegFloat = quantity(..., "s", "when the dropout starts")
    duration: PositiveFloat = quantity(..., "s", "how long the last measurement is held")


Fault = Annotated[Union[CableBreak, RotorFault, SensorDropout], Discriminator("kind")]


def fault_label(fault) -> str:
    """One line naming a fault, e.g. ``cable of quad 2 breaks at t = 3 s``."""
    if fault.kind == "rotor":
        what = "stops" if fault.efficiency == 0.0 else f"drops to {fault.efficiency:.0%}"
        return f"rotor {fault.rotor} of quad {fault.quad} {what} at t = {fault.at:g} s"
    if fault.kind == "sensor":
        return (f"measurements of quad {fault.quad} drop out at t = {fault.at:g} s for "
                f"{fault.duration:g} s")
    return f"cable of quad {fault.quad} breaks at t = {fault.at:g} s"


def fault_records(faults, t_end: float) -> list[dict]:
    """The faults of a run as ``metrics.json`` records: what, when, and whether it fired (its
    time was reached before the run ended at ``t_end``)."""
    return [{**f.model_dump(mode="json"), "fired": bool(f.at <= t_end), "label": fault_label(f)}
            for f in faults]
