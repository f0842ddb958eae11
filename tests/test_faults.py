"""Faults (``faults:``): a cable break changes the run from its time on and not before, the
broken cable carries nothing, and the status says which faults fired and when."""

from __future__ import annotations

import numpy as np
import pytest

from quadpayload import ScenarioError, load_scenario, simulate

SHORT = {"sim.t_final": 2.0}
BREAK = {"kind": "cable", "quad": 2, "at": 1.0}


@pytest.fixture(scope="module")
def intact():
    return simulate(load_scenario("cable-nsmc", SHORT))


def test_a_cable_break_changes_the_run_from_its_time_and_not_before(intact):
    broken = simulate(load_scenario("cable-nsmc", {**SHORT, "faults": [BREAK]}))
    assert broken.completed and intact.completed
    before = intact.time < BREAK["at"]
    np.testing.assert_array_equal(broken.states[before], intact.states[before])
    after = intact.time >= BREAK["at"]
    tension = broken.logged("tension")
    np.testing.assert_array_equal(tension[after, 1], 0.0)       # quad 2 (index 1) carries nothing
    assert tension[after][:, [0, 2]].max() > 0.0                 # the others still pull
    late = intact.time >= BREAK["at"] + 0.2
    assert np.abs(broken.states[late] - intact.states[late]).max() > 1e-3


def test_the_status_says_which_faults_fired_and_when(intact):
    fired = simulate(load_scenario("cable-nsmc", {**SHORT, "faults": [BREAK]}))
    later = {**BREAK, "quad": 3, "at": 5.0}
    pending = simulate(load_scenario("cable-nsmc", {**SHORT, "faults": [later]}))
    assert fired.metrics()["faults"] == [{**BREAK, "fired": True,
                                          "label": "cable of quad 2 breaks at t = 1 s"}]
    assert pending.metrics()["faults"][0]["fired"] is False
    # a fault that never fires leaves the run as it is
    np.testing.assert_array_equal(pending.states, intact.states)
    assert "faults" not in intact.metrics()
    assert "faults" in fired.to_dataset().attrs


@pytest.mark.parametrize(("over", "message"), [
    ({"faults": [{**BREAK, "quad": 4}]}, "faults.0.quad: 4 is not a quad of formation.n = 3"),
    ({"faults": [{**BREAK, "at": -1.0}]},
     "faults.0.at: Input should be greater than or equal to 0"),
    ({"faults": [{"kind": "engine", "quad": 1, "at": 1.0}]}, "faults.0"),
])
def test_faults_that_cannot_happen_are_refused(over, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario("cable-nsmc", over)


def test_a_cable_break_needs_the_cable_plant():
    with pytest.raises(ScenarioError, match="faults.0.kind: a cable break needs plant.model"):
        load_scenario("paper-nsmc", {"faults": [BREAK]})


ROTORS = {"actuators.model": "rotors", "sim.t_final": 2.0}
WEAK = {"kind": "rotor", "quad": 1, "rotor": 3, "efficiency": 0.6, "at": 1.0}


@pytest.mark.slow   # compiles the loop with a rotor fault
def test_a_weak_rotor_makes_its_share_of_the_force_from_its_time_on():
    healthy = simulate(load_scenario("paper-smc-known", ROTORS))
    weak = simulate(load_scenario("paper-smc-known", {**ROTORS, "faults": [WEAK]}))
    assert healthy.completed and weak.completed
    before = healthy.time < WEAK["at"]
    np.testing.assert_array_equal(weak.states[before], healthy.states[before])
    k = int(np.searchsorted(healthy.time, WEAK["at"]))
    assert healthy.time[k] == WEAK["at"]
    made_weak, made_healthy = weak.logged("rotor_force"), healthy.logged("rotor_force")
    # at the fault's time both runs have the same rotor states: the weak rotor makes 60 %
    assert made_weak[k, 0, 2] == pytest.approx(0.6 * made_healthy[k, 0, 2], rel=1e-12)
    np.testing.assert_array_equal(made_weak[k, 0, [0, 1, 3]], made_healthy[k, 0, [0, 1, 3]])
    assert np.abs(weak.states[k + 20:] - healthy.states[k + 20:]).max() > 1e-4
    assert weak.metrics()["faults"][0]["label"] == "rotor 3 of quad 1 drops to 60% at t = 1 s"


def test_a_rotor_fault_needs_the_rotors():
    with pytest.raises(ScenarioError, match="a rotor fault needs actuators.model: rotors"):
        load_scenario("paper-smc-known", {"faults": [WEAK]})
