"""Closed-loop simulation: a compiled fixed-step RK4 integrator and a scipy RK45 reference path,
both composed of the generic stage functions of stages.py.

The right-hand side is one sequence of stages: the plant prepares the state (attitude trig),
the reference gives the desired states, the sensors what the controller sees, the controller
the commanded inputs (and its own states' rates), the actuators the applied inputs (and their
own states' rates), the plant (with the environment's forces) the state derivative. The state
vector is ``[plant | controller | actuators]`` (stages.py). :func:`closed_loop_rhs_inline` composes
it for :func:`closed_loop_rhs` (the RK45 path's and the tests'); :func:`integrate_rk4` composes
the same inlined pieces (``_evaluate_controller``, ``_applied``) in its stage loop, where one
controller evaluation also serves the log row and the sampled mode's hold. Numba
specialises both on the parameter bundles' types, so every combination of parts gets its own
compiled integrator, cached on disk; this module imports no concrete part.

Two control modes (errata, control modes):

- continuous: the controller is evaluated inside every integrator stage (the paper's ode45 run);
  the controller's own states (NSMC weights) and the actuators' (rotor forces) are states of
  the closed loop, integrated by the same integrator;
- sampled: the controller runs every ``sample_every`` steps and its output is held between
  samples (zero-order hold), as on flight hardware. The controller-state rates are held too, so
  the weights take one forward-Euler step per control period: what a digital adaptive law does.
  The actuators are physics: their states' rates are evaluated in every stage, under the held
  command. A control delay of ``delay`` periods (``sim.control_delay``) holds, from sample k
  on, the input computed at sample k - delay (before sample ``delay``: the first input); the
  controller-state rates are not delayed (the controller's own computer integrates its law at
  once; only its output travels). docs/conventions.md, "Control delay".

Divergence (non-finite state, |phi| or |theta| > 1.5 rad, position beyond 1 km) ends a run with
a status naming the quad, the state and the time; the logs stop at the last finite sample.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit
from numba.typed import List

from quadpayload.core import compile_cache
from quadpayload.core import layout as L
from quadpayload.core.dispatch import (
    actuate,
    actuator_diagnostics,
    control,
    controller_diagnostics,
    passes_through,
    plant_derivative,
    plant_diagnostics,
    plant_forces,
    plant_prepare,
    reference,
    sense,
    sensor_diagnostics,
)
from quadpayload.core.numerics import kernel


@kernel(inline="always")
def _evaluate_controller(t, y, loop, work, sizes, u_out, rate_out):
    """Reference, sensors and controller at (t, y): commanded inputs into ``u_out``, the
    controller states' rates into ``rate_out``. Needs the plant's trig of y (plant_prepare)."""
    pw = work.plant
    reference(loop.reference, t, work.ref)
    if passes_through(loop.sensors):
        meas = y
        meas_trig = pw.trig
    else:
        sense(loop.sensors, t, y, pw.trig, work.sensors, work.meas, work.meas_trig)
        meas = work.meas
        meas_trig = work.meas_trig
    z = y[sizes.n_plant: sizes.n_plant + sizes.n_z]
    control(loop.controller, t, meas, meas_trig, work.ref, z, work.controller, loop.plant, pw,
            u_out, rate_out)


@kernel(inline="always")
def _applied(t, y, u_cmd, loop, work, sizes, x_rate):
    """The inputs the plant gets at (t, y) under the command ``u_cmd``: the commanded ones
    themselves where the actuators pass them through, else the actuators' output written into
    ``work.u_applied``, with their states' rates into ``x_rate`` (n_act,)."""
    if passes_through(loop.actuators):
        return u_cmd
    off = sizes.n_plant + sizes.n_z
    actuate(loop.actuators, t, u_cmd, y[off: off + sizes.n_act], work.actuators,
            work.u_applied, x_rate)
    return work.u_applied


@kernel(inline="always")
def closed_loop_rhs_inline(t, y, loop, work, sizes, sampled, dy):
    """dy/dt of the closed loop. Continuous mode evaluates the controller at (t, y); sampled
    mode applies the held inputs and controller-state rates."""
    n_plant = sizes.n_plant
    n_z = sizes.n_z
    plant_prepare(loop.plant, y, work.plant)
    if sampled:
        u_cmd = work.u_held
        for k in range(n_z):
            dy[n_plant + k] = work.rate_held[k]
    else:
        u_cmd = work.u
        _evaluate_controller(t, y, loop, work, sizes, u_cmd, dy[n_plant: n_plant + n_z])
    u = _applied(t, y, u_cmd, loop, work, sizes, dy[n_plant + n_z:])
    plant_derivative(loop.plant, loop.environment, t, y, u, work.plant, dy)


