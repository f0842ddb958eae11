"""SMC with known dynamics, eq. 15 (Theorem 3.1), a41 restored in u4 (errata, a41 in u4).

The law knows the true f, interconnection force included:

- on P1 (eq. 8) that force contains the neighbours' current inputs, so the law is an algebraic
  loop, solved exactly (R6): an N x N system for u1 and, with the channel force mapping, one
  N x N system per horizontal channel, each diagonal plus rank one (Sherman-Morrison, O(N));
  the literal mapping couples them into one dense 2N x 2N system;
- on a plant whose forces follow from the state alone (P2, the cables), it takes the true
  forces of the state (errata, cable plant).

With ``tracking: tilt`` and ``force_estimate: model`` its own force enters the feed-forward: on
P2 the force of the state, on P1 the interconnection force under the inputs of the previous
evaluation (the force depends on the neighbours' inputs, which the feed-forward itself moves:
that loop is stable only with a slow command filter, docs/controllers.md).
"""

from __future__ import annotations

from collections import namedtuple
from typing import Literal

import numpy as np

from quadpayload.core import layout as L
from quadpayload.core.controllers.surfaces import (
    SURFACE_DIAGNOSTICS,
    SURFACE_WORK_FIELDS,
    SurfaceControllerConfig,
    all_surfaces,
    inputs_from_drift_model,
    model_diagnostics,
    position_axis,
    surface_diagnostics,
    surface_params,
    surface_work,
)
from quadpayload.core.controllers.tracking import (
    FORCE_ESTIMATES,
    clear_force_estimate,
    copy_force_estimate,
    extension_params,
    extension_rates,
    n_extension_states,
)
from quadpayload.core.dispatch import plant_forces
from quadpayload.core.numerics import kernel, solve_in_place
from quadpayload.core.plants.paper import PaperPlant
from quadpayload.core.plants.quadrotor import affine_terms
from quadpayload.core.stages import Controller, get, register


class SMCKnownConfig(SurfaceControllerConfig):
    """``controller.kind: smc_known`` (its model is the plant itself: ``nominal`` is unused)."""

    kind: Literal["smc_known"] = "smc_known"

    force_estimates = ("none", "model", "measured")


NONE = FORCE_ESTIMATES["none"]
SMCKnownParams = namedtuple("SMCKnownParams", ["surf", "ext"])
# gmodel: the input gains g3, g5 of the solved channels; col_*: the rank-one systems' columns;
# u_solve: right-hand sides; dense, dense_rhs: the literal mapping's 2N x 2N system
SMCKnownWork = namedtuple("SMCKnownWork", SURFACE_WORK_FIELDS + (
    "gmodel", "col_a", "col_b", "col_c", "u_solve", "dense", "dense_rhs"))


@kernel(inline="always")
def _rank_one_solve(d, p, w, c, r, out):
    """Solve (diag(d) + c p w^T) x = r by Sherman-Morrison, O(N). Overwrites d with 1/d
    (one division per row instead of three)."""
    n = d.shape[0]
    wdr = 0.0
    wdp = 0.0
    for j in range(n):
        d[j] = 1.0 / d[j]
        wdr += w[j] * r[j] * d[j]
        wdp += w[j] * p[j] * d[j]
    scale = c * wdr / (1.0 + c * wdp)
    for j in range(n):
        out[j] = (r[j] - scale * p[j]) * d[j]


