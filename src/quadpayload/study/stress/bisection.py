"""Bisection of a success rate along one condition: the largest level at which it is at least
:data:`PASS_RATE`, assuming success falls as the level rises.

A :class:`Search` is a state machine, so that every (controller, condition) of a stress test
advances one level per round and the rounds' runs go out together: :meth:`Search.next_level`
says which level to run next (None once done), :meth:`Search.record` takes its successes.
It runs ``lo`` first (failing there: the verdict is "< lo"), then ``hi`` (passing there: ">=
hi"), then up to ``steps`` midpoints of the bracket [last level passed, first level failed].
A level snaps to a multiple of ``quantum`` (the control period of a delay); a midpoint that
snaps onto an end of the bracket ends the search early. :func:`bisect` drives a search with a
function (the tests' synthetic success rates).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

PASS_RATE = 0.5     # a level passes when its success rate is at least this


@dataclass
class Search:
    lo: float
    hi: float
    steps: int
    quantum: float = 0.0        # levels are multiples of it (0: any level)
    log: bool = False           # midpoints on a log scale (lo > 0)
    tried: list[tuple[float, int, int]] = field(default_factory=list)  # level, successes, n
    passed: float | None = None     # the largest level passed so far
    failed: float | None = None     # the smallest level failed so far
    done: bool = False

    def __post_init__(self):
        if not self.lo < self.hi:
            raise ValueError(f"need lo < hi, got [{self.lo}, {self.hi}]")
        if self.log and self.lo <= 0.0:
            raise ValueError(f"a log-scale search needs lo > 0, got {self.lo}")
        if self.steps < 0:
            raise ValueError(f"steps must be >= 0, got {self.steps}")

    def _snap(self, level: float) -> float:
        if self.quantum <= 0.0:
            return level
        return round(round(level / self.quantum) * self.quantum, 12)

    def _midpoint(self) -> float:
        a, b = self.passed, self.failed
        mid = math.sqrt(a * b) if self.log else 0.5 * (a + b)
        return self._snap(mid)

    def next_level(self) -> float | None:
        """The level to run next, or None when the search is done."""
        if self.done:
            return None
        if not self.tried:
            return self.lo
        if len(self.tried) == 1:
            return self.hi
        mid = self._midpoint()
        if len(self.tried) - 2 >= self.steps or mid in (self.passed, self.failed):
            self.done = True
            return None
        return mid

    def record(self, level: float, successes: int, n: int) -> None:
        """The outcome of ``level``: ``successes`` of ``n`` paired draws."""
        if n < 1 or not 0 <= successes <= n:
            raise ValueError(f"need 0 <= successes <= n >= 1, got {successes} of {n}")
        self.tried.append((level, successes, n))
        passes = successes >= PASS_RATE * n
        if passes:
            self.passed = level if self.passed is None else max(self.passed, level)
        else:
            self.failed = level if self.failed is None else min(self.failed, level)
        if len(self.tried) == 1 and not passes:
            self.done = True            # fails at lo: "< lo"
        elif len(self.tried) == 2 and passes:
            self.done = True            # passes at hi: ">= hi"

    @property
    def verdict(self) -> str:
        """``below`` (fails at lo), ``above`` (passes at hi) or ``found``."""
        if self.passed is None:
            return "below"
        if self.failed is None:
            return "above"
        return "found"

    @property
    def level(self) -> float:
        """The level found: the largest level passed (lo when it fails at lo)."""
        return self.lo if self.passed is None else self.passed

    @property
    def at_level(self) -> tuple[int, int]:
        """(successes, draws) at :attr:`level`."""
        for level, k, n in self.tried:
            if level == self.level:
                return k, n
        raise ValueError("the search has not run its level yet")


def bisect(rate: Callable[[float], tuple[int, int]], lo: float, hi: float, steps: int, *,
           quantum: float = 0.0, log: bool = False) -> Search:
    """Run a :class:`Search` to its end with ``rate(level) -> (successes, n)``."""
    search = Search(lo, hi, steps, quantum=quantum, log=log)
    while (level := search.next_level()) is not None:
        search.record(level, *rate(level))
    return search
