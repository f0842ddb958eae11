"""Scenario loading: bad input is refused by ``load_scenario`` with the field's dotted name and
what is allowed, before anything runs; ``extends``, overrides and ``show`` output work."""

from __future__ import annotations

import math

import pytest

from quadpayload.config.scenario import (
    ScenarioError,
    dotted_slot,
    load_scenario,
    parse_overrides,
    scenario_yaml,
    shipped_ids,
)
from quadpayload.config.schema import Scenario
from quadpayload.core.trajectories.circle import CircleLeader
from quadpayload.core.trajectories.ramp import RampLeader

SHIPPED = ["cable-geometric", "cable-nsmc", "cable-nsmc-tilt", "cable-pid", "cable-smc-known",
           "cable-smc-unknown", "cable-smc-unknown-integral", "field-nsmc", "field-smc-known",
           "field-smc-unknown", "paper-nsmc", "paper-smc-known", "paper-smc-unknown",
           "paper-smc-unknown-st", "rigid-geometric", "rigid-nsmc-tilt"]

# (overrides on paper-smc-known, substrings the message must contain)
REFUSED = {
    "n below 2": ({"formation.n": 1}, ["formation.n", "greater than or equal to 2", "got 1"]),
    "zero quad mass": ({"quadrotor.mass": 0.0}, ["quadrotor.mass", "greater than 0"]),
    "negative quad mass": ({"quadrotor.mass": -1.1}, ["quadrotor.mass", "greater than 0"]),
    "zero payload mass": ({"payload.mass": 0}, ["payload.mass", "greater than 0"]),
    "negative inertia": ({"quadrotor.ix": -1.22}, ["quadrotor.ix", "greater than 0"]),
    "zero cable length": ({"cable.length": 0.0}, ["cable.length", "greater than 0"]),
    "alpha zero": ({"formation.alpha": 0.0}, ["formation.alpha", "greater than 0"]),
    "alpha beyond pi/2": ({"formation.alpha": 2.0},
                          ["formation.alpha", f"less than {math.pi / 2}", "got 2.0"]),
    "dt not dividing the control period": (
        {"sim.control": "sampled", "sim.control_rate": 300, "sim.dt": 0.001},
        ["sim.dt (0.001 s) must divide the control period", "sim.control_rate"]),
    "t_final zero": ({"sim.t_final": 0}, ["sim.t_final", "greater than 0"]),
    "t_final negative": ({"sim.t_final": -5.0}, ["sim.t_final", "greater than 0"]),
    "log interval not a multiple of dt": ({"sim.log_interval": 0.0015},
                                          ["sim.log_interval", "whole multiple of sim.dt"]),
    "unknown top-level key": ({"controler": {"kind": "nsmc"}}, ["controler", "unknown key"]),
    "unknown nested key": ({"controller.etaa": 5}, ["controller.etaa", "unknown key"]),
    "wrong type": ({"formation.n": "three"}, ["formation.n", "valid integer", "'three'"]),
    "fractional n": ({"formation.n": 2.5}, ["formation.n", "valid integer"]),
    "unknown choice": ({"controller.kind": "lqr"}, ["controller.kind", "'nsmc'", "'pid'"]),
    "positions for another n": ({"formation.n": 4,
                                 "initial.quad_positions": [[0, 5, 0], [-3, 3.5, 0], [2, 2, 0]]},
                                ["initial.quad_positions", "3 positions", "formation.n = 4"]),
    "too few positions": ({"initial.quad_positions": [[0, 0, 0], [1, 1, 0]]},
                          ["initial.quad_positions", "2 positions", "formation.n = 3"]),
    "rk45 with switching sign": (
        {"sim.integrator": "rk45", "controller.kind": "smc_unknown",
         "controller.switching": "sign"},
        ["sim.integrator", "rk45", "controller.switching = sign"]),
    "rk45 with sampled control": ({"sim.integrator": "rk45", "sim.control": "sampled"},
                                  ["sim.integrator", "sim.control = continuous"]),
    "eta of three": ({"controller.eta": [1, 2, 3]},
                     ["controller.eta", "a number or a list of 4", "item 4"]),
    "negative eta entry": ({"controller.eta": [1, 2, 3, -4]},
                           ["controller.eta", "item 4", "greater than 0"]),
    "actuators model not a name": ({"actuators.model": [1]},
                                   ["actuators.model", "valid string", "[1]"]),
    "plant model not a name": ({"plant.model": {"a": 1}}, ["plant.model", "valid string"]),
    "unknown leader kind": ({"leader.kind": "spiral"},
                            ["leader.kind", "'ramp', 'hover', 'circle', 'waypoints'", "'spiral'"]),
    "bad circle radius": ({"leader": {"kind": "circle", "radius": -1.0}},
                          ["leader.radius", "greater than 0"]),
    "waypoint times": ({"leader": {"kind": "waypoints", "points": [
        {"t": 2.0, "position": [0, 0, 8]}, {"t": 1.0, "position": [1, 0, 8]}]}},
        ["leader.points", "must increase strictly"]),
    "negative nominal mass": ({"controller.nominal.mass": -1}, ["controller.nominal.mass"]),
}


