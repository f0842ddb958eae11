"""Metrics (errata, metrics) on hand-made arrays with values computed by hand: a first-order step
response (steady error, RMS), a sine of known total variation, two sines of known power, a
triangle of known sides, and the whole metrics.json mapping of a two-quad run built from them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadpayload import load_scenario, simulate
from quadpayload.sim.metrics import (
    compute_metrics,
    headline,
    high_frequency_share,
    min_distance_to,
    min_pairwise_distance,
    quad_metrics,
    rms,
    sample_window,
    total_variation_rate,
)

# the run of the hand-made tests: 40 s sampled at 80 Hz (t_k = k / 80, k = 0 .. 3200), so that
# t = 20 s (the default transient, and 40 s minus the default 20 s steady window) is sample 1600
RATE, K = 80, 3200
TIME = np.arange(K + 1) / RATE
W0 = 1600                       # first sample of both windows
NW = K - W0 + 1                 # samples in them (1601)

# first-order response: the error decays from a + b to the offset a with time constant TAU,
# e_k = a + b r^k with r = exp(-dt / TAU)
A_OFF, B_STEP, TAU = 0.2, 0.8, 2.0
R = math.exp(-1.0 / RATE / TAU)


def _geometric_mean(q: float, first: int, last: int) -> float:
    """Mean of q^k for k = first .. last: q^first (1 - q^n) / (n (1 - q)), n = last - first + 1."""
    n = last - first + 1
    return q**first * (1.0 - q**n) / (n * (1.0 - q))


def _first_order_error() -> np.ndarray:
    return A_OFF + B_STEP * R ** np.arange(K + 1)


def test_first_order_step_response_steady_error_and_rms():
    e = _first_order_error()
    steady, short = sample_window(TIME, TIME[-1] - 20.0)
    assert not short and steady.sum() == NW and np.argmax(steady) == W0
    # steady error: a + b mean(r^k) over the window
    want_steady = A_OFF + B_STEP * _geometric_mean(R, W0, K)
    assert float(e[steady].mean()) == pytest.approx(want_steady, rel=1e-12)
    # RMS: mean of (a + b r^k)^2 = a^2 + 2 a b mean(r^k) + b^2 mean(r^2k), whole run and window
    for first in (0, W0):
        mean_sq = (A_OFF**2 + 2 * A_OFF * B_STEP * _geometric_mean(R, first, K)
                   + B_STEP**2 * _geometric_mean(R * R, first, K))
        assert rms(e[first:]) == pytest.approx(math.sqrt(mean_sq), rel=1e-12)
    # the continuous limit, by hand: the decay is e^-10 of its start at 20 s, so the steady
    # error is the offset to 1e-5 and the whole-run RMS is sqrt(a^2 + 2ab TAU/T + b^2 TAU/2T)
    assert want_steady == pytest.approx(A_OFF, abs=1e-5)
    assert rms(e) == pytest.approx(math.sqrt(A_OFF**2 + 2 * A_OFF * B_STEP * TAU / 40
                                             + B_STEP**2 * TAU / 80), rel=1e-2)


def test_rms_of_a_sine_is_amplitude_over_root_two():
    t = np.arange(1000) / 1000.0                 # one whole period of 1 Hz
    assert rms(3.0 * np.sin(2 * np.pi * t)) == pytest.approx(3.0 / math.sqrt(2), rel=1e-12)


def test_total_variation_of_a_sine_is_four_a_f_t():
    # A sin(2 pi f t) over T s runs 4 A per period: TV = 4 A f T, so 4 A f per second; the
    # samples (8 per period) include every extremum, so the sampled TV is the exact one
    amp, f = 1.5, 2.0
    tv = total_variation_rate(amp * np.sin(2 * np.pi * f * TIME), TIME)
    assert tv == pytest.approx(4 * amp * f, rel=1e-12)


def test_total_variation_of_a_ramp_and_a_square_wave():
    t = np.linspace(0.0, 2.0, 201)
    assert total_variation_rate(3.0 * t, t) == pytest.approx(3.0, rel=1e-12)
    k = np.arange(200)
    square = np.where((k // 10) % 2 == 0, 1.0, -1.0)        # 19 jumps of 2 in 1.99 s
    assert total_variation_rate(square, k * 0.01) == pytest.approx(19 * 2.0 / 1.99, rel=1e-12)
    assert total_variation_rate(np.ones(1), np.zeros(1)) == 0.0   # no time span


def test_high_frequency_share_of_two_sines_is_their_power_ratio():
    dt = 1e-3
    t = np.arange(0.0, 10.0, dt)                 # whole periods: each sine is one FFT bin
    slow, fast = np.sin(2 * np.pi * 1.0 * t), np.sin(2 * np.pi * 50.0 * t)
    assert high_frequency_share(slow, dt, 5.0) < 1e-20
    assert high_frequency_share(fast, dt, 5.0) == pytest.approx(1.0, abs=1e-12)
    # power goes with amplitude squared: 2^2 / (1^2 + 2^2) above the cutoff
    assert high_frequency_share(slow + 2 * fast, dt, 5.0) == pytest.approx(0.8, abs=1e-12)
    assert high_frequency_share(np.full(100, 7.0), dt, 5.0) == 0.0    # no variance


# a triangle with sides 3, 4, 5 m (a right angle at the first corner)
TRIANGLE = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 4.0, 0.0]])


def test_min_pairwise_distance_of_a_triangle():
    assert min_pairwise_distance(TRIANGLE[None]) == pytest.approx(3.0, rel=1e-15)
    # over time: twice as large, then moved, then shrunk to a 1.5 m shortest side
    samples = np.stack([2 * TRIANGLE, TRIANGLE + 10.0, 0.5 * TRIANGLE])
    assert min_pairwise_distance(samples) == pytest.approx(1.5, rel=1e-15)
    # streamed in blocks of one sample (3 pairs): the same
    assert min_pairwise_distance(samples, max_elements=3) == pytest.approx(1.5, rel=1e-15)
    assert min_pairwise_distance(TRIANGLE[None, :1]) == math.inf     # one point: no pair


def test_min_pairwise_distance_of_many_points_uses_the_tree():
    # 100 points 1 m apart on a line, one pair 0.25 m apart: above 64 points, a k-d tree
    points = np.zeros((2, 100, 3))
    points[:, :, 0] = np.arange(100.0)
    points[1, 37, 0] = 36.25
    assert min_pairwise_distance(points) == pytest.approx(0.25, rel=1e-12)


def test_min_distance_to_a_moving_point():
    # a point 1.5 m under the right-angle corner, then 2 m under the 3 m corner
    below = np.array([[0.0, 0.0, -1.5], [3.0, 0.0, -2.0]])
    assert min_distance_to(np.stack([TRIANGLE, TRIANGLE]), below) == pytest.approx(1.5)
    assert min_distance_to(TRIANGLE[None] + 1.0, below[1:] + 1.0) == pytest.approx(2.0)


def test_sample_window_of_a_short_run_takes_every_sample():
    t = np.arange(31) / 10.0                    # 3 s
    mask, short = sample_window(t, 20.0)
    assert short and mask.all()
    mask, short = sample_window(t, 2.9)         # 2.9 and 3.0: two samples suffice
    assert not short and mask.sum() == 2


# the two-quad run of the hand-made tests
AMP, FREQ, HOVER = 1.5, 2.0, 10.0


def _two_quad_run(with_payload: bool = True) -> dict:
    n_t = TIME.size
    error = np.zeros((n_t, 2, 3))
    error[:, 0, 0] = _first_order_error()            # quad 1, x: the step response
    error[:, 0, 2] = -0.3                            # quad 1, z: a constant offset
    error[:, 1, 1] = 0.05                            # quad 2, y
    u = np.zeros((n_t, 2, 4))
    u[:, 0, 0] = HOVER + AMP * np.sin(2 * np.pi * FREQ * TIME)   # quad 1, u1: chattering
    u[:, 0, 1] = -2.0                                # quad 1, u2: constant, negative
    u[:, 1, 0] = HOVER
    u[:, 1, 3] = np.where(TIME < 1.0, 4.0, 1.0)     # quad 2, u4: a step down at 1 s
    position = np.zeros((n_t, 2, 3))
    position[:, 1, 0] = 3.0                          # quads 3 m apart
    kwargs = {}
    if with_payload:
        kwargs["payload_position"] = np.tile([1.5, 0.0, -2.0], (n_t, 1))   # 2.5 m from each
        kwargs["tension"] = np.stack([4.0 + 2.0 * TIME / TIME[-1], np.full(n_t, 3.0)], axis=1)
    return compute_metrics(TIME, position, error, u, status="completed", message="done",
                           **kwargs)


def test_metrics_of_a_hand_made_run():
    m = _two_quad_run()
    assert (m["status"], m["message"], m["t_end_s"], m["short_run"]) == ("completed", "done",
                                                                       40.0, False)
    assert m["windows_s"] == {"steady": 20.0, "transient": 20.0, "hf_cutoff_hz": 5.0}
    assert m["windows_used_s"] == {"steady": [20.0, 40.0], "after_transient": [20.0, 40.0]}
    q1, q2 = m["quads"]
    assert (q1["quad"], q2["quad"]) == (1, 2)
    assert q1["steady_error_m"]["x"] == pytest.approx(
        A_OFF + B_STEP * _geometric_mean(R, W0, K), rel=1e-12)
    assert q1["steady_error_m"]["z"] == pytest.approx(-0.3, rel=1e-12)
    assert q1["rms_error_m"]["z"] == pytest.approx(0.3, rel=1e-12)
    assert q1["rms_error_after_transient_m"]["z"] == pytest.approx(0.3, rel=1e-12)
    assert q2["rms_error_m"] == pytest.approx({"x": 0.0, "y": 0.05, "z": 0.0}, rel=1e-12)
    # u1 = 10 + 1.5 sin(4 pi t): peak 11.5, mean over the window 10 (whole periods and one
    # zero), total variation 4 A f = 12 per second
    assert q1["peak_abs_u"]["u1"] == pytest.approx(HOVER + AMP, rel=1e-12)
    assert q1["steady_mean_abs_u"]["u1"] == pytest.approx(HOVER, rel=1e-12)
    assert q1["steady_mean_u"]["u1"] == pytest.approx(HOVER, rel=1e-12)
    # RMS sqrt(10^2 + 1.5^2 / 2), to the one extra sample at a zero of the sine
    assert q1["steady_rms_u"]["u1"] == pytest.approx(math.sqrt(HOVER**2 + AMP**2 / 2),
                                                     rel=1e-5)
    assert q1["chattering_tv_per_s"]["u1"] == pytest.approx(4 * AMP * FREQ, rel=1e-12)
    assert q1["chattering_hf_share"]["u1"] < 1e-3      # 2 Hz, under the 5 Hz cutoff
    # u2 = -2: |u| is 2, its signed mean -2, no variation
    assert (q1["peak_abs_u"]["u2"], q1["steady_mean_abs_u"]["u2"]) == (2.0, 2.0)
    assert (q1["steady_mean_u"]["u2"], q1["steady_rms_u"]["u2"]) == (-2.0, 2.0)
    assert q1["steady_std_u"]["u2"] == 0.0
    assert q1["steady_std_u"]["u1"] == pytest.approx(AMP / math.sqrt(2), rel=1e-3)
    assert (q1["chattering_tv_per_s"]["u2"], q1["chattering_hf_share"]["u2"]) == (0.0, 0.0)
    # u4 of quad 2 steps 4 -> 1 at 1 s: the peak sees it, the windows after 20 s do not
    assert (q2["peak_abs_u"]["u4"], q2["steady_mean_abs_u"]["u4"]) == (4.0, 1.0)
    assert q2["chattering_tv_per_s"]["u4"] == 0.0
    assert m["min_quad_distance_m"] == pytest.approx(3.0, rel=1e-15)
    assert m["min_quad_payload_distance_m"] == pytest.approx(2.5, rel=1e-15)  # 1.5, 2: 3-4-5
    assert m["max_tension_n"] == 6.0


def test_a_run_without_payload_has_no_payload_metrics():
    m = _two_quad_run(with_payload=False)
    assert m["min_quad_payload_distance_m"] is None and m["max_tension_n"] is None
    assert m["min_quad_distance_m"] == pytest.approx(3.0)


def test_headline_takes_the_worst_quad():
    h = headline(_two_quad_run())
    assert h["status"] == "completed"
    assert h["steady_ez_m"] == pytest.approx(0.3, rel=1e-12)        # |-0.3| of quad 1
    assert h["rms_ey_m"] == pytest.approx(0.05, rel=1e-12)          # quad 2
    assert (h["peak_u1"], h["peak_u4"], h["steady_mean_abs_u4"]) == (pytest.approx(11.5), 4.0, 1.0)
    assert (h["steady_mean_u2"], h["steady_mean_abs_u2"]) == (-2.0, 2.0)   # quad 1: u2 = -2
    assert h["tv_u1_per_s"] == pytest.approx(12.0, rel=1e-12)
    assert (h["min_quad_distance_m"], h["min_quad_payload_distance_m"]) == \
        (pytest.approx(3.0), pytest.approx(2.5))
    assert headline({"status": "diverged", "quads": []}) == {"status": "diverged"}


def test_quad_metrics_are_those_of_the_run_mapping():
    m = _two_quad_run()
    steady, _ = sample_window(TIME, 20.0)
    err, u = np.zeros((TIME.size, 3)), np.zeros((TIME.size, 4))
    err[:, 1], u[:, 0], u[:, 3] = 0.05, HOVER, np.where(TIME < 1.0, 4.0, 1.0)
    distances = ("quad", "min_quad_distance_m", "min_quad_distance_after_transient_m")
    assert quad_metrics(TIME, err, u, steady, steady, 1 / RATE, 5.0) == \
        {k: v for k, v in m["quads"][1].items() if k not in distances}


def test_quad_distances_over_the_whole_run_and_after_the_transient():
    # three quads on the 3-4-5 triangle; before 20 s (the transient) quad 3 passes 0.5 m from
    # quad 1 (at t = 10 s), after it the triangle holds: team minimum 0.5 m over the run and
    # 3 m after the transient; nearest neighbours after it: quad 1 -> 3, quad 2 -> 3,
    # quad 3 -> 4 (to quad 1)
    position = np.tile(TRIANGLE, (TIME.size, 1, 1))
    position[TIME == 10.0, 2] = [0.0, 0.5, 0.0]
    zeros = np.zeros_like(position)
    m = compute_metrics(TIME, position, zeros, np.zeros((TIME.size, 3, 4)))
    assert m["min_quad_distance_m"] == pytest.approx(0.5, rel=1e-15)
    assert m["min_quad_distance_after_transient_m"] == pytest.approx(3.0, rel=1e-15)
    assert [q["min_quad_distance_m"] for q in m["quads"]] == pytest.approx([0.5, 3.0, 0.5])
    assert [q["min_quad_distance_after_transient_m"] for q in m["quads"]] == \
        pytest.approx([3.0, 3.0, 4.0])


def test_payload_errors_of_a_hand_made_run():
    # the payload lags its reference by the first-order step response in x, sits 0.1 m too low
    # (z) and has no y error: steady x error a + b mean(r^k) over the window, RMS as in
    # test_first_order_step_response_steady_error_and_rms; z: 0.1 both ways
    n_t = TIME.size
    actual = np.zeros((n_t, 3))
    desired = np.zeros((n_t, 3))
    desired[:, 0] = _first_order_error()
    desired[:, 2] = 0.1
    zeros = np.zeros((n_t, 2, 3))
    zeros[:, 1, 0] = 3.0
    m = compute_metrics(TIME, zeros, np.zeros((n_t, 2, 3)), np.zeros((n_t, 2, 4)),
                        payload_position=actual, payload_position_d=desired)
    mean_sq = (A_OFF**2 + 2 * A_OFF * B_STEP * _geometric_mean(R, 0, K)
               + B_STEP**2 * _geometric_mean(R * R, 0, K))
    assert m["payload"]["steady_error_m"] == pytest.approx(
        {"x": A_OFF + B_STEP * _geometric_mean(R, W0, K), "y": 0.0, "z": 0.1}, rel=1e-12)
    assert m["payload"]["rms_error_m"] == pytest.approx(
        {"x": math.sqrt(mean_sq), "y": 0.0, "z": 0.1}, rel=1e-12)
    assert headline(m)["payload_steady_ez_m"] == pytest.approx(0.1, rel=1e-12)
    assert "payload" not in _two_quad_run(with_payload=False)


def test_metrics_of_a_lone_sample_have_no_quads():
    one = np.zeros((1, 3, 3))
    m = compute_metrics(np.zeros(1), one, one, np.zeros((1, 3, 4)), status="diverged",
                        message="diverged: at t = 0")
    assert m == {"status": "diverged", "message": "diverged: at t = 0", "quads": []}
    r = simulate(load_scenario("paper-smc-unknown", {"sim.t_final": 0.01,
                                                     "sim.log_interval": 0.01}))
    r.time, r.states, r.diag = r.time[:1], r.states[:1], r.diag[:1]
    assert r.metrics()["quads"] == []


def test_a_short_run_says_so_and_a_long_one_does_not():
    short = simulate(load_scenario("paper-smc-unknown", {"sim.t_final": 3.0})).metrics()
    assert short["short_run"] is True
    assert short["windows_used_s"]["steady"] == [0.0, 3.0]
    long = simulate(load_scenario("paper-smc-unknown", {"sim.t_final": 45.0,
                                                        "sim.log_interval": 0.1})).metrics()
    assert long["short_run"] is False
    assert long["windows_used_s"]["steady"] == pytest.approx([25.0, 45.0])
    assert long["windows_used_s"]["after_transient"] == pytest.approx([20.0, 45.0])