def _closed_loop_rhs(t, y, loop, work, sizes, sampled, dy):
    """:func:`closed_loop_rhs_inline`, callable from Python (the RK45 path and the tests)."""
    closed_loop_rhs_inline(t, y, loop, work, sizes, sampled, dy)


def rhs_function(loop, work, sizes, cacheable: bool = True):
    """A ``f(t, y)`` for scipy's solvers: the compiled closed-loop rhs, continuous mode."""
    rhs = compiled("closed_loop_rhs", cacheable)

    def f(t, y):
        y = np.ascontiguousarray(y, dtype=np.float64)  # the kernels take contiguous states
        dy = np.empty_like(y)
        rhs(t, y, loop, work, sizes, False, dy)
        return dy

    return f


@kernel(inline="always")
def _limits_crossed(y, n, has_payload):
    """Branch-free test of the attitude and position limits of :func:`divergence_margin`, run
    after every step; the culprit search (:func:`check_state`) runs only when it is true."""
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
def divergence_margin(y, n, has_payload):
    """The divergence tests (errata, divergence) in their fixed order: per quad, finiteness of
    its states, then |phi|, |theta| <= ATTITUDE_LIMIT and |x|, |y|, |z| <= POSITION_LIMIT; then
    finiteness of the payload, controller and actuator states; then the payload position.

    Returns (margin, status, quad, state): inside every limit, the smallest distance to one
    (rad or m) with the status, quad and state it belongs to; otherwise the first test failed
    in that order, with a negative margin (-inf for a non-finite state). quad = -1 for the
    payload, the controller or the actuator states, whose state index counts from the first
    state after the quads'; -1 as state index when none. A continuous event function for
    adaptive solvers while inside, whose root lands on the limit itself; past a limit only its
    sign matters.
    """
    best = math.inf
    status, quad, state = L.ST_COMPLETED, -1, -1
    for i in range(n):
        b = L.NX * i
        for k in range(L.NX):
            if not math.isfinite(y[b + k]):
                return -math.inf, L.ST_NONFINITE, i, k
        for k in (L.PHI, L.THETA):
            m = L.ATTITUDE_LIMIT - abs(y[b + k])
            if m < 0.0:
                return m, L.ST_ATTITUDE, i, k
            if m < best:
                best, status, quad, state = m, L.ST_ATTITUDE, i, k
        for k in range(3):
            m = L.POSITION_LIMIT - abs(y[b + k])
            if m < 0.0:
                return m, L.ST_POSITION, i, k
            if m < best:
                best, status, quad, state = m, L.ST_POSITION, i, k
    for k in range(L.NX * n, y.shape[0]):
        if not math.isfinite(y[k]):
            return -math.inf, L.ST_NONFINITE, -1, k - L.NX * n
    if has_payload:
        off = L.NX * n
        for k in range(3):
            m = L.POSITION_LIMIT - abs(y[off + k])
            if m < 0.0:
                return m, L.ST_POSITION, -1, k
            if m < best:
                best, status, quad, state = m, L.ST_POSITION, -1, k
    return best, status, quad, state


@kernel()
def check_state(y, n, has_payload):
    """The culprit of a divergence: (status, quad, state) of the first test of
    :func:`divergence_margin` that fails, or (ST_COMPLETED, -1, -1) when none does.

    The integrator tests finiteness and the limits branch-free every step (a probe sum and
    :func:`_limits_crossed`) and calls this search only on a hit.
    """
    margin, status, quad, state = divergence_margin(y, n, has_payload)
    if margin < 0.0:
        return status, quad, state
    return L.ST_COMPLETED, -1, -1


