"""The two interconnection plants: P1 (paper eq. 8) and P2 (cable plant), errata, plants.

Reference values are cited beside each check. Simulations are short except one 120 s P1 run
(about 1 s of wall time once the kernels are compiled).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import quadpayload.sim.simulation as simulation_module
from quadpayload import formation_offsets, load_scenario, simulate
from quadpayload.core import layout
from quadpayload.core.plants.cable import cable_forces, cable_potential_energy
from quadpayload.core.plants.quadrotor import (
    C_PHI,
    C_PSI,
    C_THETA,
    S_PHI,
    S_PSI,
    S_THETA,
    TRIG_WIDTH,
    attitude_trig,
)
from quadpayload.sim.assemble import assemble
from quadpayload.sim.engine import closed_loop_rhs, rhs_function

NX = layout.NX

# Section-4 parameters (errata, parameters)
M, M_L, G = 1.1, 0.5, 9.8
ALPHA = math.pi / 6


def p1_hover_thrust(n, alpha, m=M, m_l=M_L, g=G):
    """errata, paper plant: in hover P1 gives u1 = (m g + m_L g) / (1 + (N - 1) sin alpha) per
    quad."""
    return (m * g + m_l * g) / (1.0 + (n - 1) * math.sin(alpha))


def test_attitude_trig_rows_hold_cos_and_sin_of_every_quads_angles():
    n = 5
    rng = np.random.default_rng(11)
    y = rng.uniform(-1.5, 1.5, size=layout.NX * n)
    trig = np.full((n, TRIG_WIDTH), np.nan)
    attitude_trig(y, n, trig)
    ang = y.reshape(n, layout.NX)[:, layout.PHI: layout.PSI + 1]
    np.testing.assert_allclose(trig[:, [C_PHI, C_THETA, C_PSI]], np.cos(ang), atol=3e-15)
    np.testing.assert_allclose(trig[:, [S_PHI, S_THETA, S_PSI]], np.sin(ang), atol=3e-15)


def test_p1_hover_thrust_reference_value():
    # errata, paper plant and paper claims: 7.84 N for N = 3 ("less than the quad's own weight",
    # 10.78 N)
    assert p1_hover_thrust(3, ALPHA) == pytest.approx(7.84, abs=1e-12)


# --- P1: accelerations under held inputs --------------------------------------------------------

def _p1_at_rest(n, alpha, z=8.0):
    """A P1 assembly with every quad at rest, level, at its formation position at height z."""
    s = load_scenario("paper-smc-known", {"formation.n": n, "formation.alpha": alpha,
                                          "initial.quad_positions": None})
    a = assemble(s)
    y = a.y0.copy()
    for i in range(n):
        y[NX * i + layout.Z] = z
        y[NX * i + layout.PSI] = 0.5     # yaw does not enter z (eq. 1) -- a non-trivial value
    return s, a, y


def _p1_derivative(a, y, u):
    """dy/dt of the P1 plant under held inputs u (N, 4): the engine's own rhs in sampled mode
    (inputs held, errata, control modes), so no controller runs."""
    work = a.make_work()
    work.u_held[:] = u
    dy = np.zeros_like(y)
    closed_loop_rhs(0.0, y, a.loop, work, a.sizes, True, dy)
    return dy


@pytest.mark.parametrize(("n", "alpha"), [(3, ALPHA), (2, 0.4), (5, ALPHA), (7, 1.1)])
def test_p1_hover_thrust_gives_zero_acceleration(n, alpha):
    _, a, y = _p1_at_rest(n, alpha)
    u1 = p1_hover_thrust(n, alpha)
    u = np.zeros((n, 4))
    u[:, 0] = u1
    dy = _p1_derivative(a, y, u)
    acc = dy[: NX * n].reshape(n, NX)
    # eq. 1 + eq. 8 (F_z = sum_{j != i} u1_j sin alpha - m_L g) at rest, level: every
    # acceleration vanishes at the P1 hover thrust (errata, paper plant)
    np.testing.assert_allclose(acc[:, layout.ZD], 0.0, atol=1e-12)
    np.testing.assert_allclose(acc[:, 6:12], 0.0, atol=1e-12)
    np.testing.assert_allclose(acc[:, 0:6], 0.0, atol=0)      # at rest: zero velocities


def test_p1_vertical_coupling_of_eq8():
    # eq. 8: quad i's z-acceleration is [u1_i + sin(alpha) sum_{j != i} u1_j - m_L g]/m - g,
    # so raising only quad 1's thrust by du lifts quad 1 by du/m and its neighbours by
    # du sin(alpha)/m (the neighbours' thrust pushes quad i up -- errata, paper plant; as printed)
    _, a, y = _p1_at_rest(3, ALPHA)
    du = 0.37
    u = np.zeros((3, 4))
    u[:, 0] = p1_hover_thrust(3, ALPHA)
    u[0, 0] += du
    acc = _p1_derivative(a, y, u)[: NX * 3].reshape(3, NX)
    np.testing.assert_allclose(acc[:, layout.ZD], [du / M, du * 0.5 / M, du * 0.5 / M],
                               rtol=1e-12)
    # the quad's own weight m g (10.78 N) is NOT hover on P1: net upward acceleration
    u[:, 0] = M * G
    acc = _p1_derivative(a, y, u)[: NX * 3].reshape(3, NX)
    expected = (M * G * (1 + 2 * 0.5) - M_L * G) / M - G      # eq. 8, all u1 = m g
    np.testing.assert_allclose(acc[:, layout.ZD], expected, rtol=1e-12)
    assert expected > 1.0


def test_p1_zero_input_through_public_rhs():
    # rhs_function (continuous mode, controller none -> u = 0): eq. 8 leaves F_z = -m_L g,
    # so z'' = -g - m_L g / m for every quad, and nothing else moves
    s = load_scenario("paper-smc-known", {"controller.kind": "none"})
    a = assemble(s)
    f = rhs_function(a.loop, a.make_work(), a.sizes)
    dy = f(0.0, a.y0.copy()).reshape(3, NX)
    np.testing.assert_allclose(dy[:, layout.ZD], -G - M_L * G / M, rtol=1e-14)
    np.testing.assert_allclose(np.delete(dy, layout.ZD, axis=1), 0.0, atol=0)


@pytest.mark.slow
def test_p1_smc_known_settles_at_hover_thrust():
    # errata, paper claims: "the 16 N cannot come from eq. 8 as printed (it gives 7.84 N)". The full
    # 120 s section-4 run (errata R8: judge stability over the full 120 s).
    r = simulate(load_scenario("paper-smc-known"))
    assert r.completed, r.message
    assert r.time[-1] == pytest.approx(120.0)
    m = r.metrics()
    for q in m["quads"]:
        # steady u1 = its mean over the last 20 s (errata, metrics); the residual tilt that
        # holds the formation against drag at 1 m/s costs only ~1e-4 relative
        assert q["steady_mean_u"]["u1"] == pytest.approx(7.84, rel=1e-3)
    ds = r.to_dataset()
    late = ds["time"].values >= 100.0
    u1 = ds["u"].values[late, :, 0]
    att = ds["attitude"].values[late]
    tilt = np.cos(att[..., 0]) * np.cos(att[..., 1])
    # vertical force balance of eq. 1 + eq. 8 in steady flight (z'' = z' = 0):
    # cos(phi) cos(theta) u1_i + sin(alpha) sum_{j != i} u1_j = (m + m_L) g
    neighbours = u1.sum(axis=1, keepdims=True) - u1
    np.testing.assert_allclose(tilt * u1 + 0.5 * neighbours, (M + M_L) * G, rtol=1e-6)
    # and it gets there: early on u1 is far from hover (take-off from the ground)
    assert abs(ds["u"].values[0, 0, 0] - 7.84) > 1.0


# --- P2: energy conservation without dissipation -------------------------------------------------

def _conservative_cable_scenario(dt, t_final=2.0):
    """P2 with every dissipation removed (cable damping, payload drag, quad drag, ground) and
    zero inputs: the quads and the payload fall freely together, and only the elastic cables
    act inside the system.

    In free fall the internal dynamics feel no gravity, so a payload released at rest below
    stretched cables would spring back through the rest length within a quarter period
    (~15 ms) and the cables would go slack and taut again: the tension law's kink at d = L
    would cut RK4 to order ~3 there. To keep every cable taut all along, the ring of quads is
    set spinning about the vertical axis through the payload (centripetal force = cable pull),
    with the payload 0.5 m below the quads' plane and a small extra velocity of its own.
    """
    r_ring, dz, z0 = 4.08, 0.5, 20.0
    pos = [(r_ring * math.cos(2 * math.pi * i / 3), r_ring * math.sin(2 * math.pi * i / 3), z0)
           for i in range(3)]
    return load_scenario("cable-smc-known", {
        "controller.kind": "none", "cable.damping": 0.0, "payload.drag": 0.0,
        "ground.enabled": False, "quadrotor.drag_translational": [0.0, 0.0, 0.0],
        "quadrotor.drag_rotational": [0.0, 0.0, 0.0], "initial.quad_positions": pos,
        "initial.payload_position": [0.0, 0.0, z0 - dz],
        "sim.dt": dt, "sim.t_final": t_final, "sim.log_interval": 0.01})


def _spinning(assembly_fn):
    """Wrap ``assemble`` so the initial state gets the spin velocities (the scenario schema has
    no initial velocities). Everything else is the real assembly and the real RK4 kernel."""

    def patched(scn):
        a = assembly_fn(scn)
        y0 = a.y0.copy()
        n = a.n
        pay = y0[NX * n: NX * n + 3]
        for i in range(n):
            b = NX * i
            p = y0[b: b + 3]
            d = np.linalg.norm(pay - p)
            tension = scn.cable.stiffness * (d - scn.cable.length)
            # m w^2 r = T r / d  ->  w^2 = T / (m d)   (horizontal component of the pull)
            w = math.sqrt(tension / (scn.quadrotor.mass * d))
            y0[b + layout.XD: b + layout.XD + 3] = w * np.array([-p[1], p[0], 0.0])
        y0[NX * n + 3: NX * n + 6] = [0.3, -0.2, 0.1]
        return dataclasses.replace(a, y0=y0)

    return patched


def _total_energy(scn, states, sy):
    """Quad KE + m g z, payload KE + m_L g z, plus the cables' elastic energy [J], per sample."""
    n = scn.formation.n
    m, m_l, g = scn.quadrotor.mass, scn.payload.mass, scn.quadrotor.gravity
    q = states[:, : NX * n].reshape(len(states), n, NX)
    pay = states[:, NX * n: NX * n + 6]
    energy = (0.5 * m * (q[..., 6:9] ** 2).sum(-1) + m * g * q[..., 2]).sum(-1)
    energy += 0.5 * m_l * (pay[:, 3:6] ** 2).sum(-1) + m_l * g * pay[:, 2]
    energy += np.array([cable_potential_energy(np.ascontiguousarray(y), sy, n) for y in states])
    return energy


