"""The leader's trajectories as modules of their own (core/trajectories) and the reference as a
stage (core/reference.py): the lemniscate's geometry and a closed loop that tracks it, a
trajectory registered from outside the package, ``reference.kind``, and the payload's reference
row that the geometric controller tracks and the dataset reports. The derivatives of every
trajectory against finite differences are in test_formation.py."""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Literal

import numba
import numpy as np
import pytest

from quadpayload import load_scenario, simulate
from quadpayload.config.fields import Number, quantity
from quadpayload.config.keys import scenario_keys
from quadpayload.config.leader import YawAtRate, leader_sections
from quadpayload.config.scenario import ScenarioError, parse_overrides
from quadpayload.core import compile_cache
from quadpayload.core import layout as L
from quadpayload.core.builtin import TRAJECTORIES
from quadpayload.core.dispatch import reference
from quadpayload.core.numerics import kernel
from quadpayload.core.reference import payload_references, scenario_context
from quadpayload.core.stages import get
from quadpayload.core.trajectories import base
from quadpayload.core.trajectories.base import leader_state, trajectory_params
from quadpayload.sim.assemble import assemble
from quadpayload.sim.check import ConformanceError, check_trajectory

LEMNISCATE = {"kind": "lemniscate", "center": [2.0, -1.0], "altitude": 6.0, "half_width": 4.0,
              "angular_rate": 0.5, "phase": 0.0}


def _row(p, t: float) -> np.ndarray:
    out = np.full(L.NREF, np.nan)
    leader_state(p, t, out)
    return out


# --- the lemniscate ------------------------------------------------------------------------------

def test_the_lemniscate_is_geronos_figure_eight():
    # half_height = half_width / 2 (the default) is Gerono's lemniscate x^4 = a^2 (x^2 - y^2)
    # about its centre; it crosses itself there at theta = pi/2 and 3 pi/2 and repeats after
    # 2 pi / w
    s = load_scenario("paper-smc-known", {"leader": {**LEMNISCATE, "half_height": 2.0}})
    p = trajectory_params(s)
    a, w = 4.0, 0.5
    period = 2.0 * math.pi / w
    for t in np.linspace(0.0, period, 37):
        row = _row(p, float(t))
        x, y = row[0] - 2.0, row[1] + 1.0
        assert x**4 == pytest.approx(a * a * (x * x - y * y), abs=1e-9)
        assert row[2] == 6.0
        np.testing.assert_allclose(_row(p, float(t) + period), row, atol=1e-9)
    for theta in (0.5 * math.pi, 1.5 * math.pi):
        np.testing.assert_allclose(_row(p, theta / w)[0:2], [2.0, -1.0], atol=1e-12)
    # at t = 0 the tip of the lobe at x = cx + a, moving along +y at 2 b w
    np.testing.assert_allclose(_row(p, 0.0)[0:6], [6.0, -1.0, 6.0, 0.0, 2.0, 0.0], atol=1e-12)


def test_the_lemniscate_from_a_scenario_and_the_command_line():
    s = load_scenario("paper-smc-known", parse_overrides(
        ["leader.kind=lemniscate", "leader.half_width=3", "leader.angular_rate=0.25"]))
    assert (s.leader.kind, s.leader.half_width, s.leader.half_height) == ("lemniscate", 3.0, 2.5)
    keys = {r.key: r for r in scenario_keys("leader")}
    assert "lemniscate" in keys["leader.kind"].choices
    assert keys["leader.half_width"].kind == "lemniscate" and keys["leader.half_width"].unit == "m"
    with pytest.raises(ScenarioError, match="leader.half_width"):
        load_scenario("paper-smc-known", {"leader": {**LEMNISCATE, "half_width": -1.0}})