@kernel(inline="always")
def _write_log_row(t, y, u_cmd, u_applied, loop, work, sizes, log_t, log_y, log_diag, idx):
    """Log row ``idx`` at (t, y): states, applied inputs, reference, the plant's, the
    controller's, the actuators' and the sensors' diagnostics. The sensors, the controller and
    the actuators must have just run at the same (t, y); ``u_cmd`` is the command the actuators
    got."""
    n = sizes.n
    pw = work.plant
    row = log_diag[idx]
    plant_forces(loop.plant, t, y, u_applied, pw)
    plant_diagnostics(loop.plant, y, u_applied, pw, row[:, sizes.d_plant: sizes.d_ctrl])
    z = y[sizes.n_plant: sizes.n_plant + sizes.n_z]
    controller_diagnostics(loop.controller, t, y, pw.trig, work.ref, z, work.controller,
                           loop.plant, pw, u_applied, row[:, sizes.d_ctrl: sizes.d_act])
    if not passes_through(loop.actuators):
        off = sizes.n_plant + sizes.n_z
        actuator_diagnostics(loop.actuators, t, u_cmd, y[off: off + sizes.n_act],
                             work.actuators, u_applied, row[:, sizes.d_act: sizes.d_sens])
    if not passes_through(loop.sensors):
        sensor_diagnostics(loop.sensors, t, work.meas, work.meas_trig, work.sensors,
                           row[:, sizes.d_sens: sizes.d_width])
    log_t[idx] = t
    for k in range(log_y.shape[1]):
        log_y[idx, k] = y[k]
    for i in range(n):
        for k in range(4):
            row[i, k] = u_applied[i, k]
        for k in range(L.NREF):
            row[i, 4 + k] = work.ref[i, k]


def _log_sample(t, y, loop, work, sizes, log_t, log_y, log_diag, idx):
    """Evaluate the controller at (t, y) and log it (continuous mode; the RK45 path)."""
    plant_prepare(loop.plant, y, work.plant)
    _evaluate_controller(t, y, loop, work, sizes, work.u, work.rate_scratch)
    u = _applied(t, y, work.u, loop, work, sizes, work.act_rate_scratch)
    _write_log_row(t, y, work.u, u, loop, work, sizes, log_t, log_y, log_diag, idx)


@kernel(inline="always")
def _settle(y, cur, swapped):
    """Copy the current state into the caller's y when it lives in the spare buffer."""
    if swapped:
        for k in range(y.shape[0]):
            y[k] = cur[k]


@kernel(inline="always")
def _delay_input(work, k, delay):
    """Sample k of a delayed loop: push the input just computed (``work.u_scratch``) into the
    ring of the last ``delay`` ones and hold the one computed at sample k - delay in
    ``work.u_held``; sample 0 fills the ring with the first input."""
    ring = work.u_ring
    slot = k % delay
    fresh = work.u_scratch
    for i in range(fresh.shape[0]):
        for j in range(4):
            if k == 0:
                for s in range(delay):
                    ring[s, i, j] = fresh[i, j]
            work.u_held[i, j] = ring[slot, i, j]
            ring[slot, i, j] = fresh[i, j]


# classical RK4 tableau: stage nodes and final weights
RK4_NODES = (0.0, 0.5, 0.5, 1.0)
RK4_WEIGHTS = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)


