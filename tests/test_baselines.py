"""The field's baselines (docs/baselines.md): the cooperative geometric payload controller
(geometric.py) and the cascaded PID (pid.py). The tension split's promise (it sums to the
commanded net force, its internal part to zero, and at a vertical force it holds the design
cable angles), the refusal of the geometric controller on P1, short closed-loop runs whose
errors decay, and the PID's anti-windup. Both controllers also pass the conformance check
(test_conformance.py runs it over every registered controller)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadpayload import load_scenario, simulate
from quadpayload.config.scenario import ScenarioError
from quadpayload.core.controllers.geometric import design_directions, tension_split
from quadpayload.core.controllers.pid import integrator_rate
from quadpayload.core.formation import formation_angles

finite = st.floats(-50.0, 50.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(n=st.integers(2, 12), alpha=st.floats(0.05, 1.5), beta_leader=st.floats(-6.28, 6.28),
       force=st.tuples(finite, finite, st.floats(0.0, 100.0)))
def test_the_tension_split_sums_to_the_net_force_and_its_internal_part_to_zero(
        n, alpha, beta_leader, force):
    qd = design_directions(alpha, formation_angles(n, beta_leader))
    f = np.asarray(force, dtype=float)
    mu = np.zeros((n, 3))
    tension_split(f, qd, float(qd[:, 2].mean()), mu)
    scale = 1.0 + np.abs(f).sum()
    np.testing.assert_allclose(mu.sum(axis=0), f, rtol=0, atol=1e-12 * scale)
    internal = mu - f / n               # what the minimum-norm share F/N leaves
    np.testing.assert_allclose(internal.sum(axis=0), 0.0, rtol=0, atol=1e-12 * scale)
    # at a vertical net force every cable holds its design direction with one tension,
    # F_z / (N cos alpha) (equally spaced azimuths)
    mu_v = np.zeros((n, 3))
    tension_split(np.array([0.0, 0.0, f[2]]), qd, float(qd[:, 2].mean()), mu_v)
    np.testing.assert_allclose(mu_v, f[2] / (n * math.cos(alpha)) * qd, rtol=0,
                               atol=1e-12 * scale)


def test_the_geometric_controller_is_refused_on_the_paper_plant(no_simulation):
    with pytest.raises(ScenarioError, match="needs a plant with a payload state") as err:
        load_scenario("paper-nsmc", {"controller.kind": "geometric"})
    assert "plant.model: cable" in str(err.value) and "\n" not in str(err.value)


def test_the_loops_must_be_ordered_in_time_scale(no_simulation):
    with pytest.raises(ScenarioError, match="payload_bandwidth < cable_bandwidth"):
        load_scenario("cable-geometric", {"controller.cable_bandwidth": 20.0})
    with pytest.raises(ScenarioError, match="position_bandwidth < attitude_bandwidth"):
        load_scenario("cable-pid", {"controller.position_bandwidth": 8.0})


def test_the_geometric_controller_lifts_and_carries_the_payload():
    # from the ground, 5 s smooth start: the payload error peaks at about 2.6 m near 3 s (the
    # cables go taut one after the other) and is below 0.2 m at 8 s
    r = simulate(load_scenario("cable-geometric", {"sim.t_final": 8.0}))
    assert r.completed
    e = np.linalg.norm(r.payload_position_d - r.payload_states[:, :3], axis=1)
    assert e[-1] < 0.2 and e[-1] < 0.1 * e.max()
    assert r.metrics()["min_quad_distance_m"] > 2.9


def test_the_pid_brings_every_quad_to_its_reference():
    r = simulate(load_scenario("cable-pid", {"sim.t_final": 8.0}))
    assert r.completed
    e = np.abs(r.position_error).max(axis=(1, 2))
    assert e[-1] < 0.2 and e[-1] < 0.3 * e.max()


def test_integrator_rate_stops_while_saturated_or_at_its_bound():
    assert integrator_rate(0.0, 0.3, 1.0, False, True) == 0.3       # free: the error
    assert integrator_rate(0.0, 0.3, 1.0, True, True) == 0.0        # saturated, driving on
    assert integrator_rate(0.0, -0.3, 1.0, True, False) == -0.3     # saturated, backing off
    assert integrator_rate(1.0, 0.3, 1.0, False, False) == 0.0      # at the bound, outward
    assert integrator_rate(1.0, -0.3, 1.0, False, False) == -0.3    # at the bound, inward


@pytest.mark.slow   # a closed-loop PID run
def test_the_pid_integrators_stay_bounded_while_the_tilt_is_limited():
    # the leader hovers 30 m away in x and the tilt is limited to 0.01 rad: the horizontal
    # force is saturated for the whole run and the x error (about 30 m) would wind the
    # integrator up to 150 m s in 5 s; conditional integration keeps it at zero
    r = simulate(load_scenario("cable-pid", {
        "sim.t_final": 5.0, "leader": {"kind": "hover", "position": [30.0, 0.0, 8.0]},
        "controller.max_tilt": 0.01, "controller.position_integral_limit": 1000.0,
        "reference.smooth_start": 0.0}))
    assert r.completed
    integral = r.logged("integral")
    assert r.logged("saturated").all()
    assert (r.position_error[:, :, 0] > 25.0).all()
    assert np.abs(integral[:, :, 0]).max() == 0.0
