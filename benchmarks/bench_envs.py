"""The learning environments' throughput against the batch kernel and Gymnasium's SyncVectorEnv,
and the time of ``gymnasium.make`` in machine units.

Usage::

    python benchmarks/bench_envs.py                    # 64 worlds, 1 s episodes, 2 threads
    python benchmarks/bench_envs.py --worlds 16 --t-final 0.5 --rounds 1

For ``field-nsmc`` (3 quads, rotors, mocap sensing, Dryden wind) at 100 Hz control, ``--worlds``
worlds seeded 0, 1, ...: the batch kernel integrating them to ``--t-final``
(:func:`quadpayload.sim.batch.integrate_all`, bundles prepared beforehand), the vector
environment (``gymnasium.make_vec``) stepping them with the zero residual (the same closed
loop) to the end of the episode, and ``gymnasium.vector.SyncVectorEnv`` over as many single
environments doing the same. Timed: the integration or the steps alone (resets and bundles
excluded), best of ``--rounds`` alternating rounds (SyncVectorEnv once), compilation excluded
by a warm-up. Printed: each wall time and the same-run ratios. Then ``gymnasium.make`` of the
environment once compiled (best of 5) over the machine unit measured in the same run.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from _machine_unit import machine_unit

SCENARIO = "field-nsmc"


def time_batch(overrides: dict, worlds: int, threads: int) -> float:
    from quadpayload.config.scenario import load_scenario
    from quadpayload.sim.batch import integrate_all
    from quadpayload.sim.simulation import Rk4Run

    runs = [Rk4Run(load_scenario(SCENARIO, {**overrides, "sim.seed": w}))
            for w in range(worlds)]
    t0 = time.perf_counter()
    integrate_all(runs, threads)
    wall = time.perf_counter() - t0
    assert all(r.status.completed for r in runs), "a benchmark run diverged"
    return wall


def time_episode(env, worlds: int) -> float:
    env.reset(seed=0)
    zero = np.zeros((worlds,) + env.single_action_space.shape, np.float32)
    t0 = time.perf_counter()
    while True:
        _, _, term, trunc, _ = env.step(zero)
        if (term | trunc).all():
            break
        assert not (term | trunc).any(), "a world ended early"
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=64)
    ap.add_argument("--t-final", type=float, default=1.0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    import gymnasium as gym

    import quadpayload.envs  # noqa: F401  (registers quadpayload/Transport-v0)
    from quadpayload.envs import ENV_ID
    from quadpayload.envs.transport import TransportEnv

    overrides = {"sim.t_final": args.t_final, "sim.control_rate": 100.0}
    vec = gym.make_vec(ENV_ID, num_envs=args.worlds, overrides=overrides,
                       threads=args.threads)
    time_batch(overrides, 2, args.threads)     # warm-up: compiled code loaded
    time_episode(vec, args.worlds)
    batch, vector = [], []
    for _ in range(args.rounds):
        batch.append(time_batch(overrides, args.worlds, args.threads))
        vector.append(time_episode(vec, args.worlds))
    sync_env = gym.vector.SyncVectorEnv([lambda: TransportEnv(overrides=overrides)]
                                        * args.worlds, autoreset_mode=gym.vector.AutoresetMode
                                        .NEXT_STEP)
    sync = time_episode(sync_env, args.worlds)
    tb, tv = min(batch), min(vector)
    print(f"{args.worlds} worlds of 3 quads, {args.t_final:g} s at 100 Hz control, "
          f"{args.threads} threads (load average {os.getloadavg()[0]:.1f})")
    print(f"  batch kernel (integrate_all)   {tb:7.3f} s")
    print(f"  vector env (make_vec)          {tv:7.3f} s   {tb / tv:.2f}x the batch kernel")
    print(f"  SyncVectorEnv of single envs   {sync:7.3f} s   vector env {sync / tv:.1f}x faster")
    makes = []
    for _ in range(5):
        t0 = time.perf_counter()
        gym.make(ENV_ID).reset()
        makes.append(time.perf_counter() - t0)
    mu = machine_unit()
    print(f"  gymnasium.make + reset, compiled: {min(makes):.3f} s = {min(makes) / mu:.3f} MU "
          f"(MU {mu:.2f} s)")


if __name__ == "__main__":
    main()