@kernel(inline="always")
def _control_paper(p, t, meas, trig, ref, z, work, plant, plant_work, u):
    """On P1: the algebraic loop of R6 solved exactly."""
    sp = p.surf
    qp = plant.quad
    n = u.shape[0]
    all_surfaces(meas, ref, sp, p.ext, z, work, n)
    m = qp.m
    pairing = sp.pairing
    c_z = plant.sin_alpha / m
    weight_acc = plant.weight / m
    # u1: g1_i u1_i + c_z sum_{j!=i} u1_j = b1_i / a11 - f_z0_i + m_L g / m
    for i in range(n):
        q = meas[L.NX * i: L.NX * i + L.NX]
        f_z, f_y, f_phi, f_x, f_theta, f_psi, g1, g3, g5, g6, r_x, r_y = affine_terms(
            q, trig[i], 0.0, 0.0, 0.0, 0.0, 0.0, qp)
        work.col_a[i] = g1 - c_z
        work.col_b[i] = 1.0
        work.col_c[i] = work.brk[i, 0] / sp.a11 - f_z + weight_acc
    _rank_one_solve(work.col_a, work.col_b, work.col_b, c_z, work.col_c, work.u_solve[:, 0])
    for i in range(n):
        u[i, 0] = work.u_solve[i, 0]
    # u2, u3: a3 g_ang u_ch,i - (a1/m) sum_{j!=i} w_j u_src,j = r_i, with
    # r_i = b_ch,i - a1 f_pos0_i - a3 f_ang_i (f_pos0: f_pos without the interconnection force)
    for i in range(n):
        q = meas[L.NX * i: L.NX * i + L.NX]
        f_z, f_y, f_phi, f_x, f_theta, f_psi, g1, g3, g5, g6, r_x, r_y = affine_terms(
            q, trig[i], u[i, 0], 0.0, 0.0, 0.0, 0.0, qp)
        f_pos2 = f_y if position_axis(0, pairing) == 1 else f_x
        f_pos3 = f_y if position_axis(1, pairing) == 1 else f_x
        work.u_solve[i, 1] = work.brk[i, 1] - sp.a21 * f_pos2 - sp.a23 * f_phi
        work.u_solve[i, 2] = work.brk[i, 2] - sp.a31 * f_pos3 - sp.a33 * f_theta
        work.u_solve[i, 3] = (work.brk[i, 3] - sp.a41 * f_psi) / (sp.a41 * g6)
        work.gmodel[i, 1] = g3
        work.gmodel[i, 2] = g5
    src2 = plant.fx_src if position_axis(0, pairing) == 0 else plant.fy_src
    src3 = plant.fx_src if position_axis(1, pairing) == 0 else plant.fy_src
    if src2 == 1 and src3 == 2:
        for ch in range(2):
            a1 = sp.a21 if ch == 0 else sp.a31
            a3 = sp.a23 if ch == 0 else sp.a33
            ax = position_axis(ch, pairing)
            for j in range(n):
                w = plant.beta_cs[j, 0] if ax == 0 else plant.beta_cs[j, 1]
                work.col_b[j] = w
                work.col_a[j] = a3 * work.gmodel[j, 1 + ch] + a1 / m * w
                work.col_c[j] = 1.0
            # column p = ones, row w: diag(d) - (a1/m) 1 w^T
            _rank_one_solve(work.col_a, work.col_c, work.col_b, -a1 / m,
                            work.u_solve[:, 1 + ch], u[:, 1 + ch])
    else:
        # literal mapping (R5): the channels couple through each other's inputs; dense solve
        mat = work.dense
        rhs = work.dense_rhs
        for r in range(2 * n):
            for c in range(2 * n):
                mat[r, c] = 0.0
        for ch in range(2):
            a1 = sp.a21 if ch == 0 else sp.a31
            a3 = sp.a23 if ch == 0 else sp.a33
            ax = position_axis(ch, pairing)
            src = plant.fx_src if ax == 0 else plant.fy_src
            for i in range(n):
                row = ch * n + i
                mat[row, row] += a3 * work.gmodel[i, 1 + ch]
                rhs[row] = work.u_solve[i, 1 + ch]
                for j in range(n):
                    if j != i:
                        w = plant.beta_cs[j, 0] if ax == 0 else plant.beta_cs[j, 1]
                        mat[row, (src - 1) * n + j] -= a1 / m * w
        solve_in_place(mat, rhs)
        for ch in range(2):
            for i in range(n):
                u[i, 1 + ch] = rhs[ch * n + i]
    for i in range(n):
        u[i, 3] = work.u_solve[i, 3]
    # the f this law used is the true f under the solved inputs: the diagnostics log it as
    # such, so it is not formed here, in every stage


