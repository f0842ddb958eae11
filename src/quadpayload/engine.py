"""Closed-loop simulation: compiled fixed-step RK4 kernel and a scipy RK45 reference path.

Both paths evaluate the same compiled functions, :func:`quadpayload.controllers.laws.control`
and :func:`plant_derivative`: the RK45 path through :func:`closed_loop_rhs`, the RK4 kernel
inside its stage loop, where the controller has a single inlined call site that the samples
and the log rows share. There is no second copy of the equations. Two control modes (SPEC §8):

- continuous: the controller is evaluated inside every integrator stage (the paper's ode45 run);
  the NSMC's weights are states of the closed loop, integrated by the same integrator;
- sampled: the controller runs every ``sample_every`` steps and its output is held between
  samples (zero-order hold), as on flight hardware. The weight rates are held too, so the
  weights take one forward-Euler step per control period: what a digital adaptive law does.

Divergence (non-finite state, |phi| or |theta| > 1.5 rad, position beyond 1 km) ends a run with
a status naming the quad, the state and the time; the logs stop at the last finite sample.
"""

from __future__ import annotations

import math

import numpy as np

from . import layout as L
from .controllers.laws import control, control_inline, plant_forces, true_f
from .controllers.surfaces import lumped
from .numerics import kernel
from .plants.quadrotor import TRIG_WIDTH, attitude_trig, quad_derivative


def make_work(n: int, hidden_units: int, n_theta: int) -> L.Work:
    """Scratch arrays for the kernels (allocated once per run)."""
    return L.Work(
        ref=np.zeros((n, L.NREF)), u=np.zeros((n, 4)), fext=np.zeros((n, 3)),
        tension=np.zeros(n), pay_force=np.zeros(3), e_pos=np.zeros((n, 3)),
        e_vel=np.zeros((n, 3)), e_sum=np.zeros(3), s=np.zeros((n, 4)), brk=np.zeros((n, 4)),
        fmodel=np.zeros((n, 6)), gmodel=np.zeros((n, 4)), varpi=np.zeros(L.N_IN),
        sigma=np.zeros(n * max(hidden_units, 1)), col_a=np.zeros(n), col_b=np.zeros(n),
        col_c=np.zeros(n), u_scratch=np.zeros((n, 4)), rate_scratch=np.zeros(n_theta),
        dense=np.zeros((2 * n, 2 * n)), dense_rhs=np.zeros(2 * n), trig=np.zeros((n, TRIG_WIDTH)))


@kernel(inline="always")
def plant_derivative(y, u, model, work, dy):
    """Time derivative of the plant states (quads, payload) under inputs u (N, 4).

    R6: all inputs are known before the interconnection forces are formed. Needs the attitude
    trig of y in work.trig (left by :func:`control`, or computed by the caller).
    """
    n = u.shape[0]
    plant_forces(y, u, model, work)
    for i in range(n):
        b = L.NX * i
        quad_derivative(y[b: b + L.NX], work.trig[i], u[i], work.fext[i, 0], work.fext[i, 1],
                        work.fext[i, 2], model.qp, dy[b: b + L.NX])
    if model.sy[L.SY_PLANT] == L.PLANT_CABLE:
        off = L.NX * n
        inv_ml = 1.0 / model.sy[L.SY_ML]
        for a in range(3):
            dy[off + a] = y[off + 3 + a]
            dy[off + 3 + a] = work.pay_force[a] * inv_ml


@kernel(inline="always")
def closed_loop_rhs(t, y, model, work, u_held, rate_held, sampled, dy):
    """dy/dt of the closed loop (the RK45 path and the tests; :func:`integrate_rk4` runs the
    same steps in its stage loop). Continuous mode evaluates the controller at (t, y); sampled
    mode applies the held inputs and weight rates."""
    n = u_held.shape[0]
    n_plant = dy.shape[0] - rate_held.shape[0]
    if sampled:
        u = u_held
        for k in range(rate_held.shape[0]):
            dy[n_plant + k] = rate_held[k]
        attitude_trig(y, n, work.trig)
    else:
        u = work.u
        control_inline(t, y, model, work, u, dy[n_plant:])
    plant_derivative(y, u, model, work, dy)
    return n


