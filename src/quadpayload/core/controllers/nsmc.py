"""The neuro-sliding-mode controller, eqs. 23-27: eq. 26 with the input gains restored (R13) and
no switching term (Remark 4.2); the network (network.py) estimates f, and its weights adapt by
eq. 27 with R14. The weights are the controller's own states, integrated with the plant's.

Two options beyond the paper (docs/controllers.md): ``network.mode: residual`` learns only the
residual over the nominal rigid-body model, so the network's lumped output per surface is an
estimate of the external force per unit mass (errata R12: only the lumped term is
identifiable), which the tilt feed-forward can use (``tilt.force_estimate: network``);
``network.basis: rbf`` replaces the random tanh layer by Gaussian radial basis functions on a
grid, under the same adaptation law."""

from __future__ import annotations

from collections import namedtuple
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from quadpayload.config.fields import Integer, NonNegFloat, PositiveFloat, Section, quantity
from quadpayload.config.tunable import Tunable
from quadpayload.core import layout as L
from quadpayload.core.controllers.network import (
    N_IN,
    N_OUT,
    activate,
    hidden_preactivation,
    hidden_weights,
    measured_formation_input,
    network_inputs,
    outputs_and_rates,
    rbf_activate,
    rbf_centres,
)
from quadpayload.core.controllers.surfaces import (
    SURFACE_DIAGNOSTICS,
    SURFACE_WORK_FIELDS,
    SurfaceControllerConfig,
    all_surfaces,
    inputs_from_model,
    nominal_quad,
    position_axis,
    surface_diagnostics,
    surface_order,
    surface_params,
    surface_work,
)
from quadpayload.core.controllers.tracking import (
    FORCE_ESTIMATES,
    extension_params,
    extension_rates,
    n_extension_states,
    rotor_command_saturated,
    state_force_estimate,
)
from quadpayload.core.numerics import kernel
from quadpayload.core.plants.quadrotor import affine_terms
from quadpayload.core.sensors import neighbour_block
from quadpayload.core.stages import Controller, register


class InputScale(Section):
    """Scales that bring the network inputs to O(1) (R12)."""

    position: PositiveFloat = quantity(5.0, "m", "scale of the position errors")
    velocity: PositiveFloat = quantity(2.0, "m/s", "scale of the velocity errors")
    angle: PositiveFloat = quantity(0.5, "rad", "scale of the angles")
    rate: PositiveFloat = quantity(1.0, "rad/s", "scale of the angular rates")


class NetworkConfig(Section):
    """What the network learns and with which hidden layer."""

    mode: Literal["full", "residual"] = Field(
        "full", description="full: f1..f6 (eq. 24); residual: f minus the nominal rigid-body "
                            "model, so its output estimates the external force")
    basis: Literal["random_tanh", "rbf"] = Field(
        "random_tanh", description="random_tanh: tanh(H^T varpi), H fixed U(-1, 1) (R12); rbf: "
                                   "Gaussian units centred on a grid over the scaled inputs")
    rbf_width: PositiveFloat = quantity(3.0, "1", "b, the width of the Gaussian units (in "
                                                  "scaled-input units; 18 inputs enter the "
                                                  "distance)")


class NSMCConfig(SurfaceControllerConfig):
    """``controller.kind: nsmc``."""

    kind: Literal["nsmc"] = "nsmc"
    hidden_units: Integer = Field(20, ge=1, le=4096, description="h, per network")
    gamma: PositiveFloat = quantity(1.0, "mixed", "adaptation gain of eq. 27 (its unit depends "
                                                  "on the output: 1/s^2 for f1)")
    k_n: NonNegFloat = quantity(0.01, "mixed", "sigma-modification leakage of eq. 27 (s for f1)")
    adaptation_sign: Literal["lyapunov", "paper"] = Field(
        "lyapunov", description="R14: the sign of eq. 27 that the Lyapunov argument needs, or the "
                                "printed one (diverges)")
    control_law: Literal["restored", "paper"] = Field(
        "restored", description="R13: input gains of (26) restored or as printed")
    input_scale: InputScale = InputScale()
    network: NetworkConfig = NetworkConfig()

    force_estimates = ("none", "network", "measured")
    # the surfaces' keys and the adaptation of eq. 27 (config/tunable.py)
    tunable: ClassVar[tuple[Tunable, ...]] = SurfaceControllerConfig.tunable + (
        Tunable("gamma", 0.1, 20.0, log=True),
        Tunable("k_n", 1e-3, 1.0, log=True),
        Tunable("network.rbf_width", 1.0, 6.0, when={"network.basis": ("rbf",)}),
    )

    @classmethod
    def check_scenario(cls, scenario) -> None:
        from quadpayload.config.scenario import ScenarioError

        super().check_scenario(scenario)
        c = scenario.controller
        if (c.tracking == "tilt" and c.tilt.force_estimate == "network"
                and c.network.mode != "residual"):
            raise ScenarioError(
                "controller.tilt.force_estimate: 'network' needs controller.network.mode "
                "'residual' (a full network's output is not a force); allowed with mode "
                "'full': 'none', 'measured'")
        if c.control_law == "paper" and (c.network.mode != "full" or c.tracking != "paper"):
            raise ScenarioError(
                "controller.control_law: 'paper' (the printed eq. 26) goes only with "
                "network.mode 'full' and tracking 'paper'; allowed: control_law 'restored'")