@kernel(forceinline=True)
def _control_paper_entry(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
    ep = p.ext
    n = u.shape[0]
    if ep.n_states > 0 and ep.force_estimate != NONE:
        # the interconnection force under the previous evaluation's inputs (module docstring)
        plant_forces(plant, t, meas, work.u_prev, plant_work)
        copy_force_estimate(plant_work.fext, work, n)
    elif ep.n_states > 0:
        clear_force_estimate(work, n)
    _control_paper(p, t, meas, trig, ref, z, work, plant, plant_work, u)
    if ep.n_states > 0:
        extension_rates(meas, trig, ref, z, work.s, ep, plant.quad, work, u, n, z_rate)


@kernel(forceinline=True)
def _control_state_forces(p, t, meas, trig, ref, z, work, plant, plant_work, u, z_rate):
    """On a plant whose forces follow from the state: the true forces of the measured state."""
    n = u.shape[0]
    sp = p.surf
    ep = p.ext
    qp = plant.quad
    all_surfaces(meas, ref, sp, ep, z, work, n)
    plant_forces(plant, t, meas, u, plant_work)
    fe = plant_work.fext
    for i in range(n):
        inputs_from_drift_model(meas[L.NX * i: L.NX * i + L.NX], trig[i], fe[i, 0], fe[i, 1],
                                fe[i, 2], qp, sp, work.brk[i], work.fmodel[i], u[i])
    if ep.n_states > 0:
        if ep.force_estimate != NONE:
            copy_force_estimate(fe, work, n)
        else:
            clear_force_estimate(work, n)
        extension_rates(meas, trig, ref, z, work.s, ep, qp, work, u, n, z_rate)


@kernel(forceinline=True)
def _diagnostics_paper(p, t, y, trig, ref, z, work, plant, plant_work, u, out):
    # the f this law used is the true f under the solved inputs
    surface_diagnostics(y, trig, u, p.surf, work, plant, plant_work, True, z, 0, 0.0, out)


class SMCKnown(Controller):
    """Eq. 15 with the true plant."""

    kind = "smc_known"
    label = "SMC, known dynamics (eq. 15)"
    section = SMCKnownConfig
    params_type = SMCKnownParams
    diagnostics = SURFACE_DIAGNOSTICS

    def params(self, scenario, context):
        return SMCKnownParams(surf=surface_params(scenario),
                              ext=extension_params(scenario, 0))

    def work(self, scenario, context):
        n = scenario.formation.n
        dense = get("plant", scenario.plant.model).dense_input_coupling(scenario)
        m = 2 * n if dense else 1
        return SMCKnownWork(**surface_work(n), gmodel=np.zeros((n, 4)), col_a=np.zeros(n),
                            col_b=np.zeros(n), col_c=np.zeros(n), u_solve=np.zeros((n, 4)),
                            dense=np.zeros((m, m)), dense_rhs=np.zeros(m))

    def n_states(self, scenario):
        return n_extension_states(scenario.controller, scenario.formation.n)

    def check_plant(self, plant):
        if plant.forces_depend_on_inputs and not isinstance(plant, PaperPlant):
            raise ValueError(f"controller.kind: smc_known cannot solve the algebraic loop of "
                             f"plant.model {plant.kind!r} (its forces depend on the inputs)")

    def control_kernel(self, plant):
        self.check_plant(plant)
        return _control_paper_entry if plant.forces_depend_on_inputs else _control_state_forces

    def diagnostics_kernel(self, plant):
        if plant.forces_depend_on_inputs:
            return _diagnostics_paper
        return model_diagnostics


SMC_KNOWN = register(SMCKnown())
