"""Sliding surfaces, eqs. 12-13, with the channel pairing of errata R7 and the gains of R8: the
pieces that the three controllers of section 3 share (configuration keys, parameter bundle,
scratch arrays, the law's input step and the logged diagnostics).

Channel pairing (R7): by default s2 <-> (y, phi, u2) and s3 <-> (x, theta, u3), keeping the
paper's input numbering; the printed pairing s2 <-> (x, phi, u2), s3 <-> (y, theta, u3) is a
switch. The angle of s2 is always phi (driven by u2), that of s3 always theta (u3); only the
position axes swap.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from quadpayload.config.fields import NonNegFloat, Number, PositiveFloat, Section, quantity
from quadpayload.config.parts import ControllerSection
from quadpayload.config.schema import NominalParams
from quadpayload.config.tunable import Tunable
from quadpayload.core import layout as L
from quadpayload.core.controllers.surface_gains import surface_coefficients
from quadpayload.core.controllers.tracking import (
    EXTENSION_WORK_FIELDS,
    IntegralConfig,
    TiltConfig,
    extension_work,
    load_extension_states,
)
from quadpayload.core.numerics import kernel
from quadpayload.core.plants.quadrotor import affine_terms, omega_r, quad_params
from quadpayload.core.stages import Diagnostic, get

GAIN_PROFILES = {"default": 5.0, "paper-magnitudes": 50.0}
EtaLike = PositiveFloat | tuple[PositiveFloat, PositiveFloat, PositiveFloat, PositiveFloat]
EpsLike = NonNegFloat | tuple[NonNegFloat, NonNegFloat, NonNegFloat, NonNegFloat]


class SurfaceGains(Section):
    """Overrides of the surface coefficients of eq. 13 (left out: a11 = a12 = a41 = a42 = 2 as
    in section 4; a21..a24, a31..a34 from lambda by errata R8). a11, a12, a41, a42 must be > 0:
    on s1 = 0 (s4 = 0) the error obeys e' = -(a12/a11) e, and u1, u4 divide by a11, a41."""

    a11: PositiveFloat | None = quantity(None, "1", "coefficient of e_z' in s1 (null: 2)")
    a12: PositiveFloat | None = quantity(None, "1/s", "coefficient of e_z in s1 (null: 2)")
    a21: Number | None = quantity(None, "rad/m", "coefficient of the position error rate in s2 "
                                                 "(null: R8)")
    a22: Number | None = quantity(None, "rad/(m s)", "coefficient of the position error in s2 "
                                                     "(null: R8)")
    a23: Number | None = quantity(None, "1", "coefficient of e_phi' in s2 (null: R8)")
    a24: Number | None = quantity(None, "1/s", "coefficient of e_phi in s2 (null: R8)")
    a31: Number | None = quantity(None, "rad/m", "coefficient of the position error rate in s3 "
                                                 "(null: R8)")
    a32: Number | None = quantity(None, "rad/(m s)", "coefficient of the position error in s3 "
                                                     "(null: R8)")
    a33: Number | None = quantity(None, "1", "coefficient of e_theta' in s3 (null: R8)")
    a34: Number | None = quantity(None, "1/s", "coefficient of e_theta in s3 (null: R8)")
    a10: PositiveFloat | None = quantity(None, "1/s^2", "integral gain of s1 (surface: "
                                                        "integral; null: integral.z_gain)")
    a20: Number | None = quantity(None, "rad/(m s^2)", "integral gain of s2 (surface: "
                                                       "integral; null: the quadruple pole)")
    a30: Number | None = quantity(None, "rad/(m s^2)", "integral gain of s3 (surface: "
                                                       "integral; null: the quadruple pole)")
    a41: PositiveFloat | None = quantity(None, "1", "coefficient of e_psi' in s4 (null: 2)")
    a42: PositiveFloat | None = quantity(None, "1/s", "coefficient of e_psi in s4 (null: 2)")


