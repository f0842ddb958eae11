"""Bad input is refused before anything runs, naming the field (issue: reliability under hostile
input); a bug is exit 3 with one line, never a traceback posing as a divergence."""

from __future__ import annotations

import math

import pytest

import quadpayload.sim.simulation
from quadpayload import ScenarioError, load_scenario, simulate
from quadpayload.cli.app import main

INF, NAN = math.inf, math.nan
REFUSED = {
    "infinite t_final": ({"sim.t_final": INF}, "sim.t_final: Input should be a finite number"),
    "NaN in a position": ({"initial.quad_positions": [[0, 0, NAN], [1, 1, 0], [2, 2, 0]]},
                          "initial.quad_positions.0.2: Input should be a finite number"),
    "inf in a velocity": ({"leader.velocity": [INF, 0, 0]},
                          "leader.velocity.0: Input should be a finite number"),
    "NaN gain": ({"controller.gamma": NAN}, "controller.gamma: Input should be a finite"),
    "boolean mass": ({"payload.mass": True}, "payload.mass: a number is expected, got the "
                                             "boolean true"),
    "boolean count": ({"formation.n": True}, "formation.n: a number is expected"),
    "boolean in a vector": ({"controller.eta": [5, 5, True, 5]}, "item 3: a number is expected"),
    "zero a11": ({"controller.surfaces.a11": 0}, "controller.surfaces.a11: Input should be "
                                                 "greater than 0"),
    "negative a12": ({"controller.surfaces.a12": -2}, "controller.surfaces.a12"),
    "azimuth beyond a turn": ({"formation.beta_leader": 1e17},
                              "formation.beta_leader: Input should be less than or equal to 6.28"),
    "yaw beyond a turn": ({"initial.quad_yaw": -7.0}, "initial.quad_yaw: Input should be "
                                                      "greater than or equal to -6.28"),
    "a list for a preset": ({"quadrotor.preset": []}, "quadrotor.preset: Input should be "
                                                       "'paper' or 'generic-1kg'"),
}


@pytest.mark.parametrize(("overrides", "message"), REFUSED.values(), ids=REFUSED.keys())
def test_refused_naming_the_field(overrides, message):
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper-nsmc", overrides)
    assert message in " ".join(str(info.value).split())


@pytest.mark.parametrize(("overrides", "message"), [
    ({"controller.surfaces.a24": -1.0}, "surface s2 are not Hurwitz"),
    ({"controller.surfaces.a32": 50.0}, "surface s3 are not Hurwitz"),
])
def test_coupled_gains_that_are_not_hurwitz_are_refused_before_running(overrides, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario("paper-smc-known", overrides)


@pytest.mark.parametrize("overrides", [["--set", "sim.t_final=1e7"],
                                       ["--set", "sim.t_final=1e9", "--set", "sim.dt=1e-6"]])
def test_runs_too_large_for_memory_exit_2(overrides, tmp_path, capsys):
    assert main(["run", "paper-nsmc", *overrides, "--out", str(tmp_path)]) == 2
    assert "GiB of memory" in capsys.readouterr().err


def test_a_repeated_yaml_key_is_refused(tmp_path):
    path = tmp_path / "twice.yaml"
    path.write_text("sim:\n  t_final: 5\ncontroller:\n  kind: nsmc\nsim:\n  dt: 0.002\n")
    with pytest.raises(ScenarioError, match="duplicate key 'sim'"):
        load_scenario(str(path))


@pytest.mark.parametrize("overrides", [[("sim.t_final", 1)], "sim.t_final=1", {3: 4}])
def test_overrides_of_the_wrong_type_are_refused(overrides):
    with pytest.raises(ScenarioError, match="overrides: a mapping of dotted keys"):
        load_scenario("paper-nsmc", overrides)


@pytest.mark.parametrize("source", [None, 3, ["paper-nsmc"]])
def test_a_source_of_the_wrong_type_is_refused(source):
    with pytest.raises(ScenarioError, match="a shipped id, a YAML path or a mapping"):
        load_scenario(source)


@pytest.mark.parametrize("scenario", ["paper-nsmc", None, {"sim": {}}])
def test_simulate_refuses_a_non_scenario(scenario):
    with pytest.raises(TypeError, match="validated Scenario"):
        simulate(scenario)


def test_empty_out_is_refused(capsys):
    assert main(["run", "paper-nsmc", "--out", ""]) == 2
    assert "--out: an empty path" in capsys.readouterr().err


def test_a_foreign_netcdf_is_refused(tmp_path, capsys):
    import numpy as np
    import xarray as xr

    path = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("t", np.arange(3.0))}).to_netcdf(path)
    for command in (["export", str(path), "--format", "csv"],
                    ["plot", str(path), "--out", str(tmp_path / "figs")]):
        assert main(command) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "not a quadpayload result" in err[0]


def test_an_internal_error_is_exit_3_with_a_log(monkeypatch, tmp_path, capsys):
    def broken(scenario, **kwargs):
        raise RuntimeError("kernel exploded")

    monkeypatch.setattr(quadpayload.sim.simulation, "simulate", broken)
    assert main(["run", "paper-nsmc", "--set", "sim.t_final=0.01", "--out",
                 str(tmp_path / "x")]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "internal error" in err[0] and "kernel exploded" in err[0]
    log = err[0].rsplit("traceback in ", 1)[1]
    assert "RuntimeError: kernel exploded" in open(log).read()
    with pytest.raises(RuntimeError):
        main(["--debug", "run", "paper-nsmc", "--out", str(tmp_path / "y")])


@pytest.mark.parametrize(("overrides", "message"), [
    ({"controller.pairing": "paper", "leader.yaw": 0.0},
     "controller.pairing: 'paper' with the leader's initial yaw 0 rad"),
    ({"controller.surfaces.a34": -1.0}, "controller.surfaces.a31..a34: the sliding dynamics"),
])
def test_gains_that_cannot_exist_are_refused_at_load_time(overrides, message, tmp_path):
    # errata R7, R8: the coupled-surface gains depend on the plant and the leader's yaw, and
    # are checked when the scenario is validated, before a folder is made or anything runs
    with pytest.raises(ScenarioError, match="paper-nsmc"):
        load_scenario("paper-nsmc", overrides)
    argv = ["run", "paper-nsmc", "--out", str(tmp_path / "out"), "--quiet"]
    for key, value in overrides.items():
        argv += ["--set", f"{key}={value}"]
    assert main(argv) == 2
    assert not (tmp_path / "out").exists()
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper-nsmc", overrides)
    assert message in str(info.value)


def test_libyaml_and_pyyaml_read_every_shipped_scenario_alike():
    # config.yamlio parses with libyaml where PyYAML has it; a scenario's values must not depend
    # on whether an install has it (PyYAML's own parser is the reference)
    import yaml

    from quadpayload.config.scenario import resources, shipped_ids
    from quadpayload.config.yamlio import load_yaml

    folder = resources.files("quadpayload.config") / "scenarios"
    for sid in shipped_ids():
        text = (folder / f"{sid}.yaml").read_text()
        assert load_yaml(text) == yaml.load(text, Loader=yaml.SafeLoader), sid  # noqa: S506
