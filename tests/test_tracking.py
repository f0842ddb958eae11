"""The extensions of the paper's family (core/controllers/tracking.py, docs/controllers.md):
tilt feed-forward, integral surfaces, super-twisting, the residual and RBF networks,
anti-windup. Closed-loop claims are checked on the full 120 s runs the issue names (each takes
well under a second once compiled)."""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from quadpayload import ScenarioError, load_scenario
from quadpayload.core import layout as L
from quadpayload.core.controllers.network import N_IN, rbf_activate, rbf_centres
from quadpayload.core.controllers.surface_gains import (
    integral_surface_gains,
    surface_coefficients,
)
from quadpayload.core.controllers.tracking import (
    _filter_rates,
    desired_tilt,
    rotor_command_saturated,
)
from quadpayload.core.plants.quadrotor import C_PSI, S_PSI, TRIG_WIDTH, quad_params


def worst(metrics, axis):
    return max(abs(q["steady_error_m"][axis]) for q in metrics["quads"])


# --- gains and kernels against hand-computed values ------------------------------------------

@settings(max_examples=40, deadline=None)
@given(lam=st.floats(0.05, 5.0), k=st.floats(0.5, 20.0))
def test_integral_gains_place_a_quadruple_pole(lam, k):
    # on s = 0: I'''' + a4 I''' + k a1 I'' + k a2 I' + k a0 I = 0 must be (D + lam)^4
    a0, a1, a2, a3, a4 = integral_surface_gains(lam, k)
    got = np.array([a3, a4, k * a1, k * a2, k * a0])
    np.testing.assert_allclose(got, np.poly([-lam] * 4), rtol=1e-12)


def test_integral_surface_replaces_the_triple_pole_and_adds_the_integral_gains():
    paper = surface_coefficients(load_scenario("cable-smc-unknown"))
    scenario = load_scenario("cable-smc-unknown-integral")
    integral = surface_coefficients(scenario)
    # hover coupling of s3 at the leader's initial yaw, 0.5 rad (R8)
    k3 = scenario.quadrotor.gravity * math.cos(0.5)
    lam = 0.7
    assert paper["a30"] == 0.0 and paper["a34"] == pytest.approx(3 * lam)
    assert integral["a34"] == pytest.approx(4 * lam)
    assert integral["a30"] == pytest.approx(lam**4 / k3)
    assert integral["a10"] == 0.0       # integral.z is off by default
    with_z = surface_coefficients(load_scenario("cable-smc-unknown-integral",
                                                {"controller.integral.z": True}))
    assert with_z["a10"] == pytest.approx(2.0**2 / (4 * 2.0))   # a12^2 / (4 a11)


def test_unstable_integral_gains_are_refused_naming_them():
    with pytest.raises(ScenarioError, match=r"controller.surfaces.a30..a34: the sliding"):
        load_scenario("cable-smc-unknown-integral", {"controller.surfaces.a30": -0.5})


def _quad(mass=2.0, k1=0.3, k2=0.5):
    s = load_scenario("paper-smc-known", {"quadrotor.mass": mass,
                                          "quadrotor.drag_translational": [k1, k2, 0.1]})
    return quad_params(s.quadrotor, s.plant)


def _trig(psi):
    cs = np.zeros(TRIG_WIDTH)
    cs[C_PSI], cs[S_PSI] = math.cos(psi), math.sin(psi)
    return cs


def test_desired_tilt_balances_drag_at_zero_yaw():
    # hover thrust m g, desired velocity (2, 0) m/s: sin(theta) u1 = k1 vx -> theta = asin(k1 vx
    # / (m g)); phi = 0 (ZYX rotation, s_y = -1)
    qp = _quad()
    ref = np.zeros(L.NREF)
    ref[L.R_VEL] = 2.0
    u1 = qp.m * qp.g
    phi, theta = desired_tilt(_trig(0.0), ref, 0.0, 0.0, u1, qp)
    assert theta == pytest.approx(math.asin(0.3 * 2.0 / u1), rel=1e-12)
    assert phi == pytest.approx(0.0, abs=1e-15)


