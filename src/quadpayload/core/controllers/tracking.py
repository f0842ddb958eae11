"""Opt-in extensions of the paper's sliding-mode family that make the errors go to zero
(docs/controllers.md): a tilt feed-forward through a third-order command filter, integral
sliding surfaces, super-twisting, and anti-windup of every integral or adaptive state.

With the paper's surfaces the desired roll and pitch are zero, so a quad that must tilt to hold
its place against drag and the interconnection (or cable) force keeps a position error of
(a4/a2) times that tilt on s = 0 (errata R8). The extensions remove it in two ways:

- ``tracking: tilt``: the desired roll and pitch come from the horizontal force the quad must
  produce, ``u1 b3_h = m p''_d,h + K p'_d,h - F_ext_hat,h`` (eq. 1: ``m p'' = u1 b3 - K p' +
  F_ext - m g e_z``) under the thrust u1 it commands, rotated by the yaw into ``b3' =
  (cos(phi) sin(theta), s_y sin(phi), .)``, and passed through a third-order filter
  ``zeta''' = w^3 (zeta_raw - zeta) - 3 w^2 zeta' - 3 w zeta''`` (a triple pole at -w). Its
  states give zeta_d and its first two derivatives to the surfaces and the equivalent
  control, so s' = -eta s holds exactly.
- ``surface: integral``: ``s = a1 e' + a2 e + a3 e_zeta' + a4 e_zeta + a0 int(e)``; with a3 = 1
  the integral of the error obeys a quartic on s = 0, placed as a quadruple pole at -lambda.

The controller's own states (a slice of the closed-loop state) are laid out as
``[network weights | tilt filter (6 per quad) | integrals (4 per quad) | super-twisting (4 per
quad)]``; each block is empty where its option is off.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Literal

import numpy as np
from pydantic import Field

from quadpayload.config.fields import PositiveFloat, Section, quantity
from quadpayload.core import layout as L
from quadpayload.core.dispatch import plant_forces
from quadpayload.core.numerics import kernel
from quadpayload.core.plants.quadrotor import C_PSI, S_PSI, rotor_forces

FORCE_ESTIMATES = {"none": 0, "model": 1, "network": 2, "measured": 3}
NONE, MEASURED = FORCE_ESTIMATES["none"], FORCE_ESTIMATES["measured"]
TILT_STATES = 6         # phi_d, phi_d', phi_d'', theta_d, theta_d', theta_d'' per quad
EXTRA_STATES = 4        # one per surface (integral, super-twisting)
MIN_VERTICAL_SHARE = 0.2  # below this share of its weight the thrust sets no tilt
MAX_TILT_SINE = 0.8       # the desired tilt stays below asin(0.8) = 53 degrees


class TiltConfig(Section):
    """The tilt feed-forward of ``tracking: tilt``."""

    filter_rate: PositiveFloat = quantity(
        4.0, "rad/s", "w_f, the triple pole of the command filter that smooths the desired roll "
                      "and pitch (docs/controllers.md gives the stable range per plant)", le=200.0)
    force_estimate: Literal["none", "model", "network", "measured"] = Field(
        "none", description="the external force in the feed-forward: none (drag and desired "
                            "acceleration only), model (the known-dynamics SMC's own force), "
                            "network (the NSMC's residual estimate, network.mode: residual), "
                            "measured (a load cell's cable force, plants whose forces follow "
                            "from the state)")


class IntegralConfig(Section):
    """The integral term of ``surface: integral``."""

    z: bool = Field(False, description="an integral term on s1 (altitude) too")
    z_gain: PositiveFloat | None = quantity(
        None, "1/s^2", "a10, the integral gain of s1 (null: a12^2 / (4 a11), a double pole)")


class TwistingConfig(Section):
    """Gains of ``switching: super_twisting``: ``u_sw = k1 |s|^(1/2) sign(s) - v``,
    ``v' = -k2 sign(s)``. Left out, they follow Levant's choice (Int. J. Control 76, 2003,
    p. 926) ``k1 = 1.5 sqrt(C)``, ``k2 = 1.1 C`` with C the switching gain epsilon_k."""

    k1: PositiveFloat | None = quantity(None, "sqrt(unit of s)/s", "null: 1.5 sqrt(epsilon)")
    k2: PositiveFloat | None = quantity(None, "unit of s/s^2", "null: 1.1 epsilon")


# tilt: 1 with tracking: tilt; filter_rate: w_f [rad/s]; force_estimate: FORCE_ESTIMATES;
# z_tilt, z_int, z_st: offsets of the blocks in the controller's states; integral: 1 with
# surface: integral; integral_z: its s1 term; twisting: 1 with super-twisting, k1/k2 (4 each);
# anti_windup: stop the integral and adaptive states while a rotor command saturates; f_max:
# the rotor force limit [N] (inf with ideal actuators); b_over_d: the mixer's yaw factor [1/m]
ExtensionParams = namedtuple("ExtensionParams", [
    "tilt", "filter_rate", "force_estimate", "z_tilt", "integral", "integral_z", "z_int",
    "twisting", "k1", "k2", "z_st", "anti_windup", "f_max", "b_over_d", "n_states"])


def extension_work(n: int) -> dict[str, np.ndarray]:
    """Scratch of the extensions: desired attitude from the filter, integrals of the surfaces'
    errors, the errors themselves, the external force estimate, the last inputs."""
    return dict(att_d=np.zeros((n, TILT_STATES)), e_int=np.zeros((n, EXTRA_STATES)),
                e_surf=np.zeros((n, EXTRA_STATES)), force_hat=np.zeros((n, 3)),
                u_prev=np.zeros((n, 4)), st_v=np.zeros((n, EXTRA_STATES)))


EXTENSION_WORK_FIELDS = tuple(extension_work(1))


def n_extension_states(controller, n: int) -> int:
    """The extensions' share of a controller's states for N = ``n`` quads."""
    total = 0
    if getattr(controller, "tracking", "paper") == "tilt":
        total += TILT_STATES * n
    if getattr(controller, "surface", "paper") == "integral":
        total += EXTRA_STATES * n
    if getattr(controller, "switching", "") == "super_twisting":
        total += EXTRA_STATES * n
    return total


def extension_params(scenario, first_state: int, epsilon=(0.0,) * 4) -> ExtensionParams:
    """The extensions' bundle of ``scenario``: ``first_state`` is where their states start in
    the controller's (after the network weights); ``epsilon`` the switching gains that set the
    default super-twisting gains."""
    from quadpayload.core.stages import get

    c = scenario.controller
    n = scenario.formation.n
    tilt = getattr(c, "tracking", "paper") == "tilt"
    integral = getattr(c, "surface", "paper") == "integral"
    twisting = getattr(c, "switching", "") == "super_twisting"
    z = first_state
    z_tilt = z
    z += TILT_STATES * n if tilt else 0
    z_int = z
    z += EXTRA_STATES * n if integral else 0
    z_st = z
    z += EXTRA_STATES * n if twisting else 0
    tw = getattr(c, "twisting", None)
    k1 = tuple(1.5 * math.sqrt(e) if tw is None or tw.k1 is None else float(tw.k1)
               for e in epsilon)
    k2 = tuple(1.1 * e if tw is None or tw.k2 is None else float(tw.k2) for e in epsilon)
    q = scenario.quadrotor
    f_max = get("actuators", scenario.actuators.model).force_limit(scenario)
    return ExtensionParams(
        tilt=tilt, filter_rate=float(c.tilt.filter_rate) if tilt else 1.0,
        force_estimate=FORCE_ESTIMATES[c.tilt.force_estimate] if tilt else 0,
        z_tilt=z_tilt, integral=integral,
        integral_z=bool(integral and c.integral.z), z_int=z_int, twisting=twisting,
        k1=np.asarray(k1, dtype=float), k2=np.asarray(k2, dtype=float), z_st=z_st,
        anti_windup=bool(getattr(c, "anti_windup", True) and math.isfinite(f_max)),
        f_max=float(f_max),
        b_over_d=float(q.lift_coefficient / q.moment_factor), n_states=z - first_state)


@kernel(inline="always")
def load_extension_states(z, ep, n, work):
    """Copy the filter and integral states of every quad from ``z`` into ``work`` (zeros where
    an option is off, so the surfaces read one form)."""
    if ep.tilt:
        for i in range(n):
            b = ep.z_tilt + TILT_STATES * i
            for k in range(TILT_STATES):
                work.att_d[i, k] = z[b + k]
    if ep.integral:
        for i in range(n):
            b = ep.z_int + EXTRA_STATES * i
            for k in range(EXTRA_STATES):
                work.e_int[i, k] = z[b + k]
            if not ep.integral_z:
                work.e_int[i, 0] = 0.0
    if ep.twisting:
        for i in range(n):
            b = ep.z_st + EXTRA_STATES * i
            for k in range(EXTRA_STATES):
                work.st_v[i, k] = z[b + k]


@kernel(inline="always")
def twisting_term(s, v, k1, k):
    """The super-twisting part of bracket k: ``k1 |s|^(1/2) sign(s) - v`` (the bracket is
    subtracted from s', so s' = -eta s - k1 |s|^(1/2) sign(s) + v)."""
    root = math.sqrt(abs(s))
    return (k1[k] * root if s >= 0.0 else -k1[k] * root) - v


@kernel(inline="always")
def rotor_command_saturated(u_i, ep):
    """Whether one quad's commanded inputs ask a rotor for a force outside [0, f_max] (eq. 2
    inverted; ``ep`` has the mixer's ``b_over_d``): the condition under which integral and
    adaptive states stop (anti-windup)."""
    f1, f2, f3, f4 = rotor_forces(u_i, ep)
    lo = min(min(f1, f2), min(f3, f4))
    hi = max(max(f1, f2), max(f3, f4))
    return lo < 0.0 or hi > ep.f_max


@kernel(inline="always")
def _filter_rates(z, at, raw, w, z_rate):
    """Rates of one third-order command filter (a triple pole at -w) with states at ``at``."""
    z_rate[at] = z[at + 1]
    z_rate[at + 1] = z[at + 2]
    z_rate[at + 2] = w * w * w * (raw - z[at]) - 3.0 * w * w * z[at + 1] - 3.0 * w * z[at + 2]


@kernel(inline="always")
def desired_tilt(cs, ref, fx, fy, u1, qp):
    """Roll and pitch [rad] that give the horizontal force the quad must produce to follow
    ``ref`` with the external force (fx, fy) [N, world] under the thrust u1 [N] it commands
    (module docstring): ``u1 b3_h = m p''_d,h + K p'_d,h - F_ext,h``, rotated by the yaw."""
    m = qp.m
    ax = m * ref[L.R_ACC] + qp.k1 * ref[L.R_VEL] - fx
    ay = m * ref[L.R_ACC + 1] + qp.k2 * ref[L.R_VEL + 1] - fy
    thrust = max(u1, MIN_VERTICAL_SHARE * m * qp.g)
    c = cs[C_PSI]
    s = cs[S_PSI]
    bx = (c * ax + s * ay) / thrust
    by = (-s * ax + c * ay) / thrust
    # b3' = (cos(phi) sin(theta), s_y sin(phi), cos(phi) cos(theta)) (R2: s_y = -1 is the ZYX
    # rotation, exact at any yaw; the printed +1 only at zero yaw)
    sphi = min(max(qp.s_y * by, -MAX_TILT_SINE), MAX_TILT_SINE)
    phi = math.asin(sphi)
    sth = min(max(bx / math.cos(phi), -MAX_TILT_SINE), MAX_TILT_SINE)
    return phi, math.asin(sth)


