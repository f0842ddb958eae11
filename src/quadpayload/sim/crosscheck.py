"""The rigid-payload plant against an independent physics engine: the same system in MuJoCo,
replaying a quadpayload run's inputs (docs/model.md, Rigid payload, the MuJoCo cross-check).

MuJoCo builds the bodies (N quads and the box as free bodies with their masses and inertias)
and the cables as spatial tendons between a site at each quad's centre and one at each
attachment point, limited to at most the cable length L (``range="0 L"``): tension-only, and
soft, as every MuJoCo constraint (``solreflimit``: a time constant and damping ratio chosen for
the cables' k_c and c_c, :func:`cable_solref`). Each quad gets, held over each step, the run's
logged rotor thrust u1 along the run's logged body z axis (eq. 1's R e_3 of its Euler angles):
the cables pull at the quads' centres, so nothing in MuJoCo turns a quad, and its attitude is
eq. 1's (the paper's Euler-rate quadrotor, which a free body replaying u2..u4 would not follow;
it is not what this checks). The run must use sampled control at one sample per logged step, so
that the logged inputs are those held over each step. The payload's position and attitude of
the two are compared.

``mujoco`` is imported here only, when a cross-check runs: the package imports without it
(``pip install quadpayload[crosscheck]``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadpayload.core import layout as L
from quadpayload.core.plants.rigid import (
    attachment_points,
    euler_quaternion,
    inertia_tensor,
    rotations,
)
from quadpayload.sim.results import Result


@dataclass
class CrossCheck:
    """The payload in both engines at the run's log times (T,) [s]: positions (T, 3) [m],
    quaternions (T, 4), and the errors: position (T,) [m] and attitude angle (T,) [rad]."""

    time: np.ndarray
    position: np.ndarray            # quadpayload
    quaternion: np.ndarray
    mj_position: np.ndarray         # MuJoCo
    mj_quaternion: np.ndarray

    @property
    def position_error(self) -> np.ndarray:
        return np.linalg.norm(self.mj_position - self.position, axis=1)

    @property
    def attitude_error(self) -> np.ndarray:
        """The angle of the rotation between the two attitudes, 2 acos |q1 . q2| [rad]."""
        dot = np.abs((self.mj_quaternion * self.quaternion).sum(axis=1))
        return 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))


def cable_solref(scenario) -> tuple[float, float]:
    """MuJoCo's (time constant [s], damping ratio) of a cable's length limit: those of the cable
    spring k_c, c_c on the mass the cable moves, the quad and its share of the payload in
    series, m_e = m m_L/N / (m + m_L/N): tau = sqrt(m_e / k_c), zeta = c_c / (2 sqrt(k_c m_e))
    (MuJoCo turns them into a mass-normalised stiffness 1/(tau zeta)^2, so they match k_c only
    about, which the tolerance allows)."""
    s = scenario
    m, share = s.quadrotor.mass, s.payload.mass / s.formation.n
    m_e = m * share / (m + share)
    k, c = s.cable.stiffness, s.cable.damping
    return math.sqrt(m_e / k), max(c / (2.0 * math.sqrt(k * m_e)), 0.05)


def _v(values) -> str:
    return " ".join(f"{float(v):.17g}" for v in np.ravel(values))


def mjcf(scenario, y0: np.ndarray) -> str:
    """The MJCF model of ``scenario`` from the plant state ``y0`` (layout.py, rigid plant)."""
    s = scenario
    n = s.formation.n
    q = s.quadrotor
    off = L.NX * n
    tau, zeta = cable_solref(s)
    box = 0.5 * np.asarray(s.plant.box, dtype=float)
    j = inertia_tensor(s)
    full = _v([j[0, 0], j[1, 1], j[2, 2], j[0, 1], j[0, 2], j[1, 2]])
    pay = y0[off:off + L.NPAY_RIGID]
    bodies = [
        f'<body name="payload" pos="{_v(pay[0:3])}" quat="{_v(pay[L.P_QUAT:L.P_QUAT + 4])}">'
        f'<freejoint/><inertial pos="0 0 0" mass="{s.payload.mass:.17g}" '
        f'fullinertia="{full}"/><geom type="box" size="{_v(box)}" contype="0" conaffinity="0" '
        f'mass="0"/>'
        + "".join(f'<site name="a{i}" pos="{_v(r)}"/>' for i, r in enumerate(attachment_points(s)))
        + "</body>"]
    for i in range(n):
        b = L.NX * i
        # eq. 1's ZYX Euler angles as the body's initial orientation
        euler = _v(y0[b + L.PHI:b + L.PSI + 1][::-1])
        bodies.append(
            f'<body name="quad{i}" pos="{_v(y0[b:b + 3])}" euler="{euler}">'
            f'<freejoint/><inertial pos="0 0 0" mass="{q.mass:.17g}" '
            f'diaginertia="{_v([q.ix, q.iy, q.iz])}"/><site name="q{i}"/></body>')
    tendons = "".join(
        f'<spatial name="cable{i}" limited="true" range="0 {s.cable.length:.17g}" '
        f'solreflimit="{tau:.17g} {zeta:.17g}" solimplimit="0.95 0.99 0.001">'
        f'<site site="q{i}"/><site site="a{i}"/></spatial>' for i in range(n))
    return (f'<mujoco model="{s.name}"><compiler angle="radian" eulerseq="ZYX"/>'
            f'<option timestep="{s.sim.dt:.17g}" gravity="0 0 {-q.gravity:.17g}" '
            f'integrator="RK4"><flag contact="disable"/></option>'
            f'<worldbody>{"".join(bodies)}</worldbody><tendon>{tendons}</tendon></mujoco>')


def crosscheck(result: Result) -> CrossCheck:
    """Replay ``result``'s logged inputs in MuJoCo from its initial state (see the module's
    docstring) and return both payloads."""
    import mujoco

    s = result.scenario
    n = s.formation.n
    if not (s.sim.control == "sampled" and math.isclose(s.sim.control_rate * s.sim.dt, 1.0)
            and math.isclose(s.sim.log_interval, s.sim.dt)):
        raise ValueError("crosscheck: the run needs sim.control: sampled with one sample and "
                         "one log row per sim.dt (the inputs held over each step are logged)")
    model = mujoco.MjModel.from_xml_string(mjcf(s, result.states[0]))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    u = result.logged("u")
    quad_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"quad{i}") for i in range(n)]
    pay_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "payload")
    angles = result.quad_states[:, :, L.PHI:L.PSI + 1]
    axis = np.stack([rotations(np.array([euler_quaternion(*a) for a in angles[:, i]]))[:, :, 2]
                     for i in range(n)], axis=1)       # (T, N, 3) body z axes, world
    thrust = axis * u[:, :, 0:1]
    T = result.time.size
    pos, quat = np.empty((T, 3)), np.empty((T, 4))
    for k in range(T):
        pos[k] = data.xpos[pay_id]
        quat[k] = data.xquat[pay_id]
        if k == T - 1:
            break
        for i, bid in enumerate(quad_ids):
            data.xfrc_applied[bid, 0:3] = thrust[k, i]
        mujoco.mj_step(model, data)
    off = L.NX * n
    return CrossCheck(time=result.time, position=result.states[:, off:off + 3],
                      quaternion=result.payload_attitude.copy(), mj_position=pos,
                      mj_quaternion=quat)


def crosscheck_scenario(t_final: float = 3.0):
    """The cross-check's run: 4 quads and the 1 kg default box hanging in the air, tilted by
    0.03 rad in roll and 0.015 rad in pitch, each quad at its formation azimuth, L sin(alpha) -
    |r_xy| out from its attachment point and as high above it as a cable stretched by the hover
    share's static T / k_c reaches (the four tensions equal at the start), under the geometric
    controller (sampled at every 1 ms step, logged at every step), no drag, no ground."""
    from quadpayload.config.scenario import load_scenario

    length, alpha, z = 4.0, math.pi / 6, 6.0
    mass, stiffness, g = 1.0, 2000.0, 9.8
    attitude = (0.03, 0.015, math.pi / 4)
    base = load_scenario("cable-geometric", {"formation.n": 4, "plant.model": "rigid"})
    ends = rotations(euler_quaternion(*attitude))[0] @ attachment_points(base).T   # (3, 4)
    gap = length * math.sin(alpha) - math.hypot(ends[0, 0], ends[1, 0])
    d = length + mass * g / 4 / math.cos(alpha) / stiffness
    rise = math.sqrt(d * d - gap * gap)
    quads = []
    for i in range(4):
        beta = math.pi / 2 + i * math.pi / 2
        quads.append((ends[0, i] + gap * math.cos(beta), ends[1, i] + gap * math.sin(beta),
                      z + ends[2, i] + rise))
    return load_scenario("cable-geometric", {
        "formation.n": 4, "payload.mass": mass, "payload.drag": 0.0, "plant.model": "rigid",
        "cable.stiffness": stiffness, "quadrotor.gravity": g,
        "plant.angular_drag": 0.0, "ground.enabled": False,
        "quadrotor.drag_translational": [0.0, 0.0, 0.0],
        "quadrotor.drag_rotational": [0.0, 0.0, 0.0],
        "leader.kind": "hover", "leader.position": list(quads[0]),
        "initial.quad_positions": quads, "initial.payload_position": [0.0, 0.0, z],
        "initial.payload_attitude": list(attitude), "reference.smooth_start": 0.0,
        "sim.t_final": t_final, "sim.dt": 1e-3, "sim.control": "sampled",
        "sim.control_rate": 1000.0, "sim.log_interval": 1e-3})


def rotation_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(T,) the angle [rad] of R(a)^T R(b) for (T, 4) quaternions (an independent check of
    :attr:`CrossCheck.attitude_error`, through the plant's rotation matrices)."""
    ra, rb = rotations(a), rotations(b)
    tr = np.einsum("tij,tij->t", ra, rb)
    return np.arccos(np.clip(0.5 * (tr - 1.0), -1.0, 1.0))
