"""The README's quick start in machine units: the main job from an empty numba cache, then the
default suite in the state it leaves, for a git revision (and optionally another beside it).

Usage::

    python benchmarks/bench_suite.py                     # HEAD
    python benchmarks/bench_suite.py --rev HEAD --base HEAD~3

Each revision is exported (``git archive``) into a temporary folder and runs with this
interpreter and ``PYTHONPATH=FOLDER/src`` (the test extras must be installed here): first
``quadpayload reproduce --out results --quiet`` into an empty ``NUMBA_CACHE_DIR`` (what CI's
first command compiles), then ``pytest -q`` from a copy of that cache, with the revision's own
``pytest`` options. Each wall time is divided by the machine unit measured just before and just
after it (their mean). Printed: the wall times, the MU figures and pytest's last line.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _machine_unit import machine_unit

REPO = Path(__file__).resolve().parents[1]


def export(rev: str, into: Path) -> Path:
    into.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(REPO), "archive", rev], check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into


def timed(argv: list[str], cwd: Path, env: dict) -> tuple[float, float, str]:
    """(wall seconds, MU figure, last line of output) of one command."""
    mu0 = machine_unit()
    start = time.perf_counter()
    done = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    mu = (mu0 + machine_unit()) / 2.0
    lines = (done.stdout + done.stderr).strip().splitlines() or [""]
    if done.returncode != 0:
        sys.exit(f"{' '.join(argv)} failed ({done.returncode}): {lines[-1]}")
    return wall, wall / mu, lines[-1]


def measure(rev: str, work: Path) -> None:
    tree = export(rev, work / "tree")
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "CI": "true",
           "NUMBA_CACHE_DIR": str(work / "cache-main")}
    wall, mu, _ = timed([sys.executable, "-m", "quadpayload", "reproduce", "--out", "results",
                         "--quiet"], tree, env)
    print(f"{rev}: main job from an empty cache  {wall:7.1f} s  {mu:6.1f} MU")
    shutil.copytree(work / "cache-main", work / "cache-suite")
    env["NUMBA_CACHE_DIR"] = str(work / "cache-suite")
    wall, mu, last = timed([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"],
                           tree, env)
    print(f"{rev}: default suite after it       {wall:7.1f} s  {mu:6.1f} MU   ({last})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rev", default="HEAD", help="the revision to measure (default HEAD)")
    ap.add_argument("--base", default=None, help="a revision measured after it, for comparison")
    args = ap.parse_args()
    for rev in [args.rev] + ([args.base] if args.base else []):
        with tempfile.TemporaryDirectory(prefix="bench-suite-") as tmp:
            measure(rev, Path(tmp))


if __name__ == "__main__":
    main()