def rhs_function(model: L.Model, work: L.Work, n_theta: int):
    """A ``f(t, y)`` for scipy's solvers: the same compiled closed-loop rhs, continuous mode."""
    n = model.offsets.shape[0]
    u_held = np.zeros((n, 4))
    rate_held = np.zeros(n_theta)

    def f(t, y):
        y = np.ascontiguousarray(y, dtype=np.float64)  # the kernels take contiguous states
        dy = np.empty_like(y)
        closed_loop_rhs(t, y, model, work, u_held, rate_held, False, dy)
        return dy

    return f


@kernel(inline="always")
def _limits_crossed(y, n, has_payload):
    """Branch-free test of the attitude and position limits of :func:`check_state`."""
    bad = False
    for i in range(n):
        b = L.NX * i
        bad |= abs(y[b + L.PHI]) > L.ATTITUDE_LIMIT
        bad |= abs(y[b + L.THETA]) > L.ATTITUDE_LIMIT
        for k in range(3):
            bad |= abs(y[b + k]) > L.POSITION_LIMIT
    if has_payload:
        for k in range(3):
            bad |= abs(y[L.NX * n + k]) > L.POSITION_LIMIT
    return bad


@kernel()
def check_state(y, n, has_payload):
    """Divergence test (SPEC §8): returns (status, quad, state index); quad = -1 for the
    payload or the controller states, -1 as state index when none.

    The integrator tests finiteness and the limits branch-free every step and calls this
    search for the culprit, in a fixed order (quads, then payload and weights), only on a hit.
    """
    for i in range(n):
        b = L.NX * i
        for k in range(L.NX):
            if not math.isfinite(y[b + k]):
                return L.ST_NONFINITE, i, k
        if abs(y[b + L.PHI]) > L.ATTITUDE_LIMIT:
            return L.ST_ATTITUDE, i, L.PHI
        if abs(y[b + L.THETA]) > L.ATTITUDE_LIMIT:
            return L.ST_ATTITUDE, i, L.THETA
        for k in range(3):
            if abs(y[b + k]) > L.POSITION_LIMIT:
                return L.ST_POSITION, i, k
    for k in range(L.NX * n, y.shape[0]):
        if not math.isfinite(y[k]):
            return L.ST_NONFINITE, -1, k - L.NX * n
    if has_payload:
        off = L.NX * n
        for k in range(3):
            if abs(y[off + k]) > L.POSITION_LIMIT:
                return L.ST_POSITION, -1, k
    return L.ST_COMPLETED, -1, -1


@kernel()
def divergence_margin(y, n, has_payload):
    """Smallest distance to a divergence limit (rad or m) with the status, quad and state it
    belongs to; negative past a limit, -inf for a non-finite state. A continuous event function
    for adaptive solvers, whose root lands on the limit itself."""
    best = math.inf
    status, quad, state = L.ST_COMPLETED, -1, -1
    for i in range(n):
        b = L.NX * i
        for k in range(L.NX):
            if not math.isfinite(y[b + k]):
                return -math.inf, L.ST_NONFINITE, i, k
        for k in (L.PHI, L.THETA):
            m = L.ATTITUDE_LIMIT - abs(y[b + k])
            if m < best:
                best, status, quad, state = m, L.ST_ATTITUDE, i, k
        for k in range(3):
            m = L.POSITION_LIMIT - abs(y[b + k])
            if m < best:
                best, status, quad, state = m, L.ST_POSITION, i, k
    for k in range(L.NX * n, y.shape[0]):
        if not math.isfinite(y[k]):
            return -math.inf, L.ST_NONFINITE, -1, k - L.NX * n
    if has_payload:
        off = L.NX * n
        for k in range(3):
            m = L.POSITION_LIMIT - abs(y[off + k])
            if m < best:
                best, status, quad, state = m, L.ST_POSITION, -1, k
    return best, status, quad, state


