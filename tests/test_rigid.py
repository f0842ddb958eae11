"""The rigid payload plant (plants/rigid.py; docs/model.md, Rigid payload): energy, the point-mass
reduction, the attitude staying a rotation, and its refusals.

The bounds are the ones docs/model.md states; each check can fail (a wrong torque, lever arm or
inertia term breaks the energy balance; a wrong attachment velocity breaks the reduction).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import quadpayload.sim.simulation as simulation_module
from quadpayload import load_scenario, simulate
from quadpayload.core import layout as L
from quadpayload.core.plants.rigid import attachment_points, inertia_tensor, rotations
from quadpayload.sim.assemble import assemble

NX = L.NX
Z0 = 20.0                  # m, the quads' start height
SPIN, DZ = 1.5, 0.5        # rad/s about z; m, the quads above the box's top face
R_ATT = 0.3 * math.sqrt(2)   # m, the default box's corners from its centre


def _ring(w=SPIN, dz=DZ, length=4.0, stiffness=2000.0, m=1.1):
    """The ring radius [m] on which quads spinning at ``w`` [rad/s] about the box's corners
    (radius R_ATT, ``dz`` below them) are held on their circle by the cables' tension."""
    d = length
    for _ in range(50):   # d = L + T / k_c, T hg / d = m w^2 r, r = hg + R_ATT
        hg = math.sqrt(d * d - dz * dz)
        d = length + m * w * w * (hg + R_ATT) * d / hg / stiffness
    return math.sqrt(d * d - dz * dz) + R_ATT


def _conservative(t_final=3.0, dt=1e-3, **extra):
    """Four quads on a ring above a box in the air, tilted a little: zero inputs (no thrust:
    the whole system falls freely, no control forces), no drag, no cable damping, no ground."""
    r_ring = _ring()
    pos = [(r_ring * math.cos(math.pi / 4 + k * math.pi / 2),
            r_ring * math.sin(math.pi / 4 + k * math.pi / 2), Z0) for k in range(4)]
    return load_scenario("cable-smc-known", {
        "plant.model": "rigid", "formation.n": 4, "controller.kind": "none",
        "cable.damping": 0.0, "payload.drag": 0.0, "payload.mass": 1.0,
        "plant.angular_drag": 0.0, "ground.enabled": False,
        "quadrotor.drag_translational": [0.0, 0.0, 0.0],
        "quadrotor.drag_rotational": [0.0, 0.0, 0.0], "initial.quad_positions": pos,
        "initial.payload_position": [0.0, 0.0, Z0 - DZ - 0.05],
        "initial.payload_attitude": [0.02, -0.01, 0.0],
        "sim.dt": dt, "sim.t_final": t_final, "sim.log_interval": 0.01, **extra})


def _spinning(assembly_fn):
    """The real assembly, with the quads and the box spinning at SPIN about z and the box
    tumbling a little (the schema has no initial velocities)."""

    def patched(scn):
        a = assembly_fn(scn)
        y0 = a.y0.copy()
        n = a.n
        for i in range(n):
            b = NX * i
            x, y = y0[b], y0[b + 1]
            y0[b + L.XD: b + L.XD + 3] = SPIN * np.array([-y, x, 0.0])
        off = NX * n
        y0[off + L.P_OMEGA: off + L.P_OMEGA + 3] = [0.1, -0.05, SPIN]
        return dataclasses.replace(a, y0=y0)

    return patched


