"""The machine unit (MU): the seconds of a fixed pure-Python loop, the loop of the project's
``machine-unit`` tool. A time measured in the same sitting, divided by it, survives the
machine's drift from minute to minute."""

from __future__ import annotations

import time


def machine_unit(rounds: int = 3) -> float:
    """Seconds of the fixed pure-Python loop, best of ``rounds``."""
    best = float("inf")
    for _ in range(rounds):
        start = time.perf_counter()
        sum(i * i for i in range(3 * 10**7))
        best = min(best, time.perf_counter() - start)
    return best
