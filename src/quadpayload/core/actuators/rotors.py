"""``actuators.model: rotors``: four rotor forces per quad, with limits and a first-order lag.

The controller's inputs u of every quad are allocated to four rotor forces through eq. 2,

    u1 = F1 + F2 + F3 + F4,  u2 = F4 - F2,  u3 = F3 - F1,  u4 = (d/b)(-F1 + F2 - F3 + F4),

within ``[0, f_max]`` each (``actuators.saturation``):

- ``clip``: eq. 2 inverted exactly, then each rotor clipped to its limits;
- ``priority``: roll and pitch first, then the collective thrust, and yaw gives way first.
  This is the order of PX4's sequential desaturation of its control allocation, solved here in
  closed form for eq. 2: the rotor pairs (1, 3) and (2, 4) carry u3 and u2 as differences
  about their means a = (F1 + F3)/2 and c = (F2 + F4)/2; u2 and u3 are kept when each is at most
  f_max (otherwise clipped to +-f_max), u1 = 2 (a + c) is kept when the pairs' ranges allow it
  (otherwise clipped to them), and of u4 (c - a) the rotors get what the two leave.

Each rotor's force F is a state of the loop, lagging its command: dF/dt = (F_cmd - F)/tau, with
``time_constant_up`` while it rises and ``time_constant_down`` while it falls. The plant gets the
inputs that the produced forces make through eq. 2. The rotors start at the hover trim (each
quad's share of the hover load, a quarter per rotor): the quads have no ground contact.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Literal

import numpy as np
from pydantic import Field

from quadpayload.config.fields import PositiveFloat, quantity
from quadpayload.config.parts import ActuatorsConfig
from quadpayload.core.numerics import kernel
from quadpayload.core.plants.quadrotor import rotor_forces, rotor_inputs
from quadpayload.core.stages import Actuators, Diagnostic, get, register

RotorsParams = namedtuple("RotorsParams", [
    "n",            # quads
    "f_max",        # force limit of one rotor [N]
    "b_over_d",     # eq. 2: b/d [1/m] (lift over moment coefficient)
    "d_over_b",     # and d/b [m]
    "inv_tau_up",   # 1 / time constant while a rotor's force rises [1/s]
    "inv_tau_down",  # 1 / time constant while it falls [1/s]
    "priority",     # True: the priority allocation; False: clip each rotor
    "fault_at",     # (N, 4) when each rotor loses efficiency (faults) [s]; inf: never
    "efficiency",   # (N, 4) the share of its force a rotor makes from then on
])

ROTORS = ("F1", "F2", "F3", "F4")
N_ROTORS = 4


@kernel(inline="always")
def _limit(f, f_max):
    return min(max(f, 0.0), f_max)


@kernel(inline="always")
def clip_allocation(u, p):
    """Rotor forces F1..F4 [N] of one quad's inputs ``u`` (4,): eq. 2 inverted, each force
    clipped to [0, p.f_max]."""
    f1, f2, f3, f4 = rotor_forces(u, p)
    fm = p.f_max
    return _limit(f1, fm), _limit(f2, fm), _limit(f3, fm), _limit(f4, fm)


@kernel(inline="always")
def priority_allocation(u, p):
    """Rotor forces F1..F4 [N] in [0, p.f_max] of one quad's inputs ``u`` (4,): u2 and u3
    first, then u1, then u4 (see the module docstring). Where eq. 2's inverse lies within the
    limits it is returned unchanged."""
    fm = p.f_max
    r = min(max(u[1], -fm), fm)     # F4 - F2
    q = min(max(u[2], -fm), fm)     # F3 - F1
    hr = 0.5 * abs(r)
    hq = 0.5 * abs(q)
    # the pair means a = (F1 + F3)/2 in [hq, fm - hq], c = (F2 + F4)/2 in [hr, fm - hr], and
    # a + c = u1/2: thrust within what the pairs' ranges allow
    s = min(max(0.5 * u[0], hq + hr), 2.0 * fm - hq - hr)
    half_d = 0.5 * (u[3] * p.b_over_d)  # c - a of eq. 2's u4
    a = 0.5 * (s - half_d)
    c = 0.5 * (s + half_d)
    # yaw: c within what keeps both pairs in range at this thrust; a moves by as much the other
    # way, so a + c stays s
    c_new = min(max(c, max(hr, s - (fm - hq))), min(fm - hr, s - hq))
    a += c - c_new
    # the limits once more: a rounding error of the shift never leaves a force outside them
    return (_limit(a - 0.5 * q, fm), _limit(c_new - 0.5 * r, fm), _limit(a + 0.5 * q, fm),
            _limit(c_new + 0.5 * r, fm))


@kernel(inline="always")
def allocate(u, p):
    """The rotor forces F1..F4 [N] that the saturation policy of ``p`` commands for ``u``."""
    if p.priority:
        return priority_allocation(u, p)
    return clip_allocation(u, p)


@kernel(inline="always")
def _lag(f_cmd, f, p):
    """dF/dt [N/s] of a rotor at force ``f`` commanded ``f_cmd``."""
    return (f_cmd - f) * (p.inv_tau_up if f_cmd > f else p.inv_tau_down)


@kernel(inline="always")
def _made(f, f_max, t, p, i, k):
    """The force rotor k of quad i makes [N]: its lagged force within the limits, times its
    efficiency once a fault has struck it."""
    f = _limit(f, f_max)
    if t >= p.fault_at[i, k]:
        f *= p.efficiency[i, k]
    return f


@kernel(forceinline=True)
def _actuate(p, t, u_cmd, x, work, u, x_rate):
    fm = p.f_max
    for i in range(p.n):
        b = N_ROTORS * i
        c1, c2, c3, c4 = allocate(u_cmd[i], p)
        x_rate[b] = _lag(c1, x[b], p)
        x_rate[b + 1] = _lag(c2, x[b + 1], p)
        x_rate[b + 2] = _lag(c3, x[b + 2], p)
        x_rate[b + 3] = _lag(c4, x[b + 3], p)
        # the force a rotor makes never leaves its limits (the integrator's stages might)
        u1, u2, u3, u4 = rotor_inputs(_made(x[b], fm, t, p, i, 0), _made(x[b + 1], fm, t, p, i, 1),
                                      _made(x[b + 2], fm, t, p, i, 2),
                                      _made(x[b + 3], fm, t, p, i, 3), p)
        u[i, 0] = u1
        u[i, 1] = u2
        u[i, 2] = u3
        u[i, 3] = u4


@kernel(forceinline=True)
def _diagnostics(p, t, u_cmd, x, work, u, out):
    fm = p.f_max
    for i in range(p.n):
        b = N_ROTORS * i
        c1, c2, c3, c4 = allocate(u_cmd[i], p)
        row = out[i]
        row[0] = c1
        row[1] = c2
        row[2] = c3
        row[3] = c4
        for k in range(N_ROTORS):
            row[4 + k] = _made(x[b + k], fm, t, p, i, k)
            row[8 + k] = 1.0 if (row[k] <= 0.0 or row[k] >= fm) else 0.0
            row[12 + k] = u_cmd[i, k]


def lags(scenario) -> tuple[tuple[str, float], tuple[str, float]]:
    """(key, value [s]) of the rotors' time constants while a force rises and while it falls:
    ``time_constant_up`` / ``time_constant_down`` where given, else ``time_constant``."""
    a = scenario.actuators
    up = ("time_constant_up", a.time_constant_up) if a.time_constant_up is not None \
        else ("time_constant", a.time_constant)
    down = ("time_constant_down", a.time_constant_down) if a.time_constant_down is not None \
        else ("time_constant", a.time_constant)
    return up, down


def hover_share(scenario) -> float:
    """Each quad's share of the hover load [N] on the plant in use (Plant.hover_thrust)."""
    return float(get("plant", scenario.plant.model).hover_thrust(scenario))


