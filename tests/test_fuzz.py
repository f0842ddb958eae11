"""Property-based checks of the input edge (Hypothesis): random overrides of a shipped scenario
either load or are refused with ScenarioError naming a field, and every scenario that loads runs
to a status (completed or diverged), never an exception and never a NaN in its logs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadpayload import ScenarioError, load_scenario, shipped_ids, simulate

ANY = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-3, 12),
                st.booleans(), st.text(max_size=3), st.none(),
                st.lists(st.floats(-10, 10), max_size=4))
NUMBER = st.floats(-2.0, 12.0, allow_nan=False, allow_infinity=False)
KEYS = {
    "payload.mass": NUMBER, "quadrotor.mass": NUMBER, "cable.length": NUMBER,
    "formation.alpha": NUMBER, "formation.n": st.integers(1, 6), "controller.eta": NUMBER,
    "controller.lambda": NUMBER, "controller.surfaces.a11": NUMBER,
    "controller.kind": st.sampled_from(["smc_known", "smc_unknown", "nsmc", "none", "pid"]),
    "plant.model": st.sampled_from(["paper", "cable", "rope"]),
    "sim.control": st.sampled_from(["continuous", "sampled"]),
    "sim.control_rate": st.sampled_from([50.0, 100.0, 333.0, 1000.0]),
    "leader.velocity": st.lists(NUMBER, min_size=3, max_size=3),
    "initial.quad_positions": st.none(),
    "controller.hidden_units": st.integers(0, 8),
    "actuators.model": st.sampled_from(["ideal", "rotors", "motors"]),
    "actuators.f_max": NUMBER,
    "actuators.saturation": st.sampled_from(["priority", "clip"]),
    "quadrotor.preset": st.sampled_from(["paper", "generic-1kg"]),
}
OVERRIDES = st.dictionaries(st.sampled_from(sorted(KEYS)), st.none(), max_size=5).flatmap(
    lambda keys: st.fixed_dictionaries({k: st.one_of(KEYS[k], ANY) for k in keys}))


def _check(source: str, overrides: dict) -> None:
    run = {**overrides, "sim.t_final": 0.05, "sim.log_interval": 0.01}
    try:
        s = load_scenario(source, run)
    except ScenarioError as exc:
        message = str(exc)
        assert message and ":" in message, message       # names a field or the file
        return
    try:
        r = simulate(s)
    except ScenarioError as exc:                         # refused before running
        assert "overflow" in str(exc) or "memory" in str(exc), exc
        return
    assert r.completed or r.message.startswith("diverged"), r.message
    assert np.isfinite(r.states).all() and np.isfinite(r.diag).all()
    assert r.time.size == 0 or math.isfinite(r.time[-1])


SOURCES = st.sampled_from(shipped_ids())


@pytest.mark.slow   # compiles the loop of each random combination of parts
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(source=SOURCES, overrides=OVERRIDES)
def test_random_overrides_load_or_are_refused_and_runs_end_in_a_status(source, overrides):
    _check(source, overrides)


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(source=SOURCES, overrides=OVERRIDES)
def test_random_overrides_many(source, overrides):
    _check(source, overrides)
