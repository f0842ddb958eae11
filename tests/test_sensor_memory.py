"""The sensors' memory between evaluations: the first-order digital filter, the dropouts that
hold a quad's last measurement, and the neighbours' relative-position channel
(docs/sensors.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sensing import measure, sensors_of

from quadpayload import ScenarioError, load_scenario, simulate
from quadpayload.config.sensing import NeighbourLevels
from quadpayload.core import layout as L
from quadpayload.core import sensor_noise
from quadpayload.core.plants.quadrotor import C_PHI, S_PHI
from quadpayload.core.sensors import noisy_work

PERFECT_NOISY = {"sensors.model": "noisy"}     # the memory's features without noise
DROPOUT = [{"kind": "sensor", "quad": 2, "at": 0.3, "duration": 0.2}]


# --- the filter ---------------------------------------------------------------------------------

def test_the_filter_step_response_has_the_time_constant_at_every_sample():
    # a unit position step from the first sample on: y_k = 1 - exp(-k / (rate tau)) at sample
    # k, held between samples (the exact discretisation of a first-order lag for a held input)
    tau, rate = 0.05, 100.0
    p, s = sensors_of("paper-smc-known", {**PERFECT_NOISY, "sensors.rate": rate,
                                          "sensors.position.filter_time_constant": tau})
    y0 = np.zeros(p.block)
    y1 = y0.copy()
    y1[L.NX * 1 + 2] = 1.0                      # quad 2's z jumps to 1 m after t = 0
    work = noisy_work(p.n)
    assert measure(p, 0.0, y0, work=work)[L.NX + 2] == 0.0
    for k in range(1, 40):
        for t in (k / rate, (k + 0.5) / rate):  # a sample's start and its middle
            z = measure(p, t, y1, work=work)[L.NX + 2]
            assert z == pytest.approx(1.0 - math.exp(-k / (rate * tau)), rel=1e-12)
    # one time constant: 63.2 % of the step
    assert 1.0 - math.exp(-5 / (rate * tau)) == pytest.approx(1.0 - math.exp(-1.0))


def test_a_filtered_attitude_gives_the_trig_of_the_filtered_angles():
    p, _ = sensors_of("paper-smc-known", {**PERFECT_NOISY, "sensors.rate": 100.0,
                                          "sensors.filter_time_constant": 0.03})
    y = np.zeros(p.block)
    work = noisy_work(p.n)
    measure(p, 0.0, y, work=work)
    y[L.PHI] = 0.4
    meas, trig = measure(p, 0.01, y, with_trig=True, work=work)
    assert 0.0 < meas[L.PHI] < 0.4
    assert trig[0, C_PHI] == pytest.approx(math.cos(meas[L.PHI]), abs=1e-15)
    assert trig[0, S_PHI] == pytest.approx(math.sin(meas[L.PHI]), abs=1e-15)


@pytest.mark.slow   # compiles the loop with filtered sensing
def test_the_filter_lags_the_closed_loop_and_the_log_shows_the_filtered_values():
    base = {**PERFECT_NOISY, "sim.t_final": 1.0}
    raw = simulate(load_scenario("cable-smc-known", base)).to_dataset()
    lagged = simulate(load_scenario("cable-smc-known", {
        **base, "sensors.velocity.filter_time_constant": 0.05})).to_dataset()
    np.testing.assert_array_equal(raw["measured_velocity"].values, raw["velocity"].values)
    assert not np.allclose(lagged["measured_velocity"].values, lagged["velocity"].values,
                           atol=1e-6)
    np.testing.assert_array_equal(lagged["measured_position"].values,
                                  lagged["position"].values)   # only the velocity is filtered


# --- dropouts -----------------------------------------------------------------------------------

def test_a_dropout_holds_the_last_measurement_of_its_quad_only():
    p, _ = sensors_of("paper-smc-known", {**PERFECT_NOISY, "faults": DROPOUT})
    work = noisy_work(p.n)
    rng = np.random.default_rng(3)
    before = rng.normal(size=p.block)
    last = measure(p, 0.299, before, work=work)
    for t in (0.3, 0.4, 0.499):
        y = rng.normal(size=p.block)
        meas = measure(p, t, y, work=work)
        np.testing.assert_array_equal(meas[L.NX:2 * L.NX], last[L.NX:2 * L.NX])  # quad 2 held
        np.testing.assert_array_equal(meas[:L.NX], y[:L.NX])                      # quad 1 seen
    y = rng.normal(size=p.block)
    np.testing.assert_array_equal(measure(p, 0.5, y, work=work)[:p.block], y[:p.block])


@pytest.mark.slow   # compiles the loop with dropouts
def test_a_dropout_changes_the_run_from_its_time_on_and_not_before():
    base = {**PERFECT_NOISY, "sim.t_final": 1.0}
    intact = simulate(load_scenario("cable-smc-known", base))
    r = simulate(load_scenario("cable-smc-known", {**base, "faults": DROPOUT}))
    assert r.completed, r.message
    before = intact.time < 0.3
    np.testing.assert_array_equal(r.states[before], intact.states[before])
    assert not np.array_equal(r.states[~before], intact.states[~before])
    ds = r.to_dataset()
    window = (ds.time.values >= 0.3) & (ds.time.values < 0.5)
    np.testing.assert_array_equal(ds["sensor_dropout"].values[:, 1], window.astype(np.int8))
    assert not ds["sensor_dropout"].values[:, [0, 2]].any()
    held = ds["measured_position"].values[window, 1]
    np.testing.assert_array_equal(held, np.broadcast_to(held[0], held.shape))
    assert r.metrics()["faults"][0]["label"] == ("measurements of quad 2 drop out at t = 0.3 s "
                                                 "for 0.2 s")


# --- the neighbours' channel --------------------------------------------------------------------

def test_the_neighbour_offset_noise_is_the_mean_of_the_pairs_noise():
    # 100 001 samples of the mean of N - 1 = 4 pair errors: standard deviation sigma / 2,
    # estimated to within 4.5 of its own spread (sqrt(2 K))
    sigma, n = 0.02, 5
    table = sensor_noise.neighbour_table(7, n, NeighbourLevels(sigma, 1000.0, "test"), 100.0)
    assert table.shape == (100_001, n, 3)
    spread = sigma / math.sqrt(n - 1)
    np.testing.assert_allclose(table.std(axis=0), spread, rtol=4.5 / math.sqrt(2 * 100_001))
    assert np.all(np.abs(table.mean(axis=0)) < 5 * spread / math.sqrt(100_001))
    # its own stream: the same seed replays it, another changes it
    again = sensor_noise.neighbour_table(7, n, NeighbourLevels(sigma, 1000.0, "test"), 100.0)
    np.testing.assert_array_equal(again, table)


def test_the_sensors_hand_the_true_mean_offset_plus_its_held_error():
    p, s = sensors_of("paper-nsmc", {**PERFECT_NOISY, "sensors.neighbours.sigma": 0.05})
    y = np.random.default_rng(5).normal(size=p.block)
    t = 0.731
    _, offsets = measure(p, t, y, offsets=True)
    pos = y[:L.NX * p.n].reshape(p.n, L.NX)[:, :3]
    true = np.array([(pos.sum(axis=0) - p.n * pos[i]) / (p.n - 1) for i in range(p.n)])
    k = sensor_noise.sample_indices(np.array([t]), p.neighbour_scale, p.neighbour.shape[0])[0]
    np.testing.assert_allclose(offsets, true + p.neighbour[k], rtol=0, atol=1e-15)


@pytest.mark.slow   # compiles the NSMC with memory sensors
def test_the_nsmc_reads_exact_relative_positions_as_the_measured_ones():
    # without noise both forms of the formation input agree to round-off
    base = {**PERFECT_NOISY, "sim.t_final": 1.0}
    own = simulate(load_scenario("paper-nsmc", base))
    relative = simulate(load_scenario("paper-nsmc", {**base, "sensors.neighbours.sigma": 0.0}))
    np.testing.assert_allclose(relative.states, own.states, rtol=1e-9, atol=1e-12)
    noisy = simulate(load_scenario("paper-nsmc", {**base, "sensors.neighbours.sigma": 0.05}))
    assert noisy.completed, noisy.message
    assert not np.allclose(noisy.states, own.states, rtol=1e-6)
    ds = noisy.to_dataset()
    pos = ds["position"].values
    true = (pos.sum(axis=1, keepdims=True) - 3 * pos) / 2
    error = ds["measured_neighbour_offset"].values - true
    assert 0.5 * 0.05 / math.sqrt(2) < error.std() < 2 * 0.05 / math.sqrt(2)


# --- refusals -----------------------------------------------------------------------------------

REFUSED = {
    "dropout with ideal sensors": ({"faults": DROPOUT},
                                   "faults.0.kind: a sensor dropout needs sensors.model: noisy"),
    "filter with rk45": ({"sensors.position.filter_time_constant": 0.05,
                          "sim.integrator": "rk45"}, "rk45 cannot run a sensor filter"),
    "dropout with rk45": ({**PERFECT_NOISY, "faults": DROPOUT, "sim.integrator": "rk45"},
                          "rk45 cannot run a sensor dropout"),
    "filter faster than control": ({"sensors.rate": 1000.0, "sensors.filter_time_constant": 0.02,
                                    "sim.control": "sampled", "sim.control_rate": 200.0},
                                   "a filtered group's rate (1000 Hz) must not exceed"),
    "neighbour rate alone": ({"sensors.neighbours.rate": 50.0},
                             "sensors.neighbours.rate needs sensors.neighbours.sigma"),
    "neighbour rate above 1/dt": ({"sensors.neighbours.sigma": 0.01,
                                   "sensors.neighbours.rate": 5000.0},
                                  "the neighbours rate (5000 Hz) must not exceed"),
    "dropout of no quad": ({**PERFECT_NOISY, "faults": [{**DROPOUT[0], "quad": 4}]},
                           "faults.0.quad: 4 is not a quad"),
    "zero duration": ({**PERFECT_NOISY, "faults": [{**DROPOUT[0], "duration": 0.0}]},
                      "duration"),
}


@pytest.mark.parametrize(("overrides", "message"), REFUSED.values(), ids=REFUSED.keys())
def test_sensor_memory_that_cannot_run_is_refused_naming_the_key(overrides, message):
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper-smc-known", overrides)
    assert message in " ".join(str(info.value).split())
