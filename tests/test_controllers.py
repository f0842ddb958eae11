"""The paper's three controllers (section 3) as docs/errata.md resolves them."""

from __future__ import annotations

import numpy as np
import pytest

from quadpayload import load_scenario
from quadpayload.core import layout as L
from quadpayload.core.controllers.network import (
    N_IN,
    N_OUT,
    hidden_preactivation,
    outputs_and_rates,
)
from quadpayload.core.controllers.surface_gains import (
    coupled_surface_gains,
    surface_coefficients,
)
from quadpayload.sim.assemble import assemble


def worst(metrics, key, axis):
    return max(abs(q[key][axis]) for q in metrics["quads"])


# --- surfaces and gains -------------------------------------------------------------------------

def test_surface_gains_from_lambda_match_spec_values():
    # errata R8: lambda = 0.7, k = g cos 0.5 -> a31 = 0.17092, a32 = 0.039882, a33 = 1, a34 = 2.1;
    # a21, a22 flip sign with s_y = -1
    g = surface_coefficients(load_scenario("paper-smc-known"))
    assert g["a31"] == pytest.approx(0.17092, abs=5e-6)
    assert g["a32"] == pytest.approx(0.039882, abs=5e-7)
    assert (g["a33"], g["a34"]) == (1.0, pytest.approx(2.1))
    assert g["a21"] == pytest.approx(-0.17092, abs=5e-6)
    assert g["a22"] == pytest.approx(-0.039882, abs=5e-7)
    flipped = surface_coefficients(load_scenario("paper-smc-known", {"plant.y_sign": "paper"}))
    assert flipped["a21"] == pytest.approx(0.17092, abs=5e-6)
    # section 4 values for the decoupled surfaces
    assert (g["a11"], g["a12"], g["a41"], g["a42"]) == (2.0, 2.0, 2.0, 2.0)


def test_coupled_gains_place_a_triple_pole():
    # a3 E''' + a4 E'' + k a1 E' + k a2 E = 0 must have the triple root -lambda (errata R8)
    for lam, k in [(0.7, 8.6), (0.3, -4.0), (1.5, 2.0)]:
        a1, a2, a3, a4 = coupled_surface_gains(lam, k)
        roots = np.roots([a3, a4, k * a1, k * a2])
        np.testing.assert_allclose(roots, -lam, atol=1e-4)


def test_surface_overrides_win():
    g = surface_coefficients(load_scenario("paper-smc-known", {"controller.surfaces.a32": 0.05}))
    assert g["a32"] == 0.05


# --- SMC with known dynamics (eq. 15, Theorem 3.1) ------------------------------------------------

@pytest.mark.parametrize("sid", ["paper-smc-known", "cable-smc-known"])
def test_known_smc_surfaces_decay_exponentially(sid, run):
    # Theorem 3.1 made observable: eq. 15 gives s_k' = -eta_k s_k exactly, so s(t) = s(0) e^(-eta t)
    # for every surface of every quad (on P1 only if the algebraic loop of R6 is solved exactly)
    r = run(sid, **{"sim.t_final": 2.0})
    ds = r.to_dataset()
    t = ds["time"].values
    s = ds["s"].values
    eta = 5.0
    expected = s[0][None, :, :] * np.exp(-eta * t)[:, None, None]
    np.testing.assert_allclose(s, expected, atol=1e-7 * np.abs(s[0]).max())


def test_known_smc_lyapunov_non_increasing(run):
    # eq. 16-18: V = sum s^2 / 2 with V' = -sum eta s^2 <= 0
    ds = run("paper-smc-known", **{"sim.t_final": 10.0}).to_dataset()
    v = ds["lyapunov"].values
    assert (np.diff(v, axis=0) <= 1e-12 * v.max()).all()
    assert v[-1].max() < 1e-12 * v[0].max()


def test_known_smc_uses_the_true_dynamics_on_both_plants(run):
    for sid in ("paper-smc-known", "cable-smc-known"):
        ds = run(sid, **{"sim.t_final": 3.0}).to_dataset()
        np.testing.assert_allclose(ds["lumped_model"].values, ds["lumped_true"].values,
                                   atol=1e-9)


def test_u4_at_t0_matches_the_paper_magnitudes(run):
    # errata R9: u4(0) = (Iz/a41)(eta4 s4(0) + eps4 sat(s4(0)/kappa)) with s4(0) = a42 * 0.5 = 1:
    # 55.5 N m for eta4 = 50 (SMC known) and 111 N m for eta4 = eps4 = 50 (SMC unknown)
    known = run("paper-smc-known", **{"controller.eta": 50, "sim.t_final": 0.01}).to_dataset()
    assert known["u"].values[0, :, 3] == pytest.approx([55.5] * 3, abs=1e-9)
    unknown = run("paper-smc-unknown", **{"controller.gains": "paper-magnitudes",
                                          "sim.t_final": 0.01}).to_dataset()
    assert unknown["u"].values[0, :, 3] == pytest.approx([111.0] * 3, abs=1e-9)


