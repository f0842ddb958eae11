"""The three control laws of section 3 evaluated for all quads at once.

- SMC with known dynamics, eq. 15 (Theorem 3.1), a41 restored in u4 (SPEC §7). On P1 the true f
  contains the neighbours' current inputs (eq. 8), so the law is an algebraic loop that is solved
  exactly (R6): an N x N system for u1 and, with the channel force mapping, one N x N system per
  horizontal channel, each diagonal plus rank one (Sherman-Morrison, O(N)); the literal mapping
  couples them into one dense 2N x 2N system. On P2 the true cable force is taken from the state.
- SMC with unknown dynamics, eq. 19 with its typos fixed (z''_d in u1, x'_d in u2, a41 in u4)
  and eq. 37: the nominal model (nominal parameters, no interconnection force) plus
  ``eps_k sw(s_k)``.
- NSMC, eq. 26 with the input gains restored (R13) and no switching term (Remark 4.2); the
  network's weights adapt by eq. 27 with R14.

Every law writes the f it used (surface order) to ``work.fmodel`` for the diagnostics, except
the SMC with known dynamics on P1, whose f is the true f under the solved inputs.
"""

from __future__ import annotations

from .. import layout as L
from ..formation import quad_references
from ..numerics import kernel, solve_in_place, switching
from ..plants.cable import cable_forces
from ..plants.paper import paper_forces
from ..plants.quadrotor import affine_terms, attitude_trig, omega_r
from .network import activate, hidden_preactivation, network_inputs, outputs_and_rates
from .surfaces import position_axis, surfaces_and_brackets, tracking_errors


@kernel(inline="always")
def surface_order(f_z, f_y, f_phi, f_x, f_theta, f_psi, pairing):
    """Physical drift terms -> f1..f6 in the order of the surfaces (R7 pairing)."""
    if pairing == 0:
        return f_z, f_y, f_phi, f_x, f_theta, f_psi
    return f_z, f_x, f_phi, f_y, f_theta, f_psi


@kernel(inline="always")
def plant_forces(y, u, model, work):
    """External forces on every quad for inputs ``u`` (P1: eq. 8; P2: cables) -> work.fext."""
    if model.sy[L.SY_PLANT] == L.PLANT_PAPER:
        paper_forces(u, model.sy, model.beta_cs, work.fext)
    else:
        cable_forces(y, model.sy, work.fext, work.tension, work.pay_force)


