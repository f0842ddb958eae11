"""The wind in the closed loop (``environment.model: wind``, docs/wind.md): it acts through the
linear drag of the quads and the payload, changes a run from a gust's start on and not before,
is logged, replays from the seed, and is refused where it cannot run."""

from __future__ import annotations

import numpy as np
import pytest

from quadpayload import ScenarioError, load_scenario, simulate
from quadpayload.core import layout as L
from quadpayload.sim.assemble import assemble
from quadpayload.sim.engine import rhs_function

WIND = {"environment.model": "wind"}
GUST = {"amplitude": [0.0, 3.0, 0.0], "start": 1.0, "duration": 0.5}


def _rhs(sid: str, over: dict) -> np.ndarray:
    a = assemble(load_scenario(sid, {"controller.kind": "none", **over}))
    return rhs_function(a.loop, a.make_work(), a.sizes)(0.0, a.y0.copy())


@pytest.mark.slow   # compiles two loops with wind
@pytest.mark.parametrize("sid", ["paper-smc-known", "cable-smc-known"])
def test_a_mean_wind_adds_k_w_to_each_quad(sid):
    # -K (v - w) = -K v + K w: the wind's share of x'' is K1 w_x / m (K1 = 0.1 N s/m, m = 1.1 kg)
    still = _rhs(sid, {})
    windy = _rhs(sid, {**WIND, "environment.wind.mean": [2.0, -1.0, 0.5]})
    n = 3
    d = (windy - still)[: L.NX * n].reshape(n, L.NX)
    np.testing.assert_allclose(d[:, L.XD], 0.1 * 2.0 / 1.1, rtol=1e-12)
    np.testing.assert_allclose(d[:, L.XD + 1], 0.1 * -1.0 / 1.1, rtol=1e-12)
    np.testing.assert_allclose(d[:, L.ZD], 0.1 * 0.5 / 1.1, rtol=1e-12)
    others = np.delete(d, [L.XD, L.XD + 1, L.ZD], axis=1)
    np.testing.assert_array_equal(others, 0.0)


@pytest.mark.slow   # compiles the cable loop with wind
def test_the_payload_feels_its_own_drag_times_the_wind():
    # cable plant: c_L w / m_L on the payload (c_L = 0.05 N s/m, m_L = 0.5 kg)
    still = _rhs("cable-smc-known", {})
    windy = _rhs("cable-smc-known", {**WIND, "environment.wind.mean": [2.0, 0.0, 0.0]})
    off = L.NX * 3
    assert windy[off + 3] - still[off + 3] == pytest.approx(0.05 * 2.0 / 0.5, rel=1e-12)


@pytest.mark.slow   # compiles the loop with wind
def test_a_gust_changes_the_run_from_its_start_and_not_before():
    base = {"sim.t_final": 2.0, **WIND}
    calm = simulate(load_scenario("cable-nsmc", base))
    gust = simulate(load_scenario("cable-nsmc", {**base, "environment.wind.gusts": [GUST]}))
    assert calm.completed and gust.completed
    before = calm.time <= GUST["start"]
    np.testing.assert_array_equal(gust.states[before], calm.states[before])
    after = calm.time >= GUST["start"] + 0.1
    assert np.abs(gust.states[after] - calm.states[after]).max() > 1e-6


@pytest.mark.slow   # compiles the loop with wind
def test_the_wind_is_logged():
    r = simulate(load_scenario("paper-nsmc", {
        "sim.t_final": 2.0, **WIND, "environment.wind.mean": [1.0, 0.0, 0.0],
        "environment.wind.gusts": [GUST]}))
    ds = r.to_dataset()
    w = ds["wind_velocity"]
    assert w.dims == ("time", "axis") and w.attrs["units"] == "m/s"
    # the 1 - cos gust peaks at mid-duration with its amplitude
    np.testing.assert_allclose(w.sel(time=GUST["start"] + GUST["duration"] / 2).values,
                               [1.0, 3.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(w.sel(time=0.5).values, [1.0, 0.0, 0.0], atol=0)
    assert "wind_velocity" not in simulate(load_scenario("paper-nsmc", {"sim.t_final": 0.1})
                                           ).to_dataset()


@pytest.mark.slow   # compiles the loop with turbulence
def test_turbulence_replays_from_the_seed():
    over = {"sim.t_final": 1.0, **WIND, "environment.wind.turbulence": "dryden",
            "environment.wind.intensity": "light"}
    a = simulate(load_scenario("cable-smc-unknown", over))
    b = simulate(load_scenario("cable-smc-unknown", over))
    c = simulate(load_scenario("cable-smc-unknown", {**over, "sim.seed": 7}))
    wa = a.to_dataset()["wind_velocity"].values
    np.testing.assert_array_equal(wa, b.to_dataset()["wind_velocity"].values)
    np.testing.assert_array_equal(a.states, b.states)
    assert np.abs(wa - c.to_dataset()["wind_velocity"].values).max() > 1e-3
    assert np.abs(wa).max() > 0.05


@pytest.mark.parametrize(("over", "message"), [
    ({"environment.model": "none", "environment.wind.mean": [1.0, 0.0, 0.0]},
     "environment.wind: set environment.model"),
    ({**WIND, "environment.wind.turbulence": "dryden", "sim.integrator": "rk45"},
     "sim.integrator: rk45 cannot integrate turbulence"),
])
def test_wind_that_cannot_run_is_refused(over, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario("paper-nsmc", over)


def test_a_wind_key_selects_the_wind_as_a_sensor_level_selects_the_noise():
    # environment.model left out: wind when a wind key differs from still air, else none; the
    # resolved scenario writes it as null and reads back the same
    from quadpayload.config.scenario import scenario_from_yaml, scenario_yaml

    windy = load_scenario("paper-nsmc", {"environment.wind.mean": [1.0, 0.0, 0.0]})
    assert windy.environment.model == "wind"
    assert load_scenario("paper-nsmc").environment.model == "none"
    assert load_scenario("paper-nsmc", {"environment.wind.mean": [0.0, 0.0, 0.0]}
                         ).environment.model == "none"
    for s in (windy, load_scenario("paper-nsmc")):
        text = scenario_yaml(s)
        assert "model: null" in text.split("environment:", 1)[1].split("\n")[1]
        assert scenario_from_yaml(text) == s