def force_limit(scenario) -> float:
    """f_max [N] of one rotor: ``actuators.f_max``, or ``thrust_to_weight`` times a quarter of
    the quad's hover share."""
    a = scenario.actuators
    if a.f_max is not None:
        return float(a.f_max)
    return float(a.thrust_to_weight) * hover_share(scenario) / N_ROTORS


class RotorsConfig(ActuatorsConfig):
    """``actuators`` with ``model: rotors``: the force limit of every model, then the rotors'
    saturation policy and lags."""

    saturation: Literal["priority", "clip"] = Field(
        "priority", description="rotors: priority keeps roll/pitch, then thrust, and gives up "
                                "yaw first; clip clips each rotor")
    time_constant: PositiveFloat = quantity(0.05, "s", "rotors: first-order lag of a rotor's "
                                                       "force (PX4's simulated quad: 0.05 s), "
                                                       ">= 2 sim.dt")
    time_constant_up: PositiveFloat | None = quantity(
        None, "s", "rotors: the lag while a rotor's force rises (null: time_constant)")
    time_constant_down: PositiveFloat | None = quantity(
        None, "s", "rotors: the lag while a rotor's force falls (null: time_constant)")


class Rotors(Actuators):
    """Four rotor forces per quad: allocation with limits (eq. 2), first-order lag."""

    kind = "rotors"
    section = RotorsConfig
    label = "rotor forces with limits and lag (eq. 2)"
    params_type = RotorsParams
    saturates = True
    faults = ("rotor",)
    diagnostics = (
        Diagnostic("rotor_force_cmd", N_ROTORS, units="N", dim="rotor", coords=ROTORS,
                   long_name="rotor forces commanded, after the saturation policy"),
        Diagnostic("rotor_force", N_ROTORS, units="N", dim="rotor", coords=ROTORS,
                   long_name="rotor forces produced (the lagged states)"),
        Diagnostic("rotor_saturated", N_ROTORS, units="1", dim="rotor", coords=ROTORS,
                   long_name="1 where the commanded rotor force is at 0 or f_max", flag=True),
        Diagnostic("u_cmd", 4, units="N, N, N, N m", dim="input",
                   coords=("u1", "u2", "u3", "u4"),
                   long_name="the controller's inputs, before the rotors"),
    )

    def params(self, scenario, context):
        s = scenario
        (_, up), (_, down) = lags(s)
        q = s.quadrotor
        fault_at = np.full((s.formation.n, N_ROTORS), np.inf)
        efficiency = np.ones((s.formation.n, N_ROTORS))
        for fault in s.faults:
            if fault.kind == "rotor":
                i, k = fault.quad - 1, fault.rotor - 1
                if fault.at < fault_at[i, k]:
                    fault_at[i, k], efficiency[i, k] = fault.at, fault.efficiency
        return RotorsParams(n=s.formation.n, f_max=force_limit(s),
                            b_over_d=float(q.lift_coefficient / q.moment_factor),
                            d_over_b=float(q.moment_factor / q.lift_coefficient),
                            inv_tau_up=1.0 / up,
                            inv_tau_down=1.0 / down,
                            priority=s.actuators.saturation == "priority",
                            fault_at=fault_at, efficiency=efficiency)

    def n_states(self, scenario):
        return N_ROTORS * scenario.formation.n

    def initial_states(self, scenario, context):
        """Every rotor at a quarter of its quad's hover share (N)."""
        return np.full(self.n_states(scenario), hover_share(scenario) / N_ROTORS)

    def force_limit(self, scenario):
        return force_limit(scenario)

    def check_scenario(self, scenario):
        """Refuse rotors that cannot hold the hover load (f_max at most a quarter of the hover
        share: no authority left to climb or tilt) and lags shorter than two integrator steps
        (RK4 resolves a lag of tau >= 2 dt to 5e-4 per step; at tau = dt the error is 2 % per
        step, and beyond tau = dt / 2.785 the lag's step is unstable)."""
        s = scenario
        a = s.actuators
        share = hover_share(s)
        if a.f_max is not None and N_ROTORS * a.f_max <= share:
            raise ValueError(
                f"actuators.f_max: {a.f_max:g} N per rotor cannot hold the hover load of "
                f"{share:.4g} N per quad on plant {s.plant.model}; allowed: f_max > "
                f"{share / N_ROTORS:.4g} N")
        if s.sim.integrator != "rk4":
            return
        floor = 2.0 * s.sim.dt
        for key, tau in lags(s):
            if tau < floor:
                raise ValueError(
                    f"actuators.{key}: {tau:g} s is shorter than 2 sim.dt = {floor:g} s, too "
                    f"short a lag for the RK4 step; allowed: >= {floor:g} s (or a smaller "
                    f"sim.dt)")

    def actuate_kernel(self):
        return _actuate

    def diagnostics_kernel(self):
        return _diagnostics


ROTORS_PART = register(Rotors())
