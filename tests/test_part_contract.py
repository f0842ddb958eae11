"""The part contract (core/stages.py) is checked where a part is declared: a broken part is
refused when its class statement runs or when it is registered, with a message that names the
class and what is wrong; one registry serves the engine and the configuration, and
``unregister`` takes a part out of both; every selected part's refusal hook runs at validation,
controllers' included; parts ask each other for capabilities, not names."""

from __future__ import annotations

from collections import namedtuple
from typing import Literal

import numpy as np
import pytest

from quadpayload.config.fields import NonNegFloat, PositiveFloat, quantity
from quadpayload.config.keys import scenario_keys
from quadpayload.config.parts import (
    ActuatorsConfig,
    ControllerSection,
    ReferenceConfig,
    SensorsConfig,
    controller_sections,
    registered_kinds,
)
from quadpayload.config.scenario import ScenarioError, load_scenario
from quadpayload.core import stages
from quadpayload.core.actuators.ideal import IdealActuators
from quadpayload.core.sensors import IdealSensors
from quadpayload.core.stages import (
    Controller,
    Diagnostic,
    Environment,
    PartError,
    Plant,
    Sensors,
    register,
    unregister,
)


def _control(p, t, meas, trig, ref, z, work, plant_p, plant_work, u, z_rate):
    u[:] = 0.0


def _control_short(p, t, meas, trig, ref, z, work, plant_p, plant_work, u):
    u[:] = 0.0


def _controller(kind: str, **attrs) -> type[Controller]:
    """A controller class of ``kind`` with its own section and bundle (``attrs`` override)."""
    section = type(f"{kind}Config", (ControllerSection,), {
        "__annotations__": {"kind": Literal[kind]}, "kind": kind})
    body = {"kind": kind, "section": section,
            "params_type": namedtuple(f"{kind}Params", []),
            "params": lambda self, scenario, context: self.params_type(),
            "control_kernel": lambda self, plant: _control}
    body.update(attrs)
    return type(f"{kind.title()}Controller", (Controller,), body)


@pytest.fixture
def registered():
    """``registered(part)``: registers ``part`` for one test and unregisters it after."""
    done = []

    def add(part):
        done.append(register(part))
        return part

    yield add
    for part in done:
        if part.kind in registered_kinds(part.stage):
            unregister(part.stage, part.kind)


# --- refused at the class statement ---------------------------------------------------------

def test_a_missing_kernel_is_refused_naming_the_part_and_the_kernel():
    with pytest.raises(PartError, match=r"HalfPlant \(plant part 'half'\): no "
                                        r"derivative_kernel\(\); .*kernel\(p, env, t, y, u, "
                                        r"work, dy\)"):
        class HalfPlant(Plant):
            kind = "half"
            params_type = namedtuple("HalfParams", [])

            def prepare_kernel(self):
                return _control

            def forces_kernel(self):
                return _control


def test_a_controller_without_a_control_kernel_is_refused():
    with pytest.raises(PartError, match=r"LazyController \(controller part 'lazy'\): no "
                                        r"control_kernel\(\); .*control_kernel\(plant\)"):
        _controller("lazy", control_kernel=Controller.control_kernel)


def test_a_pass_through_part_needs_no_kernel():
    class Twin(Sensors):
        kind = "twin"
        params_type = namedtuple("TwinParams", [])
        passthrough = True

    assert Twin().sense_kernel() is not None


def test_a_declared_diagnostic_without_a_diagnostics_kernel_is_refused():
    with pytest.raises(PartError, match=r"QuietController \(controller part 'quiet'\): "
                                        r"declares diagnostics \(effort\) but no "
                                        r"diagnostics_kernel\(\)"):
        _controller("quiet", diagnostics=(Diagnostic("effort", units="N"),))


def test_diagnostics_of_a_stage_that_logs_none_are_refused():
    with pytest.raises(PartError, match=r"Breeze \(environment part 'breeze'\): declares "
                                        r"diagnostics, but environment parts log none"):
        class Breeze(Environment):
            kind = "breeze"
            params_type = namedtuple("BreezeParams", [])
            diagnostics = (Diagnostic("gust"),)

            def forces_kernel(self):
                return _control


def test_a_part_without_a_bundle_type_of_its_own_is_refused():
    with pytest.raises(PartError, match=r"Bare \(sensors part 'bare'\): params_type must be "
                                        r"a namedtuple class"):
        class Bare(Sensors):
            kind = "bare"
            passthrough = True


