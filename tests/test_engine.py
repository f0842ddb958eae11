"""The simulation engine: RK4 order, RK4 vs RK45, control modes, seeding, divergence, logging.

Everything goes through the public ``simulate``; horizons are short (<= 5 s). Reference values
are cited beside each check (errata: docs/errata.md).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from quadpayload import load_scenario, simulate
from quadpayload.core import layout
from quadpayload.core.controllers.network import N_IN
from quadpayload.sim.assemble import assemble

NX = layout.NX


def _slopes(errors: dict) -> list[float]:
    dts = sorted(errors, reverse=True)
    return [math.log2(errors[a] / errors[b]) for a, b in zip(dts[:-1], dts[1:], strict=True)]


# --- RK4 order ---------------------------------------------------------------------------------

def test_rk4_order_on_a_linear_system_with_exact_solution():
    # P1 with zero inputs (controller none) and heavy linear drag K3 = 20 N s/m is linear:
    # m z'' = -m g - K3 z' + F_z with F_z = -m_L g (eq. 8, all u = 0), so from rest
    #   z'(t) = -(g'/c)(1 - e^{-c t}),  z(t) = z0 - (g'/c) t + (g'/c^2)(1 - e^{-c t}),
    # c = K3/m, g' = g + m_L g/m. An exponential, so RK4 is not exact; the global error must
    # fall as dt^4 (classical RK4).
    k = 20.0
    errors = {}
    for dt in (0.02, 0.01, 0.005, 0.0025):
        s = load_scenario("paper-smc-known", {
            "controller.kind": "none", "quadrotor.drag_translational": [k, k, k],
            "sim.dt": dt, "sim.t_final": 1.0, "sim.log_interval": 0.04})
        r = simulate(s)
        assert r.completed, r.message
        m, m_l, g = s.quadrotor.mass, s.payload.mass, s.quadrotor.gravity
        c, g_eff = k / m, g + m_l * g / m
        t = r.time[:, None]
        z0 = np.array(s.initial.quad_positions)[:, 2]
        z_exact = z0 - (g_eff / c) * t + (g_eff / c**2) * (1.0 - np.exp(-c * t))
        v_exact = -(g_eff / c) * (1.0 - np.exp(-c * t))
        q = r.states[:, : NX * 3].reshape(r.time.size, 3, NX)
        errors[dt] = max(np.abs(q[:, :, layout.Z] - z_exact).max(),
                         np.abs(q[:, :, layout.ZD] - v_exact).max())
        # nothing else moves (no horizontal force, no torque)
        np.testing.assert_array_equal(q[:, :, [0, 1]], np.broadcast_to(q[:1, :, [0, 1]],
                                                                        q[:, :, [0, 1]].shape))
    assert errors[0.0025] < 1e-7
    for slope in _slopes(errors):
        assert 3.5 <= slope <= 4.5, (errors, _slopes(errors))


@pytest.mark.parametrize("scenario", ["paper-smc-known", "paper-nsmc"])
def test_rk4_order_of_the_closed_loop(scenario):
    # Continuous-time closed loop (errata, control modes): the controller is evaluated inside every
    # RK4 stage and the NSMC's weights are integrated by the same RK4 (errata R12), so the whole
    # closed loop converges at order 4. A controller held over the step, or weights advanced by
    # Euler, would show order 1 here. Errors against a dt = 0.625 ms reference, 1 s horizon.
    def run(dt):
        r = simulate(load_scenario(scenario, {"sim.dt": dt, "sim.t_final": 1.0,
                                              "sim.log_interval": 0.04}))
        assert r.completed, r.message
        return r

    ref = run(0.000625)
    errors = {}
    for dt in (0.01, 0.005, 0.0025):
        r = run(dt)
        np.testing.assert_allclose(r.time, ref.time, atol=1e-12)
        errors[dt] = np.abs(r.states - ref.states).max()
    assert errors[0.0025] < 1e-6
    for slope in _slopes(errors):
        assert 3.5 <= slope <= 4.5, (errors, _slopes(errors))


# --- RK4 vs RK45 -------------------------------------------------------------------------------

@pytest.mark.slow   # compiles the RK45 right-hand side of a loop of its own
def test_rk4_and_rk45_agree_on_a_smooth_closed_loop():
    # errata, control modes: adaptive RK45 (scipy) for reference runs of smooth controllers, on the
    # same compiled rhs. SMC known (no switching) is smooth; at dt = 1 ms RK4's error is ~1e-10 m
    # and RK45 runs at rtol 1e-7, atol 1e-9, so 1e-6 m is a loose bound (the required 1e-4).
    base = {"sim.t_final": 5.0}
    a = simulate(load_scenario("paper-smc-known", base))
    b = simulate(load_scenario("paper-smc-known", {**base, "sim.integrator": "rk45"}))
    assert a.completed and b.completed
    np.testing.assert_allclose(a.time, b.time, atol=1e-12)
    da, db = a.to_dataset(), b.to_dataset()
    np.testing.assert_allclose(da["position"].values, db["position"].values, rtol=0, atol=1e-6)
    np.testing.assert_allclose(da["attitude"].values, db["attitude"].values, rtol=0, atol=1e-6)
    np.testing.assert_allclose(da["u"].values, db["u"].values, rtol=0, atol=1e-4)
    # not trivially equal: the run really moves (the quads climb from the ground to 8 m)
    assert np.ptp(da["position"].values[:, :, 2]) > 5.0


# --- control modes -----------------------------------------------------------------------------

def test_continuous_and_sampled_1khz_agree():
    # errata, control modes: a sampled-data controller at 1 kHz with zero-order hold is close to the
    # continuous-time loop; the difference is the hold, O(T_s): halving the rate doubles it
    base = {"sim.t_final": 5.0}
    cont = simulate(load_scenario("paper-smc-known", base)).to_dataset()
    diffs = {}
    for rate in (1000.0, 500.0):
        r = simulate(load_scenario("paper-smc-known", {**base, "sim.control": "sampled",
                                                       "sim.control_rate": rate}))
        assert r.completed, r.message
        diffs[rate] = np.abs(r.to_dataset()["position"].values - cont["position"].values).max()
    assert diffs[1000.0] < 1e-2                         # observed 2.7 mm over 5 s
    assert diffs[1000.0] > 1e-6                         # the hold is really applied
    assert diffs[500.0] / diffs[1000.0] == pytest.approx(2.0, rel=0.1)


def test_sampled_inputs_are_held_between_samples():
    # zero-order hold (errata, control modes): at 100 Hz with dt = 1 ms, u changes only every 10
    # steps
    r = simulate(load_scenario("paper-smc-known", {
        "sim.t_final": 0.2, "sim.control": "sampled", "sim.control_rate": 100.0,
        "sim.log_interval": 0.001}))
    assert r.completed, r.message
    u = r.to_dataset()["u"].values                   # (T, N, 4), one row per step
    change = np.abs(np.diff(u, axis=0)).max(axis=(1, 2)) > 0.0
    steps = np.flatnonzero(change) + 1               # index of the first row of a new value
    assert steps.size > 5
    assert set(steps % 10) == {0}


# --- seeding -----------------------------------------------------------------------------------

def test_same_seed_same_arrays_different_seed_different_arrays():
    # R12: H is random U(-1, 1) from a seeded numpy Generator (sim.seed)
    base = {"sim.t_final": 2.0}
    r1 = simulate(load_scenario("paper-nsmc", base))
    r2 = simulate(load_scenario("paper-nsmc", base))
    r3 = simulate(load_scenario("paper-nsmc", {**base, "sim.seed": 1}))
    for r in (r1, r2, r3):
        assert r.completed, r.message
    assert np.array_equal(r1.time, r2.time)
    assert np.array_equal(r1.states, r2.states)
    assert np.array_equal(r1.diag, r2.diag)
    assert np.array_equal(r1.theta_final, r2.theta_final)
    assert np.abs(r1.states - r3.states).max() > 1e-3
    assert np.abs(r1.theta_final - r3.theta_final).max() > 1e-3
    # the hidden weights themselves
    h0 = assemble(load_scenario("paper-nsmc")).loop.controller.H
    h1 = assemble(load_scenario("paper-nsmc", {"sim.seed": 1})).loop.controller.H
    assert h0.shape == (3, N_IN, 20)
    assert not np.array_equal(h0, h1)
    assert np.abs(h0).max() <= 1.0 and np.abs(h1).max() <= 1.0
    assert np.array_equal(h0, assemble(load_scenario("paper-nsmc")).loop.controller.H)


def test_seed_does_not_matter_without_a_network():
    base = {"sim.t_final": 1.0}
    a = simulate(load_scenario("paper-smc-known", base))
    b = simulate(load_scenario("paper-smc-known", {**base, "sim.seed": 7}))
    assert np.array_equal(a.states, b.states)


# --- divergence ----------------------------------------------------------------------------------

MESSAGE = re.compile(r"quad (\d+), state (" + "|".join(layout.STATE_NAMES)
                     + r"), at t = (\d+\.\d+) s")


def _assert_diverged_cleanly(r, t_final):
    assert r.completed is False
    assert r.status.code != layout.ST_COMPLETED
    match = MESSAGE.search(r.message)
    assert match, f"message names no quad / state / time: {r.message!r}"
    quad, state, t = int(match.group(1)), match.group(2), float(match.group(3))
    assert 1 <= quad <= r.scenario.formation.n
    assert quad == r.status.quad + 1 and state == layout.STATE_NAMES[r.status.state]
    assert 0.0 < t < t_final and t == pytest.approx(r.status.time, abs=1e-4)
    # never NaNs: logs stop at the last finite sample (errata, divergence)
    assert r.time.size > 1 and r.time[-1] <= r.status.time + 1e-12
    assert np.isfinite(r.states).all() and np.isfinite(r.diag).all()
    ds = r.to_dataset()
    for name, var in ds.data_vars.items():
        assert np.isfinite(var.values).all(), name
    assert ds.attrs["status"] == "diverged"
    assert ds.attrs["status_message"] == r.message
    assert r.metrics()["status"] == "diverged"
    return quad, state, t


@pytest.mark.parametrize("mode", [{}, {"sim.control": "sampled", "sim.control_rate": 100.0}])
def test_divergent_run_returns_its_status_not_nans(mode):
    # R14: the printed "+" adaptation sign diverges within about a second
    r = simulate(load_scenario("paper-nsmc", {"sim.t_final": 5.0,
                                              "controller.adaptation_sign": "paper", **mode}))
    _, _, t = _assert_diverged_cleanly(r, 5.0)
    assert t < 3.0


@pytest.mark.slow   # compiles the RK45 right-hand side of another loop
def test_divergent_run_rk45_names_the_quad_and_state():
    r = simulate(load_scenario("paper-nsmc", {"sim.t_final": 5.0, "sim.integrator": "rk45",
                                              "controller.adaptation_sign": "paper"}))
    assert r.completed is False
    assert np.isfinite(r.states).all()
    _assert_diverged_cleanly(r, 5.0)


def test_divergence_tests_run_in_their_documented_order():
    # engine.divergence_margin's order: per quad (finite, phi, theta, x, y, z), then the states
    # after the quads (finite), then the payload position. Two quads, a payload, two weights.
    from quadpayload.sim import engine

    n, off = 2, 2 * NX
    y = np.zeros(2 * NX + layout.NPAY + 2)
    assert tuple(engine.check_state(y, n, True)) == (layout.ST_COMPLETED, -1, -1)
    margin, *_ = engine.divergence_margin(y, n, True)
    assert margin == layout.ATTITUDE_LIMIT                 # nearest limit of the zero state
    y[NX + layout.PHI] = 3.0                                # quad 2 rolled 1.5 rad too far
    y[layout.Z] = 1000.5                                    # quad 1 0.5 m too high: first
    assert tuple(engine.check_state(y, n, True)) == (layout.ST_POSITION, 0, layout.Z)
    y[layout.Z] = 0.0
    assert tuple(engine.check_state(y, n, True)) == (layout.ST_ATTITUDE, 1, layout.PHI)
    y[NX + layout.PHI] = 0.0
    y[off + 1] = -1000.5                                    # payload y beyond 1 km
    y[off + layout.NPAY + 1] = math.nan                     # the second weight
    assert tuple(engine.check_state(y, n, True)) == (layout.ST_NONFINITE, -1, layout.NPAY + 1)
    y[off + layout.NPAY + 1] = 0.0
    assert tuple(engine.check_state(y, n, True)) == (layout.ST_POSITION, -1, 1)
    assert tuple(engine.check_state(y, n, False)) == (layout.ST_COMPLETED, -1, -1)


def test_branch_free_limit_test_agrees_with_the_divergence_tests():
    # the integrator's per-step test (engine._limits_crossed) and the culprit search
    # (engine.divergence_margin) state the limits twice: on finite states, at the limits
    # themselves too, they must agree
    from quadpayload.sim import engine

    rng = np.random.default_rng(11)
    n = 3
    edges = (layout.ATTITUDE_LIMIT, np.nextafter(layout.ATTITUDE_LIMIT, 2.0),
             layout.POSITION_LIMIT, np.nextafter(layout.POSITION_LIMIT, 2e3))
    hits = 0
    for trial in range(3000):
        has_payload = trial % 2 == 0
        y = rng.normal(0.0, 1.0, n * NX + layout.NPAY + 4)
        y[[NX * i + k for i in range(n) for k in range(3)] + [n * NX + k for k in range(3)]] \
            *= 400.0
        for j in rng.integers(0, y.size, 2):
            y[j] = rng.choice(edges) * rng.choice((-1.0, 1.0))
        crossed = bool(engine._limits_crossed(y, n, has_payload))
        assert crossed == (engine.divergence_margin(y, n, has_payload)[0] < 0.0), y
        hits += crossed
    assert 0 < hits < 3000


# --- logging -------------------------------------------------------------------------------------

@pytest.mark.parametrize(("log_interval", "t_final", "integrator"), [
    (0.01, 1.5, "rk4"), (0.003, 1.5, "rk4"), (0.05, 1.5, "rk4"), (0.25, 1.5, "rk4"),
    (0.001, 0.2, "rk4"),
    # the adaptive integrator compiles its own loop; 10 x 0.07 s lies past 0.7 s in floating point
    pytest.param(0.05, 1.5, "rk45", marks=pytest.mark.slow),
    pytest.param(0.07, 0.7, "rk45", marks=pytest.mark.slow)])
def test_log_interval_and_final_time(log_interval, t_final, integrator):
    r = simulate(load_scenario("paper-smc-known", {"sim.t_final": t_final,
                                                   "sim.log_interval": log_interval,
                                                   "sim.integrator": integrator}))
    assert r.completed, r.message
    assert r.time[0] == 0.0
    np.testing.assert_allclose(np.diff(r.time), log_interval, rtol=0, atol=1e-12)
    assert r.time[-1] == pytest.approx(t_final, abs=1e-12)
    assert r.time.size == round(t_final / log_interval) + 1
    assert r.states.shape[0] == r.time.size == r.diag.shape[0]
    ds = r.to_dataset()
    np.testing.assert_array_equal(ds["time"].values, r.time)
    assert ds.sizes["time"] == r.time.size
    # the first logged state is the initial state (section 4, errata, parameters)
    q0 = r.states[0, : NX * 3].reshape(3, NX)
    np.testing.assert_array_equal(q0[:, 0:3], np.array(r.scenario.initial.quad_positions))
