"""The reference stage: the desired state of every quad, and of the payload, at time t.

``reference.kind: formation``, the paper's: the leader's trajectory (``leader.kind``, one module
each in :mod:`quadpayload.core.trajectories`) and the rigid circular formation around it (eqs.
3-7, errata, formation), with the optional smooth start (``reference.smooth_start``) that
blends each quad's reference from its initial state to the formation trajectory
(:func:`~quadpayload.core.formation.smooth_start_blend`). Row N of the reference it fills is
the payload's desired state: the leader moved by eq. 6's offset and eq. 3's drop, blended from
the payload's initial position. The geometric controller tracks that row, and the dataset's
``payload_position_d`` and the payload metrics are taken from the same kernel
(:func:`payload_references`): one source of truth for the payload's reference.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from quadpayload.core import layout as L
from quadpayload.core.dispatch import reference
from quadpayload.core.formation import (
    formation_angles,
    formation_offsets,
    formation_rows,
    payload_row,
    smooth_start_blend,
)
from quadpayload.core.numerics import kernel
from quadpayload.core.stages import Reference, get, register
from quadpayload.core.trajectories.base import leader_state, trajectory_params

# trajectory: the leader's trajectory bundle (core/trajectories); offsets: (N, 2) formation
# offsets of the quads from the leader [m]; smooth_start: blend time [s] (0: the step start);
# start: (N, 3) initial quad positions [m]; start_yaw: initial yaw of every quad [rad];
# payload_row: fill row N (a run on a plant with a payload, and payload_references);
# payload_offset (2,) [m] and drop [m]: the payload's place below the leader (eqs. 3, 6);
# payload_smooth_start [s] (0 on a plant without a payload) and payload_start (3,) [m]: its
# blend from the payload's initial position
FormationParams = namedtuple("FormationParams", [
    "trajectory", "offsets", "smooth_start", "start", "start_yaw", "payload_row",
    "payload_offset", "drop", "payload_smooth_start", "payload_start"])


def initial_yaw(s) -> float:
    """The leader's desired yaw at t = 0 [rad]."""
    out = np.zeros(L.NREF)
    leader_state(trajectory_params(s), 0.0, out)
    return float(out[L.R_PSI])


def scenario_context(s) -> dict:
    """What several parts derive from scenario ``s``, computed once per run: the formation
    ``offsets`` (N, 2) [m], the leader's ``trajectory`` bundle, the quads' ``start_positions``
    (N, 3) [m] (``initial.quad_positions`` or, where null, on the ground under the formation
    positions at t = 0) and the azimuths ``beta`` (N,) [rad]."""
    n = s.formation.n
    _, offsets = formation_offsets(n, s.cable.length, s.formation.alpha, s.formation.beta_leader)
    anchors = get("plant", s.plant.model).cable_anchors(s)
    if anchors is not None:   # each quad above its cable's end, the leader's row still zero
        offsets = offsets + (anchors[:, :2] - anchors[0, :2])
    trajectory = trajectory_params(s)
    if s.initial.quad_positions is not None:
        start = np.asarray(s.initial.quad_positions, dtype=float)
    else:  # at rest on the ground under the formation positions at t = 0
        ref = np.zeros(L.NREF)
        leader_state(trajectory, 0.0, ref)
        start = np.zeros((n, 3))
        start[:, :2] = ref[:2] + offsets
    return {"offsets": offsets, "trajectory": trajectory, "start_positions": start,
            "beta": formation_angles(n, s.formation.beta_leader)}


def payload_start(s, context: dict) -> np.ndarray:
    """The payload's initial position (3,) [m] on a plant with a payload: ``context``'s
    ``payload_start`` where given, else the plant's own initial state (so the reference and the
    run agree)."""
    if context.get("payload_start") is not None:
        return np.asarray(context["payload_start"], dtype=float).copy()
    plant = get("plant", s.plant.model)
    off = L.NX * s.formation.n
    return np.asarray(plant.initial_states(s, context), dtype=float)[off:off + 3].copy()


def payload_geometry(s) -> tuple[np.ndarray, float]:
    """The payload's constant offset from the leader: x-y (2,) [m] (eq. 6, R0b) and the drop
    below it, ``L cos alpha`` [m] (eq. 3); for a rigid payload, of its centre of mass, whose
    cable ends lie at the plant's ``cable_anchors``."""
    payload_offset, _ = formation_offsets(s.formation.n, s.cable.length, s.formation.alpha,
                                          s.formation.beta_leader)
    drop = float(s.cable.length * np.cos(s.formation.alpha))
    anchors = get("plant", s.plant.model).cable_anchors(s)
    if anchors is None:
        return payload_offset, drop
    # a rigid payload: its centre of mass, from the leader's cable end (plant.cable_anchors)
    return payload_offset - anchors[0, :2], drop + float(anchors[0, 2])


