"""P2, a physically consistent cable plant (errata, cable plant; not in the paper).

A point-mass payload with its own six states hangs from N massless cables of rest length L,
each a stiff, tension-only spring-damper attached at the quads' centres of mass:

    T_i = max(0, k_c (d_i - L) + c_c d_i')  if d_i > L, else 0 (slack),

force ``+T_i e_i`` on quad i (``e_i`` the unit vector from the quad to the payload) and
``-sum_i T_i e_i - m_L g z`` on the payload, plus linear air drag and, optionally, a stiff,
damped ground contact at z = 0 with viscous friction, on which the payload starts at rest.
The quads have no ground contact.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from quadpayload.core import layout as L
from quadpayload.core.dispatch import environment_forces
from quadpayload.core.numerics import kernel
from quadpayload.core.plants.quadrotor import (
    TRIG_WIDTH,
    attitude_trig,
    initial_quad_states,
    quad_params,
    quads_derivative,
)
from quadpayload.core.stages import Diagnostic, Plant, register

CableParams = namedtuple("CableParams", [
    "n",            # quads
    "quad",         # QuadParams of every quad
    "has_payload",  # True: payload states follow the quads'
    "cable",        # CableLinks: cables, payload, ground
    "inv_ml",       # 1 / payload mass [1/kg]
])
CableLinks = namedtuple("CableLinks", [
    "length",       # cable rest length L [m]
    "kc", "cc",     # cable stiffness [N/m] and damping [N s/m]
    "drag",         # payload linear air drag [N s/m]
    "ground",       # payload ground contact at z = 0
    "kg", "cg",     # ground stiffness [N/m] and damping [N s/m]
    "mug",          # ground viscous friction [N s/m] (horizontal, while in contact)
    "ml", "g",      # payload mass [kg], gravity [m/s^2]
    "broken_at",    # (N,) when each cable breaks (faults) [s]; inf: it never does
])
CableWork = namedtuple("CableWork", ["trig", "fext", "tension", "pay_force"])


@kernel(inline="always")
def cable_pull(p, i, t, y, px, py, pz, vx, vy, vz):
    """Tension of cable ``i`` (p: :data:`CableLinks`) at time ``t`` [s] between quad i (its
    states in ``y``, layout.py) and the cable's end on the payload at ``(px, py, pz)`` [m],
    moving at ``(vx, vy, vz)`` [m/s]: ``(taut, T, ex, ey, ez)`` with
    ``T = max(0, k_c (d - L) + c_c d')`` [N] and ``e`` the unit vector from the quad to the
    end, when the cable is longer than L and not broken; else ``(False, 0, 0, 0, 0)``. The one
    tension-only cable law of the cable plant and the rigid plant."""
    b = L.NX * i
    dx = px - y[b + L.X]
    dy = py - y[b + L.Y]
    dz = pz - y[b + L.Z]
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d > p.length and t < p.broken_at[i]:
        ex, ey, ez = dx / d, dy / d, dz / d
        d_dot = (ex * (vx - y[b + L.XD]) + ey * (vy - y[b + L.YD])
                 + ez * (vz - y[b + L.ZD]))
        return True, max(0.0, p.kc * (d - p.length) + p.cc * d_dot), ex, ey, ez
    return False, 0.0, 0.0, 0.0, 0.0


@kernel(inline="always")
def ground_reaction(kg, cg, mug, z, vx, vy, vz):
    """Force [N] of the ground at z = 0 on a point in contact (its height ``z < 0`` [m], the
    caller tests it) moving at ``(vx, vy, vz)`` [m/s]: ``(-mu_g vx, -mu_g vy,
    max(0, -k_g z - c_g vz))``; stiffness ``kg`` [N/m], damping ``cg`` [N s/m], viscous
    friction ``mug`` [N s/m]."""
    return -mug * vx, -mug * vy, max(0.0, -kg * z - cg * vz)


@kernel(forceinline=True)
def cable_forces(t, y, p, fext, tension, payload_force):
    """Cable tensions [N], forces on the quads ``fext`` (N, 3) [N] and the total force on the
    payload ``payload_force`` (3,) [N] (cables, gravity, drag, ground) at time ``t`` [s];
    p: :data:`CableLinks`. A broken cable (``t >= p.broken_at[i]``) carries nothing."""
    n = fext.shape[0]
    off = L.NX * n
    px, py, pz = y[off], y[off + 1], y[off + 2]
    vx, vy, vz = y[off + 3], y[off + 4], y[off + 5]
    total_x = 0.0
    total_y = 0.0
    total_z = 0.0
    for i in range(n):
        taut, pull, ex, ey, ez = cable_pull(p, i, t, y, px, py, pz, vx, vy, vz)
        if taut:
            fext[i, 0] = pull * ex
            fext[i, 1] = pull * ey
            fext[i, 2] = pull * ez
            total_x += fext[i, 0]
            total_y += fext[i, 1]
            total_z += fext[i, 2]
        else:
            fext[i, 0] = 0.0
            fext[i, 1] = 0.0
            fext[i, 2] = 0.0
        tension[i] = pull
    drag = p.drag
    payload_force[0] = -total_x - drag * vx
    payload_force[1] = -total_y - drag * vy
    payload_force[2] = -total_z - drag * vz - p.ml * p.g
    if p.ground and pz < 0.0:
        gx, gy, gz = ground_reaction(p.kg, p.cg, p.mug, pz, vx, vy, vz)
        payload_force[2] += gz
        payload_force[0] += gx
        payload_force[1] += gy


@kernel()
def cable_potential_energy(y, p, n):
    """Elastic energy stored in the taut cables, sum of k_c (d_i - L)^2 / 2 [J] (p: CableLinks)."""
    off = L.NX * n
    energy = 0.0
    for i in range(n):
        b = L.NX * i
        d = math.sqrt((y[off] - y[b]) ** 2 + (y[off + 1] - y[b + 1]) ** 2
                      + (y[off + 2] - y[b + 2]) ** 2)
        if d > p.length:
            energy += 0.5 * p.kc * (d - p.length) ** 2
    return energy


@kernel(forceinline=True)
def _prepare(p, y, work):
    attitude_trig(y, p.n, work.trig)


@kernel(forceinline=True)
def _forces(p, t, y, u, work):
    cable_forces(t, y, p.cable, work.fext, work.tension, work.pay_force)


@kernel(forceinline=True)
def _derivative(p, env, t, y, u, work, dy):
    n = p.n
    cable_forces(t, y, p.cable, work.fext, work.tension, work.pay_force)
    environment_forces(env, t, y, work.fext, work.pay_force)
    quads_derivative(p.quad, y, work.trig, u, work.fext, n, dy)
    off = L.NX * n
    inv_ml = p.inv_ml
    for a in range(3):
        dy[off + a] = y[off + 3 + a]
        dy[off + 3 + a] = work.pay_force[a] * inv_ml


@kernel(forceinline=True)
def _diagnostics(p, y, u, work, out):
    for i in range(p.n):
        out[i, 0] = work.tension[i]


def cable_links(s) -> CableLinks:
    """The :data:`CableLinks` of scenario ``s``: its cables, payload, ground and cable faults."""
    broken_at = np.full(s.formation.n, np.inf)
    for fault in s.faults:
        if fault.kind == "cable":
            broken_at[fault.quad - 1] = min(broken_at[fault.quad - 1], fault.at)
    return CableLinks(
        length=float(s.cable.length), kc=float(s.cable.stiffness),
        cc=float(s.cable.damping), drag=float(s.payload.drag), ground=bool(s.ground.enabled),
        kg=float(s.ground.stiffness), cg=float(s.ground.damping),
        mug=float(s.ground.friction), ml=float(s.payload.mass),
        g=float(s.quadrotor.gravity), broken_at=broken_at)


class CablePlant(Plant):
    """P2: N quadrotors and a point-mass payload on elastic, tension-only cables."""

    kind = "cable"
    label = "P2, the cable plant"
    params_type = CableParams
    has_payload = True
    faults = ("cable",)
    forces_depend_on_inputs = False
    diagnostics = (Diagnostic("tension", units="N", long_name="cable tension"),)

    def params(self, scenario, context):
        s = scenario
        return CableParams(n=s.formation.n, quad=quad_params(s.quadrotor, s.plant),
                           has_payload=True, cable=cable_links(s), inv_ml=1.0 / s.payload.mass)

    def work(self, scenario, context):
        n = scenario.formation.n
        return CableWork(trig=np.zeros((n, TRIG_WIDTH)), fext=np.zeros((n, 3)),
                         tension=np.zeros(n), pay_force=np.zeros(3))

    def n_states(self, scenario):
        return L.NX * scenario.formation.n + L.NPAY

    def initial_states(self, scenario, context):
        """Quads as :func:`initial_quad_states`; the payload at ``initial.payload_position``
        or, where null, resting on the ground (the contact's static sink) under the quads'
        centroid."""
        s = scenario
        y0 = np.zeros(self.n_states(s))
        y0[:L.NX * s.formation.n] = initial_quad_states(s, context)
        off = L.NX * s.formation.n
        if s.initial.payload_position is not None:
            y0[off:off + 3] = s.initial.payload_position
        else:
            y0[off:off + 2] = np.asarray(context["start_positions"])[:, :2].mean(axis=0)
            if s.ground.enabled:
                y0[off + 2] = -s.payload.mass * s.quadrotor.gravity / s.ground.stiffness
        return y0

    def prepare_kernel(self):
        return _prepare

    def forces_kernel(self):
        return _forces

    def derivative_kernel(self):
        return _derivative

    def diagnostics_kernel(self):
        return _diagnostics


CABLE = register(CablePlant())
