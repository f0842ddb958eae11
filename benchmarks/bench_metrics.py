"""The metrics at many quads: their time against the simulation's, and a 100 000-quad run end
to end in machine units.

Usage::

    python benchmarks/bench_metrics.py                   # both parts, 3 rounds
    python benchmarks/bench_metrics.py --rounds 5 --t-final 2
    python benchmarks/bench_metrics.py --skip-large      # only the 10 000 quads

Part 1, in this process: ``paper-smc-known`` with ``formation.n=--n`` (default 10 000),
``initial.quad_positions=null`` and ``sim.t_final=--t-final`` (default 2 s, logged every 10 ms).
After one short warm run (numba compiles or loads its cache), each round simulates it, then
computes its metrics (``Result.metrics``) and their metrics.json text; the table gives the
best and the median over rounds of metrics / simulation and text / simulation, each ratio
measured within its round.

Part 2, whole processes: ``quadpayload run paper-smc-known --set formation.n=100000 --set
initial.quad_positions=null --set sim.t_final=0.01 --out DIR --quiet`` after one untimed run
(the numba cache warm), each round timed right after a measurement of the machine unit (MU:
the best of 3 of the fixed pure-Python loop ``sum(i * i for i in range(3 * 10**7))``, which
follows the machine's drift); time / MU, best and median. Beside it, alternating which goes
first, the same command with the scenario's own three quads: the floor of any run (start-up,
imports, the cached kernels, writing the folder). Then one more process runs the same
steps as ``quadpayload run`` with a clock around each (``--phases``): what each costs in MU
(the MU measured just before it) and as a share of that process.

Writes JSON (default benchmarks/results/metrics.json) with the load average, which matters on
a shared machine.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

T_START = time.perf_counter()   # --phases: the process's own clock, before any import of ours

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine_unit import machine_unit  # noqa: E402

LARGE = ["paper-smc-known", "--set", "formation.n=100000", "--set",
         "initial.quad_positions=null", "--set", "sim.t_final=0.01"]


def cli_command() -> list[str]:
    script = Path(sys.executable).parent / "quadpayload"
    return [str(script)] if script.is_file() else [sys.executable, "-m", "quadpayload"]


def many_quads(rounds: int, t_final: float, n: int) -> list[dict]:
    """Part 1: per round, the simulation's, the metrics' and the metrics.json text's seconds."""
    from quadpayload import load_scenario, simulate
    from quadpayload.sim.store import metrics_text

    def scenario(tf: float):
        return load_scenario("paper-smc-known", {"formation.n": n, "initial.quad_positions": None,
                                                 "sim.t_final": tf})

    simulate(scenario(0.01), progress=False)   # compile or load the kernels
    rows = []
    for k in range(rounds):
        t0 = time.perf_counter()
        result = simulate(scenario(t_final), progress=False)
        t1 = time.perf_counter()
        metrics = result.metrics()
        t2 = time.perf_counter()
        metrics_text(metrics)
        t3 = time.perf_counter()
        assert result.completed, result.message
        rows.append({"round": k, "n": n, "t_final": t_final, "samples": int(result.time.size),
                     "simulate_s": t1 - t0, "metrics_s": t2 - t1, "text_s": t3 - t2})
        print(f"  round {k}: simulate {t1 - t0:.2f} s, metrics {t2 - t1:.2f} s, "
              f"text {t3 - t2:.2f} s", flush=True)
    return rows


