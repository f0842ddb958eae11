"""The control delay (``sim.control_delay``, docs/conventions.md "Control delay"): the input
computed from the measurement at sample k is applied from sample k + d on, the first input before
that; a long delay degrades tracking; bad values are refused; a batch run equals a single run."""

from __future__ import annotations

import numpy as np
import pytest

from quadpayload import ScenarioError, load_scenario, simulate
from quadpayload.cli.app import main
from quadpayload.sim.assemble import assemble
from quadpayload.sim.batch import simulate_batch
from quadpayload.sim.engine import compiled
from quadpayload.sim.simulation import log_buffers

# geometric control (no controller states) with ideal sensors and actuators: the logged input
# is the applied one and the logged plant state is all the controller sees
SAMPLED = {"sim.control": "sampled", "sim.control_rate": 100, "sim.log_interval": 0.01,
           "sim.t_final": 2.0}


def _commands(result) -> np.ndarray:
    """The input the controller computes from each logged state (T, N, 4), outside the loop."""
    a = assemble(result.scenario)
    work, fn = a.make_work(), compiled("log_sample", a.cacheable)
    log_t, log_y, log_diag = log_buffers(a, result.time.size)
    for k, t in enumerate(result.time):
        y = np.concatenate([result.states[k], np.zeros(a.n_z + a.n_act)])
        fn(t, y, a.loop, work, a.sizes, log_t, log_y, log_diag, k)
    return log_diag[:, :, 0:4]


def test_delay_shifts_the_applied_inputs_by_whole_samples():
    d = 3
    plain = simulate(load_scenario("cable-geometric", SAMPLED))
    late = simulate(load_scenario("cable-geometric", {**SAMPLED, "sim.control_delay": 0.03}))
    assert late.scenario.sim.delay_samples == d
    u, computed = late.logged("u")[:-1], _commands(late)[:-1]   # the last row is log-only
    # applied at sample k: what was computed from the measurement at sample k - d ...
    np.testing.assert_allclose(u[d:], computed[:-d], rtol=0, atol=1e-9)
    assert np.abs(u[d:] - computed[d:]).max() > 1e-3          # ... not the fresh input
    # ... and before sample d the first input, which is the undelayed run's first one
    for k in range(d + 1):
        np.testing.assert_array_equal(u[k], plain.logged("u")[0])
    assert not np.array_equal(plain.logged("u")[1:d + 1], u[1:d + 1])


def test_zero_delay_is_the_undelayed_run():
    plain = simulate(load_scenario("cable-geometric", SAMPLED))
    zero = simulate(load_scenario("cable-geometric", {**SAMPLED, "sim.control_delay": 0.0}))
    np.testing.assert_array_equal(plain.states, zero.states)
    np.testing.assert_array_equal(plain.diag, zero.diag)


def test_a_long_delay_degrades_tracking():
    over = {**SAMPLED, "sim.t_final": 10.0}
    errors = []
    for delay in (0.0, 0.08):
        r = simulate(load_scenario("cable-geometric", {**over, "sim.control_delay": delay}))
        error = r.payload_position_d - r.payload_states[:, 0:3]
        tail = r.time >= 5.0
        errors.append(np.inf if not r.completed
                      else float(np.sqrt((error[tail] ** 2).sum(axis=1).mean())))
    assert errors[1] > 3.0 * errors[0], errors


def test_batch_equals_single_run_with_a_delay():
    s = load_scenario("cable-geometric", {**SAMPLED, "sim.control_delay": 0.05})
    single, (batched, other) = simulate(s), simulate_batch([s, s], threads=2)
    for r in (batched, other):
        np.testing.assert_array_equal(single.states, r.states)
        np.testing.assert_array_equal(single.diag, r.diag)


@pytest.mark.parametrize(("overrides", "message"), [
    ({"sim.control_delay": 0.01}, "sim.control_delay (0.01 s) needs sim.control = sampled"),
    ({**SAMPLED, "sim.control_delay": 0.013},
     "sim.control_delay (0.013 s) must be a whole number of control periods"),
    ({**SAMPLED, "sim.control_delay": -0.01}, "sim.control_delay"),
])
def test_bad_delays_are_refused(overrides, message):
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_scenario("cable-geometric", overrides)


def test_cli_refuses_a_delay_off_the_period_in_one_line(capsys, tmp_path):
    code = main(["run", "field-nsmc", "--set", "sim.control_delay=0.013", "--out",
                 str(tmp_path / "run")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert "sim.control_delay" in err and "control periods" in err
    assert not (tmp_path / "run").exists()


def test_metrics_record_the_control_and_its_delay():
    s = load_scenario("cable-geometric", {**SAMPLED, "sim.t_final": 0.5,
                                          "sim.control_delay": 0.02})
    assert simulate(s).metrics()["control"] == {"mode": "sampled", "rate_hz": 100.0,
                                                "delay_s": 0.02, "delay_periods": 2}
    plain = simulate(load_scenario("cable-geometric", {"sim.t_final": 0.5}))
    assert plain.metrics()["control"] == {"mode": "continuous", "rate_hz": None,
                                          "delay_s": 0.0, "delay_periods": 0}
