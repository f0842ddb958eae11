"""Confidence intervals of a field study's leaderboard: the Wilson score interval of a success
rate and the bootstrap percentile interval of a median.

Both are deterministic: the Wilson interval is closed-form, and the bootstrap draws its
resamples from a :class:`numpy.random.Generator` built from the ``seed`` on every call, so the
interval of a set of values does not depend on which intervals were computed before it.
"""

from __future__ import annotations

import inspect
import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import bootstrap, norm

# resamples of a bootstrap interval: (B + 1) * alpha / 2 is a whole number for the usual
# confidences (0.9, 0.95, 0.99), so the percentile ends fall on order statistics
RESAMPLES = 4999

# scipy names the bootstrap's generator ``rng`` from 1.15 and ``random_state`` before
_RNG_KEYWORD = "rng" if "rng" in inspect.signature(bootstrap).parameters else "random_state"


def _check_confidence(confidence: float) -> None:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie strictly between 0 and 1, got {confidence}")


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    r"""The Wilson score interval of a success rate: ``successes`` of ``n`` trials.

    With :math:`\hat p = k/n` and :math:`z` the normal quantile of :math:`(1 + c)/2`
    (Wilson 1927; Brown, Cai & DasGupta 2001, eq. 4):

    .. math::
        \frac{k + z^2/2}{n + z^2} \pm \frac{z\sqrt{n}}{n + z^2}
        \sqrt{\hat p (1 - \hat p) + \frac{z^2}{4n}}

    Unlike the normal (Wald) interval it stays inside [0, 1] and does not collapse to a point
    at 0 or ``n`` successes, which small-sample success rates of a field study often are.
    The ends are exactly 0 at no successes and exactly 1 at all. ``n = 0`` gives
    ``(nan, nan)``.
    """
    _check_confidence(confidence)
    if n < 0 or not 0 <= successes <= max(n, 0):
        raise ValueError(f"need 0 <= successes <= n, got {successes} of {n}")
    if n == 0:
        return math.nan, math.nan
    z = float(norm.ppf(0.5 + confidence / 2.0))
    rate = successes / n
    centre = (successes + z * z / 2.0) / (n + z * z)
    half = z * math.sqrt(n) / (n + z * z) * math.sqrt(rate * (1.0 - rate) + z * z / (4.0 * n))
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == n else min(1.0, centre + half)
    return low, high


def median_interval(values: ArrayLike, confidence: float = 0.95, *,
                    resamples: int = RESAMPLES, seed: int = 0) -> tuple[float, float, float]:
    """The median of ``values`` and its bootstrap percentile interval: ``(median, low, high)``.

    Values that are not finite (NaN where a run diverged) are dropped first. With no value
    left everything is NaN; with one the median is that value and the interval is NaN (one
    value says nothing about its spread). The resamples come from
    ``numpy.random.default_rng(seed)`` through :func:`scipy.stats.bootstrap`, so equal values
    and seed give equal intervals. The percentile method (not BCa) keeps the interval defined
    when every value is equal, which saturated or exactly repeated measures produce.
    """
    _check_confidence(confidence)
    if resamples < 1:
        raise ValueError(f"resamples must be at least 1, got {resamples}")
    data = np.asarray(values, dtype=float).ravel()
    data = data[np.isfinite(data)]
    if data.size == 0:
        return math.nan, math.nan, math.nan
    median = float(np.median(data))
    if data.size < 2:
        return median, math.nan, math.nan
    result = bootstrap((data,), np.median, n_resamples=resamples, confidence_level=confidence,
                       method="percentile", vectorized=True,
                       **{_RNG_KEYWORD: np.random.default_rng(seed)})
    interval = result.confidence_interval
    return median, float(interval.low), float(interval.high)
