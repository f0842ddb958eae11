"""Small compiled numerical helpers shared by the controllers."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from quadpayload.core import compile_cache

# LLVM fast-math flags that allow reassociation (vectorised reductions) and fused multiply-add
# but keep NaN and infinity semantics, so that the divergence check still sees a non-finite state.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


def kernel(**options):
    """Decorator for every function of the compiled hot path: ``numba.njit`` with an on-disk
    cache keyed on the kernel sources (a second process does not recompile, an edit to any
    kernel does: :mod:`quadpayload.core.compile_cache`) and without numba's reference counting.

    Two ways to be called. A part's kernels (``forceinline=True``) are compiled once per
    signature, cached on their own and linked into every integrator that calls them, where
    LLVM inlines them: a combination of parts compiles only what it does not share with one
    compiled before. Small helpers (``inline="always"``) are inlined into the kernel that
    calls them before typing, since a compiled function of their own costs more to build than
    typing them again, and since under ``_nrt=False`` a compiled function may return only an
    array it was given, not a field of a bundle.

    The kernels never allocate: every array they touch is allocated once in Python. With
    reference counting on, numba emits atomic increments and decrements for every array that
    crosses a call and cannot prune them across branches: on routines as small as the P1 forces
    they cost several times the arithmetic. ``_nrt=False`` turns them off; a kernel that tried
    to allocate would fail to compile, not misbehave. ``error_model="numpy"``: a float division
    by zero gives inf/nan (which the divergence check reports) instead of a Python exception,
    whose test in every division would keep loops from vectorising.
    Every kernel gets the same flags, and ``forceinline`` is always set (default False): numba
    inherits an unset ``forceinline`` from the caller that first compiles a function, and its
    cache keys an entry by signature and bytecode only, so the cached code, and a run's last
    bits, would depend on which caller (a dispatch overload, Python) compiled it first.
    """
    options.setdefault("fastmath", FASTMATH)
    options.setdefault("forceinline", False)
    cache = options.pop("cache", True)
    jit = njit(_nrt=False, error_model="numpy", cache=False, **options)
    if not cache or options.get("inline") == "always":  # an IR-inlined function is never called
        return jit
    return lambda fn: compile_cache.enable(jit(fn))


@kernel(inline="always")
def tanh(x):
    """tanh(x) in plain arithmetic, so that loops over it vectorise (libm's tanh does not).

    w = exp(2|x|) - 1 is formed as expm1 of r = 2|x|/32 by its Taylor series (degree 10)
    followed by five exact-form squarings ``(1 + w)^2 - 1 = w (2 + w)``, which never subtract
    nearly equal numbers; then ``tanh|x| = w / (w + 2)``. The truncation error is below 3e-17
    relative for |x| <= 2. It grows with |x|, but there tanh is insensitive to w (relative
    sensitivity 2 / (w + 2)), so the relative error of the result stays below 1e-15 everywhere
    (9e-16 measured against numpy on [0, 20]; tested at 2e-15). |x| is clipped at 20, where
    tanh = 1 to 1e-17. Twenty dependent operations and a division; degree 12 with seven
    squarings is as accurate and lengthens the dependency chain of the activation loop.
    """
    a = min(abs(x), 20.0)
    r = a * (2.0 / 32.0)
    w = r * (1.0 + r * (1.0 / 2.0 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (
        1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0 + r * (1.0 / 40320.0 + r * (
            1.0 / 362880.0 + r * (1.0 / 3628800.0))))))))))
    for _ in range(5):
        w = w * (2.0 + w)
    return math.copysign(w / (w + 2.0), x)


@kernel(inline="always")
def sincos(x):
    """(sin x, cos x) in plain arithmetic: Cody-Waite reduction by pi/2, then Taylor series on
    [-pi/4, pi/4] (degrees 15 and 16). Absolute error below 3e-15 for |x| <= 1.6 (the attitude
    range) and 6e-14 for |x| <= 1000 rad (tested against numpy). Plain arithmetic inlines into
    the caller's loop, where two libm calls stay opaque calls.

    The quadrant q = k mod 4 picks sin or cos of the reduced argument and a sign by arithmetic
    on 0/1 and +-1 factors, which is exact, instead of branches: so the same source compiles
    for a float64 and for a four-lane ``quadpayload.core.simd.Vec4`` (the attitude trig).
    """
    k = np.floor(x * 0.6366197723675814 + 0.5)
    r = (x - k * 1.5707963267341256) - k * 6.077100506506192e-11
    r2 = r * r
    s = r * (1.0 + r2 * (-1.0 / 6 + r2 * (1.0 / 120 + r2 * (-1.0 / 5040 + r2 * (
        1.0 / 362880 + r2 * (-1.0 / 39916800 + r2 * (1.0 / 6227020800 + r2 * (
            -1.0 / 1307674368000))))))))
    c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24 + r2 * (-1.0 / 720 + r2 * (1.0 / 40320 + r2 * (
        -1.0 / 3628800 + r2 * (1.0 / 479001600 + r2 * (-1.0 / 87178291200 + r2 * (
            1.0 / 20922789888000))))))))
    q = k - 4.0 * np.floor(k * 0.25)  # quadrant 0..3
    upper = np.floor(q * 0.5)  # 1 in quadrants 2, 3, where sin < 0
    odd = q - 2.0 * upper  # 1 in quadrants 1, 3, where sin and cos swap
    even = 1.0 - odd
    q1 = q + 1.0
    q1 = q1 - 4.0 * np.floor(q1 * 0.25)  # 1 + q mod 4: 2, 3 in quadrants 1, 2, where cos < 0
    sin_sign = 1.0 - 2.0 * upper
    cos_sign = 1.0 - 2.0 * np.floor(q1 * 0.5)
    return sin_sign * (odd * c + even * s), cos_sign * (odd * s + even * c)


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


@kernel(forceinline=True)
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
