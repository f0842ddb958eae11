"""Formation geometry (paper eqs. 3-7, errata, formation, R0a, R0b) and the leader trajectories.

Reference values are cited in a comment beside each check. No simulation runs here; the only
compiled code called is the trajectories' kernels (``leader_state``, core/trajectories) and the
vectorised formation (``desired_states``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadpayload import formation_offsets, formation_positions, load_scenario
from quadpayload.core import layout
from quadpayload.core.builtin import TRAJECTORIES
from quadpayload.core.formation import desired_states
from quadpayload.core.trajectories.base import leader_state, trajectory_of, trajectory_params

SQRT3 = math.sqrt(3.0)

# Section-4 geometry (errata, parameters): N = 3, L = 4 m, alpha^d = pi/6, beta_L^d = pi/2.
PAPER = {"n": 3, "cable_length": 4.0, "alpha": math.pi / 6, "beta_leader": math.pi / 2}


# --- section 4, exactly ----------------------------------------------------------------------

def test_section4_trajectories_exactly():
    # errata, formation ("Check"): leader (t, t) gives payload (t, t - 2), X_d = t + (0, -sqrt3,
    # sqrt3), Y_d = t + (0, -3, -3) -- the values printed in the paper's section 4.
    t = np.linspace(0.0, 120.0, 121)
    leader = np.stack([t, t], axis=-1)
    payload, quads = formation_positions(leader, **PAPER)
    assert payload.shape == (t.size, 2)
    assert quads.shape == (t.size, 3, 2)
    np.testing.assert_allclose(payload[:, 0], t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(payload[:, 1], t - 2.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(quads[:, :, 0], t[:, None] + np.array([0.0, -SQRT3, SQRT3]),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(quads[:, :, 1], t[:, None] + np.array([0.0, -3.0, -3.0]),
                               rtol=0, atol=1e-12)


def test_section4_offsets():
    # same check through the offsets: payload at -L sin(alpha) (cos, sin)(beta_L) = (0, -2)
    # (eq. 6 with the R0b minus sign); quad offsets = the X_d, Y_d constants of errata, formation.
    payload_off, quad_off = formation_offsets(3, 4.0, math.pi / 6, math.pi / 2)
    np.testing.assert_allclose(payload_off, [0.0, -2.0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(quad_off, [[0.0, 0.0], [-SQRT3, -3.0], [SQRT3, -3.0]],
                               rtol=0, atol=1e-14)
    assert np.array_equal(quad_off[0], [0.0, 0.0])   # eq. 7 at i = 1 is the leader, exactly


# --- random geometries -------------------------------------------------------------------------

def _random_geometry(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 13))                       # n in 2..12
    length = float(rng.uniform(0.3, 12.0))
    alpha = float(rng.uniform(0.02, 0.5 * math.pi - 0.02))   # open interval (0, pi/2)
    beta = float(rng.uniform(-2.0 * math.pi, 2.0 * math.pi))
    leader = rng.uniform(-50.0, 50.0, size=(9, 2))
    return n, length, alpha, beta, leader


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5, 6, 7, 11, 2024])
def test_random_geometry(seed):
    n, length, alpha, beta, leader = _random_geometry(seed)
    payload, quads = formation_positions(leader, n=n, cable_length=length, alpha=alpha,
                                         beta_leader=beta)
    assert quads.shape == (leader.shape[0], n, 2)
    rel = quads - payload[:, None, :]
    # eq. 3: every quad at L_xy = L sin(alpha) from the payload (horizontal projection)
    np.testing.assert_allclose(np.hypot(rel[..., 0], rel[..., 1]), length * math.sin(alpha),
                               rtol=1e-12)
    # eq. 5 with R0a: beta_i = beta_L + 2 pi (i - 1)/N, so the azimuths are equally spaced
    # by 2 pi / N, starting at beta_L for the leader
    az = np.arctan2(rel[..., 1], rel[..., 0])
    expected = beta + 2.0 * math.pi * np.arange(n) / n
    wrapped = np.angle(np.exp(1j * (az - expected[None, :])))
    np.testing.assert_allclose(wrapped, 0.0, atol=1e-10)
    step = np.angle(np.exp(1j * (np.roll(az, -1, axis=1) - az)))
    np.testing.assert_allclose(step, np.angle(np.exp(1j * 2.0 * math.pi / n)), atol=1e-10)
    # eq. 7 at i = 1 (R0b): quad index 0 is the leader itself, bit for bit
    assert np.array_equal(quads[:, 0, :], leader)
    # the formation is rigid: the quads' centroid is the payload (regular polygon)
    np.testing.assert_allclose(quads.mean(axis=1), payload, atol=1e-9 * max(1.0, length))


@pytest.mark.parametrize("seed", [0, 3, 9])
def test_vectorised_over_leading_axes(seed):
    n, length, alpha, beta, _ = _random_geometry(seed)
    rng = np.random.default_rng(100 + seed)
    kw = {"n": n, "cable_length": length, "alpha": alpha, "beta_leader": beta}
    leader = rng.normal(size=(4, 5, 2))
    payload, quads = formation_positions(leader, **kw)
    assert payload.shape == (4, 5, 2)
    assert quads.shape == (4, 5, n, 2)
    # row by row equals the vectorised call
    for a in range(4):
        for b in range(5):
            p1, q1 = formation_positions(leader[a, b], **kw)
            assert p1.shape == (2,) and q1.shape == (n, 2)
            np.testing.assert_allclose(p1, payload[a, b], rtol=0, atol=1e-13)
            np.testing.assert_allclose(q1, quads[a, b], rtol=0, atol=1e-13)
    # (T, 2) -> (T, n, 2), and the offsets are constant in time (rigid formation)
    lead_t = rng.normal(size=(7, 2))
    _, q_t = formation_positions(lead_t, **kw)
    assert q_t.shape == (7, n, 2)
    _, offsets = formation_offsets(n, length, alpha, beta)
    np.testing.assert_allclose(q_t - lead_t[:, None, :], np.broadcast_to(offsets, (7, n, 2)),
                               atol=1e-12)


@pytest.mark.parametrize("kwargs", [
    {"n": 1, "cable_length": 4.0, "alpha": 0.5, "beta_leader": 0.0},
    {"n": 3, "cable_length": 4.0, "alpha": 0.0, "beta_leader": 0.0},
    {"n": 3, "cable_length": 4.0, "alpha": 0.5 * math.pi, "beta_leader": 0.0},
    {"n": 3, "cable_length": 0.0, "alpha": 0.5, "beta_leader": 0.0},
])
def test_invalid_geometry_refused(kwargs):
    with pytest.raises(ValueError):
        formation_positions(np.zeros(2), **kwargs)


def test_leader_shape_refused():
    with pytest.raises(ValueError):
        formation_positions(np.zeros((4, 3)), **PAPER)


# --- leader trajectories and their analytic derivatives ----------------------------------------

LEADERS = {
    "ramp": {"kind": "ramp", "start": [1.0, -2.0, 3.0], "velocity": [0.5, -1.5, 0.2],
             "yaw": 0.3, "yaw_rate": 0.1},
    "hover": {"kind": "hover", "position": [2.0, -1.0, 6.0], "yaw": 0.5, "yaw_rate": -0.2},
    "circle": {"kind": "circle", "center": [1.0, 2.0], "altitude": 6.0, "radius": 3.0,
               "angular_rate": 0.7, "phase": 0.4, "yaw": 0.1, "yaw_rate": 0.05},
    "waypoints": {"kind": "waypoints", "points": [
        {"t": 1.0, "position": [0.0, 0.0, 2.0], "yaw": 0.0},
        {"t": 3.0, "position": [4.0, -2.0, 8.0], "yaw": 0.5},
        {"t": 6.5, "position": [4.0, 3.0, 7.0], "yaw": -0.3},
        {"t": 10.0, "position": [-1.0, 3.0, 7.5], "yaw": 0.2}]},
    "lemniscate": {"kind": "lemniscate", "center": [1.0, -2.0], "altitude": 7.0,
                   "half_width": 4.0, "half_height": 1.5, "angular_rate": 0.6, "phase": 0.3,
                   "yaw": -0.2, "yaw_rate": 0.15},
}


def _traj(leader: dict):
    return trajectory_params(load_scenario("paper-smc-known", {"leader": leader}))


def _leader(t: float, traj) -> np.ndarray:
    out = np.full(layout.NREF, np.nan)  # the kernel writes every entry
    leader_state(traj, float(t), out)
    return out


def _check_derivatives(traj, times, h=1e-5, atol=2e-7):
    R = layout
    for t in times:
        ref = _leader(t, traj)
        plus, minus = _leader(t + h, traj), _leader(t - h, traj)
        fd = (plus - minus) / (2.0 * h)
        # errata, formation: derivatives are analytic; they must equal the central differences of
        # the positions (velocity), of the velocity (acceleration), of yaw and yaw rate
        np.testing.assert_allclose(ref[R.R_VEL:R.R_VEL + 3], fd[R.R_POS:R.R_POS + 3],
                                   atol=atol, err_msg=f"velocity at t = {t}")
        np.testing.assert_allclose(ref[R.R_ACC:R.R_ACC + 3], fd[R.R_VEL:R.R_VEL + 3],
                                   atol=atol, err_msg=f"acceleration at t = {t}")
        np.testing.assert_allclose(ref[R.R_PSID], fd[R.R_PSI], atol=atol,
                                   err_msg=f"yaw rate at t = {t}")
        np.testing.assert_allclose(ref[R.R_PSIDD], fd[R.R_PSID], atol=atol,
                                   err_msg=f"yaw acceleration at t = {t}")


@pytest.mark.parametrize("kind", TRAJECTORIES)
def test_reference_derivatives_match_finite_differences(kind):
    # every trajectory the package registers has a case here
    traj = _traj(LEADERS[kind])
    assert trajectory_of(traj).kind == kind
    # interior times of every waypoint segment plus the holds before / after (no knot exactly)
    times = [0.0137, 0.5, 1.7, 2.9, 3.3, 5.0, 6.2, 8.1, 9.9, 12.0, 37.3]
    _check_derivatives(traj, times)
    # the derivatives are not trivially zero (the check can fail)
    speeds = [np.abs(_leader(t, traj)[layout.R_VEL:layout.R_VEL + 3]).max() for t in times]
    if kind != "hover":
        assert max(speeds) > 0.1


def test_ramp_is_section4_leader():
    # errata, parameters: leader x_d = t, y_d = t, z_d = 8, psi_d = 0.5 (the scenario defaults)
    traj = trajectory_params(load_scenario("paper-smc-known"))
    for t in (0.0, 1.5, 60.0, 120.0):
        ref = _leader(t, traj)
        np.testing.assert_allclose(ref[0:3], [t, t, 8.0], atol=1e-12)
        np.testing.assert_allclose(ref[3:6], [1.0, 1.0, 0.0], atol=1e-15)
        np.testing.assert_allclose(ref[6:9], 0.0, atol=1e-15)
        assert ref[layout.R_PSI] == pytest.approx(0.5, abs=1e-15)


def test_circle_values():
    # x = cx + r cos(w t + ph), y = cy + r sin(w t + ph), |v| = r w, |a| = r w^2
    c = LEADERS["circle"]
    traj = _traj(c)
    for t in (0.0, 2.0, 7.7):
        ref = _leader(t, traj)
        ang = c["angular_rate"] * t + c["phase"]
        np.testing.assert_allclose(ref[0:3], [c["center"][0] + c["radius"] * math.cos(ang),
                                              c["center"][1] + c["radius"] * math.sin(ang),
                                              c["altitude"]], atol=1e-12)
        assert np.linalg.norm(ref[3:6]) == pytest.approx(c["radius"] * c["angular_rate"])
        assert np.linalg.norm(ref[6:9]) == pytest.approx(c["radius"] * c["angular_rate"] ** 2)


def test_min_jerk_waypoints_pass_through_at_rest():
    pts = LEADERS["waypoints"]["points"]
    traj = _traj(LEADERS["waypoints"])
    R = layout
    for p in pts:
        ref = _leader(p["t"], traj)
        # each waypoint is reached at its time, at rest (minimum-jerk segments, rest at each
        # waypoint: config.WaypointsLeader docstring)
        np.testing.assert_allclose(ref[R.R_POS:R.R_POS + 3], p["position"], atol=1e-12)
        np.testing.assert_allclose(ref[R.R_VEL:R.R_VEL + 3], 0.0, atol=1e-12)
        np.testing.assert_allclose(ref[R.R_ACC:R.R_ACC + 3], 0.0, atol=1e-12)
        assert ref[R.R_PSI] == pytest.approx(p["yaw"], abs=1e-12)
        assert ref[R.R_PSID] == pytest.approx(0.0, abs=1e-12)
        # just either side of the waypoint: continuous position, velocity ~ 0 (C^2 blend)
        for dt in (-1e-6, 1e-6):
            near = _leader(p["t"] + dt, traj)
            np.testing.assert_allclose(near[R.R_POS:R.R_POS + 3], p["position"], atol=1e-9)
            np.testing.assert_allclose(near[R.R_VEL:R.R_VEL + 3], 0.0, atol=1e-9)
    # minimum-jerk blend s = 10 tau^3 - 15 tau^4 + 6 tau^5 (Flash & Hogan 1985): at the
    # segment midpoint s = 1/2 and ds/dt = (15/8) / duration
    for p0, p1 in zip(pts[:-1], pts[1:], strict=True):
        duration = p1["t"] - p0["t"]
        mid = _leader(0.5 * (p0["t"] + p1["t"]), traj)
        delta = np.subtract(p1["position"], p0["position"])
        np.testing.assert_allclose(mid[R.R_POS:R.R_POS + 3],
                                   np.add(p0["position"], 0.5 * delta), atol=1e-12)
        np.testing.assert_allclose(mid[R.R_VEL:R.R_VEL + 3], 1.875 * delta / duration,
                                   atol=1e-12)
    # held before the first and after the last waypoint
    np.testing.assert_allclose(_leader(0.0, traj)[0:3], pts[0]["position"], atol=1e-15)
    np.testing.assert_allclose(_leader(99.0, traj)[0:3], pts[-1]["position"], atol=1e-15)
    np.testing.assert_allclose(_leader(99.0, traj)[3:9], 0.0, atol=1e-15)


@pytest.mark.parametrize("kind", ["ramp", "circle", "waypoints", "lemniscate"])
def test_quad_references_are_rigid_formation(kind):
    # quad references = leader + constant offsets of eq. 7 (x, y), leader's altitude, and the
    # leader's velocity, acceleration and yaw for every quad (rigid formation, errata, formation)
    s = load_scenario("paper-smc-known", {"leader": LEADERS[kind], "formation.n": 5,
                                          "formation.beta_leader": 0.3,
                                          "initial.quad_positions": None})
    traj = trajectory_params(s)
    _, offsets = formation_offsets(5, s.cable.length, s.formation.alpha, s.formation.beta_leader)
    times = np.linspace(0.0, 11.0, 23)
    ref = desired_states(times, traj, offsets)
    assert ref.shape == (times.size, 5, layout.NREF)
    _, quads = formation_positions(ref[:, 0, 0:2], n=5, cable_length=s.cable.length,
                                   alpha=s.formation.alpha,
                                   beta_leader=s.formation.beta_leader)
    np.testing.assert_allclose(ref[:, :, 0:2], quads, atol=1e-12)
    np.testing.assert_allclose(ref[:, :, 2], np.broadcast_to(ref[:, :1, 2], (times.size, 5)),
                               atol=0)
    np.testing.assert_allclose(ref[:, :, 3:], np.broadcast_to(ref[:, :1, 3:], ref[:, :, 3:].shape),
                               atol=0)
    for k, t in enumerate(times):
        np.testing.assert_allclose(ref[k, 0], _leader(t, traj), atol=0)