# --- NSMC (eqs. 23-27, R12-R14) ---------------------------------------------------------------

@pytest.mark.parametrize("h", [20, 3, 7, 22])  # the default, and vector tails of 3, 3, 2
def test_adaptation_rate_is_the_r14_formula(h):
    # hand-made inputs: d theta_k/dt = gamma (-a_k s_c(k) sigma - k_n theta_k)
    g = surface_coefficients(load_scenario("paper-nsmc"))
    coeff = [g["a11"], g["a21"], g["a23"], g["a31"], g["a33"], g["a41"]]
    surface = [0, 1, 1, 2, 2, 3]   # outputs train on the surface that contains them (R12)
    rng = np.random.default_rng(7)
    theta = rng.normal(size=N_OUT * h)
    sigma = np.tanh(rng.normal(size=h))
    s = np.array([0.4, -1.3, 2.2, -0.7])
    out = np.zeros(N_OUT * h)
    f_hat = np.zeros(N_OUT)
    outputs_and_rates(theta, 0, sigma, s, (2.5, 0.3, -1.0, *coeff), f_hat, out, 0)
    # eq. 24: f_hat_k = theta_k^T sigma
    np.testing.assert_allclose(f_hat, theta.reshape(N_OUT, h) @ sigma, rtol=1e-13)
    expected = np.concatenate([
        2.5 * (-coeff[k] * s[surface[k]] * sigma - 0.3 * theta[k * h:(k + 1) * h])
        for k in range(N_OUT)])
    np.testing.assert_allclose(out, expected, rtol=1e-13)
    # the printed sign (R14) is the same law with +
    out_p = np.zeros_like(out)
    outputs_and_rates(theta, 0, sigma, s, (2.5, 0.3, 1.0, *coeff), f_hat, out_p, 0)
    np.testing.assert_allclose(out_p + 0.3 * 2.5 * theta, -(out + 0.3 * 2.5 * theta),
                               rtol=1e-12)
    # the controller builds the tuple from the scenario: gamma, k_n and the R14 sign
    p = assemble(load_scenario("paper-nsmc", {"controller.gamma": 2.5, "controller.k_n": 0.3,
                                              "controller.adaptation_sign": "paper"})).loop
    assert (p.controller.gamma, p.controller.k_n, p.controller.adapt_sign) == (2.5, 0.3, 1.0)


@pytest.mark.parametrize("h", [20, 1, 6, 23])
def test_hidden_layer_is_h_transpose_varpi(h):
    # eq. 23 before the activation, against numpy, for the default h and vector tails
    rng = np.random.default_rng(h)
    H = rng.uniform(-1.0, 1.0, size=(N_IN, h))
    varpi = rng.normal(size=N_IN)
    out = np.full(h, np.nan)
    hidden_preactivation(H, varpi, out)
    np.testing.assert_allclose(out, H.T @ varpi, rtol=1e-13, atol=1e-14)


def test_nsmc_weights_respect_identifiability(run):
    # errata R12: f4, f5 share regressor and surface, so theta_4 = (a31/a33) theta_5 (and f2, f3)
    r = run("paper-nsmc", **{"sim.t_final": 3.0})
    g = surface_coefficients(r.scenario)
    th = r.theta_final.reshape(3, N_OUT, -1)
    assert np.abs(th).max() > 1e-3
    np.testing.assert_allclose(th[:, 3], g["a31"] / g["a33"] * th[:, 4], atol=1e-12)
    np.testing.assert_allclose(th[:, 1], g["a21"] / g["a23"] * th[:, 2], atol=1e-12)


@pytest.fixture(scope="module")
def paper_runs(run):
    return {sid: run(sid) for sid in ("paper-smc-known", "paper-smc-unknown", "paper-nsmc")}


@pytest.mark.slow
def test_nsmc_removes_the_z_offset_of_the_smc_unknown(paper_runs):
    # errata, paper claims: z error -> about zero for the NSMC; the SMC-unknown keeps a z offset
    m_nsmc = paper_runs["paper-nsmc"].metrics()
    m_unknown = paper_runs["paper-smc-unknown"].metrics()
    z_nsmc = worst(m_nsmc, "steady_error_m", "z")
    z_unknown = worst(m_unknown, "steady_error_m", "z")
    assert z_unknown > 0.05
    assert z_nsmc <= 0.1 * z_unknown


@pytest.mark.slow
def test_structural_x_offset_is_common_to_all_controllers(paper_runs):
    # errata, structural offset: e_x,ss = (a34/a32) theta_ss, about 0.9 m for every controller on P1
    for r in paper_runs.values():
        ex = worst(r.metrics(), "steady_error_m", "x")
        assert 0.8 < ex < 1.0


