"""Compile time of the closed loop, in machine units, from an empty numba cache.

Usage::

    python benchmarks/bench_compile.py                       # this tree
    python benchmarks/bench_compile.py --base HEAD~3         # and a revision, interleaved

Every measurement is a fresh process (``quadpayload run SCENARIO --set sim.t_final=0.01``) and
is reported as its wall time over the machine unit (MU: the seconds of a fixed pure-Python loop,
best of 3, the loop of the project's ``machine-unit`` tool), measured before each sequence, so
that the figures survive the machine's drift. Per side and round:

- ``cold``: each of ``--cold`` (default ``paper-nsmc,cable-geometric``) from its own empty
  cache;
- ``then``: the sequence ``--sequence`` in one cache that starts empty: the first entry compiles
  everything it needs, each later one only what it does not share with those before it;
- ``warm``: the first of ``--cold`` again from its filled cache (the start-up of a cached run).

With ``--base REV`` the revision is installed as in ``bench_ab.py`` and the two sides alternate
which goes first, round by round. Prints a table of medians over the rounds and writes
``benchmarks/results/compile-<timestamp>.json``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _machine_unit import machine_unit  # noqa: E402
from _results import write_results  # noqa: E402
from bench_ab import REPO, RESULTS, SetupError, base_venv, git  # noqa: E402

COLD = "paper-nsmc,cable-geometric"
SEQUENCE = "paper-smc-known,paper-smc-unknown,paper-nsmc,cable-nsmc,cable-geometric,field-nsmc"


def timed_run(python: str, env: dict, sid: str, out: Path) -> float:
    """Wall seconds of one ``quadpayload run`` process of ``sid`` (0.01 s simulated)."""
    start = time.perf_counter()
    proc = subprocess.run([python, "-m", "quadpayload", "run", sid, "--set", "sim.t_final=0.01",
                           "--out", str(out), "--quiet"], env=env, capture_output=True,
                          text=True)
    if proc.returncode:
        raise RuntimeError(f"{sid} exited with {proc.returncode}:\n{proc.stderr[-2000:]}")
    return time.perf_counter() - start


def side_env(cache: Path, pythonpath: Path | None) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    env.pop("PYTHONPATH", None)
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    return env


def measure_side(python: str, pythonpath: Path | None, cold: list[str], sequence: list[str],
                 work: Path) -> dict:
    """One round of one side: cold runs, the shared-cache sequence and a warm start, in MU."""
    row = {}
    for sid in cold:
        cache = Path(tempfile.mkdtemp(dir=work))
        unit = machine_unit()
        env = side_env(cache, pythonpath)
        row[f"cold {sid}"] = timed_run(python, env, sid, work / "out") / unit
        if sid == cold[0]:
            row[f"warm {sid}"] = timed_run(python, env, sid, work / "out") / unit
    cache = Path(tempfile.mkdtemp(dir=work))
    unit = machine_unit()
    for sid in sequence:
        row[f"then {sid}"] = timed_run(python, side_env(cache, pythonpath), sid,
                                       work / "out") / unit
    row["then total"] = sum(row[f"then {sid}"] for sid in sequence)
    row["cold mean"] = statistics.mean(row[f"cold {sid}"] for sid in cold)
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", default=None, help="git revision to compare against")
    ap.add_argument("--keep-venv", type=Path, default=None, metavar="DIR",
                    help="install the base into DIR and keep it; reuse DIR if it works")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--cold", default=COLD, help="comma-separated scenario ids")
    ap.add_argument("--sequence", default=SEQUENCE, help="comma-separated scenario ids")
    args = ap.parse_args(argv)
    cold = [s for s in args.cold.split(",") if s]
    sequence = [s for s in args.sequence.split(",") if s]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        sides = [("tree", sys.executable, REPO / "src")]
        meta = {"tree": git("rev-parse", "HEAD")}
        if args.base:
            try:
                rev = git("rev-parse", args.base)
                python, how = base_venv(args, rev, work, dict(os.environ))
            except SetupError as exc:
                print(exc, file=sys.stderr)
                return 2
            sides.append(("base", str(python), None))
            meta.update(base=rev, base_install=how)
        rows = []
        for r in range(args.rounds):
            for name, python, path in (sides if r % 2 == 0 else sides[::-1]):
                row = measure_side(python, path, cold, sequence, work)
                row.update(side=name, round=r)
                rows.append(row)
                print(f"round {r + 1}/{args.rounds} {name}: cold mean {row['cold mean']:.2f} MU,"
                      f" sequence {row['then total']:.2f} MU", flush=True)
    keys = [k for k in rows[0] if k not in ("side", "round")]
    names = [name for name, _, _ in sides]
    print("\n| MU (median of rounds) | " + " | ".join(names)
          + (" | tree/base |" if args.base else " |"))
    print("|---|" + "---:|" * (len(names) + bool(args.base)))
    for k in keys:
        med = {n: statistics.median(r[k] for r in rows if r["side"] == n) for n in names}
        ratio = f" | {med['tree'] / med['base']:.2f}" if args.base else ""
        print(f"| {k} | " + " | ".join(f"{med[n]:.2f}" for n in names) + ratio + " |")
    write_results(str(RESULTS / f"compile-{time.strftime('%Y%m%d-%H%M%S')}.json"), rows,
                  command=" ".join(sys.argv), **meta)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
