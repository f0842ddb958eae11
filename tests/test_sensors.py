"""Noisy sensors (``sensors.preset``, docs/sensors.md): the noise and bias statistics match the
settings, the noise is held within a sample and changes at its boundaries, it replays from the
seed, ``perfect`` is the true-state loop bit for bit, the shipped scenarios run with ``mocap``
and ``gps``, the dataset holds what the controller measured, and bad levels are refused."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shipped_params
from sensing import measure, sensors_of

from quadpayload import ScenarioError, load_scenario, simulate
from quadpayload.config.scenario import shipped_ids, validate
from quadpayload.config.sensing import PRESETS, ChannelLevels, resolve
from quadpayload.core import layout as L
from quadpayload.core import sensor_noise
from quadpayload.core.plants.quadrotor import C_PHI, S_PHI
from quadpayload.sim.assemble import assemble
from quadpayload.sim.batch import simulate_batch
from quadpayload.sim.store import load_result

MOCAP = {"sensors.preset": "mocap"}
GPS = {"sensors.preset": "gps"}
GROUP_STATES = {"position": L.X, "attitude": L.PHI, "velocity": L.XD, "rates": L.PHID}

# the shipped scenarios that see the true state (the field-* ones use mocap: tests/test_field.py)
IDEAL_SENSING = [sid for sid in shipped_ids() if not sid.startswith("field-")]


def _levels(sigma, bias_sigma=(0.0, 0.0, 0.0), rate=1000.0, bias=None) -> ChannelLevels:
    return ChannelLevels(tuple(sigma), bias, tuple(bias_sigma), rate, "test")


# --- statistics ---------------------------------------------------------------------------------

def test_the_held_noise_has_the_set_mean_and_standard_deviation():
    # 100 001 samples per quad and axis: the sample mean's spread is sigma / 316 and the sample
    # standard deviation's sigma / 447 (sqrt(2 K)); the bounds are 5 and 4.5 of them
    sigma = np.array([0.01, 0.02, 0.03])
    bias = np.array([[0.5, -0.2, 0.1], [-0.3, 0.0, 0.2]])
    table = sensor_noise.noise_table(11, "position", _levels(sigma), bias, t_final=100.0)
    assert table.shape == (100_001, 2, 3)
    k = table.shape[0]
    assert np.all(np.abs(table.mean(axis=0) - bias) < 5 * sigma / np.sqrt(k))
    np.testing.assert_allclose(table.std(axis=0, ddof=1), np.broadcast_to(sigma, (2, 3)),
                               rtol=0.01)
    # white: the lag-1 correlation of each series is within 5 / sqrt(K) of 0
    e = (table - table.mean(axis=0))[:, 0, 0]
    assert abs(np.dot(e[1:], e[:-1]) / np.dot(e, e)) < 5 / np.sqrt(k)


def test_the_drawn_biases_have_the_set_standard_deviation():
    # 20 000 quads: each column's sample sd has the spread sigma_b / 200; bound 3 % (6 of them)
    levels = {g: _levels((0.0, 0.0, 0.0), bias_sigma=(0.001, 0.002, 0.004)) for g in
              ("position", "velocity", "attitude", "rates")}
    levels["velocity"] = _levels((0.0,) * 3, bias=((0.1, 0.2, 0.3),))
    bias = sensor_noise.biases(5, 20_000, levels)
    np.testing.assert_allclose(bias["position"].std(axis=0), [0.001, 0.002, 0.004], rtol=0.03)
    assert np.all(np.abs(bias["attitude"].mean(axis=0))
                  < 5 * np.array([0.001, 0.002, 0.004]) / np.sqrt(20_000))
    np.testing.assert_array_equal(bias["velocity"], np.tile([0.1, 0.2, 0.3], (20_000, 1)))


def test_a_group_without_white_noise_holds_its_bias_in_one_row():
    bias = np.array([[0.1, 0.2, 0.3]])
    table = sensor_noise.noise_table(0, "rates", _levels((0.0,) * 3), bias, t_final=120.0)
    np.testing.assert_array_equal(table, bias[np.newaxis])
    assert sensor_noise.sample_scale(_levels((0.0,) * 3)) == 0.0


def test_the_presets_resolve_and_explicit_keys_override_them():
    s = load_scenario("paper-nsmc", {**GPS, "sensors.position.sigma": 0.2,
                                     "sensors.attitude.rate": 100.0})
    levels = resolve(s.sensors, s.sim.dt)
    assert levels["position"].sigma == (0.2, 0.2, 0.2)
    assert levels["position"].bias_sigma == PRESETS["gps"]["position"].bias_sigma
    assert levels["position"].rate == 10.0 and levels["attitude"].rate == 100.0
    assert levels["rates"].rate == 200.0
    every = resolve(load_scenario("paper-nsmc", {**MOCAP, "sensors.rate": 50.0}).sensors, 1e-3)
    assert {lv.rate for lv in every.values()} == {50.0}
    # noise keys on the perfect preset: the noisy part, sampled once per step
    custom = load_scenario("paper-nsmc", {"sensors.velocity.sigma": 0.01})
    assert custom.sensors.model == "noisy"
    assert resolve(custom.sensors, 1e-3)["velocity"].rate == 1000.0


def test_a_resolved_scenario_takes_another_preset_by_one_key():
    # a dump (quadpayload show, a sweep's base) leaves the model the preset selects as null
    data = load_scenario("paper-nsmc").model_dump(mode="json")
    assert data["sensors"]["model"] is None
    data["sensors"]["preset"] = "gps"
    assert validate(data).sensors.model == "noisy"
    zero = load_scenario("paper-nsmc", {"sensors.model": "noisy"}).model_dump(mode="json")
    assert zero["sensors"]["model"] == "noisy"   # set against the preset: kept


# --- zero-order hold ----------------------------------------------------------------------------

def test_the_noise_is_held_within_a_sample_and_changes_at_its_boundary():
    p, s = sensors_of("paper-smc-known", MOCAP)   # 100 Hz: a sample is 10 steps of 1 ms
    y = assemble(s).y0.copy()
    dt = s.sim.dt
    for k in (0, 3, 57):
        # every RK4 stage time of every step inside sample k
        inside = [(10 * k + j) * dt + node * dt for j in range(10) for node in (0.0, 0.5, 1.0)
                  if (j, node) != (9, 1.0)]
        held = [measure(p, t, y) - y for t in inside]
        for h in held[1:]:
            np.testing.assert_array_equal(h, held[0])
        after = measure(p, (10 * k + 10) * dt, y) - y
        for group, off in GROUP_STATES.items():
            assert np.all(after[off:off + 3] != held[0][off:off + 3]), group


def test_the_controller_gets_the_trig_of_the_measured_angles():
    p, s = sensors_of("cable-nsmc", GPS)
    y = assemble(s).y0.copy()
    rng = np.random.default_rng(4)
    for i in range(3):
        y[L.NX * i + L.PHI: L.NX * i + L.PSI + 1] = rng.uniform(-1.0, 1.0, 3)
    meas, meas_trig = measure(p, 0.731, y, with_trig=True)
    angles = np.array([meas[L.NX * i + L.PHI: L.NX * i + L.PSI + 1] for i in range(3)])
    np.testing.assert_allclose(meas_trig[:, C_PHI:C_PHI + 3], np.cos(angles), rtol=0, atol=4e-15)
    np.testing.assert_allclose(meas_trig[:, S_PHI:S_PHI + 3], np.sin(angles), rtol=0, atol=4e-15)


def test_every_boundary_on_the_step_grid_starts_its_own_sample():
    # t = step * dt as the integrator forms it: rounding never puts a boundary in the sample
    # before it
    scale = sensor_noise.sample_scale(_levels((1.0,) * 3, rate=100.0))
    steps = np.arange(0, 120_001, 10)
    times = 0.0 + steps * 1e-3
    np.testing.assert_array_equal(sensor_noise.sample_indices(times, scale, 12_001), steps // 10)
    compiled = np.array([sensor_noise.sample_index(t, scale, 12_001) for t in times[:2000]])
    np.testing.assert_array_equal(compiled, steps[:2000] // 10)


def test_the_compiled_and_the_numpy_index_agree():
    rng = np.random.default_rng(2)
    times = rng.uniform(0.0, 130.0, 5000)
    for rate in (10.0, 100.0, 200.0, 333.0):
        scale = sensor_noise.sample_scale(_levels((1.0,) * 3, rate=rate))
        rows = sensor_noise.n_samples(120.0, scale)
        expected = sensor_noise.sample_indices(times, scale, rows)
        got = [sensor_noise.sample_index(t, scale, rows) for t in times]
        np.testing.assert_array_equal(got, expected)


# --- determinism --------------------------------------------------------------------------------

def test_the_noise_replays_from_the_seed_and_each_group_has_its_own_stream():
    a, _ = sensors_of("paper-nsmc", MOCAP)
    b, _ = sensors_of("paper-nsmc", MOCAP)
    c, _ = sensors_of("paper-nsmc", {**MOCAP, "sim.seed": 1})
    d, _ = sensors_of("paper-nsmc", {**MOCAP, "sensors.position.rate": 50.0})
    for group in ("position", "velocity", "attitude", "rates"):
        np.testing.assert_array_equal(getattr(a, group), getattr(b, group))
        assert np.abs(getattr(a, group) - getattr(c, group)).max() > 0.0
    np.testing.assert_array_equal(a.bias, b.bias)
    # the position rate changes the position table only
    assert d.position.shape[0] == 101 and a.position.shape[0] == 201
    for group in ("velocity", "attitude", "rates"):
        np.testing.assert_array_equal(getattr(a, group), getattr(d, group))


@pytest.mark.slow   # compiles the loop with noisy sensors
def test_a_batch_run_equals_a_single_run_bit_for_bit():
    s = load_scenario("cable-nsmc", {**MOCAP, "sim.t_final": 0.5})
    single = simulate(s)
    (batched,) = simulate_batch([s], threads=1)
    np.testing.assert_array_equal(single.states, batched.states)
    np.testing.assert_array_equal(single.diag, batched.diag)


# --- perfect is the true-state loop -------------------------------------------------------------

@pytest.mark.parametrize("sid", IDEAL_SENSING)
def test_the_shipped_scenarios_see_the_true_state(sid):
    s = load_scenario(sid)
    assert (s.sensors.model, s.sensors.preset) == ("ideal", "perfect")


@pytest.mark.slow   # compiles two loops with noisy sensors
@pytest.mark.parametrize("sid", ["cable-smc-known", "paper-nsmc"])
def test_noisy_sensors_without_noise_are_the_true_state_loop_bit_for_bit(sid):
    # the measured copy of every state (payload included) and its trig are the truth's
    true = simulate(load_scenario(sid, {"sim.t_final": 1.0}))
    zero = simulate(load_scenario(sid, {"sim.t_final": 1.0, "sensors.model": "noisy"}))
    np.testing.assert_array_equal(zero.states, true.states)
    np.testing.assert_array_equal(zero.diag[:, :, :true.diag.shape[2]], true.diag)
    # and the controller was given the truth, as the sensors' own columns log it
    ds = zero.to_dataset()
    np.testing.assert_array_equal(ds["measured_position"].values, ds["position"].values)
    np.testing.assert_array_equal(ds["measured_rates"].values, ds["angular_rate"].values)


# --- the closed loop ----------------------------------------------------------------------------

@pytest.mark.slow   # compiles each loop with noisy sensors
@pytest.mark.parametrize("sid", shipped_params(IDEAL_SENSING))
def test_every_shipped_scenario_completes_with_motion_capture(sid):
    r = simulate(load_scenario(sid, {**MOCAP, "sim.t_final": 2.0}))
    assert r.completed, r.message
    true = simulate(load_scenario(sid, {"sim.t_final": 2.0}))
    assert np.abs(r.states - true.states).max() > 1e-6   # the controller saw the noise


@pytest.mark.slow   # compiles each loop with noisy sensors
@pytest.mark.parametrize("sid", shipped_params(IDEAL_SENSING))
def test_every_shipped_scenario_ends_completed_or_diverged_with_gnss(sid):
    r = simulate(load_scenario(sid, {**GPS, "sim.t_final": 2.0}))
    assert r.status_word in ("completed", "diverged")
    assert np.isfinite(r.states).all() and np.isfinite(r.diag).all()
    if not r.completed:
        assert r.status.time > 0.0 and "diverged" in r.message


@pytest.mark.slow   # compiles the loop with noisy sensors
def test_sampled_control_with_the_sensor_slower_than_the_controller_completes():
    r = simulate(load_scenario("paper-nsmc", {**GPS, "sim.t_final": 2.0,
                                              "sim.control": "sampled",
                                              "sim.control_rate": 200.0}))
    assert r.completed, r.message


# --- what the controller saw --------------------------------------------------------------------

@pytest.mark.slow   # compiles the loop with noisy sensors
def test_the_dataset_holds_the_truth_plus_the_held_noise_and_bias(tmp_path):
    s = load_scenario("cable-nsmc", {**GPS, "sim.t_final": 1.0})
    r = simulate(s)
    p = assemble(s).loop.sensors
    ds = r.to_dataset()
    truth = {"position": "position", "velocity": "velocity", "attitude": "attitude",
             "rates": "angular_rate"}
    for group, name in truth.items():
        table = getattr(p, group)
        k = sensor_noise.sample_indices(ds.time.values, getattr(p, f"{group}_scale"),
                                        table.shape[0])
        measured = ds[f"measured_{group}"]
        assert measured.dims == ds[name].dims
        np.testing.assert_array_equal(measured.values, ds[name].values + table[k])
        g = ("position", "velocity", "attitude", "rates").index(group)
        np.testing.assert_array_equal(ds[f"sensor_bias_{group}"].values, p.bias[g])
        np.testing.assert_array_equal(ds[f"sensor_bias_{group}"].attrs["noise_sigma"],
                                      p.sigma[g])
    # continuous control: at a log time the controller was given exactly the logged row
    j = 37
    meas = measure(p, float(ds.time[j]), r.states[j].copy())
    for group, off in GROUP_STATES.items():
        np.testing.assert_array_equal(meas[L.NX * 2 + off: L.NX * 2 + off + 3],
                                      ds[f"measured_{group}"].values[j, 2])
    np.testing.assert_array_equal(meas[L.NX * 3:], r.states[j, L.NX * 3:])  # payload: true
    # and the run folder keeps them
    r.save(tmp_path / "run")
    saved = load_result(tmp_path / "run")
    np.testing.assert_array_equal(saved["measured_rates"].values, ds["measured_rates"].values)
    assert saved["sensor_bias_position"].shape == (3, 3)
    assert "measured_position" not in simulate(load_scenario("cable-nsmc", {
        "sim.t_final": 0.1})).to_dataset()


# --- refusals -----------------------------------------------------------------------------------

REFUSED = {
    "negative sigma": ({"sensors.position.sigma": -0.1}, "sensors.position.sigma"),
    "negative bias sigma": ({"sensors.attitude.bias_sigma": [0.0, -1e-3, 0.0]},
                            "sensors.attitude.bias_sigma"),
    "zero rate": ({**MOCAP, "sensors.rate": 0.0}, "sensors.rate: Input should be greater than 0"),
    "negative group rate": ({**MOCAP, "sensors.velocity.rate": -10.0}, "sensors.velocity.rate"),
    "rate above 1/dt": ({**MOCAP, "sensors.rate": 2000.0},
                        "sensors.rate: the position rate (2000 Hz) must not exceed 1/sim.dt"),
    "rates of sampled control": ({**GPS, "sim.control": "sampled", "sim.control_rate": 250.0},
                                 "sim.control_rate: with sampled control one of the attitude"),
    "bias and its sigma": ({"sensors.position.bias": [0.0, 0.0, 0.1],
                            "sensors.position.bias_sigma": 0.1},
                           "sensors.position: give bias or bias_sigma, not both"),
    "bias per quad": ({"sensors.position.bias": [[0, 0, 0], [0, 0, 1]]},
                      "sensors.position.bias: 2 vectors given for formation.n = 3 quads"),
    "ideal with a preset": ({"sensors.model": "ideal", **GPS},
                            "sensors.model: ideal passes the true state on; sensors.preset: gps"),
    "ideal with a level": ({"sensors.model": "ideal", "sensors.rates.sigma": 0.01},
                           "sensors.rates.sigma need sensors.model: noisy"),
    "unknown preset": ({"sensors.preset": "lidar"}, "sensors.preset"),
    "noise with rk45": ({**MOCAP, "sim.integrator": "rk45"},
                        "sim.integrator: rk45 cannot integrate sensor noise"),
    "sigma beyond its bound": ({"sensors.attitude.sigma": 4.0}, "sensors.attitude.sigma"),
}


@pytest.mark.parametrize(("overrides", "message"), REFUSED.values(), ids=REFUSED.keys())
def test_bad_levels_are_refused_naming_the_key(overrides, message):
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper-nsmc", overrides)
    assert message in " ".join(str(info.value).split())


@pytest.mark.slow   # compiles the RK45 right-hand side of another loop
def test_a_bias_alone_runs_with_rk45():
    s = load_scenario("paper-smc-unknown", {"sensors.position.bias": [0.0, 0.0, 0.01],
                                            "sim.integrator": "rk45", "sim.t_final": 0.2})
    r = simulate(s)
    assert r.completed, r.message
    np.testing.assert_allclose(r.to_dataset()["measured_position"].values
                               - r.to_dataset()["position"].values,
                               np.broadcast_to([0.0, 0.0, 0.01], (r.time.size, 3, 3)),
                               atol=1e-12)


def test_a_noise_table_beyond_memory_exits_2_naming_its_keys(run_cli, tmp_path):
    # 1e7 s at 100 Hz: 1e9 samples x 4 groups x 3 quads x 3 x 8 B = 288 GB of tables, while the
    # logs (1000 rows) are small
    code, _, err = run_cli("run", "paper-smc-known", "--set", "sensors.preset=mocap",
                           "--set", "sim.t_final=1e7", "--set", "sim.log_interval=1e4",
                           "--out", str(tmp_path / "big"))
    assert code == 2
    assert "sensors.rate, sim.t_final:" in err and "the sensors part 'noisy'" in err