def _integrate_rk4(y, t0, dt, step_begin, step_end, sample_every, delay, log_every, loop, work,
                   sizes, log_t, log_y, log_diag, log_idx, log_final):
    """Advance ``y`` in place from step ``step_begin`` to ``step_end`` by classical RK4.

    ``sample_every = 0`` selects continuous control; otherwise the controller runs at steps that
    are multiples of it, and its input is applied ``delay`` samples later (:func:`_delay_input`;
    0: at once). Logged at steps that are multiples of ``log_every`` (into row
    ``log_idx[0]``, incremented) and, with ``log_final``, at ``step_end`` once the run completes.
    Returns (status, quad, state, step) at the first divergence, or (ST_COMPLETED, -1, -1,
    step_end). The chunked interface lets Python show progress between calls.

    The controller has one call site, inlined: every stage in continuous mode, stage 0 of a
    sample or log step in sampled mode. A log row reuses stage 0's evaluation at (t, y).
    """
    n = sizes.n
    has_payload = sizes.has_payload
    sampled = sample_every > 0
    ny = y.shape[0]
    n_plant = sizes.n_plant
    n_z = sizes.n_z
    stages = work.stages
    # the state lives in ``cur``; a step writes the next state into ``spare`` and the two swap,
    # instead of copying it back; _settle puts the state into the caller's y on return
    cur, spare = y, work.ytmp
    swapped = False
    for step in range(step_begin, step_end + (1 if log_final else 0)):
        t = t0 + step * dt
        final = step == step_end  # the log-only pass at the end state
        is_log = final or step % log_every == 0
        is_sample = sampled and not final and step % sample_every == 0
        u_cmd = work.u_held if sampled else work.u
        # row slices, not 2-D indexing: LLVM vectorises these loops only over slices
        for st in range(4):
            if st > 0:
                h = RK4_NODES[st] * dt
                prev = stages[st - 1]
                for k in range(ny):
                    spare[k] = cur[k] + h * prev[k]
            ys = spare if st > 0 else cur
            dy = stages[st]
            plant_prepare(loop.plant, ys, work.plant)
            if not sampled or (st == 0 and (is_sample or is_log)):
                if not sampled:
                    u_out, rate_out = work.u, dy[n_plant: n_plant + n_z]
                elif is_sample:  # a delayed input goes through the ring (_delay_input)
                    u_out = work.u_scratch if delay > 0 else work.u_held
                    rate_out = work.rate_held
                else:  # a log step between samples: evaluate, apply the held inputs
                    u_out, rate_out = work.u_scratch, work.rate_scratch
                if is_sample and work.held_ready[0] != 0:
                    work.held_ready[0] = 0  # evaluate_sample ran at this (t, y): keep its hold
                else:
                    _evaluate_controller(t + RK4_NODES[st] * dt, ys, loop, work, sizes, u_out,
                                         rate_out)
                    if is_sample and delay > 0:
                        _delay_input(work, step // sample_every, delay)
            u = _applied(t + RK4_NODES[st] * dt, ys, u_cmd, loop, work, sizes,
                         dy[n_plant + n_z:])
            if st == 0 and is_log:
                _write_log_row(t, cur, u_cmd, u, loop, work, sizes, log_t, log_y, log_diag,
                               log_idx[0])
                log_idx[0] += 1
                if final:
                    _settle(y, cur, swapped)
                    return L.ST_COMPLETED, -1, -1, step_end
            if sampled:
                for k in range(n_z):
                    dy[n_plant + k] = work.rate_held[k]
            plant_derivative(loop.plant, loop.environment, t + RK4_NODES[st] * dt, ys, u,
                             work.plant, dy)
        s0, s1, s2, s3 = stages[0], stages[1], stages[2], stages[3]
        # probe = sum of new_y * 0: 0 if every new state is finite, NaN otherwise (inf * 0 is
        # NaN; our fast-math flags keep NaN semantics, so x * 0 is not folded to 0); formed in
        # the same vectorised pass, not in a second scan over the controller states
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


def _evaluate_sample(y, t0, dt, step, loop, work, sizes):
    """The sampled controller's evaluation at step ``step`` of state ``y``, as
    :func:`_integrate_rk4` makes it at a sample step: the held inputs and controller-state rates
    into ``work.u_held`` and ``work.rate_held``, the measurement into ``work.meas``. Marks the
    hold ready (``work.held_ready``), so the integrator's next call, starting at this step,
    applies the hold (changed or not, quadpayload.envs) instead of evaluating again."""
    plant_prepare(loop.plant, y, work.plant)
    _evaluate_controller(t0 + step * dt + RK4_NODES[0] * dt, y, loop, work, sizes,
                         work.u_held, work.rate_held)
    work.held_ready[0] = 1


# one Python source, two dispatchers each: the package's parts compile into the on-disk cache; a
# part from outside the package (stages.Part.cacheable) compiles for the process only, since the
# cache index pickles the parameter types by module name. The integrator releases the GIL, so a
# batch runs on several threads through the same compiled function.
_ENTRY_POINTS = {"integrate_rk4": (_integrate_rk4, {"nogil": True}),
                 "closed_loop_rhs": (_closed_loop_rhs, {}),
                 "log_sample": (_log_sample, {}),
                 "evaluate_sample": (_evaluate_sample, {"nogil": True})}
_COMPILED = {(name, cache): kernel(cache=cache, **options)(fn)
             for name, (fn, options) in _ENTRY_POINTS.items() for cache in (True, False)}
integrate_rk4 = _COMPILED["integrate_rk4", True]
closed_loop_rhs = _COMPILED["closed_loop_rhs", True]
log_sample = _COMPILED["log_sample", True]
evaluate_sample = _COMPILED["evaluate_sample", True]


def _own_copy(fn, name: str):
    """``fn`` under the name ``name``: numba names a function's disk-cache file after its
    qualified name and keys an entry by signature and bytecode only, so a second dispatcher of
    the same function with other options needs a name of its own not to load the first's
    code."""
    copy = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__,
                              fn.__closure__)
    copy.__qualname__ = name
    copy.__doc__ = fn.__doc__
    return copy


