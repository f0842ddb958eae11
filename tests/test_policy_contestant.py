"""A learned policy on the field study's leaderboard (quadpayload.envs.policy, ``study field
--policy``): the zero residual is its controller run for run, a policy changes the outcomes, a
saved policy loads back, and bad policies are refused before anything runs."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from quadpayload.envs.policy import FORMAT, LinearPolicy, load_policy
from quadpayload.study.field.plan import plan_field
from quadpayload.study.field.study import run_field_chunk

MEASURED = ["status", "message", "t_end_s", "success", "payload_rms_m", "formation_rms_m",
            "min_separation_m", "thrust_impulse_ns"]


def _plan(*policies, repetitions=2):
    return plan_field("small", controllers=("nsmc",), axes_kept=("nominal",),
                      repetitions=repetitions, t_final=1.0, gains="default",
                      policies=policies)


def _rows(plan, label):
    df = run_field_chunk(plan, list(range(plan.n_runs)))
    return df[df["controller"] == label].reset_index(drop=True)


@pytest.mark.slow   # compiles the stepped entry points of the field loop
def test_the_zero_residual_policy_is_its_controller_run_for_run():
    plan = _plan(LinearPolicy(label="zero"), LinearPolicy(label="less", residual_scale=1.0,
                                                    k0=np.array([-1.0, 0.0, 0.0, 0.0])))
    assert [c.label for c in plan.controllers] == ["nsmc", "zero", "less"]
    df = run_field_chunk(plan, list(range(plan.n_runs)))
    by = {label: g.reset_index(drop=True) for label, g in df.groupby("controller")}
    assert list(by["zero"]["seed"]) == list(by["nsmc"]["seed"])     # the same draws
    pd.testing.assert_frame_equal(by["zero"][MEASURED], by["nsmc"][MEASURED], check_exact=True)
    # three quarters of 2 f_max less collective thrust on every quad (a small residual is mostly
    # rejected by the sliding mode): less impulse, a payload further from its reference
    assert (by["less"]["thrust_impulse_ns"] < 0.99 * by["nsmc"]["thrust_impulse_ns"]).all()
    assert (by["less"]["payload_rms_m"] > by["nsmc"]["payload_rms_m"]).all()


@pytest.mark.slow   # compiles the stepped entry points of the field loop
def test_a_saved_policy_loads_back_and_changes_the_study_s_fingerprint(tmp_path):
    rng = np.random.default_rng(0)
    policy = LinearPolicy.of_vector(rng.normal(0, 0.1, LinearPolicy.N_PARAMS), label="mine",
                                    overrides={"sim.control_rate": 100.0})
    path = policy.save(tmp_path / "policy.json")
    back = load_policy(str(path))
    assert back.label == "mine" and back.overrides == {"sim.control_rate": 100.0}
    obs = rng.normal(size=(2, 3, 25)).astype(np.float32)
    assert np.array_equal(back(obs), policy(obs))
    plan = _plan(str(path), repetitions=1)
    assert plan.controllers[-1].policy.label == "mine"
    assert f"--policy {path}" in plan.cli_options()
    other = LinearPolicy.of_vector(np.zeros(LinearPolicy.N_PARAMS), label="mine",
                                   overrides={"sim.control_rate": 100.0})
    assert _plan(other, repetitions=1).fingerprint() != plan.fingerprint()
    assert _plan(repetitions=1).fingerprint() == plan_field(
        "small", controllers=("nsmc",), axes_kept=("nominal",), repetitions=1, t_final=1.0,
        gains="default").fingerprint()


def wrong_shape(obs):
    """A policy callable that forgets the quads."""
    return np.zeros((obs.shape[0], 4), np.float32)


@pytest.mark.parametrize(("spec", "message"), [
    ("missing.json", "--policy missing.json: no such file"),
    ("plain", "a saved policy (.json) or module:attribute"),
    ("no_such_module:f", "cannot import it"),
    ("test_policy_contestant:wrong_shape", "must be finite, of shape (1, 3, 4)"),
])
def test_bad_policies_exit_2_with_one_line(run_cli, no_simulation, tmp_path, spec, message):
    code, _, err = run_cli("study", "field", "--out", str(tmp_path / "s"), "--policy", spec)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(("data", "message"), [
    ({"format": "other"}, "not a saved policy"),
    ({"format": FORMAT, "kind": "mlp"}, "kind 'mlp'; allowed: 'linear'"),
    ({"format": FORMAT, "kind": "linear", "K": [[0.0]], "k0": [0.0]}, "K must be finite (4, 25)"),
    ({"format": FORMAT, "kind": "linear", "gain": 1}, "unknown key 'gain'"),
    ({"format": FORMAT, "kind": "linear", "action": "fly", "K": np.zeros((4, 25)).tolist(),
      "k0": [0.0] * 4}, "action: one of rotor_forces, thrust_torques, residual:"),
])
def test_a_bad_saved_policy_is_refused_naming_what_is_allowed(tmp_path, data, message):
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError) as info:
        load_policy(str(path))
    assert message in str(info.value)


def test_a_policy_label_may_not_take_a_contestant_s():
    with pytest.raises(ValueError, match="the label 'nsmc' is taken"):
        _plan(LinearPolicy(label="nsmc"))