@kernel()
def diagnostics(t, y, u_applied, model, work, out):
    """Fill one logged row ``out`` (N, NDIAG): inputs, surfaces, true and model f, lumped terms,
    weight norms, tensions and the Lyapunov function of eq. 16 (and the weight term of eq. 28).

    Call right after :func:`control` at the same (t, y), which leaves s and the model f in work.
    """
    n = u_applied.shape[0]
    cp = model.cp
    plant_forces(y, u_applied, model, work)
    has_net = int(cp[L.CP_KIND]) == L.CTRL_NSMC
    # SMC known on P1 solves the loop with the true f, which is f_true here (laws._known_paper)
    known_p1 = int(cp[L.CP_KIND]) == L.CTRL_SMC_KNOWN and model.sy[L.SY_PLANT] == L.PLANT_PAPER
    h = work.sigma.shape[0] // n
    off = L.NX * n + (L.NPAY if model.sy[L.SY_PLANT] == L.PLANT_CABLE else 0)
    for i in range(n):
        row = out[i]
        for k in range(4):
            row[L.D_U + k] = u_applied[i, k]
            row[L.D_S + k] = work.s[i, k]
        true_f(y, u_applied, i, model, work, row[L.D_F_TRUE: L.D_F_TRUE + 6])
        for k in range(6):
            row[L.D_F_MODEL + k] = row[L.D_F_TRUE + k] if known_p1 else work.fmodel[i, k]
        v = 0.0
        for k in range(4):
            row[L.D_LUMP_TRUE + k] = lumped(row[L.D_F_TRUE: L.D_F_TRUE + 6], cp, k)
            row[L.D_LUMP_MODEL + k] = lumped(row[L.D_F_MODEL: L.D_F_MODEL + 6], cp, k)
            v += 0.5 * work.s[i, k] ** 2
        row[L.D_VSURF] = v
        vw = 0.0
        for k in range(6):
            norm2 = 0.0
            if has_net:
                base = off + (i * L.N_OUT + k) * h
                for j in range(h):
                    norm2 += y[base + j] ** 2
            row[L.D_THNORM + k] = math.sqrt(norm2)
            vw += norm2
        row[L.D_VWEIGHT] = vw / (2.0 * cp[L.CP_GAMMA]) if has_net else 0.0
        row[L.D_TENSION] = work.tension[i] if model.sy[L.SY_PLANT] == L.PLANT_CABLE else 0.0


@kernel(inline="always")
def _write_log_row(t, y, u_applied, model, work, log_t, log_y, log_diag, idx):
    """Log row ``idx`` at (t, y); :func:`control` must have just run at the same (t, y)."""
    n = u_applied.shape[0]
    diagnostics(t, y, u_applied, model, work, log_diag[idx])
    log_t[idx] = t
    for k in range(log_y.shape[1]):
        log_y[idx, k] = y[k]
    for i in range(n):
        for k in range(L.NREF):
            log_diag[idx, i, L.NDIAG + k] = work.ref[i, k]


@kernel()
def _log_row(t, y, sampled, u_held, model, work, log_t, log_y, log_diag, idx):
    """Evaluate the controller at (t, y) and log it (the RK45 path; RK4 logs in its loop)."""
    if sampled:
        control(t, y, model, work, work.u_scratch, work.rate_scratch)
        _write_log_row(t, y, u_held, model, work, log_t, log_y, log_diag, idx)
    else:
        control(t, y, model, work, work.u, work.rate_scratch)
        _write_log_row(t, y, work.u, model, work, log_t, log_y, log_diag, idx)


@kernel(inline="always")
def _settle(y, cur, swapped):
    """Copy the current state into the caller's y when it lives in the spare buffer."""
    if swapped:
        for k in range(y.shape[0]):
            y[k] = cur[k]


# classical RK4 tableau: stage nodes and final weights
RK4_NODES = (0.0, 0.5, 0.5, 1.0)
RK4_WEIGHTS = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)