class SurfaceControllerConfig(ControllerSection):
    """Keys shared by the controllers built on the sliding surfaces of eq. 13."""

    gains: Literal["default", "paper-magnitudes"] = Field(
        "default", description="R9: eta = eps = 5 (default) or 50 (paper-magnitudes)")
    eta: EtaLike | None = quantity(None, "1/s", "reaching gains eta_1..4 (s' = -eta s); one "
                                                "number for all four; null: the gain profile")
    lambda_: PositiveFloat = quantity(0.7, "1/s", "R8 triple-pole location", alias="lambda",
                                      le=100.0)
    surfaces: SurfaceGains = SurfaceGains()
    pairing: Literal["standard", "paper"] = Field(
        "standard", description="R7: s2 <-> (y, phi, u2), s3 <-> (x, theta, u3), or the printed "
                                "s2 <-> (x, phi, u2), s3 <-> (y, theta, u3)")
    nominal: NominalParams = NominalParams()
    tracking: Literal["paper", "tilt"] = Field(
        "paper", description="paper: desired roll and pitch zero (eq. 13); tilt: from the force "
                             "the quad must produce, through a command filter (controller.tilt)")
    tilt: TiltConfig = TiltConfig()
    surface: Literal["paper", "integral"] = Field(
        "paper", description="paper: the surfaces of eq. 13; integral: an integral of the "
                             "position error in s2, s3 (and s1 with integral.z), the coupled "
                             "gains a quadruple pole at -lambda")
    integral: IntegralConfig = IntegralConfig()
    anti_windup: bool = Field(True, description="stop the integral, super-twisting and "
                                                "adaptive states while a rotor command "
                                                "saturates (rotor actuators only)")

    # the force estimates of the tilt feed-forward this controller can give
    force_estimates: ClassVar[tuple[str, ...]] = ("none", "measured")
    # the search space of ``quadpayload tune`` (config/tunable.py): the poles of the coupled
    # surfaces, one reaching gain for all four surfaces (null: the default profile's 5), the
    # altitude surface's pole a12/a11 (a11 = 2) and the tilt filter
    tunable: ClassVar[tuple[Tunable, ...]] = (
        Tunable("lambda", 0.2, 3.0, log=True),
        Tunable("eta", 1.0, 50.0, log=True, unset=GAIN_PROFILES["default"]),
        Tunable("surfaces.a12", 0.5, 8.0, log=True, unset=2.0),
        Tunable("tilt.filter_rate", 1.0, 20.0, log=True, when={"tracking": ("tilt",)}),
    )

    def gain_vector(self, which: str) -> tuple[float, float, float, float]:
        """eta (or epsilon, where the controller has it) as four floats, from the gain profile
        where the key is left out."""
        value = getattr(self, which, None)
        if value is None:
            value = GAIN_PROFILES[self.gains]
        if isinstance(value, (int, float)):
            return (float(value),) * 4
        return tuple(float(v) for v in value)

    @classmethod
    def check_scenario(cls, scenario) -> None:
        """The coupled-surface gains exist and are Hurwitz for this plant and leader (R7, R8);
        the tilt feed-forward's force estimate exists for this controller and plant."""
        from quadpayload.config.scenario import ScenarioError

        surface_coefficients(scenario)
        c = scenario.controller
        if c.tracking != "tilt":
            return
        est = c.tilt.force_estimate
        if est not in cls.force_estimates:
            raise ScenarioError(
                f"controller.tilt.force_estimate: {est!r} is not available to controller "
                f"{c.kind!r}; allowed: {', '.join(repr(e) for e in cls.force_estimates)}")
        if est == "measured" and get("plant", scenario.plant.model).forces_depend_on_inputs:
            raise ScenarioError(
                f"controller.tilt.force_estimate: 'measured' needs a plant whose forces follow "
                f"from the state (a load cell on a cable); plant.model "
                f"{scenario.plant.model!r} has none; allowed there: 'none', 'model' "
                f"(smc_known)")