def large_run(rounds: int) -> list[dict]:
    """Part 2: per round, the MU and the seconds of the whole ``quadpayload run`` process of
    the large run and of the same run with its three quads (the floor of any run: start-up,
    imports, the cached kernels, writing)."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_metrics_") as tmp:
        large = cli_command() + ["run", *LARGE, "--out", tmp, "--quiet"]
        small = cli_command() + ["run", LARGE[0], "--set", "sim.t_final=0.01", "--out", tmp,
                                 "--quiet"]
        for argv in (large, small):
            subprocess.run(argv, check=True, capture_output=True)   # the numba cache warm
        pair = (("large", large), ("small", small))
        for k in range(rounds):
            row = {"round": k}
            for name, argv in (pair if k % 2 == 0 else pair[::-1]):   # alternate the first
                mu = machine_unit()
                t0 = time.perf_counter()
                subprocess.run(argv, check=True, capture_output=True)
                wall = time.perf_counter() - t0
                row.update({f"{name}_mu_s": mu, f"{name}_wall_s": wall,
                            f"{name}_wall_mu": wall / mu})
            rows.append(row)
            print(f"  round {k}: 100 000 quads {row['large_wall_mu']:.2f} MU, 3 quads "
                  f"{row['small_wall_mu']:.2f} MU (MU {row['large_mu_s']:.3f} s)", flush=True)
        mu = machine_unit()
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, __file__, "--phases", tmp], check=True,
                             capture_output=True, text=True)
        wall = time.perf_counter() - t0
    phases = json.loads(out.stdout.strip().splitlines()[-1])
    phases["interpreter start and exit"] = wall - sum(phases.values())
    return rows + [{"phases_s": phases, "mu_s": mu, "wall_s": wall}]


def phases(out: str) -> None:
    """``--phases DIR``: the steps of ``quadpayload run`` on the large run, each timed; prints
    one JSON line of seconds per step (the imports counted from this script's start)."""
    from quadpayload.cli.app import build_parser
    from quadpayload.cli.arguments import scenario_from_args
    from quadpayload.cli.run import run_summary
    from quadpayload.sim.results import dataset_content
    from quadpayload.sim.simulation import simulate
    from quadpayload.sim.store import metrics_text, write_netcdf, write_run_folder

    clock = {"imports": time.perf_counter() - T_START}

    def lap(name: str) -> None:
        clock[name] = time.perf_counter() - T_START - sum(clock.values())

    args = build_parser().parse_args(["run", *LARGE, "--out", out, "--quiet"])
    scenario = scenario_from_args(args)
    lap("scenario")
    result = simulate(scenario, progress=False)
    lap("simulate (assembly, integration)")
    metrics = result.metrics()
    lap("metrics")
    text = metrics_text(metrics)
    lap("metrics.json text")
    data, coords, attrs = dataset_content(result)
    lap("dataset content")
    written = write_run_folder(Path(out), lambda p: write_netcdf(p, data, coords, attrs), text)
    lap("result.nc, metrics.json, manifest")
    run_summary(scenario.name, result.message, result.wall_time_s, float(result.time[-1]),
                written, metrics)
    lap("summary")
    print(json.dumps(clock))


def report(small: list[dict], large: list[dict]) -> None:
    if small:
        r = small[0]
        metric = [row["metrics_s"] / row["simulate_s"] for row in small]
        text = [row["text_s"] / row["simulate_s"] for row in small]
        print(f"\nN = {r['n']}, {r['t_final']:g} s ({r['samples']} samples), "
              f"{len(small)} rounds\n")
        print("| ratio | best | median |\n|---|---:|---:|")
        print(f"| metrics / simulation | {min(metric):.3f} | {statistics.median(metric):.3f} |")
        print(f"| metrics.json text / simulation | {min(text):.3f} | "
              f"{statistics.median(text):.3f} |")
    if large:
        rounds = [row for row in large if "large_wall_mu" in row]
        print(f"\nwhole `quadpayload run` processes, 0.01 s, {len(rounds)} rounds\n")
        print("| quads | best [MU] | median [MU] |\n|---|---:|---:|")
        for name, n in (("large", "100 000"), ("small", "3")):
            runs = [row[f"{name}_wall_mu"] for row in rounds]
            print(f"| {n} | {min(runs):.2f} | {statistics.median(runs):.2f} |")
        print()
        last = large[-1]
        whole = last["wall_s"]
        print(f"one more process, by step ({whole / last['mu_s']:.2f} MU in all):\n")
        print("| step | MU | share |\n|---|---:|---:|")
        for name, seconds in last["phases_s"].items():
            print(f"| {name} | {seconds / last['mu_s']:.2f} | {seconds / whole:.0%} |")


def main() -> None:
    if len(sys.argv) == 3 and sys.argv[1] == "--phases":
        phases(sys.argv[2])
        return
    import os

    from _results import write_results

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--t-final", type=float, default=2.0, help="part 1's run [s] (2)")
    ap.add_argument("--n", type=int, default=10_000, help="part 1's quads (10 000)")
    ap.add_argument("--skip-large", action="store_true", help="no part 2")
    ap.add_argument("--json", type=Path,
                    default=Path(__file__).parent / "results" / "metrics.json")
    args = ap.parse_args()
    load = os.getloadavg()
    print(f"part 1: {args.n} quads, {args.t_final:g} s", flush=True)
    small = many_quads(args.rounds, args.t_final, args.n)
    large = []
    if not args.skip_large:
        print("part 2: 100 000 quads, whole processes", flush=True)
        large = large_run(args.rounds)
    report(small, large)
    write_results(str(args.json), small + large, command=" ".join(sys.argv),
                  load_average_start=load)


if __name__ == "__main__":
    main()