def _energy_run(monkeypatch, dt):
    scn = _conservative_cable_scenario(dt)
    real_assemble = simulation_module.assemble
    monkeypatch.setattr(simulation_module, "assemble", _spinning(real_assemble))
    r = simulate(scn)
    monkeypatch.setattr(simulation_module, "assemble", real_assemble)
    assert r.completed, r.message
    sy = real_assemble(scn).loop.plant.cable
    return scn, r, _total_energy(scn, r.states, sy)


def test_p2_energy_conserved_and_rk4_order(monkeypatch):
    errors = {}
    for dt in (1e-3, 5e-4, 2.5e-4):
        scn, r, energy = _energy_run(monkeypatch, dt)
        ds = r.to_dataset()
        # the premise: all cables taut over the whole run (smooth problem), quads really moving
        assert (ds["tension"].values > 50.0).all()
        assert (ds["slack"].values == 0).all()
        assert np.abs(ds["velocity"].values).max() > 10.0
        # zero inputs, no torques, no drag: the attitude stays exactly level and still
        assert np.array_equal(ds["attitude"].values[..., :2], np.zeros_like(
            ds["attitude"].values[..., :2]))
        assert np.array_equal(ds["angular_rate"].values, np.zeros_like(
            ds["angular_rate"].values))
        # free fall of the centre of mass: z_cm = z_cm(0) + vz_cm(0) t - g t^2 / 2
        n = scn.formation.n
        masses = np.r_[np.full(n, scn.quadrotor.mass), scn.payload.mass]
        zs = np.c_[ds["position"].values[:, :, 2], ds["payload_position"].values[:, 2]]
        vzs = np.c_[ds["velocity"].values[:, :, 2], ds["payload_velocity"].values[:, 2]]
        zcm = zs @ masses / masses.sum()
        vcm0 = vzs[0] @ masses / masses.sum()
        t = ds["time"].values
        np.testing.assert_allclose(zcm, zcm[0] + vcm0 * t - 0.5 * scn.quadrotor.gravity * t**2,
                                   atol=1e-9)
        errors[dt] = np.abs(energy - energy[0]).max()
        # conserved: the max drift is tiny against the ~2 kJ of the system
        assert errors[dt] < 1e-8 * abs(energy[0]), (dt, errors[dt], energy[0])
    # RK4 is 4th order: halving dt shrinks the energy error ~16x (slope log2 in 3.5 .. 4.5)
    slopes = [math.log2(errors[a] / errors[b]) for a, b in ((1e-3, 5e-4), (5e-4, 2.5e-4))]
    for s in slopes:
        assert 3.5 <= s <= 4.5, (errors, slopes)


