"""The reference stage: the leader's trajectory and the rigid circular formation around it
(eqs. 3-7, errata, formation), the desired state of every quad at time t, with the optional
smooth start (``reference.smooth_start``) that blends each quad's reference from its initial
state to the formation trajectory (:func:`~quadpayload.core.formation.smooth_start_blend`)."""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from quadpayload.core import layout as L
from quadpayload.core.formation import (
    formation_angles,
    formation_offsets,
    leader_state,
    payload_reference,
    quad_references,
    smooth_start_blend,
)
from quadpayload.core.numerics import kernel
from quadpayload.core.stages import Reference, get, register

# traj: the flat leader-trajectory vector (layout TR_*); offsets: (N, 2) formation offsets of
# the quads from the leader [m]; smooth_start: blend time [s] (0: the step start); start: (N, 3)
# initial quad positions [m]; start_yaw: initial yaw of every quad [rad]
FormationParams = namedtuple("FormationParams", ["traj", "offsets", "smooth_start", "start",
                                                 "start_yaw"])


def trajectory_vector(s) -> np.ndarray:
    """The leader of scenario ``s`` as the flat vector that ``formation.leader_state`` reads."""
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


def initial_yaw(s) -> float:
    """The leader's desired yaw at t = 0 [rad]."""
    return float(trajectory_vector(s)[L.TR_YAW])


def scenario_context(s) -> dict:
    """What several parts derive from scenario ``s``, computed once per run: the formation
    ``offsets`` (N, 2) [m], the leader ``traj`` vector, the quads' ``start_positions`` (N, 3)
    [m] (``initial.quad_positions`` or, where null, on the ground under the formation positions
    at t = 0) and the azimuths ``beta`` (N,) [rad]."""
    n = s.formation.n
    _, offsets = formation_offsets(n, s.cable.length, s.formation.alpha, s.formation.beta_leader)
    traj = trajectory_vector(s)
    if s.initial.quad_positions is not None:
        start = np.asarray(s.initial.quad_positions, dtype=float)
    else:  # at rest on the ground under the formation positions at t = 0
        ref = np.zeros(L.NREF)
        leader_state(0.0, traj, ref)
        start = np.zeros((n, 3))
        start[:, :2] = ref[:2] + offsets
    return {"offsets": offsets, "traj": traj, "start_positions": start,
            "beta": formation_angles(n, s.formation.beta_leader)}


def payload_start(s, context: dict) -> np.ndarray:
    """The payload's initial position (3,) [m] on a plant with a payload (the plant's own
    initial state, so the reference and the run agree)."""
    plant = get("plant", s.plant.model)
    off = L.NX * s.formation.n
    return np.asarray(plant.initial_states(s, context), dtype=float)[off:off + 3].copy()


def payload_geometry(s) -> tuple[np.ndarray, float]:
    """The payload's constant offset from the leader: x-y (2,) [m] (eq. 6, R0b) and the drop
    below it, ``L cos alpha`` [m] (eq. 3)."""
    payload_offset, _ = formation_offsets(s.formation.n, s.cable.length, s.formation.alpha,
                                          s.formation.beta_leader)
    return payload_offset, float(s.cable.length * np.cos(s.formation.alpha))


def payload_references(s, times: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """The desired payload state (T, NREF) at ``times`` (T,) [s] of scenario ``s``: the leader
    moved by the formation's payload offset and cable drop, with the smooth start from the
    payload's initial position ``start`` (3,) [m] (default: the plant's initial state). The
    geometric controller tracks it (core/controllers/geometric.py); the dataset's
    ``payload_position_d`` and the payload metrics are taken from it."""
    times = np.atleast_1d(np.asarray(times, dtype=float))
    traj = trajectory_vector(s)
    offset, drop = payload_geometry(s)
    # a plant without a payload (P1) has no payload start to blend from: its desired payload
    # position is the formation's
    duration = float(s.reference.smooth_start) if get("plant", s.plant.model).has_payload \
        else 0.0
    if start is None:
        start = payload_start(s, scenario_context(s)) if duration > 0.0 else np.zeros(3)
    out = np.zeros((times.size, L.NREF))
    for k, t in enumerate(times):
        payload_reference(t, traj, offset, drop, duration, np.asarray(start, dtype=float),
                          out[k])
    return out


@kernel(forceinline=True)
def _reference(p, t, out):
    quad_references(t, p.traj, p.offsets, out)
    if p.smooth_start > 0.0:
        for i in range(out.shape[0]):
            smooth_start_blend(t, p.smooth_start, p.start[i], p.start_yaw, out[i])


class FormationReference(Reference):
    """The paper's reference: leader trajectory plus constant formation offsets, with the
    optional smooth start from the quads' initial state."""

    kind = "formation"
    label = "leader trajectory and circular formation (eqs. 3-7)"
    params_type = FormationParams

    def params(self, scenario, context):
        return FormationParams(traj=context["traj"],
                               offsets=np.ascontiguousarray(context["offsets"]),
                               smooth_start=float(scenario.reference.smooth_start),
                               start=np.ascontiguousarray(context["start_positions"],
                                                          dtype=float),
                               start_yaw=float(scenario.initial.quad_yaw))

    def reference_kernel(self):
        return _reference


FORMATION = register(FormationReference())
