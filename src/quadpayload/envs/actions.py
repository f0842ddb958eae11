"""The action types of the environments (docs/learning.md, "Actions"), chosen by a key.

Every action is one row of 4 values in [-1, 1] per quad (values outside are clipped), mapped to
the inputs u1..u4 that the sampled controller's hold passes to the actuators:

- ``rotor_forces``: the four rotor forces F1..F4, each (a + 1) / 2 of [0, f_max], through eq. 2;
- ``thrust_torques``: u1 (a + 1) / 2 of [0, 4 f_max]; u2, u3 a f_max; u4 a 2 f_max d/b;
- ``residual:<controller>``: the registered controller's own command plus ``residual_scale``
  times the ``thrust_torques`` half-ranges (2 f_max, f_max, f_max, 2 f_max d/b): the zero
  action is the controller itself.

f_max is the actuators' rotor force limit, or twice a rotor's hover share for actuators that
do not saturate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadpayload.config.registry import kinds, lookup, selected_parts
from quadpayload.core.numerics import kernel
from quadpayload.core.plants.quadrotor import QuadParams, quad_params, rotor_inputs

ACTIONS = ("rotor_forces", "thrust_torques", "residual:<controller>")
RESIDUAL = "residual:"
ACTION_WIDTH = 4
DEFAULT_RESIDUAL_SCALE = 0.1


def allowed_actions() -> str:
    """The action keys, the residual's with every registered controller."""
    return ", ".join(["rotor_forces", "thrust_torques"]
                     + [f"{RESIDUAL}{k}" for k in kinds("controller")])


def residual_controller(action: str) -> str | None:
    """The controller kind of a ``residual:<kind>`` key (None for another key); an unknown
    action or controller is refused naming the allowed keys."""
    if not isinstance(action, str):
        raise ValueError(f"action: one of {allowed_actions()}; got {action!r}")
    if action in ("rotor_forces", "thrust_torques"):
        return None
    if action.startswith(RESIDUAL) and action[len(RESIDUAL):] in kinds("controller"):
        return action[len(RESIDUAL):]
    raise ValueError(f"action: one of {allowed_actions()}; got {action!r}")


def check_residual_plant(scenario, controller: str) -> None:
    """Refuse a residual on a controller that cannot run on the scenario's plant, naming the
    controllers that can."""
    plant = selected_parts(scenario)["plant"]
    try:
        lookup("controller", controller).check_plant(plant)
    except ValueError as exc:
        fits = []
        for k in kinds("controller"):
            try:
                lookup("controller", k).check_plant(plant)
                fits.append(f"{RESIDUAL}{k}")
            except ValueError:
                pass
        raise ValueError(f"action: {RESIDUAL}{controller} does not apply to plant.model "
                         f"{plant.kind!r} ({exc}); on this plant: rotor_forces, "
                         f"thrust_torques, {', '.join(fits)}") from None


@dataclass(frozen=True)
class ActionMap:
    """Normalised actions (..., N, 4) to the held inputs u (..., N, 4) of one scenario."""

    kind: str                 # rotor_forces | thrust_torques | residual
    f_max: float              # rotor force limit [N]
    quad: QuadParams          # the scenario's quadrotor (eq. 2's yaw factor d/b for rotor_inputs)
    residual_scale: float

    @classmethod
    def of(cls, action: str, scenario, residual_scale: float = DEFAULT_RESIDUAL_SCALE):
        controller = residual_controller(action)
        parts = selected_parts(scenario)
        f_max = parts["actuators"].force_limit(scenario)
        if not math.isfinite(f_max):
            f_max = 2.0 * parts["plant"].hover_thrust(scenario) / 4.0
        if not (math.isfinite(residual_scale) and residual_scale > 0.0):
            raise ValueError(f"residual_scale: a positive number, got {residual_scale!r}")
        return cls(kind="residual" if controller else action, f_max=float(f_max),
                   quad=quad_params(scenario.quadrotor, scenario.plant),
                   residual_scale=float(residual_scale))

    @property
    def half_ranges(self) -> np.ndarray:
        """The thrust_torques half-ranges of u1..u4 (2 f_max, f_max, f_max, 2 f_max d/b)."""
        f = self.f_max
        return np.array([2.0 * f, f, f, 2.0 * f * self.d_over_b])

    @property
    def code(self) -> int:
        """The kind as :func:`apply`'s code."""
        return KINDS.index(self.kind)

    @property
    def d_over_b(self) -> float:
        """Eq. 2's yaw factor d/b [m]."""
        return self.quad.d_over_b


# the action kinds by :func:`apply`'s code
KINDS = ("residual", "thrust_torques", "rotor_forces")
RESIDUAL_CODE, THRUST_TORQUES_CODE = 0, 1


@kernel(forceinline=False)
def apply(ws, a, kind, half_ranges, residual_scale, f_max, quad, a_clipped, u):
    """For each world w of ``ws``: the normalised actions ``a[w]`` (N, 4) clipped to [-1, 1]
    into ``a_clipped[w]``, and the inputs they stand for into ``u[w]`` (N, 4), which holds the
    controller's own command (the residual's base). ``kind``: :data:`KINDS`' code; ``quad``:
    the QuadParams whose d/b maps rotor forces to u4 (eq. 2)."""
    for k in range(ws.shape[0]):
        w = ws[k]
        for i in range(a.shape[1]):
            c = a_clipped[w, i]
            for j in range(4):
                c[j] = min(1.0, max(-1.0, a[w, i, j]))
            if kind == RESIDUAL_CODE:
                for j in range(4):
                    u[w, i, j] += residual_scale * half_ranges[j] * c[j]
            elif kind == THRUST_TORQUES_CODE:
                for j in range(4):
                    u[w, i, j] = half_ranges[j] * (c[j] + (1.0 if j == 0 else 0.0))
            else:
                u1, u2, u3, u4 = rotor_inputs(0.5 * (c[0] + 1.0) * f_max,
                                              0.5 * (c[1] + 1.0) * f_max,
                                              0.5 * (c[2] + 1.0) * f_max,
                                              0.5 * (c[3] + 1.0) * f_max, quad)
                u[w, i, 0], u[w, i, 1], u[w, i, 2], u[w, i, 3] = u1, u2, u3, u4


def checked(action, shape: tuple[int, ...], kind: str) -> np.ndarray:
    """``action`` as a float64 array of ``shape``, refused (ValueError) when of another shape or
    not finite."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"action ({kind}): an array of shape {shape} (one row of "
                         f"{ACTION_WIDTH} values in [-1, 1] per quad), got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"action ({kind}): finite values in [-1, 1], got NaN or inf")
    return a