# surface coefficients a_kj of eq. 13 (a13 = a14 = a43 = a44 = 0 are not stored), the reaching
# gains eta_k and the channel pairing (R7: 0 standard, 1 paper)
# a10, a20, a30: the integral gains (zero with surface: paper); extended: the surfaces read a
# desired attitude or integrals (tracking: tilt, surface: integral), else the paper's forms
SurfaceParams = namedtuple("SurfaceParams", [
    "pairing", "a10", "a11", "a12", "a20", "a21", "a22", "a23", "a24", "a30", "a31", "a32",
    "a33", "a34", "a41", "a42", "eta1", "eta2", "eta3", "eta4", "extended"])

_F = ("f1", "f2", "f3", "f4", "f5", "f6")
_S = ("s1", "s2", "s3", "s4")
SURFACE_DIAGNOSTICS = (
    Diagnostic("s", 4, long_name="sliding surfaces (eq. 13)", dim="surface", coords=_S),
    Diagnostic("f_true", 6, long_name="plant's f1..f6 (eq. 11, surface order)", dim="output",
               coords=_F),
    Diagnostic("f_model", 6, long_name="controller's f1..f6: true (SMC known), nominal (SMC "
                                       "unknown), network estimate (NSMC)",
               dim="output", coords=_F),
    Diagnostic("lumped_true", 4, long_name="a11 f1, a21 f2 + a23 f3, a31 f4 + a33 f5, a41 f6",
               dim="surface", coords=_S),
    Diagnostic("lumped_model", 4, long_name="the controller's model of the lumped terms",
               dim="surface", coords=_S),
    Diagnostic("theta_hat_norm", 6, long_name="||theta_hat_k|| (Fig. 32)", dim="output",
               coords=_F),
    Diagnostic("lyapunov", long_name="V of eq. 16: sum s_k^2 / 2"),
    Diagnostic("weight_energy", long_name="sum ||theta_hat_k||^2 / (2 gamma); eq. 28 needs the "
                                          "unknown ideal weights, so this is logged instead"),
)
# column offsets of SURFACE_DIAGNOSTICS in a controller's row
D_S, D_F_TRUE, D_F_MODEL, D_LUMP_TRUE, D_LUMP_MODEL, D_THNORM, D_VSURF, D_VWEIGHT = (
    0, 4, 10, 16, 20, 24, 30, 31)


def surface_params(s) -> SurfaceParams:
    """The surface bundle of scenario ``s`` (whose controller has the surface keys)."""
    a = surface_coefficients(s)
    eta = s.controller.gain_vector("eta")
    return SurfaceParams(
        pairing=0 if s.controller.pairing == "standard" else 1,
        **{k: float(a[k]) for k in SurfaceParams._fields if k.startswith("a")},
        eta1=eta[0], eta2=eta[1], eta3=eta[2], eta4=eta[3],
        extended=s.controller.tracking == "tilt" or s.controller.surface == "integral")


def nominal_quad(s):
    """The controller's nominal quadrotor bundle: the plant's, with ``controller.nominal``'s
    fields replaced (parameter mismatch)."""
    changes = {k: v for k, v in s.controller.nominal.model_dump().items() if v is not None}
    return quad_params(s.quadrotor.model_copy(update=changes), s.plant)


def surface_work(n: int) -> dict[str, np.ndarray]:
    """Scratch arrays of every surface controller: errors, s, brackets, its model f, and those
    of the extensions (tracking.py)."""
    return dict(e_pos=np.zeros((n, 3)), e_vel=np.zeros((n, 3)), s=np.zeros((n, 4)),
                brk=np.zeros((n, 4)), fmodel=np.zeros((n, 6)), **extension_work(n))


SURFACE_WORK_FIELDS = ("e_pos", "e_vel", "s", "brk", "fmodel") + EXTENSION_WORK_FIELDS