# --- P2: static tension with the quads pinned ----------------------------------------------------

def _pinned_equilibrium(alpha=ALPHA, n=3, damping=20.0):
    """Quads pinned at the formation positions at z = 8 m; only the payload moves, under the
    plant's own ``cable_forces`` (cables, gravity, drag), with cable damping, until at rest."""
    s = load_scenario("cable-smc-known", {"ground.enabled": False, "formation.n": n,
                                          "formation.alpha": alpha, "cable.damping": damping,
                                          "initial.quad_positions": None})
    a = assemble(s)
    sy = a.loop.plant.cable
    _, offsets = formation_offsets(n, s.cable.length, alpha, s.formation.beta_leader)
    y = np.zeros(a.y0.size)
    for i in range(n):
        y[NX * i: NX * i + 3] = [offsets[i, 0], offsets[i, 1], 8.0]
    off = NX * n
    centroid = offsets.mean(axis=0)
    # start 2 mm / 1 mm off the design point (eq. 4: L cos alpha below), at the rest length
    z_design = 8.0 - s.cable.length * math.cos(alpha)
    p0 = np.array([centroid[0] + 2e-3, centroid[1] - 1e-3, z_design, 0.0, 0.0, 0.0])
    fext, tension, pay_force = np.zeros((n, 3)), np.zeros(n), np.zeros(3)

    def rhs(_t, z):
        y[off: off + 6] = z
        cable_forces(0.0, y, sy, fext, tension, pay_force)
        return np.concatenate([z[3:], pay_force / s.payload.mass])

    sol = solve_ivp(rhs, (0.0, 6.0), p0, method="DOP853", rtol=1e-11, atol=1e-13)
    assert sol.success
    y[off: off + 6] = sol.y[:, -1]
    cable_forces(0.0, y, sy, fext, tension, pay_force)
    return s, y, tension.copy(), fext.copy(), pay_force.copy()


