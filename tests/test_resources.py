"""Resource preflight: a run whose logs cannot fit is refused before anything is allocated,
with the estimate, which holds metrics.json of many quads too; the pairwise metric is streamed
(memory O(N), not O(T N^2))."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from quadpayload import ScenarioError, load_scenario, simulate
from quadpayload.cli.app import main
from quadpayload.sim.metrics import compute_metrics, min_pairwise_distance
from quadpayload.sim.simulation import METRICS_BYTES_PER_QUAD, available_memory, memory_estimate
from quadpayload.sim.store import metrics_text

HUGE = {"formation.n": 100_000, "initial.quad_positions": None}


def test_a_run_beyond_memory_is_refused_with_the_estimate(capsys):
    s = load_scenario("paper-smc-unknown", HUGE)
    assert memory_estimate(s) > available_memory()
    with pytest.raises(ScenarioError, match="GiB of memory .* raise sim.log_interval"):
        simulate(s)
    assert main(["run", "paper-smc-unknown", "--set", "formation.n=100000", "--set",
                 "initial.quad_positions=null", "--out", "unused"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "12001 log rows x 100000 quads" in err[0]


def test_the_estimate_scales_with_the_log():
    base = memory_estimate(load_scenario("paper-nsmc"))
    coarse = memory_estimate(load_scenario("paper-nsmc", {"sim.log_interval": 0.1}))
    assert 8 < base / coarse < 11        # ten times fewer rows (plus fixed arrays)


def test_the_estimate_holds_metrics_json_of_many_quads():
    # two samples of 3000 quads: the logs are small, metrics.json's mapping and text are not
    n, rng = 3000, np.random.default_rng(0)
    position = rng.normal(size=(2, n, 3)) * 100.0
    args = (np.array([0.0, 0.01]), position, rng.normal(size=(2, n, 3)),
            rng.normal(size=(2, n, 4)))
    rotors = {"rotor_force": rng.random((2, n, 4)), "rotor_saturated": np.zeros((2, n, 4))}
    tracemalloc.start()
    try:
        metrics_text(compute_metrics(*args, **rotors))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert 0.5 * METRICS_BYTES_PER_QUAD * n < peak < METRICS_BYTES_PER_QUAD * n


@pytest.mark.parametrize(("t", "n"), [(7, 3), (50, 10), (3, 70)])   # dense blocks, k-d tree
def test_streamed_pairwise_distance_equals_the_brute_force(t, n):
    rng = np.random.default_rng(n)
    pos = rng.normal(size=(t, n, 3))
    diff = pos[:, :, None, :] - pos[:, None, :, :]
    dist = np.sqrt((diff**2).sum(-1))
    dist[:, np.arange(n), np.arange(n)] = np.inf
    assert min_pairwise_distance(pos, max_elements=64) == pytest.approx(dist.min(), rel=1e-12)
    assert min_pairwise_distance(pos) == pytest.approx(dist.min(), rel=1e-12)


@pytest.mark.slow
def test_two_thousand_quads_on_the_cable_plant(tmp_path):
    s = load_scenario("cable-nsmc", {"formation.n": 2000, "initial.quad_positions": None,
                                     "sim.t_final": 2.0})
    r = simulate(s)
    assert r.completed, r.message
    r.save(tmp_path)
    assert r.metrics()["min_quad_distance_m"] > 0