def _energy(scn, states):
    """Quads' KE + m g z, the box's translational and rotational KE + m_L g z and the cables'
    elastic energy k_c (d_i - L)^2 / 2 [J], per sample (computed here, independently of the
    plant's kernels)."""
    n = scn.formation.n
    m, m_l, g = scn.quadrotor.mass, scn.payload.mass, scn.quadrotor.gravity
    q = states[:, : NX * n].reshape(len(states), n, NX)
    pay = states[:, NX * n:]
    energy = (0.5 * m * (q[..., 6:9] ** 2).sum(-1) + m * g * q[..., 2]).sum(-1)
    energy += 0.5 * m_l * (pay[:, 3:6] ** 2).sum(-1) + m_l * g * pay[:, 2]
    j = inertia_tensor(scn)
    om = pay[:, L.P_OMEGA: L.P_OMEGA + 3]
    energy += 0.5 * np.einsum("ti,ij,tj->t", om, j, om)
    rot = rotations(pay[:, L.P_QUAT: L.P_QUAT + 4])
    ends = pay[:, None, 0:3] + np.einsum("tij,kj->tki", rot, attachment_points(scn))
    d = np.linalg.norm(ends - q[..., 0:3], axis=-1)
    energy += 0.5 * scn.cable.stiffness * (np.maximum(d - scn.cable.length, 0.0) ** 2).sum(-1)
    return energy


def _run_spinning(monkeypatch, scn):
    real = simulation_module.assemble
    monkeypatch.setattr(simulation_module, "assemble", _spinning(real))
    r = simulate(scn)
    monkeypatch.setattr(simulation_module, "assemble", real)
    assert r.completed, r.message
    return r


def test_rigid_energy_is_conserved_at_rk4_order_and_the_attitude_stays_a_rotation(monkeypatch):
    drift = {}
    for dt in (1e-3, 5e-4):
        scn = _conservative(dt=dt)
        r = _run_spinning(monkeypatch, scn)
        ds = r.to_dataset()
        # the premise: the box tumbles about all three axes, every cable taut throughout
        om = ds["payload_angular_velocity"].values
        assert (np.abs(om).max(axis=0) > 0.2).all()
        assert (ds["slack"].values == 0).all() and (ds["tension"].values > 5.0).all()
        energy = _energy(scn, r.states)
        drift[dt] = np.abs(energy - energy[0]).max()
        # docs/model.md: below 1e-10 of the system's ~1.1 kJ over 3 s
        assert drift[dt] < 1e-10 * abs(energy[0]), (dt, drift[dt], energy[0])
        q = ds["payload_attitude"].values
        assert np.abs(np.linalg.norm(q, axis=1) - 1.0).max() < 1e-9
        rot = rotations(q)
        err = np.abs(np.einsum("tki,tkj->tij", rot, rot) - np.eye(3)).max()
        assert err < 1e-9 and np.abs(np.linalg.det(rot) - 1.0).max() < 1e-9
    # RK4 is 4th order: halving dt shrinks the energy error ~16x
    assert math.log2(drift[1e-3] / drift[5e-4]) > 3.5, drift


def _reduction_pair(t_final=10.0):
    """The cable plant and the rigid plant with its attachment points at the centre of mass, a
    1 mm box and a tiny inertia, under the geometric controller, the payload starting in the
    air 2.5 m below the quads (the ground contact differs by construction: a point against a
    box's eight corners)."""
    base = {"sim.t_final": t_final, "payload.mass": 1.0, "ground.enabled": False,
            "initial.payload_position": [-1.0 / 3.0, 3.5, -2.5]}
    cable = load_scenario("cable-geometric", base)
    rigid = load_scenario("cable-geometric", {
        **base, "plant.model": "rigid", "plant.box": [1e-3, 1e-3, 1e-3],
        "plant.attachments": [[0.0, 0.0, 0.0]] * 3,
        "plant.inertia": [[1e-6, 0, 0], [0, 1e-6, 0], [0, 0, 1e-6]], "plant.angular_drag": 0.0})
    return simulate(cable), simulate(rigid)