def test_desired_tilt_rotates_with_the_yaw_and_takes_the_external_force():
    # a world force of -1 N along y (the cable pulls towards -y) at yaw 90 degrees: in the yaw
    # frame it is along -x', so the quad pitches (theta > 0) to push back along +x'
    qp = _quad()
    ref = np.zeros(L.NREF)
    u1 = 20.0
    phi, theta = desired_tilt(_trig(math.pi / 2), ref, 0.0, -1.0, u1, qp)
    assert theta == pytest.approx(math.asin(1.0 / u1), rel=1e-9)
    assert phi == pytest.approx(0.0, abs=1e-12)
    # the same force at zero yaw is a roll: b3'_y = -sin(phi) = 1 / u1
    phi, theta = desired_tilt(_trig(0.0), ref, 0.0, -1.0, u1, qp)
    assert phi == pytest.approx(-math.asin(1.0 / u1), rel=1e-9)
    assert theta == pytest.approx(0.0, abs=1e-12)


def test_command_filter_has_a_triple_pole():
    # step response of zeta''' = w^3 (r - zeta) - 3 w^2 zeta' - 3 w zeta'':
    # 1 - exp(-w t) (1 + w t + (w t)^2 / 2)
    w = 3.0

    def rhs(t, x):
        rate = np.zeros(3)
        _filter_rates(x, 0, 1.0, w, rate)
        return rate

    t = np.linspace(0.0, 4.0, 9)
    sol = solve_ivp(rhs, (0.0, 4.0), np.zeros(3), t_eval=t, rtol=1e-11, atol=1e-13)
    wt = w * t
    np.testing.assert_allclose(sol.y[0], 1.0 - np.exp(-wt) * (1.0 + wt + wt**2 / 2.0),
                               atol=1e-9)
    # the second state is the first's derivative
    np.testing.assert_allclose(sol.y[1], w * np.exp(-wt) * wt**2 / 2.0, atol=1e-9)


def test_rotor_command_saturation_from_the_inverted_mixer():
    Mixer = namedtuple("Mixer", ["b_over_d", "f_max"])
    p = Mixer(b_over_d=2.5, f_max=5.0)
    hover = np.array([16.0, 0.0, 0.0, 0.0])          # 4 N per rotor
    assert not rotor_command_saturated(hover, p)
    assert rotor_command_saturated(np.array([16.0, 0.0, 3.0, 0.0]), p)   # F3 = 5.5 N > 5 N
    assert rotor_command_saturated(np.array([2.0, 0.0, 1.5, 0.0]), p)    # F1 = -0.5 N < 0
    assert not rotor_command_saturated(np.array([16.0, 0.0, 1.9, 0.0]), p)   # F3 = 4.95 N


def test_rbf_activation_is_the_gaussian_of_the_distance_to_each_centre():
    h = 5
    centres = rbf_centres(1, h)[0]
    np.testing.assert_allclose(centres[0], np.linspace(-1.0, 1.0, h))
    assert not centres[N_IN - 1].any()               # the bias input has no centre
    varpi = np.random.default_rng(1).uniform(-1.0, 1.0, N_IN)
    varpi[N_IN - 1] = 1.0
    width = 2.0
    sigma = centres.T @ varpi
    rbf_activate(sigma, varpi, (centres**2).sum(axis=0), 1.0 / (2.0 * width**2))
    d2 = ((varpi[:N_IN - 1, None] - centres[:N_IN - 1]) ** 2).sum(axis=0)
    np.testing.assert_allclose(sigma, np.exp(-d2 / (2.0 * width**2)), rtol=1e-12)


# --- validation at the edge --------------------------------------------------------------------

