"""A key the user types (a ``--set``, an override mapping, the mapping or the YAML file given as
the scenario) is never dropped: one of another controller kind is refused in one line naming
the kind that has it, before anything runs. Keys of another kind that a scenario inherits through
``extends`` are dropped, and ``quadpayload show`` names them."""

from __future__ import annotations

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from quadpayload import ScenarioError, load_scenario
from quadpayload.config.parts import controller_sections
from quadpayload.config.scenario import scenario_yaml
from quadpayload.sweep.plan import plan_sweep
from quadpayload.sweep.spec import SweepError

GAMMA = "controller.gamma is a key of nsmc; this scenario's controller.kind is smc_known"
BOGUS = ("controller.input_scale.bogus: unknown key; controller.input_scale (a key of nsmc) "
         "has: position, velocity, angle, rate; this scenario's controller.kind is smc_known")
# what cable-geometric inherits from cable-nsmc and paper-smc-known and geometric does not have
GEOMETRIC_DROPPED = ("# dropped (inherited keys of other controllers; controller.kind is "
                     "geometric): controller.gains, controller.hidden_units, controller.gamma, "
                     "controller.k_n")


@pytest.mark.parametrize("argv, line", [
    (["--set", "controller.gamma=3"], f"scenario 'paper-smc-known': {GAMMA}"),
    (["--set", "controller.input_scale.bogus=3"], f"scenario 'paper-smc-known': {BOGUS}"),
])
def test_a_set_key_of_another_kind_exits_2_with_one_line(run_cli, no_simulation, tmp_path,
                                                         argv, line):
    out_dir = tmp_path / "never"
    code, out, err = run_cli("run", "paper-smc-known", *argv, "--out", str(out_dir), "--quiet")
    assert (code, out) == (2, "")
    assert err == f"quadpayload: error: {line}\n"
    assert not out_dir.exists()


def test_a_key_of_another_kind_in_the_users_file_exits_2(run_cli, no_simulation, tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("extends: paper-smc-known\ncontroller:\n  input_scale:\n    bogus: 1\n")
    code, out, err = run_cli("run", str(path), "--out", str(tmp_path / "never"), "--quiet")
    assert (code, out) == (2, "")
    assert err == f"quadpayload: error: scenario '{path}': {BOGUS}\n"
    # the file's own kind does not make its keys of another kind inherited
    path.write_text("extends: paper-nsmc\ncontroller:\n  kind: smc_known\n  gamma: 2\n")
    code, _, err = run_cli("show", str(path))
    assert code == 2 and err == f"quadpayload: error: scenario '{path}': {GAMMA}\n"


@pytest.mark.parametrize("source, overrides", [
    ("paper-smc-known", {"controller.gamma": 3}),
    ("paper-nsmc", {"controller.kind": "smc_known", "controller.gamma": 3}),
    ("paper-smc-known", {"controller": {"kind": "smc_known", "gamma": 3}}),
    ({"controller": {"kind": "smc_known", "gamma": 3}}, None),
    ({"extends": "paper-nsmc", "controller": {"kind": "smc_known", "gamma": 3}}, None),
])
def test_the_api_refuses_a_typed_key_of_another_kind(source, overrides):
    with pytest.raises(ScenarioError) as info:
        load_scenario(source, overrides)
    assert str(info.value).endswith(f": {GAMMA}") and "\n" not in str(info.value)


def test_a_key_that_several_kinds_have_names_them_all():
    with pytest.raises(ScenarioError, match="controller.eta is a key of nsmc, smc_known, "
                                            "smc_unknown; this scenario's controller.kind is pid"):
        load_scenario("cable-pid", {"controller.eta": 5})


def test_inherited_keys_of_another_kind_are_still_dropped(tmp_path):
    path = tmp_path / "switch.yaml"
    path.write_text("extends: paper-nsmc\ncontroller:\n  kind: smc_known\n  eta: 6\n")
    for scenario in (load_scenario(path), load_scenario("paper-nsmc",
                                                        {"controller.kind": "smc_known"})):
        assert scenario.controller.kind == "smc_known"
        assert not hasattr(scenario.controller, "gamma")
    assert load_scenario(path).controller.eta == 6.0
    # a shipped scenario that switches the kind of its base, and the same through a mapping
    assert load_scenario("cable-geometric").controller.kind == "geometric"
    mapping = load_scenario({"extends": "paper-nsmc", "controller": {"kind": "pid"}})
    assert mapping.controller.kind == "pid"


def test_show_names_the_dropped_inherited_keys(run_cli, tmp_path):
    code, out, err = run_cli("show", "cable-geometric")
    assert code == 0 and err == ""
    assert out.splitlines()[0] == GEOMETRIC_DROPPED
    # the comment keeps the output a scenario that loads back
    assert yaml.safe_load(out) == yaml.safe_load(scenario_yaml(load_scenario("cable-geometric")))
    path = tmp_path / "shown.yaml"
    path.write_text(out)
    assert load_scenario(path) == load_scenario("cable-geometric")
    code, out, _ = run_cli("show", "paper-nsmc", "--set", "controller.kind=pid")
    assert code == 0 and out.splitlines()[0] == (
        "# dropped (inherited keys of other controllers; controller.kind is pid): "
        "controller.gains, controller.hidden_units, controller.gamma, controller.k_n")
    code, out, _ = run_cli("show", "paper-nsmc")
    assert code == 0 and not out.startswith("#")


def test_a_sweeps_set_key_of_another_kind_is_refused():
    # the base is resolved with its own kind first: gamma would be lost for the nsmc runs too
    sweep = {"name": "x", "base": "paper-smc-known", "controllers": ["smc_known", "nsmc"],
             "set": {"controller.gamma": 3.0}, "vary": {"payload.mass": [0.5]}}
    with pytest.raises(SweepError, match=GAMMA):
        plan_sweep(sweep)


def _foreign() -> list[tuple[str, str, list[str]]]:
    """(kind, key, the kinds that have it) for every key that a kind lacks and another has."""
    sections = controller_sections()
    names = {k: [f.alias or n for n, f in s.model_fields.items()] for k, s in sections.items()}
    return [(kind, key, [k for k, keys in names.items() if key in keys])
            for kind in sections for key in sorted(set().union(*names.values()))
            if key not in names[kind]]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(_foreign()), st.sampled_from(["overrides", "mapping"]),
       st.one_of(st.floats(allow_nan=False), st.integers(), st.none(), st.text(max_size=3)))
def test_any_typed_key_of_another_kind_is_refused(case, how, value):
    kind, key, owners = case
    if how == "overrides":
        source, overrides = "paper-smc-known", {"controller.kind": kind, f"controller.{key}": value}
    else:
        source, overrides = {"extends": "paper-smc-known",
                             "controller": {"kind": kind, key: value}}, None
    with pytest.raises(ScenarioError) as info:
        load_scenario(source, overrides)
    assert str(info.value).endswith(f": controller.{key} is a key of {', '.join(owners)}; "
                                    f"this scenario's controller.kind is {kind}")