@kernel(inline="always")
def position_axis(channel, pairing):
    """World axis (0 = x, 1 = y) of the position in surface s2 (channel 0) or s3 (channel 1)."""
    if pairing == 0:
        return 1 if channel == 0 else 0
    return 0 if channel == 0 else 1


@kernel(inline="always")
def surface_order(f_z, f_y, f_phi, f_x, f_theta, f_psi, pairing):
    """Physical drift terms -> f1..f6 in the order of the surfaces (R7 pairing)."""
    if pairing == 0:
        return f_z, f_y, f_phi, f_x, f_theta, f_psi
    return f_z, f_x, f_phi, f_y, f_theta, f_psi


@kernel(inline="always")
def tracking_errors(y, refs, n, e_pos, e_vel):
    """Position and velocity errors, desired - actual (docs/conventions.md), for every quad
    [m, m/s]."""
    for i in range(n):
        b = L.NX * i
        for a in range(3):
            e_pos[i, a] = refs[i, L.R_POS + a] - y[b + a]
            e_vel[i, a] = refs[i, L.R_VEL + a] - y[b + 6 + a]


@kernel(inline="always")
def _paper_coupled(q, ref, e_pos, e_vel, ax, ang, a1, a2, a3, a4, eta):
    """Surface s2 or s3 of eq. 13 with zero desired roll and pitch, and its bracket."""
    e_ang = -q[ang]
    e_ang_dot = -q[ang + 6]
    s = a1 * e_vel[ax] + a2 * e_pos[ax] + a3 * e_ang_dot + a4 * e_ang
    b = a1 * ref[L.R_ACC + ax] + a2 * e_vel[ax] + a4 * e_ang_dot + eta * s
    return s, b


@kernel(inline="always")
def _coupled(q, ref, e_pos, e_vel, ax, ang, att, a0, a1, a2, a3, a4, eta, e_int):
    """Surface s2 or s3 of eq. 13 and its bracket (see :func:`surfaces_and_brackets`);
    ``att`` = (zeta_d, zeta_d', zeta_d'') the desired angle and its rates."""
    e_ang = att[0] - q[ang]
    e_ang_dot = att[1] - q[ang + 6]
    s = a1 * e_vel[ax] + a2 * e_pos[ax] + a3 * e_ang_dot + a4 * e_ang + a0 * e_int
    b = (a1 * ref[L.R_ACC + ax] + a2 * e_vel[ax] + a3 * att[2] + a4 * e_ang_dot
         + a0 * e_pos[ax] + eta * s)
    return s, b


