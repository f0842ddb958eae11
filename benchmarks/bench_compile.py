"""Compile time of the RK4 integrator per combination of parts, from an empty numba cache.

Usage::

    python benchmarks/bench_compile.py

Each combination (the three paper controllers on P1 and P2) runs in a fresh process with its own
empty ``NUMBA_CACHE_DIR``: the first 0.01 s run compiles, a second process loads the cache.
Printed: compile (first run) and warm (second run) wall seconds per combination.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

SCENARIOS = ("paper-smc-known", "paper-smc-unknown", "paper-nsmc", "cable-smc-known",
             "cable-smc-unknown", "cable-nsmc")
CODE = ("import quadpayload as qp; "
        "qp.simulate(qp.load_scenario({sid!r}, {{'sim.t_final': 0.01}}))")


def _timed(sid: str, cache: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", CODE.format(sid=sid)], check=True, env=env)
    return time.perf_counter() - start


def main() -> None:
    print("| scenario | first run, empty cache [s] | second run, cached [s] |")
    print("|---|---:|---:|")
    for sid in SCENARIOS:
        with tempfile.TemporaryDirectory() as cache:
            cold = _timed(sid, cache)
            warm = _timed(sid, cache)
        print(f"| {sid} | {cold:.1f} | {warm:.1f} |", flush=True)


if __name__ == "__main__":
    main()