@pytest.mark.parametrize(("n", "alpha"), [(3, ALPHA), (4, 0.5), (6, 0.9)])
def test_p2_static_tension(n, alpha):
    s, y, tension, fext, pay_force = _pinned_equilibrium(alpha, n)
    off = NX * n
    assert np.abs(y[off + 3: off + 6]).max() < 1e-9          # settled
    np.testing.assert_allclose(pay_force, 0.0, atol=1e-9)
    weight = s.payload.mass * s.quadrotor.gravity
    for i in range(n):
        rel = y[off: off + 3] - y[NX * i: NX * i + 3]
        d = np.linalg.norm(rel)
        cos_actual = -rel[2] / d                             # actual cable angle alpha'
        # vertical balance with N equal tensions (symmetry): T = m_L g / (N cos alpha')
        assert tension[i] == pytest.approx(weight / (n * cos_actual), rel=1e-9)
        # errata, cable plant: each cable carries m_L g / N vertically; the cable stretch (~1 mm)
        # tilts it by a hair, so T = m_L g / (N cos alpha^d) to 1e-3 relative
        assert tension[i] == pytest.approx(weight / (n * math.cos(alpha)), rel=1e-3)
        # tension law (errata, cable plant) at rest: T = k_c (d - L)
        assert tension[i] == pytest.approx(s.cable.stiffness * (d - s.cable.length), rel=1e-6)
        # force on quad i is +T e_i, e_i the unit vector from the quad to the payload
        np.testing.assert_allclose(fext[i], tension[i] * rel / d, rtol=1e-12, atol=1e-15)
    # the payload hangs under the centroid, L cos alpha (+ stretch) below the quads (eq. 4)
    _, offsets = formation_offsets(n, s.cable.length, alpha, s.formation.beta_leader)
    np.testing.assert_allclose(y[off: off + 2], offsets.mean(axis=0), atol=1e-9)
    sag = 8.0 - y[off + 2]
    assert sag == pytest.approx(s.cable.length * math.cos(alpha), rel=2e-3)
    assert sag > s.cable.length * math.cos(alpha)