# surf: SurfaceParams; quad: nominal QuadParams (its input gains g); H: (N, N_IN, h) fixed
# hidden weights; adapt_sign: R14 (-1 Lyapunov-consistent, +1 printed); printed_law: R13
# residual: network.mode; rbf: network.basis (H holds the centres); centre_norm2 (h,) and
# inv_two_width2 their norms and 1/(2 b^2); ext: ExtensionParams (states after the weights)
NSMCParams = namedtuple("NSMCParams", [
    "surf", "quad", "H", "h", "gamma", "k_n", "adapt_sign", "printed_law", "inv_scale_pos",
    "inv_scale_vel", "inv_scale_ang", "inv_scale_rate", "residual", "rbf", "centre_norm2",
    "inv_two_width2", "ext", "neighbour_block"])
# fres: the network's output in residual mode (the nominal model added gives fmodel)
NSMCWork = namedtuple("NSMCWork", SURFACE_WORK_FIELDS + ("e_sum", "varpi", "sigma", "fres"))
# neighbour_block (NSMCParams): where meas holds the measured neighbour offsets (-1: none;
# core/sensors.py, neighbour_block)
NETWORK = FORCE_ESTIMATES["network"]


@kernel(forceinline=True)
def _control(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
    n = u.shape[0]
    sp = p.surf
    qn = p.quad
    h = p.h
    ep = p.ext
    all_surfaces(meas, ref, sp, ep, z, work, n)
    adapt = (p.gamma, p.k_n, p.adapt_sign, sp.a11, sp.a21, sp.a23, sp.a31, sp.a33, sp.a41)
    for k in range(3):
        work.e_sum[k] = 0.0
        for i in range(n):
            work.e_sum[k] += work.e_pos[i, k]
    # hidden layers of all quads first, so that the activation is one long loop
    for i in range(n):
        network_inputs(meas, i, n, ref[i], work.e_pos, work.e_vel, work.e_sum, p, work.varpi)
        if p.neighbour_block >= 0:
            measured_formation_input(meas, p.neighbour_block, i, n, ref, p.inv_scale_pos,
                                     work.varpi)
        hidden_preactivation(p.H[i], work.varpi, work.sigma[i * h: (i + 1) * h])
        if p.rbf:
            rbf_activate(work.sigma[i * h: (i + 1) * h], work.varpi, p.centre_norm2,
                         p.inv_two_width2)
    if not p.rbf:
        activate(work.sigma)
    for i in range(n):
        q = meas[L.NX * i: L.NX * i + L.NX]
        _, _, _, _, _, _, g1, g3, g5, g6, r_x, r_y = affine_terms(
            q, trig[i], 0.0, 0.0, 0.0, 0.0, 0.0, qn)
        fm = work.fmodel[i]
        outputs_and_rates(z, i * N_OUT * h, work.sigma[i * h: (i + 1) * h], work.s[i], adapt,
                          fm, z_rate, i * N_OUT * h)
        b = work.brk[i]
        if p.residual:
            # f = nominal rigid body (no external force, thrust terms added once u1 is known)
            # + the network's residual; its drift terms are formed here only, so the full
            # network's loop does not carry them
            f_z, f_y, f_phi, f_x, f_theta, f_psi, _, _, _, _, _, _ = affine_terms(
                q, trig[i], 0.0, 0.0, 0.0, 0.0, 0.0, qn)
            nominal = surface_order(f_z, f_y, f_phi, f_x, f_theta, f_psi, sp.pairing)
            for k in range(N_OUT):
                work.fres[i, k] = fm[k]
                fm[k] += nominal[k]
            inputs_from_model(b, fm, sp, g1, g3, g5, g6, r_x, r_y, u[i], True)
            continue
        if p.printed_law:
            # printed (26): divide by a11, a21 + a23, a31 + a33, a41; a41 dropped in u4 (R13)
            psidd = ref[i, L.R_PSIDD]
            u[i, 0] = (b[0] - sp.a11 * fm[0]) / sp.a11
            u[i, 1] = (b[1] - sp.a21 * fm[1] - sp.a23 * fm[2]) / (sp.a21 + sp.a23)
            u[i, 2] = (b[2] - sp.a31 * fm[3] - sp.a33 * fm[4]) / (sp.a31 + sp.a33)
            u[i, 3] = (b[3] - sp.a41 * psidd + psidd - fm[5]) / sp.a41
        else:
            inputs_from_model(b, fm, sp, g1, g3, g5, g6, r_x, r_y, u[i], False)
    if ep.n_states > 0:
        if ep.force_estimate == NETWORK:
            _network_force(work, sp, qn.m, n)
        else:
            state_force_estimate(ep, plant, t, meas, u, plant_work, work, n)
        extension_rates(meas, trig, ref, z, work.s, ep, qn, work, u, n, z_rate)
    if ep.anti_windup:
        for i in range(n):
            if rotor_command_saturated(u[i], ep):
                for j in range(i * N_OUT * h, (i + 1) * N_OUT * h):
                    z_rate[j] = 0.0


@kernel(inline="always")
def _network_force(work, sp, m, n):
    """The external force [N, world] that the residual network's lumped outputs stand for:
    m times a11 r1 / a11 on z and (a21 r2 + a23 r3) / a21, (a31 r4 + a33 r5) / a31 on the
    position axes of s2 and s3 (R12: only the lumped term per surface is identifiable, so the
    angular residual is attributed to the position channel)."""
    ax2 = position_axis(0, sp.pairing)
    ax3 = position_axis(1, sp.pairing)
    for i in range(n):
        r = work.fres[i]
        work.force_hat[i, 2] = m * r[0]
        work.force_hat[i, ax2] = m * (sp.a21 * r[1] + sp.a23 * r[2]) / sp.a21
        work.force_hat[i, ax3] = m * (sp.a31 * r[3] + sp.a33 * r[4]) / sp.a31


@kernel(forceinline=True)
def _diagnostics(p, t, y, trig, ref, z, work, plant, plant_work, u, out):
    surface_diagnostics(y, trig, u, p.surf, work, plant, plant_work, False, z, p.h, p.gamma,
                        out)


class NSMC(Controller):
    """Eqs. 23-27 with R12-R14."""

    kind = "nsmc"
    label = "neuro-SMC (eqs. 23-27)"
    section = NSMCConfig
    params_type = NSMCParams
    diagnostics = SURFACE_DIAGNOSTICS

    def params(self, scenario, context):
        c = scenario.controller
        n = scenario.formation.n
        rng = np.random.default_rng(scenario.sim.seed)
        sc = c.input_scale
        h = c.hidden_units
        rbf = c.network.basis == "rbf"
        H = rbf_centres(n, h) if rbf else hidden_weights(rng, n, h)
        return NSMCParams(
            surf=surface_params(scenario), quad=nominal_quad(scenario),
            H=np.ascontiguousarray(H), h=h,
            gamma=float(c.gamma), k_n=float(c.k_n),
            adapt_sign=-1.0 if c.adaptation_sign == "lyapunov" else 1.0,
            printed_law=c.control_law != "restored", inv_scale_pos=1.0 / sc.position,
            inv_scale_vel=1.0 / sc.velocity, inv_scale_ang=1.0 / sc.angle,
            inv_scale_rate=1.0 / sc.rate, residual=c.network.mode == "residual", rbf=rbf,
            centre_norm2=np.ascontiguousarray((H[0] ** 2).sum(axis=0)),
            inv_two_width2=1.0 / (2.0 * c.network.rbf_width ** 2),
            ext=extension_params(scenario, self._n_weights(scenario)),
            neighbour_block=neighbour_block(scenario))

    def work(self, scenario, context):
        n = scenario.formation.n
        return NSMCWork(**surface_work(n), e_sum=np.zeros(3), varpi=np.zeros(N_IN),
                        sigma=np.zeros(n * scenario.controller.hidden_units),
                        fres=np.zeros((n, N_OUT)))

    @staticmethod
    def _n_weights(scenario):
        return scenario.formation.n * N_OUT * scenario.controller.hidden_units

    def n_states(self, scenario):
        return self._n_weights(scenario) + n_extension_states(scenario.controller,
                                                               scenario.formation.n)

    def control_kernel(self, plant):
        return _control

    def diagnostics_kernel(self, plant):
        return _diagnostics


NSMC_PART = register(NSMC())