def test_a_section_of_another_kind_is_refused():
    other = _controller("first").section
    with pytest.raises(PartError, match=r"SecondController \(controller part 'second'\): its "
                                        r"section firstConfig must have kind: "
                                        r"Literal\['second'\]"):
        _controller("second", section=other)


# --- refused at registration ----------------------------------------------------------------

def test_a_kernel_of_the_wrong_arity_is_refused_naming_the_part():
    part = _controller("short", control_kernel=lambda self, plant: _control_short)()
    with pytest.raises(PartError, match=r"ShortController \(controller part 'short'\): "
                                        r"control_kernel\(\) returns _control_short\(p, t, .*u\), "
                                        r"which does not take the 11 positional parameters"):
        register(part)
    assert "short" not in registered_kinds("controller")
    assert "short" not in controller_sections()


def test_a_compiled_kernel_is_checked_by_its_python_signature():
    from quadpayload.core.numerics import kernel

    compiled = kernel(inline="always")(_control_short)
    part = _controller("compiled", control_kernel=lambda self, plant: compiled)()
    with pytest.raises(PartError, match="_control_short.*11 positional parameters"):
        register(part)


def test_a_bundle_type_claimed_by_two_parts_is_refused(registered):
    first = registered(_controller("claim_a")())
    second = _controller("claim_b", params_type=first.params_type)()
    with pytest.raises(PartError, match=r"Claim_BController \(controller part 'claim_b'\): its "
                                        r"bundle type claim_aParams is already the bundle of "
                                        r".*Claim_AController \(controller part 'claim_a'\)"):
        register(second)
    assert "claim_b" not in registered_kinds("controller")


def test_a_kind_registered_again_replaces_the_earlier_part(registered):
    first = registered(_controller("again")())
    second = registered(_controller("again", params_type=first.params_type)())
    assert stages.get("controller", "again") is second


# --- one registry, with unregister ----------------------------------------------------------

def test_a_registered_part_is_used_from_a_scenario_and_refused_once_unregistered(run_cli):
    part = register(_controller("ephemeral")())
    try:
        s = load_scenario("paper-smc-known", {"controller.kind": "ephemeral"})
        assert stages.get("controller", s.controller.kind) is part
        assert type(s.controller) is part.section
        assert run_cli("show", "paper-smc-known", "--set", "controller.kind=ephemeral")[0] == 0
    finally:
        assert unregister("controller", "ephemeral") is part
    assert "ephemeral" not in controller_sections()
    with pytest.raises(KeyError, match="no controller part named 'ephemeral'"):
        stages.get("controller", "ephemeral")
    with pytest.raises(ScenarioError, match="controller.kind: 'ephemeral' is not a registered "
                                            "controller"):
        load_scenario("paper-smc-known", {"controller.kind": "ephemeral"})
    code, out, err = run_cli("show", "paper-smc-known", "--set", "controller.kind=ephemeral")
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert "'ephemeral' is not a registered controller" in err


def test_a_sensors_part_is_unregistered_from_the_configuration_too():
    class Twin(IdealSensors):
        kind = "twin_sensors"
        params_type = namedtuple("TwinSensorsParams", [])

    register(Twin())
    try:
        assert load_scenario("paper-smc-known", {"sensors.model": "twin_sensors"})
    finally:
        unregister("sensors", "twin_sensors")
    with pytest.raises(ScenarioError, match="'twin_sensors' is not a registered sensors part"):
        load_scenario("paper-smc-known", {"sensors.model": "twin_sensors"})


def test_unregistering_an_unknown_part_names_it():
    with pytest.raises(KeyError, match="no plant part named 'nowhere' is registered"):
        unregister("plant", "nowhere")


# --- one refusal hook per part, with the selected parts --------------------------------------

def _refuse_large(self, scenario):
    super(type(self), self).check_scenario(scenario)
    if scenario.formation.n > 3:
        raise ValueError(f"controller.kind: {self.kind} steers at most 3 quads; "
                         f"formation.n is {scenario.formation.n}")


def test_a_controller_parts_own_check_runs_at_validation(registered):
    registered(_controller("few", check_scenario=_refuse_large)())
    assert load_scenario("paper-smc-known", {"controller.kind": "few", "formation.n": 3})
    with pytest.raises(ScenarioError, match="controller.kind: few steers at most 3 quads"):
        load_scenario("paper-smc-known", {"controller.kind": "few", "formation.n": 4})


