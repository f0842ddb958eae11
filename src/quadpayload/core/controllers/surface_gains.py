"""The coefficients a_kj of the sliding surfaces of eq. 13: section 4's values for the decoupled
surfaces, the coupled surfaces' gains placed from lambda (errata R8; with ``surface: integral``
a quadruple pole and the integral gains), the overrides of ``controller.surfaces``, and the
check that the sliding dynamics they give are Hurwitz."""

from __future__ import annotations

import math

import numpy as np

PAPER_SURFACE_GAINS = {"a11": 2.0, "a12": 2.0, "a41": 2.0, "a42": 2.0}  # section 4


def coupled_surface_gains(lam: float, k: float) -> tuple[float, float, float, float]:
    """Gains (a1, a2, a3, a4) of a coupled surface ``s = a1 e' + a2 e + a3 z' + a4 z`` (errata R8).

    For a channel with ``p'' ~ k zeta`` at hover, on s = 0 the position error obeys
    ``a3 E''' + a4 E'' + k a1 E' + k a2 E = 0``; a triple pole at -lam with a3 = 1 gives

        a3 = 1,  a4 = 3 lam,  a1 = 3 lam^2 / k,  a2 = lam^3 / k.
    """
    if lam <= 0.0:
        raise ValueError(f"lambda: must be > 0, got {lam}")
    if k == 0.0:
        raise ValueError("the channel's hover coupling k is zero: no surface gains exist")
    return 3.0 * lam**2 / k, lam**3 / k, 1.0, 3.0 * lam


def hover_couplings(g: float, psi: float, s_y: float, pairing: str) -> tuple[float, float]:
    """k = d(p'')/d(zeta) at hover for the s2 and s3 channels (errata, affine form: linearisation).

    ``x'' ~ g (cos psi theta + sin psi phi)``, ``y'' ~ g (sin psi theta + s_y cos psi phi)``.
    Standard pairing: s2 = (y, phi) -> s_y g cos psi; s3 = (x, theta) -> g cos psi.
    Paper pairing: s2 = (x, phi) -> g sin psi; s3 = (y, theta) -> g sin psi (zero at psi = 0,
    which is why no gains stabilise it there, R7).
    """
    if pairing == "standard":
        return s_y * g * math.cos(psi), g * math.cos(psi)
    return g * math.sin(psi), g * math.sin(psi)


def integral_surface_gains(lam: float, k: float) -> tuple[float, float, float, float, float]:
    """Gains (a0, a1, a2, a3, a4) of an integral coupled surface
    ``s = a1 e' + a2 e + a3 z' + a4 z + a0 int(e)`` (``surface: integral``).

    On s = 0 the integral I of the position error obeys
    ``a3 I'''' + a4 I''' + k a1 I'' + k a2 I' + k a0 I = 0`` (the R8 argument, one order up);
    a quadruple pole at -lam with a3 = 1 gives

        a3 = 1,  a4 = 4 lam,  a1 = 6 lam^2 / k,  a2 = 4 lam^3 / k,  a0 = lam^4 / k.
    """
    if lam <= 0.0:
        raise ValueError(f"lambda: must be > 0, got {lam}")
    if k == 0.0:
        raise ValueError("the channel's hover coupling k is zero: no surface gains exist")
    return lam**4 / k, 6.0 * lam**2 / k, 4.0 * lam**3 / k, 1.0, 4.0 * lam


def surface_coefficients(s) -> dict[str, float]:
    """a_kj of eq. 13 for scenario ``s``: section 4 values, R8 for the coupled surfaces (at
    the leader's initial yaw; with ``surface: integral`` a quadruple pole and the integral
    gains a_k0), then the overrides of ``controller.surfaces``."""
    from quadpayload.core.reference import initial_yaw

    c = s.controller
    integral = c.surface == "integral"
    s_y = -1.0 if s.plant.y_sign == "rotation" else 1.0
    k2, k3 = hover_couplings(s.quadrotor.gravity, initial_yaw(s), s_y, c.pairing)
    gains = dict(PAPER_SURFACE_GAINS, a10=0.0, a20=0.0, a30=0.0, a13=0.0, a14=0.0, a43=0.0,
                 a44=0.0)
    for name, k in (("a2", k2), ("a3", k3)):
        if abs(k) < 1e-12 * s.quadrotor.gravity:
            from quadpayload.config.scenario import ScenarioError

            raise ScenarioError(
                f"controller.pairing: {c.pairing!r} with the leader's initial yaw "
                f"{initial_yaw(s):.4g} rad leaves surface s{name[1]} no hover coupling "
                f"(k = {k:.3g}), so no gains exist (errata R7); allowed: pairing 'standard', "
                "or a yaw whose coupling is not zero")
        if integral:
            values = integral_surface_gains(c.lambda_, k)
            gains[f"{name}0"] = values[0]
            values = values[1:]
        else:
            values = coupled_surface_gains(c.lambda_, k)
        for j, value in enumerate(values, start=1):
            gains[f"{name}{j}"] = value
    if integral and c.integral.z:
        a11, a12 = gains["a11"], gains["a12"]
        gains["a10"] = a12**2 / (4.0 * a11) if c.integral.z_gain is None else c.integral.z_gain
    gains.update({k: v for k, v in c.surfaces.model_dump().items() if v is not None})
    if not integral:
        gains.update(a10=0.0, a20=0.0, a30=0.0)
    elif not c.integral.z:
        gains["a10"] = 0.0
    for name, k in (("a2", k2), ("a3", k3)):
        check_coupled_hurwitz(name, gains, k)
    return gains


def check_coupled_hurwitz(name: str, gains: dict[str, float], k: float) -> None:
    """Refuse coupled-surface gains whose sliding dynamics at hover are not Hurwitz (errata R8).

    On s = 0 the position error obeys ``a3 E''' + a4 E'' + k a1 E' + k a2 E = 0`` (with an
    integral term ``+ k a0 int(E)``, a quartic in its integral); the gains are refused unless
    every root of that polynomial has a negative real part.
    """
    from quadpayload.config.scenario import ScenarioError

    a0, a1, a2, a3, a4 = (gains[f"{name}{j}"] for j in range(5))
    coefficients = [a3, a4, k * a1, k * a2] + ([k * a0] if a0 != 0.0 else [])
    roots = np.roots(coefficients) if a3 != 0.0 else np.array([np.inf])
    if not np.all(np.real(roots) < 0.0):
        ch = name[1]
        powers = ("D^4", "D^3", "D^2", "D", "1")[5 - len(coefficients):]
        terms = " ".join(f"{v:+.4g} {d}" for v, d in zip(coefficients, powers, strict=True))
        first = 0 if a0 != 0.0 else 1
        raise ScenarioError(
            f"controller.surfaces.{name}{first}..{name}4: the sliding dynamics of surface "
            f"s{ch} are not Hurwitz at hover ({terms} has a root with real part >= 0; "
            f"k = {k:.4g}); "
            "allowed: gains whose polynomial has all its roots in the left half-plane, e.g. "
            "left null, placed from controller.lambda")