@pytest.mark.parametrize("overrides, expected", REFUSED.values(), ids=REFUSED.keys())
def test_bad_values_are_refused_with_field_and_allowed_range(overrides, expected):
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper-smc-known", overrides)
    message = str(info.value)
    assert message.startswith("scenario 'paper-smc-known': invalid scenario")
    for part in expected:
        assert part in message
    # pydantic's internal names of union members are not keys a user can write
    for jargon in ("constrained-", "tuple[", "Value error", "_leader_kind", "discriminator"):
        assert jargon not in message


def test_every_error_is_reported_at_once():
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper-smc-known", {"formation.n": 1, "sim.seed": -1, "payload.mass": 0})
    lines = str(info.value).splitlines()[1:]
    assert [line.split(":")[0].strip() for line in lines] == \
        ["payload.mass", "formation.n", "sim.seed"]


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="no such file, and not a shipped id") as info:
        load_scenario(tmp_path / "nope.yaml")
    assert "paper-nsmc" in str(info.value)  # names what is allowed
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario("paper-smc-knwon")


def test_yaml_syntax_error_names_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\n"
                    "formation:\n"
                    "  n: 3\n"
                    " alpha: 0.5\n")  # line 4: indented under nothing
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(f"{path}: YAML syntax error at line 4,")