@pytest.mark.slow
def test_nsmc_network_tracks_the_lumped_dynamics(paper_runs):
    ds = paper_runs["paper-nsmc"].to_dataset().sel(time=slice(60.0, None))
    err = np.abs(ds["lumped_model"] - ds["lumped_true"]).max().item()
    scale = np.abs(ds["lumped_true"]).max().item()
    assert err < 0.05 * scale


@pytest.mark.slow
@pytest.mark.parametrize("sid", ["paper-smc-known", "paper-smc-unknown", "paper-nsmc",
                                 "cable-smc-known", "cable-smc-unknown", "cable-nsmc",
                                 "rigid-geometric", "rigid-nsmc-tilt"])
def test_shipped_scenarios_run_120_s_without_divergence(sid, paper_runs, run):
    r = paper_runs.get(sid) or run(sid)
    assert r.completed, r.message
    assert r.time[-1] == pytest.approx(120.0)


# --- printed forms, each failing visibly ------------------------------------------------------

@pytest.mark.parametrize("over, before", [
    ({"controller.adaptation_sign": "paper"}, 3.0),       # R14: within about a second
    ({"controller.pairing": "paper"}, 20.0),              # R7: zero dynamics not Hurwitz
    ({"controller.control_law": "paper"}, 120.0),         # R13: input gains dropped
])
def test_printed_forms_report_their_divergence(over, before, run):
    r = run("paper-nsmc", **over)
    assert not r.completed
    assert r.status.time < before
    assert "quad" in r.message and "t = " in r.message
    assert np.isfinite(r.states).all()


def test_printed_pairing_fails_for_every_controller(run):
    for sid in ("paper-smc-known", "paper-smc-unknown"):
        r = run(sid, **{"controller.pairing": "paper", "sim.t_final": 20.0})
        assert not r.completed, sid


# --- continuous vs sampled, chattering ----------------------------------------------------------

def test_nsmc_continuous_and_sampled_1khz_agree(run):
    cont = run("paper-nsmc", **{"sim.t_final": 10.0})
    samp = run("paper-nsmc", **{"sim.t_final": 10.0, "sim.control": "sampled",
                                "sim.control_rate": 1000.0})
    diff = np.abs(cont.states - samp.states)[:, : L.NX * 3].max()
    assert diff < 0.02
    assert not np.array_equal(cont.states, samp.states)


def test_sign_chatters_more_than_sat_at_100_hz(run):
    # errata, control modes and paper claims: with a 100 Hz zero-order hold, sign() chatters at
    # any gain; sat is smooth here
    common = {"sim.t_final": 40.0, "sim.control": "sampled", "sim.control_rate": 100.0}
    tv = {}
    for sw in ("sign", "sat"):
        m = run("paper-smc-unknown", **common, **{"controller.switching": sw}).metrics()
        tv[sw] = max(q["chattering_tv_per_s"][u] for q in m["quads"] for u in ("u1", "u2", "u3"))
    assert tv["sign"] > 5.0 * tv["sat"]


def test_paper_magnitudes_sat_chatters_at_100_hz_and_nsmc_does_not(run):
    # errata, paper claims: T_s (eta + eps/kappa) = 0.01 * 150 = 1.5 -> the sat boundary layer
    # chatters
    common = {"sim.t_final": 40.0, "sim.control": "sampled", "sim.control_rate": 100.0,
              "controller.gains": "paper-magnitudes"}
    m_unknown = run("paper-smc-unknown", **common).metrics()
    m_nsmc = run("paper-nsmc", **common).metrics()
    tv_u = max(q["chattering_tv_per_s"]["u1"] for q in m_unknown["quads"])
    tv_n = max(q["chattering_tv_per_s"]["u1"] for q in m_nsmc["quads"])
    assert tv_u > 10.0 * tv_n


_COMPILED_PER_PLANT = """
from quadpayload import load_scenario, simulate
from quadpayload.core.controllers import nsmc, pid

for plant in ("cable", "paper"):
    for sid in ("cable-pid", "cable-nsmc"):
        simulate(load_scenario(sid, {"plant.model": plant, "sim.t_final": 0.01}))
print(sorted({tuple(map(str, sig[7:9])) for sig in pid._control.signatures}),
      len(pid._diagnostics.signatures), len(nsmc._control.signatures))
"""


@pytest.mark.slow
def test_kernels_that_read_no_plant_compile_once_for_every_plant(tmp_path):
    """PID reads no plant (Controller.reads_plant): its kernels get empty tuples for the plant's
    bundles, so paper and cable share them; the NSMC reads the plant (a load cell's estimate)
    and compiles once per plant. A fresh cache, so that every kernel compiles in the
    process."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", _COMPILED_PER_PLANT], env=env, check=True,
                         capture_output=True, text=True).stdout
    assert out.split() == ["[('Tuple()',", "'Tuple()')]", "1", "2"]