@kernel(inline="always")
def surfaces_and_brackets(q, ref, e_pos, e_vel, sp, att_d, e_int, out_s, out_b, out_e):
    """Surfaces s1..s4 (eq. 13) of one quad and the f-free parts of the brackets of eq. 15.

    ``out_b[k]`` holds everything inside the brace of u_k except the terms with f:
    ``b1 = a11 z''_d + a12 e_z' + a10 e_z + eta1 s1``,
    ``b2 = a21 p''_d + a22 e_p' + a23 zeta''_d + a24 e_zeta' + a20 e_p + eta2 s2`` (likewise
    b3), ``b4 = a41 psi''_d + a42 e_psi' + eta4 s4`` (errata, a41 in u4). Errors are desired -
    actual. The desired roll and pitch ``att_d`` = (phi_d, phi_d', phi_d'', theta_d, ...) are
    zero with the paper's tracking (tracking.py gives them otherwise); ``e_int`` the integrals
    of the surfaces' position errors (zero with the paper's surfaces), ``out_e`` receives those
    errors (e_z, e_p of s2, e_p of s3, 0), whose integrals ``e_int`` are.
    """
    pairing = sp.pairing
    ax2 = position_axis(0, pairing)
    ax3 = position_axis(1, pairing)
    e_psi = ref[L.R_PSI] - q[L.PSI]
    e_psi_dot = ref[L.R_PSID] - q[L.PSID]
    out_s[3] = sp.a41 * e_psi_dot + sp.a42 * e_psi
    out_b[3] = sp.a41 * ref[L.R_PSIDD] + sp.a42 * e_psi_dot + sp.eta4 * out_s[3]
    if not sp.extended:
        # the paper's surfaces: zero desired roll and pitch, no integrals
        out_s[0] = sp.a11 * e_vel[2] + sp.a12 * e_pos[2]
        out_b[0] = sp.a11 * ref[L.R_ACC + 2] + sp.a12 * e_vel[2] + sp.eta1 * out_s[0]
        out_s[1], out_b[1] = _paper_coupled(q, ref, e_pos, e_vel, ax2, L.PHI, sp.a21, sp.a22,
                                            sp.a23, sp.a24, sp.eta2)
        out_s[2], out_b[2] = _paper_coupled(q, ref, e_pos, e_vel, ax3, L.THETA, sp.a31, sp.a32,
                                            sp.a33, sp.a34, sp.eta3)
        return
    out_s[0] = sp.a11 * e_vel[2] + sp.a12 * e_pos[2] + sp.a10 * e_int[0]
    out_b[0] = (sp.a11 * ref[L.R_ACC + 2] + sp.a12 * e_vel[2] + sp.a10 * e_pos[2]
                + sp.eta1 * out_s[0])
    out_s[1], out_b[1] = _coupled(q, ref, e_pos, e_vel, ax2, L.PHI, att_d[0:3], sp.a20,
                                  sp.a21, sp.a22, sp.a23, sp.a24, sp.eta2, e_int[1])
    out_s[2], out_b[2] = _coupled(q, ref, e_pos, e_vel, ax3, L.THETA, att_d[3:6], sp.a30,
                                  sp.a31, sp.a32, sp.a33, sp.a34, sp.eta3, e_int[2])
    out_e[0] = e_pos[2]
    out_e[1] = e_pos[ax2]
    out_e[2] = e_pos[ax3]
    out_e[3] = 0.0


@kernel(inline="always")
def all_surfaces(y, ref, sp, ep, z, work, n):
    """Errors, surfaces and brackets of every quad into ``work`` (a surface controller's), with
    the extensions' states ``z`` (bundle ``ep``, tracking.py) read first."""
    load_extension_states(z, ep, n, work)
    tracking_errors(y, ref, n, work.e_pos, work.e_vel)
    for i in range(n):
        surfaces_and_brackets(y[L.NX * i: L.NX * i + L.NX], ref[i], work.e_pos[i],
                              work.e_vel[i], sp, work.att_d[i], work.e_int[i], work.s[i],
                              work.brk[i], work.e_surf[i])


@kernel(inline="always")
def lumped(f, sp, k):
    """Lumped dynamics seen by surface k (0-based): a11 f1, a21 f2 + a23 f3, a31 f4 + a33 f5,
    a41 f6 (errata R12, identifiability)."""
    if k == 0:
        return sp.a11 * f[0]
    if k == 1:
        return sp.a21 * f[1] + sp.a23 * f[2]
    if k == 2:
        return sp.a31 * f[3] + sp.a33 * f[4]
    return sp.a41 * f[5]


@kernel(inline="always")
def inputs_from_model(b, fm, sp, g1, g3, g5, g6, r_x, r_y, u_i, add_thrust_terms):
    """u of eqs. 15, 19 and 26 (input gains restored, R13) of one quad from its brackets ``b``
    and model f ``fm`` (surface order). With ``add_thrust_terms`` fm's horizontal terms lack
    their u1 part (eq. 11), which is added once u1 is known."""
    pairing = sp.pairing
    u_i[0] = (b[0] - sp.a11 * fm[0]) / (sp.a11 * g1)
    if add_thrust_terms:
        fpos_s2 = r_y if position_axis(0, pairing) == 1 else r_x
        fpos_s3 = r_x if position_axis(1, pairing) == 0 else r_y
        fm[1] += fpos_s2 * u_i[0]
        fm[3] += fpos_s3 * u_i[0]
    u_i[1] = (b[1] - sp.a21 * fm[1] - sp.a23 * fm[2]) / (sp.a23 * g3)
    u_i[2] = (b[2] - sp.a31 * fm[3] - sp.a33 * fm[4]) / (sp.a33 * g5)
    u_i[3] = (b[3] - sp.a41 * fm[5]) / (sp.a41 * g6)