@kernel(inline="always")
def extension_rates(meas, trig, ref, z, s, ep, qp, work, u, n, z_rate):
    """Rates of the extensions' states after the inputs ``u`` are known: the command filters
    (from ``work.force_hat``), the integrals of the surfaces' errors, the super-twisting
    states; the integral and twisting states stop while a rotor command saturates. Returns
    nothing; ``work.u_prev`` keeps ``u`` for the next evaluation."""
    for i in range(n):
        hold = ep.anti_windup and rotor_command_saturated(u[i], ep)
        if ep.tilt:
            phi, theta = desired_tilt(trig[i], ref[i], work.force_hat[i, 0],
                                      work.force_hat[i, 1], u[i, 0], qp)
            b = ep.z_tilt + TILT_STATES * i
            _filter_rates(z, b, phi, ep.filter_rate, z_rate)
            _filter_rates(z, b + 3, theta, ep.filter_rate, z_rate)
        if ep.integral:
            b = ep.z_int + EXTRA_STATES * i
            for k in range(EXTRA_STATES):
                z_rate[b + k] = 0.0 if hold else work.e_surf[i, k]
            if not ep.integral_z:
                z_rate[b] = 0.0
        if ep.twisting:
            b = ep.z_st + EXTRA_STATES * i
            for k in range(EXTRA_STATES):
                sk = s[i, k]
                sign = 1.0 if sk > 0.0 else (-1.0 if sk < 0.0 else 0.0)
                z_rate[b + k] = 0.0 if hold else -ep.k2[k] * sign
        for k in range(4):
            work.u_prev[i, k] = u[i, k]


@kernel(inline="always")
def clear_force_estimate(work, n):
    for i in range(n):
        for a in range(3):
            work.force_hat[i, a] = 0.0


@kernel(inline="always")
def copy_force_estimate(fext, work, n):
    """The external force of a model or a load cell as the feed-forward's estimate."""
    for i in range(n):
        for a in range(3):
            work.force_hat[i, a] = fext[i, a]



@kernel(inline="always")
def state_force_estimate(ep, plant, t, meas, u, plant_work, work, n):
    """The feed-forward's force estimate where it needs no model of the controller's own: a
    load cell's reading (``measured``: the plant's force at the measured state, on a plant
    whose forces follow from the state) or nothing (``none``); other estimates are left as the
    controller set them."""
    if ep.force_estimate == MEASURED:
        plant_forces(plant, t, meas, u, plant_work)
        copy_force_estimate(plant_work.fext, work, n)
    elif ep.force_estimate == NONE:
        clear_force_estimate(work, n)