@pytest.mark.slow   # a closed-loop geometric run
def test_a_closed_loop_tracks_the_lemniscate():
    # the geometric payload controller on the cable plant, from the ground with its 5 s smooth
    # start: after 10 s the payload stays within 20 cm of its reference (0.15 m at most in a
    # 30 s run, where the lobes turn) on a figure eight 8 m by 5 m whose acceleration is never
    # zero (|a_y| up to 4 b w^2 = 0.9 m/s^2)
    leader = {"kind": "lemniscate", "half_width": 4.0, "angular_rate": 0.3}
    s = load_scenario("cable-geometric", {"leader": leader, "sim.t_final": 15.0})
    r = simulate(s)
    assert r.completed
    desired = r.payload_position_d
    err = np.linalg.norm(desired - r.payload_states[:, 0:3], axis=1)
    late = r.time >= 10.0
    assert err[late].max() < 0.2
    assert np.ptp(desired[late, 0]) > 3.0 and np.ptp(desired[late, 1]) > 1.5  # it flew the eight
    # the leader's logged reference is the lemniscate's once the smooth start is over
    p = trajectory_params(s)
    after = r.time >= s.reference.smooth_start
    np.testing.assert_allclose(r.reference[after, 0],
                               np.array([_row(p, t) for t in r.time[after]]), atol=1e-12)


# --- a trajectory registered from outside the package ------------------------------------------

class HelixLeader(YawAtRate):
    """x = r cos(w t), y = r sin(w t), z = z0 + vz t."""

    kind: Literal["helix"] = "helix"
    radius: Number = quantity(2.0, "m", "radius of the helix")
    rate: Number = quantity(0.5, "rad/s", "angular rate")
    climb: Number = quantity(0.1, "m/s", "vertical speed")
    altitude: Number = quantity(5.0, "m", "height at t = 0")


HelixParams = namedtuple("HelixParams", ["r", "w", "vz", "z0", "yaw", "yaw_rate"])


@kernel(forceinline=True)
def _helix(p, t, out):
    base.yaw_at_rate(p.yaw, p.yaw_rate, t, out)
    c, s = math.cos(p.w * t), math.sin(p.w * t)
    out[L.R_POS + 0] = p.r * c
    out[L.R_POS + 1] = p.r * s
    out[L.R_POS + 2] = p.z0 + p.vz * t
    out[L.R_VEL + 0] = -p.r * p.w * s
    out[L.R_VEL + 1] = p.r * p.w * c
    out[L.R_VEL + 2] = p.vz
    out[L.R_ACC + 0] = -p.r * p.w * p.w * c
    out[L.R_ACC + 1] = -p.r * p.w * p.w * s


class Helix(base.Trajectory):
    kind = "helix"
    section = HelixLeader
    params_type = HelixParams

    def params(self, section):
        return HelixParams(section.radius, section.rate, section.climb, section.altitude,
                           section.yaw, section.yaw_rate)

    def kernel(self):
        return _helix


@pytest.fixture
def helix():
    base.register(Helix())
    yield
    base.unregister("helix")


def test_a_trajectory_registered_outside_the_package_is_usable_by_a_scenario(helix):
    s = load_scenario("paper-smc-known", {"leader": {"kind": "helix", "radius": 3.0},
                                          "reference.smooth_start": 0.0})
    assert isinstance(s.leader, HelixLeader) and s.leader.radius == 3.0
    assert "helix" in {r.key: r for r in scenario_keys("leader")}["leader.kind"].choices
    # the reference stage flies the formation around it (compile-time dispatch on its bundle)
    p = get("reference", "formation").params(s, scenario_context(s))
    out = np.zeros((s.formation.n + 1, L.NREF))
    reference(p, 2.0, out)
    c, sn = math.cos(1.0), math.sin(1.0)
    np.testing.assert_allclose(out[0, 0:9], [3 * c, 3 * sn, 5.2, -1.5 * sn, 1.5 * c, 0.1,
                                             -0.75 * c, -0.75 * sn, 0.0], atol=1e-12)
    quads = out[1:s.formation.n]  # the quads' rows: the leader's rates (row N: the payload's)
    np.testing.assert_allclose(quads[:, 3:], np.broadcast_to(out[0, 3:], quads[:, 3:].shape),
                               atol=0)
    # and its bundle keeps the run out of the disk cache (its module is not importable
    # elsewhere); the package's own trajectories do not
    assert not compile_cache.portable(numba.typeof(p))
    assert not assemble(s).cacheable
    assert assemble(load_scenario("paper-smc-known")).cacheable


def test_an_unregistered_trajectory_is_refused(helix):
    base.unregister("helix")
    assert "helix" not in leader_sections()
    with pytest.raises(ScenarioError, match="leader.kind: must be one of 'ramp'"):
        load_scenario("paper-smc-known", {"leader.kind": "helix"})