@kernel()
def integrate_rk4(y, t0, dt, step_begin, step_end, sample_every, log_every, model, work,
                  u_held, rate_held, stages, ytmp, log_t, log_y, log_diag, log_idx, log_final):
    """Advance ``y`` in place from step ``step_begin`` to ``step_end`` by classical RK4.

    ``stages`` (4, ny) and ``ytmp`` (ny,) are scratch arrays. ``sample_every = 0`` selects
    continuous control; otherwise the controller runs at steps that are multiples of it.
    Logged at steps that are multiples of ``log_every`` (into row ``log_idx[0]``,
    incremented) and, with ``log_final``, at ``step_end`` once the run completes. Returns
    (status, quad, state, step) at the first divergence, or (ST_COMPLETED, -1, -1, step_end).
    The chunked interface lets Python show progress between calls.

    The controller has one call site, inlined (a call would copy the Model and Work bundles in
    every stage, and each inlined copy costs seconds of compilation): every stage in
    continuous mode, stage 0 of a sample or log step in sampled mode. A log row reuses stage
    0's evaluation at (t, y).
    """
    n = u_held.shape[0]
    has_payload = model.sy[L.SY_PLANT] == L.PLANT_CABLE
    sampled = sample_every > 0
    ny = y.shape[0]
    n_plant = ny - rate_held.shape[0]
    # the state lives in ``cur``; a step writes the next state into ``spare`` and the two swap,
    # instead of copying it back (a pass over all ny states per step); _settle puts the state
    # into the caller's y on return
    cur, spare = y, ytmp
    swapped = False
    for step in range(step_begin, step_end + (1 if log_final else 0)):
        t = t0 + step * dt
        final = step == step_end  # the log-only pass at the end state
        is_log = final or step % log_every == 0
        is_sample = sampled and not final and step % sample_every == 0
        u_applied = u_held if sampled else work.u
        # row slices, not 2-D indexing: LLVM vectorises these loops only over slices
        for st in range(4):
            if st > 0:
                h = RK4_NODES[st] * dt
                prev = stages[st - 1]
                for k in range(ny):
                    spare[k] = cur[k] + h * prev[k]
            ys = spare if st > 0 else cur
            dy = stages[st]
            if not sampled or (st == 0 and (is_sample or is_log)):
                if not sampled:
                    u_out, rate_out = work.u, dy[n_plant:]
                elif is_sample:
                    u_out, rate_out = u_held, rate_held
                else:  # a log step between samples: evaluate, apply the held inputs
                    u_out, rate_out = work.u_scratch, work.rate_scratch
                control_inline(t + RK4_NODES[st] * dt, ys, model, work, u_out, rate_out)
            else:
                attitude_trig(ys, n, work.trig)
            if st == 0 and is_log:
                _write_log_row(t, cur, u_applied, model, work, log_t, log_y, log_diag,
                               log_idx[0])
                log_idx[0] += 1
                if final:
                    _settle(y, cur, swapped)
                    return L.ST_COMPLETED, -1, -1, step_end
            if sampled:
                for k in range(rate_held.shape[0]):
                    dy[n_plant + k] = rate_held[k]
            plant_derivative(ys, u_applied, model, work, dy)
        s0, s1, s2, s3 = stages[0], stages[1], stages[2], stages[3]
        # probe = sum of new_y * 0: 0 if every new state is finite, NaN otherwise (inf * 0 is
        # NaN; our fast-math flags keep NaN semantics, so x * 0 is not folded to 0); formed in
        # the same vectorised pass, not in a second scan over the network weights
        probe = 0.0
        for k in range(ny):
            v = cur[k] + dt * (RK4_WEIGHTS[0] * s0[k] + RK4_WEIGHTS[1] * s1[k]
                               + RK4_WEIGHTS[2] * s2[k] + RK4_WEIGHTS[3] * s3[k])
            spare[k] = v
            probe += v * 0.0
        if not math.isfinite(probe) or _limits_crossed(spare, n, has_payload):
            status, quad, state = check_state(spare, n, has_payload)
            if status != L.ST_COMPLETED:
                _settle(y, cur, swapped)  # the last finite state
                return status, quad, state, step + 1
        cur, spare = spare, cur
        swapped = not swapped
    _settle(y, cur, swapped)
    return L.ST_COMPLETED, -1, -1, step_end


@kernel()
def log_sample(t, y, model, work, log_t, log_y, log_diag, idx):
    """Log one continuous-mode sample (used by the RK45 reference path)."""
    _log_row(t, y, False, work.u, model, work, log_t, log_y, log_diag, idx)