def _needs_payload(self, scenario, parts):
    if not parts["plant"].has_payload:
        raise ValueError(f"controller.kind: {self.kind} needs a plant with a payload; "
                         f"plant.model {parts['plant'].kind!r} has none")


def test_a_check_gets_the_selected_parts(registered):
    registered(_controller("lifter", check=_needs_payload)())
    assert load_scenario("cable-smc-unknown", {"controller.kind": "lifter"})
    with pytest.raises(ScenarioError, match="lifter needs a plant with a payload; plant.model "
                                            "'paper' has none"):
        load_scenario("paper-smc-known", {"controller.kind": "lifter"})


def test_a_controllers_plant_check_runs_at_validation():
    with pytest.raises(ScenarioError, match="controller.kind: geometric needs a plant with a "
                                            "payload"):
        load_scenario("paper-smc-known", {"controller.kind": "geometric"})


# --- capabilities, not names ----------------------------------------------------------------

class _Capped(IdealActuators):
    """Pass-through actuators that declare a force limit, and apply rotor faults."""

    kind = "capped"
    params_type = namedtuple("CappedParams", [])
    saturates = True
    faults = ("rotor",)

    def force_limit(self, scenario):
        return 7.5


def test_controllers_take_the_force_limit_from_the_actuators_part(registered):
    from quadpayload.sim.assemble import assemble

    registered(_Capped())
    s = load_scenario("cable-geometric", {"actuators.model": "capped"})
    controller = assemble(s).loop.controller
    assert controller.f_max == 7.5 and controller.anti_windup
    ideal = assemble(load_scenario("cable-geometric")).loop.controller
    assert ideal.f_max == np.inf and not ideal.anti_windup


def test_a_fault_is_accepted_by_any_part_that_applies_it(registered):
    fault = [{"kind": "rotor", "quad": 1, "rotor": 1, "efficiency": 0.5, "at": 1.0}]
    with pytest.raises(ScenarioError, match="a rotor fault needs actuators.model: rotors"):
        load_scenario("paper-smc-known", {"faults": fault})
    registered(_Capped())
    assert load_scenario("paper-smc-known", {"faults": fault, "actuators.model": "capped"})
    with pytest.raises(ScenarioError, match="a rotor fault needs actuators.model: capped or "
                                            "actuators.model: rotors"):
        load_scenario("paper-smc-known", {"faults": fault})


# --- a part's own keys ---------------------------------------------------------------------

class _DeadbandConfig(ActuatorsConfig):
    deadband: PositiveFloat = quantity(0.2, "N", "deadband: the smallest thrust change applied")


class _Deadband(IdealActuators):
    """Pass-through actuators with a key of their own, read by name into the bundle."""

    kind, section = "deadband", _DeadbandConfig
    params_type = namedtuple("DeadbandParams", ["deadband", "thrust_to_weight"])

    def params(self, scenario, context):
        return stages.params_by_name(self, scenario)


def test_an_actuators_part_brings_keys_of_its_own(registered):
    registered(_Deadband())
    s = load_scenario("paper-nsmc", {"actuators.model": "deadband", "actuators.deadband": 0.5})
    assert type(s.actuators) is _DeadbandConfig and s.actuators.deadband == 0.5
    assert _Deadband().params(s, {}) == (0.5, 2.0)
    # listed with the kind that has it, after the stage's own keys
    record = next(r for r in scenario_keys("actuators") if r.key == "actuators.deadband")
    assert record.kind == "deadband" and record.unit == "N" and record.bounds == ((">", 0),)
    # its key on another model is refused, naming the part that has it
    with pytest.raises(ScenarioError, match="actuators.deadband is a key of deadband; this "
                                            "scenario's actuators.model is ideal"):
        load_scenario("paper-nsmc", {"actuators.deadband": 0.5})
    with pytest.raises(ScenarioError, match=r"actuators.deadband: Input should be greater "
                                            r"than 0 \(got -1"):
        load_scenario("paper-nsmc", {"actuators.model": "deadband", "actuators.deadband": -1})
    # a scenario dumped with its own section loads back into it
    assert load_scenario(s.model_dump(mode="json")) == s


class _LatencyConfig(SensorsConfig):
    latency: PositiveFloat = quantity(0.01, "s", "latency: how old a measurement is")


