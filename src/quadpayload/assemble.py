"""From a validated scenario to the flat arrays of the kernels (layout.py), built once per run."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import layout as L
from .config import NominalParams, PlantConfig, QuadrotorParams, Scenario
from .controllers.network import hidden_weights
from .controllers.surfaces import coupled_surface_gains, hover_couplings
from .formation import formation_angles, formation_offsets, leader_state

PAPER_SURFACE_GAINS = {"a11": 2.0, "a12": 2.0, "a41": 2.0, "a42": 2.0}  # section 4


def quad_vector(p: QuadrotorParams, plant: PlantConfig) -> np.ndarray:
    v = np.zeros(L.NQP)
    v[L.QP_M] = p.mass
    v[L.QP_G] = p.gravity
    v[L.QP_JR] = p.rotor_inertia
    v[L.QP_ARM] = p.arm_length
    v[L.QP_IX], v[L.QP_IY], v[L.QP_IZ] = p.ix, p.iy, p.iz
    v[L.QP_K1:L.QP_K3 + 1] = p.drag_translational
    v[L.QP_K4:L.QP_K6 + 1] = p.drag_rotational
    v[L.QP_B] = p.lift_coefficient
    v[L.QP_D] = p.moment_factor
    v[L.QP_SY] = -1.0 if plant.y_sign == "rotation" else 1.0
    v[L.QP_OMEGA] = 0.0 if plant.omega_r == "zero" else 1.0
    v[L.QP_INV_M] = 1.0 / p.mass
    v[L.QP_INV_IX], v[L.QP_INV_IY], v[L.QP_INV_IZ] = 1.0 / p.ix, 1.0 / p.iy, 1.0 / p.iz
    return v


def nominal_params(true: QuadrotorParams, nominal: NominalParams) -> QuadrotorParams:
    """The controller's nominal quadrotor: the plant's, with the given fields replaced."""
    changes = {k: v for k, v in nominal.model_dump().items() if v is not None}
    return true.model_copy(update=changes)


def system_vector(s: Scenario) -> np.ndarray:
    v = np.zeros(L.NSY)
    v[L.SY_N] = s.formation.n
    v[L.SY_L] = s.cable.length
    v[L.SY_ALPHA] = s.formation.alpha
    v[L.SY_SIN_ALPHA] = np.sin(s.formation.alpha)
    v[L.SY_ML] = s.payload.mass
    v[L.SY_PLANT] = L.PLANT_PAPER if s.plant.model == "paper" else L.PLANT_CABLE
    # R5: "channel" takes F_x from the input of the channel that controls x
    x_channel_input = 2 if s.controller.pairing == "standard" else 1   # u3 or u2 (0-based)
    if s.plant.force_mapping == "channel":
        v[L.SY_FX_SRC], v[L.SY_FY_SRC] = x_channel_input, 3 - x_channel_input
    else:
        v[L.SY_FX_SRC], v[L.SY_FY_SRC] = 1, 2                            # printed: u2, u3
    v[L.SY_KC] = s.cable.stiffness
    v[L.SY_CC] = s.cable.damping
    v[L.SY_DRAG] = s.payload.drag
    v[L.SY_GROUND] = 1.0 if s.ground.enabled else 0.0
    v[L.SY_KG] = s.ground.stiffness
    v[L.SY_CG] = s.ground.damping
    v[L.SY_MUG] = s.ground.friction
    v[L.SY_G] = s.quadrotor.gravity
    return v


def trajectory_vector(s: Scenario) -> np.ndarray:
    ld = s.leader
    if ld.kind == "waypoints":
        rows = [(p.t, *p.position, p.yaw) for p in ld.points]
        v = np.zeros(L.TR_P + 1 + 5 * len(rows))
        v[L.TR_YAW] = rows[0][4]
        v[L.TR_P] = len(rows)
        v[L.TR_P + 1:] = np.asarray(rows, dtype=float).ravel()
    else:
        v = np.zeros(L.TR_P + 6)
        v[L.TR_YAW] = ld.yaw
        v[L.TR_YAW_RATE] = ld.yaw_rate
        if ld.kind == "hover":
            v[L.TR_P:L.TR_P + 3] = ld.position
        elif ld.kind == "ramp":
            v[L.TR_P:L.TR_P + 3] = ld.start
            v[L.TR_P + 3:L.TR_P + 6] = ld.velocity
        else:
            v[L.TR_P:L.TR_P + 6] = (*ld.center, ld.altitude, ld.radius, ld.angular_rate,
                                    ld.phase)
    v[L.TR_KIND] = L.TRAJECTORY_KINDS[ld.kind]
    return v


def surface_coefficients(s: Scenario) -> dict[str, float]:
    """a_kj of eq. 13: section 4 values, R8 for the coupled surfaces, then the overrides."""
    c = s.controller
    psi0 = trajectory_vector(s)[L.TR_YAW]
    s_y = -1.0 if s.plant.y_sign == "rotation" else 1.0
    k2, k3 = hover_couplings(s.quadrotor.gravity, psi0, s_y, c.pairing)
    gains = dict(PAPER_SURFACE_GAINS, a13=0.0, a14=0.0, a43=0.0, a44=0.0)
    for name, k in (("a2", k2), ("a3", k3)):
        for j, value in enumerate(coupled_surface_gains(c.lambda_, k), start=1):
            gains[f"{name}{j}"] = value
    gains.update({k: v for k, v in c.surfaces.model_dump().items() if v is not None})
    return gains


def controller_vector(s: Scenario) -> np.ndarray:
    c = s.controller
    v = np.zeros(L.NCP)
    v[L.CP_KIND] = L.CONTROLLER_KINDS[c.kind]
    v[L.CP_PAIRING] = 0.0 if c.pairing == "standard" else 1.0
    gains = surface_coefficients(s)
    for k in range(4):
        for j in range(4):
            v[L.CP_A + 4 * k + j] = gains[f"a{k + 1}{j + 1}"]
    v[L.CP_ETA:L.CP_ETA + 4] = c.gain_vector("eta")
    v[L.CP_EPS:L.CP_EPS + 4] = c.gain_vector("epsilon")
    v[L.CP_SWITCH] = L.SWITCHING[c.switching]
    v[L.CP_KAPPA] = c.kappa
    v[L.CP_GAMMA] = c.gamma
    v[L.CP_KN] = c.k_n
    v[L.CP_ADAPT_SIGN] = -1.0 if c.adaptation_sign == "lyapunov" else 1.0
    v[L.CP_R13] = 0.0 if c.control_law == "restored" else 1.0
    v[L.CP_H] = c.hidden_units
    v[L.CP_NIN] = L.N_IN
    v[L.CP_INV_SCALE_POS] = 1.0 / c.input_scale.position
    v[L.CP_INV_SCALE_VEL] = 1.0 / c.input_scale.velocity
    v[L.CP_INV_SCALE_ANG] = 1.0 / c.input_scale.angle
    v[L.CP_INV_SCALE_RATE] = 1.0 / c.input_scale.rate
    return v


@dataclass(frozen=True)
class Assembly:
    """Everything a kernel needs for one run."""

    model: L.Model
    y0: np.ndarray
    n: int
    hidden_units: int      # h of the NSMC (0 for other controllers)
    n_plant: int           # plant states (quads + payload)
    n_theta: int           # network weights

    @property
    def has_payload(self) -> bool:
        return self.model.sy[L.SY_PLANT] == L.PLANT_CABLE


def initial_state(s: Scenario, offsets: np.ndarray, traj: np.ndarray, n_theta: int) -> np.ndarray:
    n = s.formation.n
    cable = s.plant.model == "cable"
    y0 = np.zeros(L.NX * n + (L.NPAY if cable else 0) + n_theta)
    if s.initial.quad_positions is not None:
        pos = np.asarray(s.initial.quad_positions, dtype=float)
    else:  # at rest on the ground under the formation positions at t = 0
        ref = np.zeros(L.NREF)
        leader_state(0.0, traj, ref)
        pos = np.zeros((n, 3))
        pos[:, :2] = ref[:2] + offsets
    for i in range(n):
        y0[L.NX * i:L.NX * i + 3] = pos[i]
        y0[L.NX * i + L.PSI] = s.initial.quad_yaw
    if cable:
        off = L.NX * n
        if s.initial.payload_position is not None:
            y0[off:off + 3] = s.initial.payload_position
        else:  # resting on the ground (static sink of the contact) under the quads' centroid
            y0[off:off + 2] = pos[:, :2].mean(axis=0)
            if s.ground.enabled:
                y0[off + 2] = -s.payload.mass * s.quadrotor.gravity / s.ground.stiffness
    return y0


def assemble(s: Scenario) -> Assembly:
    n = s.formation.n
    nsmc = s.controller.kind == "nsmc"
    h = s.controller.hidden_units if nsmc else 0
    n_theta = n * L.N_OUT * h
    _, offsets = formation_offsets(n, s.cable.length, s.formation.alpha, s.formation.beta_leader)
    traj = trajectory_vector(s)
    beta = formation_angles(n, s.formation.beta_leader)
    rng = np.random.default_rng(s.sim.seed)
    H = hidden_weights(rng, n, h) if nsmc else np.zeros((n, L.N_IN, 1))
    model = L.Model(
        qp=quad_vector(s.quadrotor, s.plant),
        qn=quad_vector(nominal_params(s.quadrotor, s.controller.nominal), s.plant),
        sy=system_vector(s), cp=controller_vector(s), traj=traj,
        offsets=np.ascontiguousarray(offsets),
        beta_cs=np.stack([np.cos(beta), np.sin(beta)], axis=-1), H=np.ascontiguousarray(H))
    y0 = initial_state(s, offsets, traj, n_theta)
    return Assembly(model=model, y0=y0, n=n, hidden_units=h, n_plant=y0.size - n_theta,
                    n_theta=n_theta)
