"""The learning environments' throughput against the batch kernel and Gymnasium's SyncVectorEnv,
and the time of ``gymnasium.make`` in machine units.

Usage::

    python benchmarks/bench_envs.py                    # 64 worlds, 1 s and 10 s episodes
    python benchmarks/bench_envs.py --worlds 16 --t-final 0.5 --rounds 1

For ``field-nsmc`` (3 quads, rotors, mocap sensing, Dryden wind) at 100 Hz control, ``--worlds``
worlds seeded 0, 1, ...: the batch kernel integrating them to ``--t-final``
(:func:`quadpayload.sim.batch.integrate_all`, bundles prepared beforehand), the vector
environment (``gymnasium.make_vec``) stepping them with the zero residual (the same closed
loop) to the end of the episode, with the run's terminations (divergence only, as the batch
kernel: ``envs.policy.RUN_TERMINATIONS``), and ``gymnasium.vector.SyncVectorEnv`` over as many
single environments doing the same. Each of ``--t-final`` (comma-separated episode lengths)
is measured on its own; an episode's end costs each world its outcome measures (``info``), so
the shorter the episode, the larger that share. Timed: the integration or the steps alone
(resets and bundles excluded), best of ``--rounds`` alternating rounds (SyncVectorEnv once),
compilation excluded by a warm-up. Printed: each wall time and the same-run ratios, and the
vector env's last step (every world's end info) alone. Then ``gymnasium.make`` of the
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


def time_episode(env, worlds: int) -> tuple[float, float]:
    """(wall time of one episode's steps, of its last step alone: every world's end info)."""
    env.reset(seed=0)
    zero = np.zeros((worlds,) + env.single_action_space.shape, np.float32)
    t0 = time.perf_counter()
    while True:
        t_last = time.perf_counter()
        _, _, term, trunc, _ = env.step(zero)
        if (term | trunc).all():
            break
        assert not (term | trunc).any(), "a world ended early"
    end = time.perf_counter()
    return end - t0, end - t_last


def measure(gym, env_id, t_final: float, args) -> None:
    from quadpayload.envs.policy import RUN_TERMINATIONS
    from quadpayload.envs.transport import TransportEnv

    overrides = {"sim.t_final": t_final, "sim.control_rate": 100.0}
    vec = gym.make_vec(env_id, num_envs=args.worlds, overrides=overrides,
                       threads=args.threads, termination=RUN_TERMINATIONS)
    time_batch(overrides, 2, args.threads)     # warm-up: compiled code loaded
    time_episode(vec, args.worlds)
    batch, vector = [], []
    for _ in range(args.rounds):
        batch.append(time_batch(overrides, args.worlds, args.threads))
        vector.append(time_episode(vec, args.worlds))
    vec.close()
    sync_env = gym.vector.SyncVectorEnv(
        [lambda: TransportEnv(overrides=overrides, termination=RUN_TERMINATIONS)] * args.worlds,
        autoreset_mode=gym.vector.AutoresetMode.NEXT_STEP)
    sync, _ = time_episode(sync_env, args.worlds)
    tb = min(batch)
    tv, t_end = min(vector)
    print(f"{args.worlds} worlds of 3 quads, {t_final:g} s at 100 Hz control, "
          f"{args.threads} threads (load average {os.getloadavg()[0]:.1f})")
    print(f"  batch kernel (integrate_all)   {tb:7.3f} s")
    print(f"  vector env (make_vec)          {tv:7.3f} s   {tb / tv:.2f}x the batch kernel "
          f"(its last step, every world's end info: {t_end:.3f} s; without it "
          f"{tb / (tv - t_end):.2f}x)")
    print(f"  SyncVectorEnv of single envs   {sync:7.3f} s   vector env {sync / tv:.1f}x faster")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=64)
    ap.add_argument("--t-final", default="1,10", help="comma-separated episode lengths [s]")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    import gymnasium as gym

    import quadpayload.envs  # noqa: F401  (registers quadpayload/Transport-v0)
    from quadpayload.envs import ENV_ID

    for t_final in (float(t) for t in args.t_final.split(",")):
        measure(gym, ENV_ID, t_final, args)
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