def test_yaml_error_noticed_late_names_where_it_started(tmp_path):
    path = tmp_path / "bracket.yaml"
    path.write_text("formation:\n"
                    "  alpha: [0.5\n"  # line 2: never closed
                    "sim:\n"
                    "  dt: 0.001\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert "at line 3" in str(info.value)
    assert "flow sequence at line 2" in str(info.value)


def test_a_scenario_must_be_a_mapping(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match="must be a mapping of sections, got list"):
        load_scenario(path)


def test_unknown_key_in_a_file(tmp_path):
    path = tmp_path / "typo.yaml"
    path.write_text("extends: paper-nsmc\ncontroller:\n  etaa: 5\n")
    with pytest.raises(ScenarioError, match=r"controller\.etaa: unknown key"):
        load_scenario(path)


@pytest.mark.parametrize("sid", SHIPPED)
def test_every_shipped_id_loads(sid):
    assert sid in shipped_ids()
    scenario = load_scenario(sid)
    assert scenario.name == sid
    assert scenario.description


def test_shipped_ids_are_exactly_these():
    assert shipped_ids() == SHIPPED


def test_extends_merges_over_the_base(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("extends: paper-nsmc\ncontroller:\n  k_n: 0.2\n")
    base, mine = load_scenario("paper-nsmc"), load_scenario(path)
    assert mine.controller.k_n == 0.2
    # everything else of the section and of the base (and of its own base) is kept
    assert mine.controller.kind == "nsmc" and mine.controller.hidden_units == 20
    assert mine.controller.model_copy(update={"k_n": 0.01}) == base.controller
    assert mine.model_copy(update={"controller": base.controller}) == base


def test_relative_extends_is_found_beside_the_file(tmp_path, monkeypatch):
    folder = tmp_path / "studies"
    folder.mkdir()
    (folder / "base.yaml").write_text("extends: paper-nsmc\nname: base\ncontroller:\n  k_n: 0.3\n")
    (folder / "variant.yaml").write_text("extends: base.yaml\nsim:\n  t_final: 7\n")
    monkeypatch.chdir(tmp_path)  # not the folder of the files
    scenario = load_scenario("studies/variant.yaml")
    assert (scenario.controller.kind, scenario.controller.k_n, scenario.sim.t_final) == \
        ("nsmc", 0.3, 7.0)


def test_extends_cycle_is_refused(tmp_path):
    (tmp_path / "a.yaml").write_text("extends: b.yaml\n")
    (tmp_path / "b.yaml").write_text("extends: a.yaml\n")
    with pytest.raises(ScenarioError, match="'extends' forms a cycle"):
        load_scenario(tmp_path / "a.yaml")


def test_overrides_with_yaml_parsed_values():
    overrides = parse_overrides(["controller.eta=[1, 2, 3, 4]", "sim.t_final=2.5",
                                 "controller.kind=nsmc", "ground.enabled=false",
                                 "initial.quad_positions=null"])
    assert overrides == {"controller.eta": [1, 2, 3, 4], "sim.t_final": 2.5,
                         "controller.kind": "nsmc", "ground.enabled": False,
                         "initial.quad_positions": None}
    scenario = load_scenario("paper-smc-known", overrides)
    assert scenario.controller.gain_vector("eta") == (1.0, 2.0, 3.0, 4.0)
    assert scenario.sim.t_final == 2.5 and scenario.controller.kind == "nsmc"
    assert scenario.ground.enabled is False and scenario.initial.quad_positions is None


def test_override_dict_form():
    scenario = load_scenario("paper-smc-known", {"controller.eta": [1, 2, 3, 4]})
    assert scenario.controller.eta == (1.0, 2.0, 3.0, 4.0)


def test_override_of_a_leader_field_keeps_the_default_kind():
    # the shipped scenarios name no leader: the override alone must mean the default ramp
    scenario = load_scenario("paper-smc-known", {"leader.velocity": [1, 0, 0]})
    assert isinstance(scenario.leader, RampLeader)
    assert scenario.leader.velocity == (1.0, 0.0, 0.0)
    circle = load_scenario("paper-smc-known", {"leader.kind": "circle", "leader.radius": 3})
    assert isinstance(circle.leader, CircleLeader) and circle.leader.radius == 3.0


@pytest.mark.parametrize("pairs, match", [
    (["controller.k_n"], "expected KEY=VALUE"),
    (["controller.eta=[1, 2"], "YAML syntax error"),
])
def test_malformed_overrides(pairs, match):
    with pytest.raises(ScenarioError, match=match):
        parse_overrides(pairs)


def test_override_through_a_value_is_refused():
    with pytest.raises(ScenarioError, match="'kind' is a value, not a section"):
        load_scenario("paper-smc-known", {"controller.kind.x": 1})


def test_dotted_keys_index_lists():
    # a mapping that lists the positions: item 0, coordinate 2
    data = {"initial": {"quad_positions": [[0, 5, 0], [-3, 3.5, 0], [2, 2, 0]]}}
    s = load_scenario(data, {"initial.quad_positions.0.2": 1.5})
    assert s.initial.quad_positions[0] == (0.0, 5.0, 1.5)
    with pytest.raises(ScenarioError, match=r"'3' is not an index of initial.quad_positions "
                                            r"\(a list of 3\)"):
        load_scenario(data, {"initial.quad_positions.3.0": 1.0})
    # without create, every part must exist
    resolved = load_scenario("paper-smc-known").model_dump(mode="json", by_alias=True)
    node, last = dotted_slot(resolved, "initial.quad_positions.1.0")
    assert node[last] == -3.0
    with pytest.raises(KeyError, match="'mas' is not a field of payload"):
        dotted_slot(resolved, "payload.mas")


@pytest.mark.parametrize("sid", SHIPPED)
def test_show_output_round_trips(tmp_path, sid):
    overrides = {"sim.t_final": 3}
    if "eta" in type(load_scenario(sid).controller).model_fields:  # a list-valued gain
        overrides["controller.eta"] = [1, 2, 3, 4]
    original = load_scenario(sid, overrides)
    path = tmp_path / "shown.yaml"
    path.write_text(scenario_yaml(original))
    again = load_scenario(path)
    assert isinstance(again, Scenario)
    assert again == original


def test_dict_source_with_extends():
    scenario = load_scenario({"extends": "paper-nsmc", "controller": {"k_n": 0.05}})
    assert scenario.controller.kind == "nsmc" and scenario.controller.k_n == 0.05


def test_each_controller_kind_has_its_own_section():
    # keys of another registered controller are dropped when the kind changes (a sweep over
    # controllers starts from one base); keys no controller has are refused
    s = load_scenario("paper-smc-unknown", {"controller.kind": "nsmc",
                                            "controller.hidden_units": 7})
    assert s.controller.kind == "nsmc" and s.controller.hidden_units == 7
    assert not hasattr(s.controller, "switching")
    assert load_scenario("paper-smc-unknown").controller.kappa == 0.5
    with pytest.raises(ScenarioError, match="controller.hidden_unit"):
        load_scenario("paper-nsmc", {"controller.hidden_unit": 7})
    with pytest.raises(ScenarioError, match="controller.kind: 'lqr' is not a registered"):
        load_scenario("paper-nsmc", {"controller.kind": "lqr"})


def test_a_plants_own_key_is_refused_on_another_plant_and_dropped_from_an_old_dump():
    with pytest.raises(ScenarioError, match="plant.force_mapping is a key of paper; this "
                                            "scenario's plant.model is cable"):
        load_scenario("cable-nsmc", {"plant.force_mapping": "literal"})
    assert load_scenario("paper-nsmc", {"plant.force_mapping": "literal"}).plant.force_mapping \
        == "literal"
    # a dump that still holds P1's key beside the cable plant (as every plant's section once
    # did) loads, without it
    dumped = load_scenario("cable-nsmc").model_dump(mode="json")
    dumped["plant"]["force_mapping"] = "channel"
    assert Scenario.model_validate(dumped) == load_scenario("cable-nsmc")
