"""Small compiled numerical helpers shared by the controllers."""

from __future__ import annotations

import math

from numba import njit


def kernel(**options):
    """Decorator for every function of the compiled hot path: ``numba.njit`` with an on-disk
    cache (a second process does not recompile) and without numba's reference counting.

    The kernels never allocate: every array they touch is allocated once in Python. With
    reference counting on, numba emits atomic increments and decrements for every array that
    crosses a call and cannot prune them across branches; measured on the P1 force routine, that
    was 900 ns per call against 210 ns without (4x the whole rigid-body model). ``_nrt=False``
    turns them off; a kernel that tried to allocate would fail to compile, not misbehave.
    """
    return njit(cache=True, _nrt=False, **options)


@kernel(fastmath=True, inline="always")
def tanh(x):
    """tanh(x) in plain arithmetic, so that loops over it vectorise (libm's tanh does not).

    exp(2|x|) - 1 = w is formed as expm1 of 2|x|/128 by its Taylor series (degree 12, truncation
    < 2e-16 relative) followed by seven exact-form squarings ``(1 + w)^2 - 1 = w (2 + w)``, which
    never subtract nearly equal numbers; then ``tanh|x| = w / (w + 2)``. The relative error is below
    1e-14 everywhere (tested against math.tanh); |x| is clipped at 20 where tanh = 1 to 1e-17.
    """
    a = min(abs(x), 20.0)
    r = a * (2.0 / 128.0)
    w = r * (1.0 + r * (1.0 / 2.0 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (
        1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0 + r * (1.0 / 40320.0 + r * (
            1.0 / 362880.0 + r * (1.0 / 3628800.0 + r * (1.0 / 39916800.0 + r * (
                1.0 / 479001600.0))))))))))))
    for _ in range(7):
        w = w * (2.0 + w)
    t = w / (w + 2.0)
    return t if x >= 0.0 else -t


@kernel(inline="always")
def switching(s, kind, kappa):
    """Switching function of the SMC with unknown dynamics (eq. 19, eq. 37).

    kind 0: sign(s); 1: sat(s/kappa) (eq. 37: s/kappa inside the boundary layer); 2: tanh(s/kappa).
    """
    if kind == 0:
        if s > 0.0:
            return 1.0
        if s < 0.0:
            return -1.0
        return 0.0
    if kind == 1:
        v = s / kappa
        return max(-1.0, min(1.0, v))
    return math.tanh(s / kappa)


@kernel()
def solve_in_place(a, b):
    """Solve a x = b by Gaussian elimination with partial pivoting; x overwrites b, a is
    destroyed. For the small dense systems of the hot path, which must not allocate."""
    n = b.shape[0]
    for col in range(n):
        piv = col
        for r in range(col + 1, n):
            if abs(a[r, col]) > abs(a[piv, col]):
                piv = r
        if piv != col:
            for c in range(n):
                a[col, c], a[piv, c] = a[piv, c], a[col, c]
            b[col], b[piv] = b[piv], b[col]
        inv = 1.0 / a[col, col]
        for r in range(col + 1, n):
            factor = a[r, col] * inv
            if factor != 0.0:
                for c in range(col, n):
                    a[r, c] -= factor * a[col, c]
                b[r] -= factor * b[col]
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for c in range(r + 1, n):
            acc -= a[r, c] * b[c]
        b[r] = acc / a[r, r]