def test_p2_cable_is_tension_only():
    # errata, cable plant: T = max(0, k_c (d - L) + c_c d') for d > L, else 0
    s = load_scenario("cable-smc-known", {"ground.enabled": False})
    a = assemble(s)
    sy = a.loop.plant.cable
    y = np.zeros(a.y0.size)
    y[0:3] = [0.0, 0.0, 10.0]
    y[NX * 1: NX * 1 + 3] = [3.0, 0.0, 10.0]
    y[NX * 2: NX * 2 + 3] = [0.0, 3.0, 10.0]
    off = NX * 3
    y[off: off + 3] = [0.0, 0.0, 10.0 - 4.01]        # 1 cm beyond L from quad 1 only
    y[off + 5] = +2.0                                # payload rising at 2 m/s
    fext, tension, pay = np.zeros((3, 3)), np.zeros(3), np.zeros(3)
    cable_forces(0.0, y, sy, fext, tension, pay)
    # quad 1: k_c 0.01 + c_c d' = 20 - 40 < 0 -> clipped to 0 (a cable cannot push)
    assert tension[0] == 0.0
    # quads 2, 3: distance sqrt(9 + 4.01^2) = 5.008 > L, taut
    # d' = e . (v_p - v_q) with e = (-3, 0, -4.01)/d and v_p = (0, 0, 2): d' = -2 * 4.01/d
    d = math.hypot(3.0, 4.01)
    ddot = -2.0 * 4.01 / d
    for i in (1, 2):
        assert tension[i] == pytest.approx(s.cable.stiffness * (d - 4.0)
                                           + s.cable.damping * ddot, rel=1e-12)
    y[off + 5] = 0.0
    y[off: off + 3] = [1.0, 1.0, 9.0]                # inside every sphere of radius L: slack
    cable_forces(0.0, y, sy, fext, tension, pay)
    np.testing.assert_array_equal(tension, 0.0)
    np.testing.assert_array_equal(fext, 0.0)
    np.testing.assert_allclose(pay, [0.0, 0.0, -s.payload.mass * s.quadrotor.gravity],
                               atol=1e-15)
    assert cable_potential_energy(y, sy, 3) == 0.0


def test_p2_cables_slack_on_the_ground_then_taut():
    # errata, cable plant: the payload starts resting on the ground under the quads' centroid, so at
    # the start every cable is slack (tension 0); take-off then pulls them taut
    r = simulate(load_scenario("cable-smc-known", {"sim.t_final": 3.0}))
    assert r.completed, r.message
    ds = r.to_dataset()
    tension = r.logged("tension")          # full precision (the dataset keeps it in float32)
    np.testing.assert_array_equal(ds["tension"].values, tension.astype(np.float32))
    np.testing.assert_array_equal(tension[0], 0.0)
    np.testing.assert_array_equal(ds["slack"].values[0], 1)
    # the slack flag is exactly "no tension", at every sample
    np.testing.assert_array_equal(ds["slack"].values, (tension <= 0.0).astype(np.int8))
    assert (tension >= 0.0).all()
    assert (tension > 0.0).any()
    # the logged tension is the tension law applied to the logged states
    n = 3
    q = ds["position"].values
    v = ds["velocity"].values
    p = ds["payload_position"].values
    pv = ds["payload_velocity"].values
    rel = p[:, None, :] - q
    d = np.linalg.norm(rel, axis=-1)
    ddot = (rel * (pv[:, None, :] - v)).sum(-1) / d
    s = r.scenario
    law = np.where(d > s.cable.length,
                   np.maximum(0.0, s.cable.stiffness * (d - s.cable.length)
                              + s.cable.damping * ddot), 0.0)
    np.testing.assert_allclose(tension, law, rtol=1e-9, atol=1e-9)
    assert tension.shape == (ds.sizes["time"], n)