def payload_references(s, times: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """The desired payload state (T, NREF) at ``times`` (T,) [s] of scenario ``s``: row N of
    its reference stage's output, with the smooth start from the payload's initial position
    ``start`` (3,) [m] (default: the plant's initial state). The dataset's
    ``payload_position_d`` and the payload metrics are taken from it; the geometric
    controller reads the same row in the run."""
    times = np.ascontiguousarray(np.atleast_1d(np.asarray(times, dtype=float)))
    context = scenario_context(s)
    context["payload_row"] = True  # on a plant without a payload too: where it would be
    if start is not None:
        context["payload_start"] = start
    part = get("reference", s.reference.kind)
    p = part.params(s, context)
    out = np.zeros((times.size, s.formation.n + 1, L.NREF))
    if times.size:
        _compiled_for(p, times, out)(p, times, out)
    return out[:, s.formation.n].copy()


@kernel()
def _references_at(p, times, out):
    """The reference stage's output at every time: ``out[k]`` (N + 1, NREF) at ``times[k]``,
    from the generic ``dispatch.reference`` that the integrator calls (equal to the run's to
    the last bit or two: LLVM may reorder the arithmetic differently in the two loops)."""
    for k in range(times.shape[0]):
        reference(p, times[k], out[k])


_ENTRY_POINTS: dict = {}   # layout of the arguments -> their compiled code


def _layout(value):
    """What numba's type of a parameter bundle depends on: the classes of its named tuples,
    its arrays' dtypes, dimensions and flags, its scalars' types; None for anything else."""
    if isinstance(value, np.ndarray):
        f = value.flags
        return value.dtype.str, value.ndim, f.c_contiguous, f.f_contiguous, f.writeable, \
            f.aligned
    if isinstance(value, tuple):
        items = tuple(_layout(v) for v in value)
        return None if None in items else (type(value), items)
    if isinstance(value, (bool, int, float)):
        return type(value)
    return None


def _compiled_for(*args):
    """The compiled code of :func:`_references_at` for ``args``, looked up by their layout
    (numba's own type resolution of a bundle costs 0.2 ms, more than the loop over a 10 s
    run's samples); the Python function under ``NUMBA_DISABLE_JIT``. A bundle from outside
    the package compiles for the process only (compile_cache.KernelCache)."""
    fn = _references_at
    if not hasattr(fn, "compile"):
        return fn
    key = _layout(args)
    entry = _ENTRY_POINTS.get(key)
    if entry is None:
        entry = fn.compile(tuple(fn.typeof_pyval(a) for a in args))
        if key is not None:
            _ENTRY_POINTS[key] = entry
    return entry


@kernel(forceinline=True)
def _reference(p, t, out):
    n = p.offsets.shape[0]
    leader_state(p.trajectory, t, out[0])
    formation_rows(p.offsets, out)
    if p.payload_row:  # from the leader's row before its own blend
        payload_row(out[0], p.payload_offset, p.drop, out[n])
        smooth_start_blend(t, p.payload_smooth_start, p.payload_start, out[n, L.R_PSI], out[n])
    if p.smooth_start > 0.0:
        for i in range(n):
            smooth_start_blend(t, p.smooth_start, p.start[i], p.start_yaw, out[i])


class FormationReference(Reference):
    """The paper's reference: leader trajectory plus constant formation offsets, with the
    optional smooth start from the quads' (and the payload's) initial state."""

    kind = "formation"
    label = "leader trajectory and circular formation (eqs. 3-7)"
    params_type = FormationParams

    def params(self, scenario, context):
        s = scenario
        offset, drop = payload_geometry(s)
        has_payload = get("plant", s.plant.model).has_payload
        # a plant without a payload (P1) has no payload start to blend from: its desired
        # payload position is the formation's
        duration = float(s.reference.smooth_start) if has_payload else 0.0
        start = payload_start(s, context) if duration > 0.0 else np.zeros(3)
        return FormationParams(trajectory=context["trajectory"],
                               offsets=np.ascontiguousarray(context["offsets"]),
                               smooth_start=float(s.reference.smooth_start),
                               start=np.ascontiguousarray(context["start_positions"],
                                                          dtype=float),
                               start_yaw=float(s.initial.quad_yaw),
                               payload_row=has_payload or bool(context.get("payload_row")),
                               payload_offset=np.ascontiguousarray(offset, dtype=float),
                               drop=drop, payload_smooth_start=duration,
                               payload_start=np.ascontiguousarray(start, dtype=float))

    def reference_kernel(self):
        return _reference


FORMATION = register(FormationReference())