@pytest.mark.slow   # compiles the rigid and the cable loops
def test_rigid_plant_reduces_to_the_point_mass_cable_plant():
    rc, rr = _reduction_pair()
    assert rc.completed and rr.completed, (rc.message, rr.message)
    pc = rc.payload_states[:, 0:3]
    pr = rr.payload_states[:, 0:3]
    # the premise: the payload flies metres, its cables slacken and pull
    assert np.ptp(pc, axis=0).max() > 3.0
    # docs/model.md: the same path to 1e-9 m over 10 s (only round-off differs)
    assert np.abs(pr - pc).max() < 1e-9, np.abs(pr - pc).max()
    np.testing.assert_allclose(rr.logged("tension"), rc.logged("tension"), atol=1e-6)


def _refusal(overrides):
    with pytest.raises(ValueError) as info:
        load_scenario("cable-geometric", {"plant.model": "rigid", "formation.n": 4,
                                          **overrides})
    return str(info.value)


def test_rigid_plant_refuses_attachment_points_off_the_body():
    msg = _refusal({"plant.attachments": [[0.3, 0.3, 0.05]] * 3 + [[0.5, 0.0, 0.0]]})
    assert "plant.attachments.3" in msg and "off the body" in msg


def test_rigid_plant_refuses_an_inertia_that_is_not_positive_definite():
    msg = _refusal({"plant.inertia": [[0.1, 0, 0], [0, -0.1, 0], [0, 0, 0.1]]})
    assert "plant.inertia" in msg and "positive definite" in msg
    msg = _refusal({"plant.inertia": [[0.1, 0.05, 0], [0, 0.1, 0], [0, 0, 0.1]]})
    assert "plant.inertia" in msg and "symmetric" in msg


def test_rigid_plant_refuses_a_formation_of_another_size_than_its_attachment_points():
    msg = _refusal({"plant.attachments": [[0.3, 0.3, 0.05], [-0.3, 0.3, 0.05],
                                          [0.0, -0.3, 0.05]]})
    assert "plant.attachments" in msg and "formation.n = 4" in msg


def test_rigid_box_starts_at_rest_on_the_ground_with_its_attachments_under_the_formation():
    s = load_scenario("cable-geometric", {"plant.model": "rigid", "formation.n": 4,
                                          "initial.quad_positions": None})
    a = assemble(s)
    off = NX * 4
    pay = a.y0[off:]
    # the static sink m_L g / k_g below the half height, level, still
    assert pay[2] == pytest.approx(0.05 - s.payload.mass * 9.8 / s.ground.stiffness)
    assert np.array_equal(pay[3:6], np.zeros(3)) and np.array_equal(pay[10:13], np.zeros(3))
    rot = rotations(pay[L.P_QUAT:L.P_QUAT + 4])[0]
    ends = rot @ attachment_points(s).T
    quads = a.y0[:off].reshape(4, NX)[:, 0:2] - pay[0:2]
    # each attachment point lies at its quad's azimuth
    diff = np.arctan2(ends[1], ends[0]) - np.arctan2(quads[:, 1], quads[:, 0])
    np.testing.assert_allclose(np.angle(np.exp(1j * diff)), 0.0, atol=1e-9)


