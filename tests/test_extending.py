"""A new controller is one module outside the package: examples/extending/pd_hover.py registers
a PD hover controller, which then runs through simulate, the batch runner, a sweep, the plots and
the conformance check, with no file of the package edited (docs/extending.md)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import quadpayload as qp
from quadpayload.cli.app import main
from quadpayload.core import stages

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "extending" / "pd_hover.py"
HOVER = {"controller.kind": "pd_hover", "leader.kind": "hover", "leader.position": [0, 0, 8],
         "sim.t_final": 12.0, "sim.log_interval": 0.05}


@pytest.fixture(scope="module")
def pd_hover():
    spec = importlib.util.spec_from_file_location("pd_hover", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules["pd_hover"] = module
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop("pd_hover", None)


def test_registered_and_configured_by_its_own_section(pd_hover):
    assert "pd_hover" in stages.kinds("controller")
    s = qp.load_scenario("cable-smc-known", {**HOVER, "controller.kp": 3.0})
    assert type(s.controller).__name__ == "PDHoverConfig" and s.controller.kp == 3.0
    with pytest.raises(qp.ScenarioError, match="controller.kp"):
        qp.load_scenario("cable-smc-known", {**HOVER, "controller.kp": -1.0})
    # an outside part compiles for the process only, never into the package's disk cache
    assert not stages.get("controller", "pd_hover").is_cacheable


@pytest.fixture(scope="module")
def hover_run(pd_hover):
    return qp.simulate(qp.load_scenario("cable-smc-known", HOVER))


@pytest.mark.slow   # compiles the example's own loop (a 12 s run)
def test_hovers_with_the_payload(hover_run):
    r = hover_run
    assert r.completed, r.message
    ds = r.to_dataset()
    err = np.abs(ds["position_error"].values[-1])
    # the weight feed-forward holds the altitude; without integral action the cables' inward
    # pull leaves a horizontal offset (0.3 m here)
    assert err[:, 2].max() < 0.02
    assert err[:, :2].max() < 0.5
    payload_err = ds["payload_position"].values[-1] - ds["payload_position_d"].values[-1]
    assert np.abs(payload_err).max() < 0.3
    # its bundle is filled by its field names from its section and the scenario
    p = stages.get("controller", "pd_hover").params(r.scenario, {})
    assert (p.kp, p.quadrotor_mass, p.formation_n) == (2.0, r.scenario.quadrotor.mass,
                                                        r.scenario.formation.n)


def test_the_example_keeps_the_issue_bound_of_50_lines():
    assert len(EXAMPLE.read_text().splitlines()) <= 50


def test_a_bundle_field_that_names_nothing_is_refused_naming_the_part(pd_hover):
    from collections import namedtuple
    from typing import Literal

    class BadConfig(pd_hover.PDHoverConfig):
        kind: Literal["pd_bad"] = "pd_bad"

    class Bad(pd_hover.PDHover):
        kind, section = "pd_bad", BadConfig
        params_type = namedtuple("BadParams", "kp quadrotor_wingspan")

    with pytest.raises(stages.PartError, match="'quadrotor_wingspan' is neither a key"):
        Bad().params(qp.load_scenario("cable-smc-known", HOVER), {})


@pytest.mark.slow   # compiles the example's own loop and its batch
def test_batch_equals_simulate(pd_hover, hover_run):
    s = hover_run.scenario
    other = qp.load_scenario("cable-smc-known", {**HOVER, "controller.kd": 3.0})
    batched = qp.simulate_batch([s, other, s], threads=2)
    for b in (batched[0], batched[2]):
        assert np.array_equal(b.states, hover_run.states)
        assert np.array_equal(b.diag, hover_run.diag)
    assert not np.array_equal(batched[1].states, hover_run.states)


@pytest.mark.slow   # a sweep of the example part and its figures
def test_sweep_and_plot(pd_hover, hover_run, tmp_path):
    sweep = {"name": "pd", "base": "cable-smc-known", "controllers": ["pd_hover", "smc_unknown"],
             "set": {"sim.t_final": 2.0, "leader.kind": "hover", "leader.position": [0, 0, 8]},
             "vary": {"payload.mass": [0.3, 0.6]}}
    path = tmp_path / "pd.yaml"
    path.write_text(yaml.safe_dump(sweep))
    assert main(["sweep", str(path), "--out", str(tmp_path / "sweep"), "--quiet"]) == 0
    import pandas as pd

    table = pd.read_parquet(tmp_path / "sweep" / "runs.parquet")
    assert sorted(set(table["controller"])) == ["pd_hover", "smc_unknown"]
    assert (table["status"] == "completed").all()
    hover_run.save(tmp_path / "run")
    assert main(["plot", str(tmp_path / "run" / "result.nc"), "--out", str(tmp_path / "figs")]) == 0
    names = {p.stem for p in (tmp_path / "figs").glob("*.png")}
    assert any("position_error" in n for n in names) and any("tension" in n for n in names)
    assert not any("surfaces" in n for n in names)   # a PD controller has no sliding surfaces


@pytest.mark.slow   # compiles the example's own conformance loops
def test_conformance(pd_hover):
    passed = qp.check_controller("pd_hover", plants=("cable",))
    assert any("batch == simulate" in p for p in passed)