@kernel(inline="always")
def inputs_from_drift_model(q, cs, fx, fy, fz, qp, sp, b, fm, u_i):
    """u of eq. 15 / 19 for one quad whose model f is the rigid body ``qp`` under the external
    force (fx, fy, fz) [N] with Omega_r = 0 (exact under R3's default): the model f goes to
    ``fm`` (surface order), the inputs to ``u_i``."""
    f_z, f_y, f_phi, f_x, f_theta, f_psi, g1, g3, g5, g6, r_x, r_y = affine_terms(
        q, cs, 0.0, fx, fy, fz, 0.0, qp)
    f = surface_order(f_z, f_y, f_phi, f_x, f_theta, f_psi, sp.pairing)
    for k in range(6):
        fm[k] = f[k]
    inputs_from_model(b, fm, sp, g1, g3, g5, g6, r_x, r_y, u_i, True)


@kernel(forceinline=True)
def model_diagnostics(p, t, y, trig, ref, z, work, plant, plant_work, u, out):
    """The diagnostics kernel of a surface controller without a network whose model f is its
    own (work.fmodel): SMC unknown, SMC known where the forces follow from the state."""
    surface_diagnostics(y, trig, u, p.surf, work, plant, plant_work, False, z, 0, 0.0, out)


@kernel(inline="always")
def surface_diagnostics(y, trig, u, sp, work, plant, plant_work, model_is_true, z, h, gamma,
                        out):
    """The logged row (SURFACE_DIAGNOSTICS) of every quad of a surface controller.

    Called right after a control evaluation at (t, y), which left s and the model f in
    ``work``, and after the plant's forces under the applied inputs ``u`` (``plant_work.fext``).
    The true f is the plant's quadrotor model under those forces; ``model_is_true``: the
    controller's f is the true f (SMC known on P1). ``z``: the network weights, h per output
    and 6 outputs per quad, ``gamma`` the adaptation gain (h = 0 without a network).
    """
    n = u.shape[0]
    qp = plant.quad
    fe = plant_work.fext
    for i in range(n):
        row = out[i]
        q = y[L.NX * i: L.NX * i + L.NX]
        f_z, f_y, f_phi, f_x, f_theta, f_psi, _, _, _, _, _, _ = affine_terms(
            q, trig[i], u[i, 0], fe[i, 0], fe[i, 1], fe[i, 2], omega_r(u[i], qp), qp)
        f = surface_order(f_z, f_y, f_phi, f_x, f_theta, f_psi, sp.pairing)
        for k in range(4):
            row[D_S + k] = work.s[i, k]
        for k in range(6):
            row[D_F_TRUE + k] = f[k]
            row[D_F_MODEL + k] = f[k] if model_is_true else work.fmodel[i, k]
        v = 0.0
        for k in range(4):
            row[D_LUMP_TRUE + k] = lumped(row[D_F_TRUE: D_F_TRUE + 6], sp, k)
            row[D_LUMP_MODEL + k] = lumped(row[D_F_MODEL: D_F_MODEL + 6], sp, k)
            v += 0.5 * work.s[i, k] ** 2
        row[D_VSURF] = v
        vw = 0.0
        for k in range(6):
            norm2 = 0.0
            base = (i * 6 + k) * h
            for j in range(h):
                norm2 += z[base + j] ** 2
            row[D_THNORM + k] = math.sqrt(norm2)
            vw += norm2
        row[D_VWEIGHT] = vw / (2.0 * gamma) if h > 0 else 0.0