@kernel(inline="always")
def true_f(y, u, i, model, work, out):
    """The plant's true f1..f6 (surface order) of quad i under inputs u; needs work.fext."""
    q = y[L.NX * i: L.NX * i + L.NX]
    f_z, f_y, f_phi, f_x, f_theta, f_psi, _, _, _, _, _, _ = affine_terms(
        q, work.trig[i], u[i, 0], work.fext[i, 0], work.fext[i, 1], work.fext[i, 2],
        omega_r(u[i], model.qp),
        model.qp)
    f = surface_order(f_z, f_y, f_phi, f_x, f_theta, f_psi, int(model.cp[L.CP_PAIRING]))
    for k in range(6):
        out[k] = f[k]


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
def _known_paper(y, model, work, u):
    """SMC with known dynamics on P1: the algebraic loop of R6 solved exactly.

    Inlined: called, it would copy the Model and Work bundles in every stage (20 % of the
    SMC-known step, measured)."""
    qp = model.qp
    sy = model.sy
    cp = model.cp
    n = u.shape[0]
    m = qp[L.QP_M]
    pairing = int(cp[L.CP_PAIRING])
    a = L.CP_A
    c_z = sy[L.SY_SIN_ALPHA] / m
    weight_acc = sy[L.SY_ML] * sy[L.SY_G] / m
    # u1: g1_i u1_i + c_z sum_{j!=i} u1_j = b1_i / a11 - f_z0_i + m_L g / m
    for i in range(n):
        q = y[L.NX * i: L.NX * i + L.NX]
        f_z, f_y, f_phi, f_x, f_theta, f_psi, g1, g3, g5, g6, r_x, r_y = affine_terms(
            q, work.trig[i], 0.0, 0.0, 0.0, 0.0, 0.0, qp)
        work.col_a[i] = g1 - c_z
        work.col_b[i] = 1.0
        work.col_c[i] = work.brk[i, 0] / cp[a] - f_z + weight_acc
    _rank_one_solve(work.col_a, work.col_b, work.col_b, c_z, work.col_c, work.u_scratch[:, 0])
    for i in range(n):
        u[i, 0] = work.u_scratch[i, 0]
    # u2, u3: a3 g_ang u_ch,i - (a1/m) sum_{j!=i} w_j u_src,j = r_i, with
    # r_i = b_ch,i - a1 f_pos0_i - a3 f_ang_i (f_pos0: f_pos without the interconnection force)
    for i in range(n):
        q = y[L.NX * i: L.NX * i + L.NX]
        f_z, f_y, f_phi, f_x, f_theta, f_psi, g1, g3, g5, g6, r_x, r_y = affine_terms(
            q, work.trig[i], u[i, 0], 0.0, 0.0, 0.0, 0.0, qp)
        for ch in range(2):
            base = a + 4 * (ch + 1)
            f_pos = f_y if position_axis(ch, pairing) == 1 else f_x
            f_ang = f_phi if ch == 0 else f_theta
            work.u_scratch[i, 1 + ch] = (work.brk[i, 1 + ch] - cp[base] * f_pos
                                         - cp[base + 2] * f_ang)
        work.u_scratch[i, 3] = (work.brk[i, 3] - cp[a + 12] * f_psi) / (cp[a + 12] * g6)
        work.gmodel[i, 1] = g3
        work.gmodel[i, 2] = g5
    decoupled = True
    for ch in range(2):
        ax = position_axis(ch, pairing)
        src = int(sy[L.SY_FX_SRC]) if ax == 0 else int(sy[L.SY_FY_SRC])
        if src != ch + 1:
            decoupled = False
    if decoupled:
        for ch in range(2):
            base = a + 4 * (ch + 1)
            ax = position_axis(ch, pairing)
            for j in range(n):
                w = model.beta_cs[j, 0] if ax == 0 else model.beta_cs[j, 1]
                work.col_b[j] = w
                work.col_a[j] = cp[base + 2] * work.gmodel[j, 1 + ch] + cp[base] / m * w
                work.col_c[j] = 1.0
            # column p = ones, row w: diag(d) - (a1/m) 1 w^T
            _rank_one_solve(work.col_a, work.col_c, work.col_b, -cp[base] / m,
                            work.u_scratch[:, 1 + ch], u[:, 1 + ch])
    else:
        # literal mapping (R5): the channels couple through each other's inputs; dense solve
        mat = work.dense
        rhs = work.dense_rhs
        for r in range(2 * n):
            for c in range(2 * n):
                mat[r, c] = 0.0
        for ch in range(2):
            base = a + 4 * (ch + 1)
            ax = position_axis(ch, pairing)
            src = int(sy[L.SY_FX_SRC]) if ax == 0 else int(sy[L.SY_FY_SRC])
            for i in range(n):
                row = ch * n + i
                mat[row, row] += cp[base + 2] * work.gmodel[i, 1 + ch]
                rhs[row] = work.u_scratch[i, 1 + ch]
                for j in range(n):
                    if j != i:
                        w = model.beta_cs[j, 0] if ax == 0 else model.beta_cs[j, 1]
                        mat[row, (src - 1) * n + j] -= cp[base] / m * w
        solve_in_place(mat, rhs)
        for ch in range(2):
            for i in range(n):
                u[i, 1 + ch] = rhs[ch * n + i]
    for i in range(n):
        u[i, 3] = work.u_scratch[i, 3]
    # the f this law used is the true f under the solved inputs: the diagnostics log it as
    # such (engine.diagnostics), so it is not formed here, in every stage


