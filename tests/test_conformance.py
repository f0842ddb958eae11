"""Every registered part passes the conformance checks (quadpayload.sim.check), and the checks
catch a part that breaks the contract."""

from __future__ import annotations

import pytest

from quadpayload import check_actuators, check_controller, check_plant
from quadpayload.core import stages
from quadpayload.sim.check import ConformanceError

# parts whose checks the default suite runs; a controller's or an actuator's check compiles
# the part on every plant it applies to (about 10 s a part from cold), a payload plant's its
# own loops (about 5 s each after the main job): under -m slow
FAST_PARTS = {"controller": (), "plant": ("paper",), "actuators": ()}


def kinds(stage: str) -> list:
    return [pytest.param(k, marks=() if k in FAST_PARTS[stage] else pytest.mark.slow)
            for k in stages.kinds(stage)]


@pytest.mark.parametrize("kind", kinds("controller"))
def test_every_registered_controller_conforms(kind):
    passed = check_controller(kind)
    assert any("batch == simulate" in p for p in passed)
    assert any("diagnostics logged" in p for p in passed)


@pytest.mark.slow   # compiles each controller with its extensions
@pytest.mark.parametrize(("kind", "overrides"), [
    ("smc_known", {"controller.tracking": "tilt", "controller.tilt.force_estimate": "model"}),
    ("smc_unknown", {"controller.surface": "integral", "controller.switching": "super_twisting",
                     "controller.tracking": "tilt"}),
    ("nsmc", {"controller.tracking": "tilt", "controller.network.mode": "residual",
              "controller.network.basis": "rbf", "controller.surface": "integral",
              "controller.lambda": 0.5}),
    ("geometric", {"controller.payload_integral": True}),
])
def test_the_paper_controllers_conform_with_their_extensions(kind, overrides):
    # the extensions add controller states (filters, integrals, twisting states)
    passed = check_controller(kind, overrides=overrides)
    assert any("batch == simulate" in p for p in passed)


@pytest.mark.parametrize("kind", kinds("plant"))
def test_every_registered_plant_conforms(kind):
    passed = check_plant(kind)
    assert len(passed) >= 4


@pytest.mark.parametrize("kind", kinds("actuators"))
def test_every_registered_actuators_part_conforms(kind):
    passed = check_actuators(kind)
    assert sum("batch == simulate" in p for p in passed) == len(stages.kinds("plant"))


def test_the_check_fails_on_a_part_that_breaks_its_declaration(monkeypatch):
    part = stages.get("controller", "smc_unknown")
    # a diagnostic declared but never logged
    bogus = (*part.diagnostics, stages.Diagnostic("made_up", 1))
    monkeypatch.setattr(type(part), "diagnostics", bogus)
    monkeypatch.setattr(type(part), "diagnostic_width", property(lambda self: 32))
    with pytest.raises(ConformanceError, match="made_up"):
        check_controller("smc_unknown", plants=("paper",))


@pytest.mark.slow   # compiles the loop with rotors
def test_the_check_fails_on_actuators_that_log_less_than_they_declare(monkeypatch):
    part = stages.get("actuators", "rotors")
    bogus = (*part.diagnostics, stages.Diagnostic("made_up", 1))
    monkeypatch.setattr(type(part), "diagnostics", bogus)
    monkeypatch.setattr(type(part), "diagnostic_width", property(lambda self: 16))
    with pytest.raises(ConformanceError, match="made_up"):
        check_actuators("rotors")


def test_unknown_kinds_are_refused_with_the_registered_ones():
    with pytest.raises(KeyError, match="registered: .*nsmc"):
        check_controller("lqr")


@pytest.mark.slow   # the geometric controller's check, on two plants
def test_the_geometric_controller_is_checked_on_the_plants_with_a_payload_only():
    passed = check_controller("geometric")
    assert passed and all("on plant cable" in p or "on plant rigid" in p for p in passed)
    assert any("on plant rigid" in p for p in passed)


def test_a_controller_is_not_checked_on_a_plant_it_refuses():
    with pytest.raises(ConformanceError, match="accepts none"):
        check_controller("geometric", plants=("paper",))