def test_a_bundle_type_claimed_twice_is_refused_at_registration():
    class Twin(base.Trajectory):
        kind = "twin"
        section = HelixLeader
        params_type = base.get("circle").params_type

        def kernel(self):
            return _helix

    with pytest.raises(ValueError, match="Twin: params_type CircleParams is the bundle of "
                                         "trajectory 'circle'"):
        base.register(Twin())


# --- the conformance check -------------------------------------------------------------------

WAYPOINTS = {"points": [{"t": 1.0, "position": [0.0, 0.0, 2.0]},
                        {"t": 4.0, "position": [3.0, -1.0, 8.0], "yaw": -0.4},
                        {"t": 9.0, "position": [5.0, 2.0, 6.0], "yaw": 1.0}]}


@pytest.mark.parametrize("kind", TRAJECTORIES)
def test_every_package_trajectory_passes_the_conformance_check(kind):
    leader = WAYPOINTS if kind == "waypoints" else {"yaw_rate": 0.2}
    passed = check_trajectory(kind, leader=leader)
    assert len(passed) == 3


class WrongHelixLeader(HelixLeader):
    kind: Literal["wrong_helix"] = "wrong_helix"


class WrongHelix(Helix):
    kind = "wrong_helix"
    section = WrongHelixLeader
    params_type = namedtuple("WrongHelixParams", HelixParams._fields)

    def params(self, section):
        return self.params_type(*Helix.params(self, section))

    def kernel(self):
        return _wrong_helix


@kernel(forceinline=True)
def _wrong_helix(p, t, out):
    _helix(p, t, out)
    out[L.R_ACC + 1] = -p.r * p.w * math.sin(p.w * t)  # w^2 missing


def test_the_conformance_check_finds_a_wrong_derivative():
    base.register(WrongHelix())
    try:
        with pytest.raises(ConformanceError, match="trajectory wrong_helix acceleration: at t "
                                                   "= 0.0137 s it is"):
            check_trajectory("wrong_helix")
    finally:
        base.unregister("wrong_helix")


# --- reference.kind and the payload's row -------------------------------------------------------

def test_reference_kind_selects_a_registered_reference_part(no_simulation):
    assert load_scenario("paper-smc-known").reference.kind == "formation"
    with pytest.raises(ScenarioError, match="reference.kind: 'spline' is not a registered "
                                            "reference part; allowed: 'formation'"):
        load_scenario("paper-smc-known", {"reference.kind": "spline"})


def test_the_geometric_controller_tracks_the_datasets_payload_reference():
    # the net cable force that the split shares out (the sum of the logged mu_i) is the payload
    # PD's on the desired payload state: F = m_L (a_d + k_x (p_d - p) + k_v (v_d - v) + g e3)
    # + c_L v_d. With the desired state of the dataset (payload_references, whose positions
    # are payload_position_d) it holds to round-off, through the smooth start's blend
    s = load_scenario("cable-geometric", {"sim.t_final": 1.5})
    r = simulate(s)
    assert r.completed
    payload = r.payload_states
    desired = payload_references(s, r.time, payload[0, 0:3])
    np.testing.assert_array_equal(r.payload_position_d, desired[:, L.R_POS:L.R_POS + 3])
    c = s.controller
    kx, kv = c.payload_bandwidth ** 2, 2.0 * c.damping * c.payload_bandwidth
    m, g = s.payload.mass, s.quadrotor.gravity
    pos_d, vel_d = desired[:, L.R_POS:L.R_POS + 3], desired[:, L.R_VEL:L.R_VEL + 3]
    force = m * (desired[:, L.R_ACC:L.R_ACC + 3] + kx * (pos_d - payload[:, 0:3])
                 + kv * (vel_d - payload[:, 3:6])) + s.payload.drag * vel_d
    force[:, 2] += m * g
    np.testing.assert_allclose(r.logged("cable_force_d").sum(axis=1), force, rtol=0,
                               atol=1e-9 * np.abs(force).max())
    # the blend is under way: the reference is neither the start nor the formation's yet
    assert np.abs(vel_d).max() > 0.05
