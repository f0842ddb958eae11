"""Time of the Dryden turbulence's discretisation (scipy's ``expm`` and ``solve``, on the BLAS)
per run, idle and beside a busy core, with the BLAS threads as they are.

Usage::

    python benchmarks/bench_discretise.py
    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_discretise.py

The model is field-nsmc's (moderate turbulence at its altitude and airspeed); best and median
of 30 calls, in ms.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time

import quadpayload.core.wind.build as build
from quadpayload import load_scenario
from quadpayload.sim.assemble import assemble


def field_model():
    """The Dryden model that assembling field-nsmc discretises."""
    seen = []
    original = build.discretise

    def spy(model, dt):
        seen.append(model)
        return original(model, dt)

    build.discretise = spy
    try:
        assemble(load_scenario("field-nsmc"))
    finally:
        build.discretise = original
    return seen[0]


def timed(model, label: str) -> None:
    times = []
    for _ in range(30):
        t0 = time.perf_counter()
        build.discretise(model, 0.001)
        times.append(time.perf_counter() - t0)
    print(f"{label:<22} best {min(times) * 1e3:.3f} ms, median "
          f"{statistics.median(times) * 1e3:.3f} ms")


def main() -> None:
    model = field_model()
    timed(model, "idle")
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        timed(model, "beside a busy core")
    finally:
        busy.kill()


if __name__ == "__main__":
    main()