def _control(t, y, model, work, u, theta_rate):
    """Inputs ``u`` (N, 4) of every quad at (t, y) and, for the NSMC, the weight rates.

    ``theta_rate`` has the length of the network-weight block of y (empty otherwise).
    Also leaves the attitude trig (work.trig), s (work.s) and the model f (work.fmodel) for
    the plant and the diagnostics at the same state.
    """
    qp = model.qp
    qn = model.qn
    sy = model.sy
    cp = model.cp
    n = u.shape[0]
    kind = int(cp[L.CP_KIND])
    attitude_trig(y, n, work.trig)
    if kind == L.CTRL_NONE:
        for i in range(n):
            for k in range(4):
                u[i, k] = 0.0
                work.s[i, k] = 0.0
            for k in range(6):
                work.fmodel[i, k] = 0.0
        return
    pairing = int(cp[L.CP_PAIRING])
    a = L.CP_A
    quad_references(t, model.traj, model.offsets, work.ref)
    tracking_errors(y, work.ref, n, work.e_pos, work.e_vel)
    for i in range(n):
        surfaces_and_brackets(y[L.NX * i: L.NX * i + L.NX], work.ref[i], work.e_pos[i],
                              work.e_vel[i], cp, work.s[i], work.brk[i])
    if kind == L.CTRL_SMC_UNKNOWN:
        # read before the loop: its stores could alias cp, which would force a reload and a
        # division by kappa per surface instead of one reciprocal
        sw = int(cp[L.CP_SWITCH])
        kappa = cp[L.CP_KAPPA]
        e0, e1, e2, e3 = cp[L.CP_EPS], cp[L.CP_EPS + 1], cp[L.CP_EPS + 2], cp[L.CP_EPS + 3]
        for i in range(n):
            si = work.s[i]
            bi = work.brk[i]
            bi[0] += e0 * switching(si[0], sw, kappa)
            bi[1] += e1 * switching(si[1], sw, kappa)
            bi[2] += e2 * switching(si[2], sw, kappa)
            bi[3] += e3 * switching(si[3], sw, kappa)
    if kind == L.CTRL_SMC_KNOWN and sy[L.SY_PLANT] == L.PLANT_PAPER:
        _known_paper(y, model, work, u)
        return
    if kind == L.CTRL_SMC_KNOWN:
        # P2: "known dynamics" is the true cable force taken from the state (SPEC §4)
        cable_forces(y, sy, work.fext, work.tension, work.pay_force)
    literal26 = kind == L.CTRL_NSMC and cp[L.CP_R13] != 0.0
    if kind == L.CTRL_NSMC:
        h = work.sigma.shape[0] // n
        off = L.NX * n + (L.NPAY if sy[L.SY_PLANT] == L.PLANT_CABLE else 0)
        for k in range(3):
            work.e_sum[k] = 0.0
            for i in range(n):
                work.e_sum[k] += work.e_pos[i, k]
        # hidden layers of all quads first, so that the activation is one long loop
        for i in range(n):
            network_inputs(y, i, n, work.ref[i], work.e_pos, work.e_vel, work.e_sum, cp,
                           work.varpi)
            hidden_preactivation(model.H[i], work.varpi, work.sigma[i * h: (i + 1) * h])
        activate(work.sigma)
    for i in range(n):
        q = y[L.NX * i: L.NX * i + L.NX]
        params = qp if kind == L.CTRL_SMC_KNOWN else qn
        fx = work.fext[i, 0] if kind == L.CTRL_SMC_KNOWN else 0.0
        fy = work.fext[i, 1] if kind == L.CTRL_SMC_KNOWN else 0.0
        fz = work.fext[i, 2] if kind == L.CTRL_SMC_KNOWN else 0.0
        # controller models use Omega_r = 0 (exact under the default R3 mode)
        f_z, f_y, f_phi, f_x, f_theta, f_psi, g1, g3, g5, g6, r_x, r_y = affine_terms(
            q, work.trig[i], 0.0, fx, fy, fz, 0.0, params)
        fm = work.fmodel[i]
        if kind == L.CTRL_NSMC:
            outputs_and_rates(y, off + i * L.N_OUT * h, work.sigma[i * h: (i + 1) * h],
                              work.s[i], cp, fm, theta_rate, i * L.N_OUT * h)
        else:
            f = surface_order(f_z, f_y, f_phi, f_x, f_theta, f_psi, pairing)
            for k in range(6):
                fm[k] = f[k]
        b = work.brk[i]
        if literal26:
            # printed (26): divide by a11, a21 + a23, a31 + a33, a41; a41 dropped in u4 (R13)
            u[i, 0] = (b[0] - cp[a] * fm[0]) / cp[a]
            u[i, 1] = (b[1] - cp[a + 4] * fm[1] - cp[a + 6] * fm[2]) / (cp[a + 4] + cp[a + 6])
            u[i, 2] = (b[2] - cp[a + 8] * fm[3] - cp[a + 10] * fm[4]) / (cp[a + 8] + cp[a + 10])
            u[i, 3] = (b[3] - cp[a + 12] * work.ref[i, L.R_PSIDD] + work.ref[i, L.R_PSIDD]
                       - fm[5]) / cp[a + 12]
            continue
        u[i, 0] = (b[0] - cp[a] * fm[0]) / (cp[a] * g1)
        if kind != L.CTRL_NSMC:
            # f_x, f_y contain u1 (eq. 11): add its term now that u1 is known
            fpos_s2 = r_y if position_axis(0, pairing) == 1 else r_x
            fpos_s3 = r_x if position_axis(1, pairing) == 0 else r_y
            fm[1] += fpos_s2 * u[i, 0]
            fm[3] += fpos_s3 * u[i, 0]
        u[i, 1] = (b[1] - cp[a + 4] * fm[1] - cp[a + 6] * fm[2]) / (cp[a + 6] * g3)
        u[i, 2] = (b[2] - cp[a + 8] * fm[3] - cp[a + 10] * fm[4]) / (cp[a + 10] * g5)
        u[i, 3] = (b[3] - cp[a + 12] * fm[5]) / (cp[a + 12] * g6)


# One source, two compiled forms: inlined at the RK4 kernel's single controller call site (and
# in the RK45 path's rhs), where a call would copy the Model and Work bundles (some 200 machine
# words) onto the stack in every stage; and a called function for the RK45 path's per-sample
# logger, which needs no inlined copy of its own (each costs seconds of compilation).
control = kernel()(_control)
control_inline = kernel(inline="always")(_control)
