"""Rotor-level actuators (``actuators.model: rotors``) and the ``generic-1kg`` quadrotor preset:
the mixer of eq. 2 and its inverse, the allocation's limits and priorities, the rotor lag's time
constants, the limit of a fast lag (the ideal loop), validation at the edge, the shipped
scenarios on a realistic frame."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from quadpayload import ScenarioError, load_scenario, shipped_ids, simulate
from quadpayload.core import layout as L
from quadpayload.core.actuators.rotors import (
    RotorsParams,
    allocate,
    clip_allocation,
    priority_allocation,
)
from quadpayload.core.dispatch import actuate
from quadpayload.core.plants.quadrotor import rotor_forces, rotor_inputs
from quadpayload.core.stages import get
from quadpayload.sim.metrics import ROTOR_METRICS
from quadpayload.sim.results import RunStatus
from quadpayload.sim.simulation import Rk4Run

F_MAX = 5.0
# eq. 2's b, d: the paper's (d/b = 0.4 m) and generic-1kg's (d/b = 0.02 m)
COEFFICIENTS = [(5.0, 2.0), (5e-6, 1e-7)]


def _params(b=5e-6, d=1e-7, f_max=F_MAX, priority=True, tau_up=0.05, tau_down=0.05, n=1):
    return RotorsParams(n=n, f_max=f_max, b_over_d=b / d, d_over_b=d / b,
                        inv_tau_up=1.0 / tau_up, inv_tau_down=1.0 / tau_down, priority=priority,
                        fault_at=np.full((n, 4), np.inf), efficiency=np.ones((n, 4)))


def _mixer_matrix(b, d):
    """Eq. 2 as printed: rows u1..u4, columns F1..F4."""
    k = d / b
    return np.array([[1.0, 1.0, 1.0, 1.0], [0.0, -1.0, 0.0, 1.0], [-1.0, 0.0, 1.0, 0.0],
                     [-k, k, -k, k]])


# --- the mixer ------------------------------------------------------------------------------

@pytest.mark.parametrize("b, d", COEFFICIENTS)
def test_the_mixer_is_eq_2_and_its_inverse_inverts_it(b, d):
    rng = np.random.default_rng(7)
    p = _params(b, d)
    m = _mixer_matrix(b, d)
    for _ in range(200):
        f = rng.uniform(0.0, 10.0, 4)
        u = np.array(rotor_inputs(*f, p))
        np.testing.assert_allclose(u, m @ f, rtol=1e-14, atol=1e-14 * (1 + d / b) * 10)
        np.testing.assert_allclose(rotor_forces(u, p), f, rtol=0, atol=1e-12)
        u_any = rng.uniform(-20.0, 20.0, 4) * np.array([1.0, 1.0, 1.0, d / b])
        f_any = np.array(rotor_forces(u_any, p))
        np.testing.assert_allclose(f_any, np.linalg.solve(m, u_any), rtol=0, atol=1e-12)
        np.testing.assert_allclose(rotor_inputs(*f_any, p), u_any, rtol=0,
                                   atol=1e-12 * (1 + d / b))


# --- the allocation -------------------------------------------------------------------------

FINITE = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(u=st.tuples(FINITE, FINITE, FINITE, FINITE), priority=st.booleans(),
       coefficients=st.sampled_from(COEFFICIENTS))
def test_no_commanded_rotor_force_leaves_its_limits(u, priority, coefficients):
    p = _params(*coefficients, priority=priority)
    f = np.array(allocate(np.array(u), p))
    assert np.all(f >= 0.0) and np.all(f <= F_MAX)


@settings(max_examples=200, deadline=None)
@given(u=st.tuples(FINITE, FINITE, FINITE, FINITE), coefficients=st.sampled_from(COEFFICIENTS))
def test_clip_clips_each_rotor_of_the_exact_inverse(u, coefficients):
    p = _params(*coefficients, priority=False)
    u = np.array(u)
    expected = np.clip(np.linalg.solve(_mixer_matrix(*coefficients), u), 0.0, F_MAX)
    np.testing.assert_allclose(clip_allocation(u, p), expected, rtol=0, atol=1e-9)


def _yaw_range(u1, u2, u3, k):
    """The smallest and largest u4 = k (-F1 + F2 - F3 + F4) of forces in [0, F_MAX] that make
    u1, u2, u3 (linear programs, independent of the allocation's algebra)."""
    a_eq = _mixer_matrix(1.0, k)[:3]
    yaw = _mixer_matrix(1.0, k)[3]
    out = []
    for sign in (1.0, -1.0):
        res = linprog(sign * yaw, A_eq=a_eq, b_eq=[u1, u2, u3], bounds=[(0.0, F_MAX)] * 4)
        assert res.status == 0
        out.append(float(yaw @ res.x))
    return out[0], out[1]


TORQUE = st.floats(-F_MAX, F_MAX, allow_nan=False)


@settings(max_examples=150, deadline=None)
@given(u2=TORQUE, u3=TORQUE, thrust=st.floats(-0.5, 1.5, allow_nan=False),
       yaw=st.floats(-3.0, 3.0, allow_nan=False), coefficients=st.sampled_from(COEFFICIENTS))
def test_priority_keeps_roll_and_pitch_then_thrust_and_gives_way_in_yaw(u2, u3, thrust, yaw,
                                                                        coefficients):
    """|u2|, |u3| <= f_max: a feasible roll/pitch command, kept; the thrust is kept where the
    pairs allow it; u4 is what remains closest to the command."""
    b, d = coefficients
    k = d / b
    p = _params(b, d)
    lo = 0.5 * (abs(u2) + abs(u3))         # the thrust range u1/2 in [lo, 2 f_max - lo]
    u1 = 2.0 * (lo + thrust * (2.0 * F_MAX - 2.0 * lo))
    u4 = yaw * k * 4.0 * F_MAX
    f = np.array(priority_allocation(np.array([u1, u2, u3, u4]), p))
    tol = 1e-12 * F_MAX * 8
    assert abs((f[3] - f[1]) - u2) <= tol and abs((f[2] - f[0]) - u3) <= tol
    s = min(max(0.5 * u1, lo), 2.0 * F_MAX - lo)
    assert abs(f.sum() - 2.0 * s) <= tol      # u1 kept where feasible, else the nearest
    if 0.0 <= thrust <= 1.0:
        assert abs(f.sum() - u1) <= tol
        y_lo, y_hi = _yaw_range(u1, u2, u3, k)
        achieved = k * (-f[0] + f[1] - f[2] + f[3])
        assert abs(achieved - min(max(u4, y_lo), y_hi)) <= 1e-6 * k * F_MAX


@settings(max_examples=150, deadline=None)
@given(f=st.tuples(*[st.floats(0.0, F_MAX, allow_nan=False)] * 4),
       coefficients=st.sampled_from(COEFFICIENTS))
def test_priority_leaves_a_command_within_the_limits_unchanged(f, coefficients):
    p = _params(*coefficients)
    u = np.array(rotor_inputs(*f, p))
    np.testing.assert_allclose(priority_allocation(u, p), f, rtol=0, atol=1e-9)


def test_priority_clips_an_infeasible_roll_command_to_the_limit():
    f = np.array(priority_allocation(np.array([10.0, 3.0 * F_MAX, 0.0, 0.0]), _params()))
    assert f[3] - f[1] == pytest.approx(F_MAX)      # as much roll as a pair can give


# --- the rotor lag --------------------------------------------------------------------------

def _step_response(f0, f_cmd, tau_up, tau_down, t_end, dt=1e-3):
    """One rotor's force under a constant command through the rotors' compiled kernel,
    integrated by classical RK4 (what the engine does under a held command)."""
    p = _params(priority=False, tau_up=tau_up, tau_down=tau_down)
    u_cmd = np.array([[4.0 * f_cmd, 0.0, 0.0, 0.0]])  # the same command to the four rotors
    x = np.full(4, f0)
    u, rate, k = np.zeros((1, 4)), np.zeros(4), np.zeros((4, 4))
    for _ in range(int(round(t_end / dt))):
        for st_, c in enumerate((0.0, 0.5, 0.5, 1.0)):
            xs = x + c * dt * k[st_ - 1] if st_ else x
            actuate(p, 0.0, u_cmd, xs, (), u, rate)
            k[st_] = rate
        x = x + dt / 6.0 * (k[0] + 2 * k[1] + 2 * k[2] + k[3])
    return x[0]


@pytest.mark.parametrize("tau_up, tau_down", [(0.02, 0.05), (0.05, 0.02)])
def test_a_rotor_step_reaches_63_percent_at_its_time_constant(tau_up, tau_down):
    up = _step_response(0.0, 4.0, tau_up, tau_down, tau_up)
    down = _step_response(4.0, 0.0, tau_up, tau_down, tau_down)
    target = 1.0 - math.exp(-1.0)     # 0.632 of the step at t = tau (first-order lag)
    assert up / 4.0 == pytest.approx(target, abs=1e-7)
    assert (4.0 - down) / 4.0 == pytest.approx(target, abs=1e-7)


@pytest.mark.slow   # compiles two loops with rotors
@pytest.mark.parametrize("control", ["continuous", "sampled"])
def test_in_the_loop_the_rotors_lag_in_every_stage_under_a_held_command(control):
    """No control: the rotors fall from the hover trim with time_constant_down; under a sampled
    controller too (the rates are not held: a held rate would give (1 - 0.01/0.05)^5 = 0.33)."""
    s = load_scenario("cable-nsmc", {"controller.kind": "none", "actuators.model": "rotors",
                                     "actuators.time_constant_up": 0.01,
                                     "actuators.time_constant_down": 0.05,
                                     "sim.control": control, "sim.control_rate": 100,
                                     "sim.t_final": 0.1, "sim.log_interval": 0.01})
    r = simulate(s)
    force = r.logged("rotor_force")
    trim = get("plant", "cable").hover_thrust(s) / 4.0
    np.testing.assert_allclose(force[0], trim)
    k = int(np.argmin(np.abs(r.time - 0.05)))
    np.testing.assert_allclose(force[k], trim * math.exp(-1.0), rtol=1e-7)
    assert (r.logged("rotor_saturated")[1:] == 1).all()   # commanded 0: at the lower limit


# --- closed loop ----------------------------------------------------------------------------

@pytest.mark.slow   # compiles four loops with rotors
@pytest.mark.parametrize("plant", ["paper", "cable"])
@pytest.mark.parametrize("saturation", ["priority", "clip"])
def test_tight_limits_keep_every_logged_rotor_force_within_them(plant, saturation):
    s = load_scenario("paper-smc-known", {"plant.model": plant, "actuators.model": "rotors",
                                          "actuators.thrust_to_weight": 1.2,
                                          "actuators.time_constant": 0.02,
                                          "actuators.saturation": saturation,
                                          "sim.t_final": 4.0})
    r = simulate(s)
    f_max = get("actuators", "rotors").params(s, {}).f_max
    for name in ("rotor_force", "rotor_force_cmd"):
        v = r.logged(name)
        assert np.isfinite(v).all() and v.min() >= 0.0 and v.max() <= f_max, name
    sat = r.logged("rotor_saturated")
    assert set(np.unique(sat)) <= {0.0, 1.0} and sat.any()   # the limits are met
    m = r.metrics()
    assert all(0.0 < q["rotor_saturation_fraction"] <= 1.0 for q in m["quads"])
    assert all(q["peak_rotor_force_n"] <= f_max for q in m["quads"])


@pytest.mark.slow   # compiles the loop with rotors
def test_a_fast_rotor_lag_with_loose_limits_approaches_the_ideal_loop():
    """The difference from ideal actuators is O(tau): about 5 mm at tau = 2 ms, five times that
    at 10 ms (measured: 4.7 mm and 24 mm on this run)."""
    over = {"sim.t_final": 3.0}
    ideal = simulate(load_scenario("paper-smc-known", over))

    def error(tau):
        r = simulate(load_scenario("paper-smc-known", {
            **over, "actuators.model": "rotors", "actuators.thrust_to_weight": 100.0,
            "actuators.time_constant": tau}))
        assert r.completed
        return float(np.abs(r.position_error - ideal.position_error).max())

    fast, slow = error(0.002), error(0.01)
    assert fast < 0.01
    assert 3.0 < slow / fast < 7.0


def test_the_ideal_actuators_add_no_state_no_log_and_no_metric():
    r = simulate(load_scenario("paper-smc-known", {"sim.t_final": 0.1}))
    assert "rotor_force" not in r.to_dataset()
    # the rotor metrics (feasibility, a check of the demand, is there for every actuator)
    assert not any(k in ROTOR_METRICS for q in r.metrics()["quads"] for k in q)
    assert "rotor_out_of_range_share" in r.metrics()["feasibility"]
    a = Rk4Run(r.scenario).assembly
    assert a.n_act == 0 and a.y0.size == a.n_plant + a.n_z


@pytest.mark.slow   # compiles loops with rotors
def test_the_rotor_states_follow_the_controllers_and_the_dataset_names_them():
    s = load_scenario("cable-nsmc", {"actuators.model": "rotors", "sim.t_final": 0.05})
    run = Rk4Run(s)
    a = run.assembly
    assert a.n_act == 4 * s.formation.n and a.y0.size == a.n_plant + a.n_z + a.n_act
    r = simulate(s)
    assert r.theta_final.size == a.n_z
    ds = r.to_dataset()
    assert ds["rotor_force"].dims == ("time", "quad", "rotor")
    assert list(ds["rotor"].values) == ["F1", "F2", "F3", "F4"]
    assert ds["rotor_saturated"].dtype == np.int8
    np.testing.assert_allclose(ds["rotor_force"].sum("rotor"), ds["u"].sel(input="u1"),
                               atol=1e-12)


def test_a_diverged_actuator_state_is_named_as_one():
    st_ = RunStatus(L.ST_NONFINITE, -1, L.NPAY + 6 + 2, 0.5)
    assert "actuator state 2" in st_.message(True, 6)
    assert "controller state 5" in RunStatus(L.ST_NONFINITE, -1, L.NPAY + 5, 0.5).message(True, 6)


@pytest.mark.slow   # compiles each shipped loop with rotors
@pytest.mark.parametrize("sid", shipped_ids())
def test_shipped_scenarios_on_a_realistic_frame_run_to_a_status_never_to_nan(sid):
    s = load_scenario(sid, {"actuators.model": "rotors", "quadrotor.preset": "generic-1kg",
                            "sim.t_final": 10.0})
    r = simulate(s)
    assert r.status_word in ("completed", "diverged")
    assert np.isfinite(r.states).all() and np.isfinite(r.diag).all()


# --- the preset and validation --------------------------------------------------------------

def test_generic_1kg_is_a_realistic_frame_and_explicit_keys_override_it():
    q = load_scenario("paper-nsmc", {"quadrotor.preset": "generic-1kg"}).quadrotor
    assert q.mass == 1.0 and 1e-3 < q.ix < 1e-1 and q.iz == 0.030
    assert 0.01 <= q.moment_factor / q.lift_coefficient <= 0.02
    # 4 rotors of SIH_T_MAX = b w_max^2 = 5 N each: thrust-to-weight 2.04, the actuators' default
    assert 4 * q.lift_coefficient * 1000.0**2 / (q.mass * q.gravity) == pytest.approx(2.04, 0.01)
    assert load_scenario("paper-nsmc", {"quadrotor.preset": "generic-1kg",
                                        "quadrotor.ix": 0.03}).quadrotor.ix == 0.03
    paper = load_scenario("paper-nsmc").quadrotor
    assert (paper.preset, paper.ix, paper.moment_factor / paper.lift_coefficient) == \
        ("paper", 1.22, 0.4)


@pytest.mark.parametrize("over, message", [
    # the hover shares of docs/conventions.md: P1 7.84 N, P2 m g + m_L g / N = 12.41 N per quad
    ({"actuators.f_max": 1.9}, r"actuators.f_max: .*7.84 N per quad .*allowed: f_max > 1.96 N"),
    ({"actuators.f_max": 3.1, "plant.model": "cable"},
     r"actuators.f_max: .*12.41 N per quad .*allowed: f_max > 3.103 N"),
    ({"actuators.time_constant": 0.0015}, r"actuators.time_constant: .*allowed: >= 0.002 s"),
    ({"actuators.time_constant_down": 0.001},
     r"actuators.time_constant_down: .*allowed: >= 0.002 s"),
    ({"actuators.thrust_to_weight": 1.0}, r"actuators.thrust_to_weight: .*greater than 1"),
    ({"actuators.time_constant": 0.0}, r"actuators.time_constant: .*greater than 0"),
])
def test_rotors_that_cannot_fly_or_be_integrated_are_refused(over, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario("paper-nsmc", {"actuators.model": "rotors", **over})


def test_an_adaptive_run_takes_a_rotor_lag_below_two_steps():
    load_scenario("paper-smc-known", {"actuators.model": "rotors", "sim.integrator": "rk45",
                                      "actuators.time_constant": 0.001})


@pytest.mark.parametrize("key, value", [("actuators.time_constant", 0.1),
                                        ("actuators.time_constant_up", 0.02),
                                        ("actuators.saturation", "clip")])
def test_a_rotor_key_on_ideal_actuators_is_refused_naming_the_model_that_reads_it(key, value):
    with pytest.raises(ScenarioError, match=rf"{key} is a key of rotors; this scenario's "
                                            r"actuators.model is ideal"):
        load_scenario("paper-nsmc", {key: value})


def test_inherited_rotor_keys_are_dropped_when_a_scenario_selects_ideal_actuators(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text("extends: field-nsmc\nactuators: {model: rotors, time_constant: 0.02}\n")
    child = tmp_path / "child.yaml"
    child.write_text("extends: base.yaml\nactuators: {model: ideal}\n")
    s = load_scenario(child)
    assert s.actuators.model == "ideal" and not hasattr(s.actuators, "time_constant")
    # the rotors' section holds their keys, with the shared force limit
    rotors = load_scenario(base).actuators
    assert rotors.time_constant == 0.02 and rotors.thrust_to_weight == 2.0


def test_ideal_actuators_read_the_limit_the_demand_is_measured_against():
    s = load_scenario("paper-nsmc", {"actuators.thrust_to_weight": 3.0})
    assert s.actuators.model == "ideal" and s.actuators.thrust_to_weight == 3.0
    assert load_scenario("paper-nsmc", {"actuators.f_max": 9.0}).actuators.f_max == 9.0


def test_a_refused_rotor_setting_exits_2_with_one_line(run_cli):
    code, _, err = run_cli("run", "paper-nsmc", "--set", "actuators.model=rotors",
                           "--set", "actuators.f_max=1", "--out", "unused")
    assert code == 2
    assert err.count("\n") == 1 and "actuators.f_max" in err