def test_a_sensors_part_brings_keys_of_its_own(registered):
    class Late(IdealSensors):
        kind, section = "late", _LatencyConfig
        params_type = namedtuple("LateParams", [])

    registered(Late())
    s = load_scenario("paper-nsmc", {"sensors.model": "late", "sensors.latency": 0.02})
    assert type(s.sensors) is _LatencyConfig and s.sensors.latency == 0.02
    with pytest.raises(ScenarioError, match="sensors.latency is a key of late"):
        load_scenario("paper-nsmc", {"sensors.latency": 0.02})


class _LiftConfig(ReferenceConfig):
    lift: NonNegFloat = quantity(0.0, "m", "lift: raise every quad's reference by this much")


def test_a_reference_part_brings_keys_of_its_own(registered):
    from quadpayload.core.reference import FormationReference

    class Lifted(FormationReference):
        kind, section = "lifted", _LiftConfig
        params_type = namedtuple("LiftedParams", FormationReference.params_type._fields)

    registered(Lifted())
    s = load_scenario("paper-nsmc", {"reference.kind": "lifted", "reference.lift": 0.5})
    assert type(s.reference) is _LiftConfig and s.reference.lift == 0.5
    with pytest.raises(ScenarioError, match="reference.lift is a key of lifted; this "
                                            "scenario's reference.kind is formation"):
        load_scenario("paper-nsmc", {"reference.lift": 0.5})


def test_a_part_section_must_extend_its_stages_section():
    with pytest.raises(PartError, match=r"its section must be a subclass of "
                                        r"quadpayload.config.parts.ActuatorsConfig"):
        class Wrong(IdealActuators):
            kind, section = "wrong", _LatencyConfig
            params_type = namedtuple("WrongParams", [])


def test_a_plant_registered_later_is_checked_with_every_registered_controller(registered):
    from quadpayload.core.plants.paper import PaperPlant

    class Odd(PaperPlant):
        kind = "odd"
        params_type = namedtuple("OddParams", PaperPlant.params_type._fields)

    def control_kernel(self, plant):
        return _control_short if plant.kind == "odd" else _control

    registered(_controller("picky", control_kernel=control_kernel)())
    with pytest.raises(PartError, match=r"PickyController \(controller part 'picky'\): "
                                        r"control_kernel\(\) returns _control_short"):
        register(Odd())
    assert "odd" not in registered_kinds("plant")


@pytest.mark.parametrize(("function", "stage_class", "method"), [
    ("reference", "Reference", "reference_kernel"),
    ("sense", "Sensors", "sense_kernel"),
    ("sensor_diagnostics", "Sensors", "diagnostics_kernel"),
    ("control", "Controller", "control_kernel"),
    ("controller_diagnostics", "Controller", "diagnostics_kernel"),
    ("actuate", "Actuators", "actuate_kernel"),
    ("actuator_diagnostics", "Actuators", "diagnostics_kernel"),
    ("plant_prepare", "Plant", "prepare_kernel"),
    ("plant_forces", "Plant", "forces_kernel"),
    ("plant_derivative", "Plant", "derivative_kernel"),
    ("plant_diagnostics", "Plant", "diagnostics_kernel"),
    ("environment_forces", "Environment", "forces_kernel"),
])
def test_the_declared_kernel_parameters_are_those_the_engine_passes(function, stage_class,
                                                                     method):
    import inspect

    from quadpayload.core import dispatch

    passed = tuple(inspect.signature(getattr(dispatch, function)).parameters)
    declared = getattr(stages, stage_class).kernels[method]
    assert len(passed) == len(declared)
    assert passed[:2] == declared[:2]  # the bundle first, then t (or the state)


# --- a leader trajectory keeps the same contract ----------------------------------------------

def test_a_trajectory_without_a_kernel_is_refused_at_its_class_statement():
    from quadpayload.core.trajectories import base

    with pytest.raises(PartError, match=r"Still \(trajectory 'still'\): no kernel\(\); .*"
                                        r"kernel\(p, t, out\)"):
        class Still(base.Trajectory):
            kind = "still"
            params_type = namedtuple("StillParams", [])


def test_a_trajectory_kernel_of_the_wrong_arity_is_refused_at_registration():
    from quadpayload.core.trajectories import base

    class Late(base.Trajectory):
        kind = "late"
        params_type = namedtuple("LateParams", [])

        def kernel(self):
            return _control_short

    with pytest.raises(PartError, match=r"Late \(trajectory 'late'\): kernel\(\) returns "
                                        r"_control_short.*3 positional parameters"):
        base.register(Late())
    assert "late" not in base.kinds()
