"""A residual policy on top of the NSMC controller, trained by CMA-ES, judged on held-out draws.

Usage::

    python examples/learning/train_residual.py --generations 12 --out out/learning
    python examples/learning/train_residual.py --generations 2 --t-final 2 --draws 2 --out /tmp/l

The policy is linear in each quad's observation, shared by the quads: a = tanh(K obs + k0),
K (4, 25), k0 (4,), a ``residual:nsmc`` action (docs/learning.md). CMA-ES (the ``cmaes``
package, Optuna's) searches K and k0 from zero (the controller itself); a candidate's fitness is
the mean episode return over ``--draws`` training draws of ``field-nsmc`` (wind, sensor noise:
seeds 0, 1, ...), one vector environment stepping every candidate's draws at once. The best
policy and the zero residual are then run on held-out draws (seeds from 1000) and compared on
the field study's outcome measures (sim/outcomes.py), which each episode's last ``info``
carries. Writes ``learning.json`` (the curve, the comparison), ``policy.json`` (the best
policy: ``quadpayload study field --policy OUT/policy.json`` ranks it beside the controllers)
and, with ``--figure``, the learning curve as a PNG.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
from cmaes import CMA

import quadpayload.envs  # noqa: F401  (registers quadpayload/Transport-v0)
from quadpayload.envs import ENV_ID
from quadpayload.envs.policy import LinearPolicy

N_PARAMS = LinearPolicy.N_PARAMS
HELD_OUT_SEED = 1000
ACTION = "residual:nsmc"


def policy_actions(params: np.ndarray, obs: np.ndarray) -> np.ndarray:
    """Actions (W, N, 4) of the linear policy ``params`` (N_PARAMS,) on ``obs`` (W, N, 25)."""
    return LinearPolicy.of_vector(params, label="candidate")(obs)


def episodes(venv, params_per_world: np.ndarray, seeds: list[int]):
    """Every world's return and last info over one episode, world w under policy
    ``params_per_world[w]``, seeded ``seeds[w]``."""
    W = venv.num_envs
    obs, _ = venv.reset(seed=seeds)
    returns = np.zeros(W)
    ends: list[dict | None] = [None] * W
    while any(e is None for e in ends):
        actions = np.stack([policy_actions(params_per_world[w], obs[w:w + 1])[0]
                            for w in range(W)])
        obs, reward, term, trunc, ended = venv.unwrapped.step_worlds(actions)
        live = np.array([e is None for e in ends])
        returns[live] += reward[live]
        for w, info in ended.items():
            if ends[w] is None:
                ends[w] = info
    return returns, ends


def train(generations: int, population: int, draws: int, t_final: float, sigma: float,
          threads: int, seed: int = 0):
    overrides = {"sim.t_final": t_final, "sim.control_rate": 100.0}
    venv = gym.make_vec(ENV_ID, num_envs=population * draws, overrides=overrides,
                        action=ACTION, threads=threads)
    es = CMA(mean=np.zeros(N_PARAMS), sigma=sigma, population_size=population, seed=seed)
    curve, best, best_fit = [], np.zeros(N_PARAMS), -np.inf
    for g in range(generations):
        candidates = [es.ask() for _ in range(population)]
        per_world = np.repeat(np.array(candidates), draws, axis=0)
        # the same training draws (seeds 0 .. draws-1) for every candidate and generation
        returns, _ = episodes(venv, per_world, [w % draws for w in range(population * draws)])
        fitness = returns.reshape(population, draws).mean(axis=1)
        es.tell([(c, -f) for c, f in zip(candidates, fitness, strict=True)])
        k = int(np.argmax(fitness))
        if fitness[k] > best_fit:
            best, best_fit = candidates[k], float(fitness[k])
        curve.append({"generation": g + 1, "best": float(fitness.max()),
                      "mean": float(fitness.mean())})
        print(f"generation {g + 1}: best return {fitness.max():.2f}, mean {fitness.mean():.2f}")
    venv.close()
    return best, curve, overrides


def held_out(params: np.ndarray, overrides: dict, draws: int, threads: int) -> dict:
    """The policy and the zero residual (the NSMC controller alone) on held-out draws."""
    venv = gym.make_vec(ENV_ID, num_envs=2 * draws, overrides=overrides,
                        action=ACTION, threads=threads)
    per_world = np.array([params] * draws + [np.zeros(N_PARAMS)] * draws)
    seeds = [HELD_OUT_SEED + (w % draws) for w in range(2 * draws)]
    returns, ends = episodes(venv, per_world, seeds)
    venv.close()
    out = {}
    for name, rows in (("policy", range(draws)), ("nsmc", range(draws, 2 * draws))):
        outcomes = [ends[w]["outcomes"] for w in rows]
        out[name] = {"return": float(np.mean(returns[list(rows)])),
                     "success": float(np.mean([o["success"] for o in outcomes])),
                     **{k: float(np.nanmean([o[k] for o in outcomes]))
                        for k in ("payload_rms_m", "formation_rms_m", "min_separation_m",
                                  "thrust_impulse_ns", "chattering")}}
    return out


def figure(curve: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    g = [c["generation"] for c in curve]
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.plot(g, [c["best"] for c in curve], label="best candidate")
    ax.plot(g, [c["mean"] for c in curve], label="population mean")
    ax.set_xlabel("CMA-ES generation")
    ax.set_ylabel("mean episode return (training draws)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=12)
    ap.add_argument("--population", type=int, default=8)
    ap.add_argument("--draws", type=int, default=4, help="training and held-out draws each")
    ap.add_argument("--t-final", type=float, default=6.0)
    ap.add_argument("--sigma", type=float, default=0.05)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--figure", type=Path, default=None, help="the learning curve's PNG")
    args = ap.parse_args(argv)
    best, curve, overrides = train(args.generations, args.population, args.draws,
                                   args.t_final, args.sigma, args.threads)
    comparison = held_out(best, overrides, args.draws, args.threads)
    report = {"curve": curve, "held_out": comparison, "policy": best.tolist(),
              "settings": vars(args) | {"out": str(args.out), "figure": str(args.figure)}}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "learning.json").write_text(json.dumps(report, indent=1))
    LinearPolicy.of_vector(best, label="cma-residual", action=ACTION, base="field-nsmc",
                           overrides={"sim.control_rate": overrides["sim.control_rate"]}
                           ).save(args.out / "policy.json")
    if args.figure is not None:
        figure(curve, args.figure)
    for name, row in comparison.items():
        print(f"held out, {name}: " + ", ".join(f"{k} {v:.3g}" for k, v in row.items()))
    return report


if __name__ == "__main__":
    main()
