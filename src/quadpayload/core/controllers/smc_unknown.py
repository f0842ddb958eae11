"""SMC with unknown dynamics: eq. 19 with its typos fixed (z''_d in u1, x'_d in u2, a41 in u4)
and the switching term of eq. 37. The controller's f is the nominal model (nominal quadrotor
parameters, no interconnection force); ``eps_k sw(s_k)`` covers the rest. With
``switching: super_twisting`` the switching term is the second-order sliding mode of
tracking.py, continuous in u, whose integral states are the controller's."""

from __future__ import annotations

from collections import namedtuple
from typing import ClassVar, Literal

from pydantic import Field

from quadpayload.config.fields import PositiveFloat, quantity
from quadpayload.config.tunable import Tunable
from quadpayload.core import layout as L
from quadpayload.core.controllers.surfaces import (
    SURFACE_DIAGNOSTICS,
    SURFACE_WORK_FIELDS,
    EpsLike,
    SurfaceControllerConfig,
    all_surfaces,
    inputs_from_drift_model,
    model_diagnostics,
    nominal_quad,
    surface_params,
    surface_work,
)
from quadpayload.core.controllers.tracking import (
    TwistingConfig,
    extension_params,
    extension_rates,
    n_extension_states,
    state_force_estimate,
    twisting_term,
)
from quadpayload.core.numerics import kernel, switching
from quadpayload.core.stages import Controller, register

SWITCHING = {"sign": 0, "sat": 1, "tanh": 2, "super_twisting": 3}


class SMCUnknownConfig(SurfaceControllerConfig):
    """``controller.kind: smc_unknown``."""

    kind: Literal["smc_unknown"] = "smc_unknown"
    epsilon: EpsLike | None = quantity(
        None, "m/s^2, rad/s^2", "switching gains eps_1 (m/s^2), eps_2..4 (rad/s^2) of eq. 37; "
                                "one number for all four; null: the gain profile")
    switching: Literal["sign", "sat", "tanh", "super_twisting"] = Field(
        "sat", description="sw of eq. 37, or super_twisting (controller.twisting)")
    kappa: PositiveFloat = quantity(0.5, "m/s, rad/s", "boundary layer of sat / tanh (eq. 37), "
                                                       "in the unit of each s_k")
    twisting: TwistingConfig = TwistingConfig()

    # the surfaces' keys, one switching gain for all four (null: the default profile's 5) and
    # the boundary layer of sat / tanh (config/tunable.py)
    tunable: ClassVar[tuple[Tunable, ...]] = SurfaceControllerConfig.tunable + (
        Tunable("epsilon", 0.5, 50.0, log=True, unset=5.0),
        Tunable("kappa", 0.05, 5.0, log=True, when={"switching": ("sat", "tanh")}),
    )


# surf: SurfaceParams; quad: the nominal QuadParams; eps1..4: switching gains; switching: 0
# sign, 1 sat, 2 tanh, 3 super-twisting; kappa: boundary layer; ext: ExtensionParams
SMCUnknownParams = namedtuple("SMCUnknownParams", [
    "surf", "quad", "eps1", "eps2", "eps3", "eps4", "switching", "kappa", "ext"])
SMCUnknownWork = namedtuple("SMCUnknownWork", SURFACE_WORK_FIELDS)


@kernel(forceinline=True)
def _control(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
    n = u.shape[0]
    sp = p.surf
    ep = p.ext
    qn = p.quad
    all_surfaces(meas, ref, sp, ep, z, work, n)
    sw = p.switching
    kappa = p.kappa
    e0, e1, e2, e3 = p.eps1, p.eps2, p.eps3, p.eps4
    for i in range(n):
        si = work.s[i]
        bi = work.brk[i]
        if sw == 3:
            v = work.st_v[i]
            for k in range(4):
                bi[k] += twisting_term(si[k], v[k], ep.k1, k)
        else:
            bi[0] += e0 * switching(si[0], sw, kappa)
            bi[1] += e1 * switching(si[1], sw, kappa)
            bi[2] += e2 * switching(si[2], sw, kappa)
            bi[3] += e3 * switching(si[3], sw, kappa)
    for i in range(n):
        # the nominal model: no interconnection force
        inputs_from_drift_model(meas[L.NX * i: L.NX * i + L.NX], trig[i], 0.0, 0.0, 0.0, qn,
                                sp, work.brk[i], work.fmodel[i], u[i])
    if ep.n_states > 0:
        state_force_estimate(ep, plant, t, meas, u, plant_work, work, n)
        extension_rates(meas, trig, ref, z, work.s, ep, qn, work, u, n, z_rate)


class SMCUnknown(Controller):
    """Eq. 19 + eq. 37: nominal model plus a switching term."""

    kind = "smc_unknown"
    label = "SMC, unknown dynamics (eq. 19)"
    section = SMCUnknownConfig
    params_type = SMCUnknownParams
    diagnostics = SURFACE_DIAGNOSTICS

    def params(self, scenario, context):
        c = scenario.controller
        eps = c.gain_vector("epsilon")
        return SMCUnknownParams(
            surf=surface_params(scenario), quad=nominal_quad(scenario), eps1=eps[0],
            eps2=eps[1], eps3=eps[2], eps4=eps[3], switching=SWITCHING[c.switching],
            kappa=float(c.kappa), ext=extension_params(scenario, 0, eps))

    def work(self, scenario, context):
        return SMCUnknownWork(**surface_work(scenario.formation.n))

    def n_states(self, scenario):
        return n_extension_states(scenario.controller, scenario.formation.n)

    def control_kernel(self, plant):
        return _control

    def diagnostics_kernel(self, plant):
        return model_diagnostics


SMC_UNKNOWN = register(SMCUnknown())