def test_the_package_imports_without_mujoco():
    # the cross-check imports mujoco lazily, in crosscheck() only
    import subprocess
    import sys

    code = ("import sys, quadpayload, quadpayload.sim.crosscheck; "
            "assert 'mujoco' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.slow
def test_rigid_payload_agrees_with_mujoco_replaying_its_inputs():
    pytest.importorskip("mujoco", reason="the crosscheck extra (mujoco)")
    from quadpayload.sim.crosscheck import crosscheck, crosscheck_scenario

    r = simulate(crosscheck_scenario(3.0))
    assert r.completed, r.message
    c = crosscheck(r)
    # the premise: the box moves and swings (cm and tenths of a degree), the cables pull
    assert np.ptp(c.position, axis=0).max() > 0.1
    tilt = np.degrees(np.arccos(rotations(c.quaternion)[:, 2, 2]))
    assert np.ptp(tilt) > 0.5, np.ptp(tilt)
    # docs/model.md: 3 mm and 0.1 deg over the first 3 s (MuJoCo's soft cable limit stretches
    # the cables by its own impedance, not by the T / k_c = 1.4 mm of the cable law)
    assert c.position_error.max() < 3e-3, c.position_error.max()
    assert np.degrees(c.attitude_error.max()) < 0.1, np.degrees(c.attitude_error.max())


def test_rigid_geometric_needs_a_rigid_payload_and_the_formation_sits_about_the_corners():
    with pytest.raises(ValueError) as info:
        load_scenario("rigid-geometric", {"plant.model": "cable"})
    assert "rigid_geometric" in str(info.value) and "plant.model: rigid" in str(info.value)
    from quadpayload.core.reference import scenario_context

    s = load_scenario("rigid-geometric")
    c = load_scenario("rigid-geometric", {"plant.model": "cable",
                                          "controller.kind": "geometric"})
    # each quad sits its corner's offset further out than on the point-mass formation
    grow = np.linalg.norm(scenario_context(s)["offsets"] - scenario_context(c)["offsets"],
                          axis=1)
    np.testing.assert_allclose(grow[1:], [0.6, 0.6 * math.sqrt(2), 0.6], atol=1e-12)


@pytest.mark.slow
def test_rigid_geometric_carries_the_box_along_the_ramp():
    from quadpayload.core.plants.rigid import rotations
    from quadpayload.sim.metrics import safety_distance

    s = load_scenario("rigid-geometric", {"sim.t_final": 30.0})
    r = simulate(s)
    assert r.completed, r.message
    late = r.time >= 15.0
    err = np.linalg.norm(r.payload_position_d - r.payload_states[:, 0:3], axis=1)[late]
    tilt = np.degrees(np.arccos(rotations(r.payload_attitude)[late, 2, 2]))
    q = r.quad_states[late, :, 0:3]
    closest = min(np.linalg.norm(q[:, i] - q[:, j], axis=1).min()
                  for i in range(4) for j in range(i + 1, 4))
    # docs/baselines.md: ~5 cm RMS after the transient, the box within 15 deg of level
    assert np.sqrt((err ** 2).mean()) < 0.1
    assert tilt.max() < 15.0
    assert closest > safety_distance(s.quadrotor.arm_length)


def test_payload_attitude_metrics_of_a_known_tilt_and_yaw():
    from quadpayload.core.plants.rigid import euler_quaternion
    from quadpayload.sim.metrics import payload_attitude_metrics

    # a box rolled by 0.1 rad and yawed by 0.2 rad from a level design attitude
    rot = rotations(np.array([euler_quaternion(0.1, 0.0, 0.2)] * 5))
    out = payload_attitude_metrics(rot, np.eye(3), np.ones(5, dtype=bool),
                                   np.full((5, 4), 2.5))
    assert out["tilt_rms_after_transient_deg"] == pytest.approx(math.degrees(0.1))
    # the angle of Rz(0.2) Rx(0.1): cos(theta) = (tr - 1) / 2
    tr = math.cos(0.2) + math.cos(0.2) * math.cos(0.1) + math.cos(0.1)
    expect = math.degrees(math.acos(0.5 * (tr - 1.0)))
    assert out["attitude_error_max_after_transient_deg"] == pytest.approx(expect)
    assert out["tension_mean_after_transient_n"] == [2.5] * 4


def test_a_diverged_rigid_payload_state_is_named():
    from quadpayload.sim.results import RunStatus

    status = RunStatus(L.ST_NONFINITE, -1, L.P_QUAT + 2, 1.5)
    assert "payload, state q_y" in status.message(True, 0, L.NPAY_RIGID)
    # after the rigid payload's 13 states: the controller's
    assert "controller state 0" in RunStatus(L.ST_NONFINITE, -1, 13, 1.5).message(
        True, 3, L.NPAY_RIGID)
