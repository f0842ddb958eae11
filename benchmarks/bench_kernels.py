"""Per-piece cost of one controller evaluation: ns per quad and call, in compiled loops.

Usage::

    python benchmarks/bench_kernels.py                 # paper-nsmc, the default h = 20
    python benchmarks/bench_kernels.py --scenario cable-nsmc --rounds 60

The state is the one ``--scenario`` reaches after 5 s. Each piece is called ``--calls`` times in
a compiled loop that perturbs its input slightly (so that nothing is hoisted out of the loop),
the pieces alternate for ``--rounds`` rounds, and each keeps its best: on a shared machine
whose speed changes from minute to minute, the best is the code's cost. Pieces: the attitude
trig, the network's inputs and hidden layer (eq. 23 before tanh), the activation, outputs and
weight rates (eqs. 24, 27), the whole controller, and the plant's right-hand side. Writes
nothing; prints a table.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import quadpayload as qp  # noqa: E402
from quadpayload import layout as L  # noqa: E402
from quadpayload.assemble import assemble  # noqa: E402
from quadpayload.controllers.laws import control, control_inline  # noqa: E402
from quadpayload.controllers.network import (  # noqa: E402
    activate,
    hidden_preactivation,
    network_inputs,
    outputs_and_rates,
)
from quadpayload.engine import make_work, plant_derivative  # noqa: E402
from quadpayload.numerics import kernel  # noqa: E402
from quadpayload.plants.quadrotor import attitude_trig  # noqa: E402


@kernel()
def _trig(calls, y, model, work, rate, dy):
    n = work.u.shape[0]
    for _ in range(calls):
        y[L.PHI] += 1e-15
        attitude_trig(y, n, work.trig)
    return work.trig[0, 0]


@kernel()
def _inputs_hidden(calls, y, model, work, rate, dy):
    n = work.u.shape[0]
    h = work.sigma.shape[0] // n
    for _ in range(calls):
        y[L.X] += 1e-15
        for i in range(n):
            network_inputs(y, i, n, work.ref[i], work.e_pos, work.e_vel, work.e_sum, model.cp,
                           work.varpi)
            hidden_preactivation(model.H[i], work.varpi, work.sigma[i * h: (i + 1) * h])
    return work.sigma[0]


@kernel()
def _activation(calls, y, model, work, rate, dy):
    # the preactivation is restored from dy's first entries each time (a copy of n h values)
    m = work.sigma.shape[0]
    for _ in range(calls):
        for k in range(m):
            work.sigma[k] = dy[k]
        activate(work.sigma)
    return work.sigma[0]


@kernel()
def _outputs_rates(calls, y, model, work, rate, dy):
    n = work.u.shape[0]
    h = work.sigma.shape[0] // n
    off = y.shape[0] - rate.shape[0]
    for _ in range(calls):
        work.s[0, 0] += 1e-15
        for i in range(n):
            outputs_and_rates(y, off + i * L.N_OUT * h, work.sigma[i * h: (i + 1) * h],
                              work.s[i], model.cp, work.fmodel[i], rate, i * L.N_OUT * h)
    return work.fmodel[0, 0]


@kernel()
def _controller(calls, y, model, work, rate, dy):
    for _ in range(calls):
        y[L.X] += 1e-15
        control_inline(5.0, y, model, work, work.u, rate)
    return work.u[0, 0]


@kernel()
def _plant(calls, y, model, work, rate, dy):
    for _ in range(calls):
        work.u[0, 0] += 1e-15
        plant_derivative(y, work.u, model, work, dy)
    return dy[L.ZD]


PIECES = {"attitude trig": _trig, "network inputs + hidden layer": _inputs_hidden,
          "activation (incl. a copy)": _activation, "outputs + weight rates": _outputs_rates,
          "whole controller": _controller, "plant right-hand side": _plant}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper-nsmc")
    ap.add_argument("--rounds", type=int, default=40)
    ap.add_argument("--calls", type=int, default=20000)
    args = ap.parse_args(argv)
    scn = qp.load_scenario(args.scenario, {"sim.t_final": 5.0})
    res = qp.simulate(scn)
    a = assemble(scn)
    y = a.y0.copy()
    y[: a.n_plant] = res.states[-1]
    y[a.n_plant:] = np.ravel(res.theta_final)
    work = make_work(a.n, a.hidden_units, a.n_theta)
    rate = np.zeros(a.n_theta)
    dy = np.zeros_like(y)
    control(5.0, y, a.model, work, work.u, rate)  # leaves refs, errors, s and sigma in work
    dy[: work.sigma.shape[0]] = work.sigma
    has_net = a.n_theta > 0
    pieces = {k: f for k, f in PIECES.items() if has_net or "network" not in k
              and "activation" not in k and "outputs" not in k}
    best = dict.fromkeys(pieces, np.inf)
    for f in pieces.values():
        f(2, y.copy(), a.model, work, rate, dy)  # compile
    for _ in range(args.rounds):
        for name, f in pieces.items():
            yy = y.copy()
            t0 = time.perf_counter()
            f(args.calls, yy, a.model, work, rate, dy)
            best[name] = min(best[name], (time.perf_counter() - t0) / args.calls / a.n * 1e9)
    print(f"{args.scenario}: N = {a.n}, h = {a.hidden_units}; best of {args.rounds} rounds, "
          f"ns per quad and call")
    for name, v in best.items():
        print(f"  {name:32s} {v:7.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