@pytest.mark.parametrize(("sid", "overrides", "message"), [
    ("cable-nsmc", {"controller.tracking": "tilt", "controller.tilt.force_estimate": "network"},
     "needs controller.network.mode 'residual'"),
    ("cable-smc-unknown", {"controller.tracking": "tilt",
                           "controller.tilt.force_estimate": "model"},
     "not available to controller 'smc_unknown'"),
    ("paper-smc-known", {"controller.tracking": "tilt",
                         "controller.tilt.force_estimate": "measured"},
     "needs a plant whose forces follow from the state"),
    ("paper-nsmc", {"controller.control_law": "paper", "controller.network.mode": "residual"},
     "goes only with network.mode 'full'"),
])
def test_force_estimates_a_controller_cannot_give_are_refused(sid, overrides, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(sid, overrides)


def test_an_override_of_the_team_size_drops_start_positions_that_no_longer_fit():
    s = load_scenario("cable-nsmc-tilt", {"formation.n": 4})
    assert s.formation.n == 4 and s.initial.quad_positions is None
    kept = load_scenario("cable-nsmc-tilt", {"formation.n": 3})
    assert len(kept.initial.quad_positions) == 3


# --- closed loop ---------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["smc_known", "smc_unknown", "nsmc"])
def test_tilt_feed_forward_removes_the_offset_on_p1(run, kind):
    # the paper's surfaces leave 0.91 m (x) and 0.27 m (y) on P1 whatever the controller
    m = run("paper-smc-known", **{"controller.kind": kind, "controller.tracking": "tilt"}).metrics()
    assert m["status"] == "completed"
    assert worst(m, "x") <= 0.01 and worst(m, "y") <= 0.01


def test_residual_nsmc_with_its_force_estimate_carries_the_payload_on_p2(run):
    m = run("cable-nsmc-tilt").metrics()
    assert m["status"] == "completed"
    assert worst(m, "x") <= 0.08 and worst(m, "y") <= 0.08 and worst(m, "z") <= 0.01


def test_integral_surfaces_remove_the_offset_of_smc_unknown_on_p2(run):
    m = run("cable-smc-unknown-integral").metrics()
    assert m["status"] == "completed"
    assert worst(m, "x") <= 0.03 and worst(m, "y") <= 0.03


def test_reaching_law_holds_exactly_with_the_tilt_feed_forward(run):
    # SMC known on P2 knows the true forces: with the filter's states in the surfaces,
    # s' = -eta s holds exactly, so s(t) = s(0) exp(-eta t) on every surface
    r = run("cable-smc-known", **{"controller.tracking": "tilt",
                                  "controller.tilt.force_estimate": "model",
                                  "sim.t_final": 0.5, "sim.log_interval": 0.05})
    ds = r.to_dataset()
    s = ds["s"].values                               # (time, quad, surface)
    t = ds["time"].values
    eta = 5.0
    expected = s[0][None] * np.exp(-eta * t)[:, None, None]
    np.testing.assert_allclose(s, expected, atol=1e-6 * np.abs(s[0]).max())


def test_super_twisting_is_continuous_where_sign_and_sat_chatter(run):
    # 100 Hz zero-order hold, eta = eps = 50: total variation of u1..u3 at least 10x below
    over = {"sim.control": "sampled", "sim.control_rate": 100, "sim.log_interval": 0.01,
            "controller.gains": "paper-magnitudes"}
    metrics = {sw: run("paper-smc-unknown", **over, **{"controller.switching": sw}).metrics()
               for sw in ("sign", "sat", "super_twisting")}

    def tv(m, u):
        return max(q["chattering_tv_per_s"][u] for q in m["quads"])

    for u in ("u1", "u2", "u3"):
        assert 10.0 * tv(metrics["super_twisting"], u) <= min(tv(metrics["sat"], u),
                                                              tv(metrics["sign"], u))
    for axis in "xyz":
        best = min(worst(metrics["sat"], axis), worst(metrics["sign"], axis))
        assert worst(metrics["super_twisting"], axis) <= best * 1.01 + 1e-3


def test_rbf_network_tracks_like_the_random_tanh_one(run):
    tanh = run("paper-nsmc", **{"sim.t_final": 30.0}).metrics()
    rbf = run("paper-nsmc", **{"sim.t_final": 30.0, "controller.network.basis": "rbf"}).metrics()
    assert rbf["status"] == "completed"
    assert worst(rbf, "z") <= max(2.0 * worst(tanh, "z"), 0.02)
