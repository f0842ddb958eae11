"""The field-* scenarios (the paper's controllers with rotor limits and lag, a 1 kg frame, wind
and turbulence, 200 Hz control) end in completion or a divergence status, never NaN, and
``reproduce --field`` reports them with the rotors' saturation share."""

from __future__ import annotations

import numpy as np
import pytest

from quadpayload import load_scenario, simulate
from quadpayload.core.actuators.rotors import force_limit
from quadpayload.study.reproduce.study import reproduce

FIELD = ["field-smc-known", "field-smc-unknown", "field-nsmc"]


@pytest.mark.slow   # each compiles its own loop
@pytest.mark.parametrize("sid", FIELD)
def test_field_scenarios_end_in_a_status_never_nan(sid):
    r = simulate(load_scenario(sid, {"sim.t_final": 2.0}))
    assert r.status_word in ("completed", "diverged"), r.message
    assert np.isfinite(r.states).all() and np.isfinite(r.diag).all()
    forces = r.logged("rotor_force")
    assert forces.min() >= 0.0 and forces.max() <= force_limit(r.scenario) + 1e-12
    assert np.abs(r.to_dataset()["wind_velocity"].values).max() > 0.5


@pytest.mark.slow   # compiles the field loop
def test_reproduce_field_reports_the_saturation_share(tmp_path):
    study = reproduce(tmp_path, field_runs=True, only=["field-smc-unknown"], t_final=1.0,
                      jobs=1, formats=("png",))
    assert [r.run_id for r in study.records] == ["field-smc-unknown"]
    report = (tmp_path / "report.md").read_text()
    section = report.split("## Field conditions", 1)[1].split("\n## ", 1)[0]
    assert "rotor saturation share" in section
    assert "| field-smc-unknown | SMC unknown | completed |" in section