# the integrator and the evaluation as the environments' step calls them: inlined by LLVM into
# the step's loop over worlds, so a call passes no bundles by value (a loop's ~200 arrays at
# every call: the step took 0.79x the batch kernel's time per control period with the calls,
# 0.85x inlined, single thread, bit for bit the same states)
_integrate_rk4_stepped, _evaluate_sample_stepped = (
    kernel(nogil=True, forceinline=True)(_own_copy(fn, name))
    for fn, name in ((_integrate_rk4, "_integrate_rk4_stepped"),
                     (_evaluate_sample, "_evaluate_sample_stepped")))


def _step_worlds(rows, ws, steps, codes, sample_every, n_steps):
    """One control period of the worlds ``ws`` (quadpayload.envs): world w's integrator call
    from ``steps[w]`` (to ``n_steps`` at most), then its controller's evaluation at the new step
    unless the run ended there or diverged, exactly as the two calls from Python would make
    them; ``steps`` and ``codes`` (W, 3: status, quad, state) are updated in place. ``rows`` is
    a ``numba.typed.List`` of the worlds' integrator arguments (envs.stepping.world_row): one
    call unboxes it once, where a call per world unboxes the ~200 arrays of its bundles again
    (about a third of what a control period of three quads computes)."""
    for i in range(ws.shape[0]):
        w = ws[i]
        y, dt, log_every, loop, work, sizes, log_t, log_y, log_diag, log_idx = rows[w]
        begin = steps[w]
        end = min(begin + sample_every, n_steps)
        # no control delay: environments refuse one (envs.episodes.environment_scenario)
        code, quad, state, at = _integrate_rk4_stepped(y, 0.0, dt, begin, end, sample_every,
                                                       0, log_every, loop, work, sizes, log_t,
                                                       log_y, log_diag, log_idx,
                                                       end == n_steps)
        steps[w] = at
        codes[w, 0] = code
        codes[w, 1] = quad
        codes[w, 2] = state
        if code == L.ST_COMPLETED and end < n_steps:
            _evaluate_sample_stepped(y, 0.0, dt, end, loop, work, sizes)


def _world_rows(row, n):
    """A typed List of ``n`` copies of ``row`` (every world's place, filled at its reset)."""
    rows = List()
    for _ in range(n):
        rows.append(row)
    return rows


def _set_world_row(rows, w, row):
    rows[w] = row


# a typed List is reference-counted, so these keep numba's reference counting (the kernels they
# call do not), and are cached on the kernel sources' hash like them: the List is made and
# written only here, since its own Python methods compile for its item type in every process
# (seconds for a loop's bundles). The step is cached like the integrator it inlines: worlds
# whose parts are outside the disk cache are stepped from Python (envs.stepping.Stepper).
# ``forceinline`` is pinned as in every kernel (core.numerics.kernel).
step_worlds, world_rows, set_world_row = (
    compile_cache.enable(njit(nogil=True, cache=False, forceinline=False)(fn))
    for fn in (_step_worlds, _world_rows, _set_world_row))


def compiled(name: str, cacheable: bool):
    """The dispatcher of entry point ``name`` for a run whose parts are all ``cacheable``."""
    return _COMPILED[name, bool(cacheable)]


def entry_point(name: str, cacheable: bool, args: tuple):
    """The compiled code of entry point ``name`` for arguments of the types of ``args``, to be
    called with such arguments without the dispatcher's type resolution of every call (about
    70 us on a loop's bundles, as much as a control period of three quads takes): for a loop
    stepped one control period at a time (quadpayload.envs). The same machine code as the
    dispatcher's."""
    dispatcher = compiled(name, cacheable)
    return dispatcher.compile(tuple(dispatcher.typeof_pyval(a) for a in args))


def integrator(cacheable: bool):
    """The RK4 dispatcher for a run whose parts are all ``cacheable`` (or not)."""
    return compiled("integrate_rk4", cacheable)
