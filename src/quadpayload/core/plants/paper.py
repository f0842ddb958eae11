"""P1, the paper's interconnection model: eq. 8 with errata R4, R5, R6.

Physically dubious, and implemented as printed (errata, paper plant): the neighbours' attitude
inputs u2, u3 act on quad i as horizontal forces (a direct feed-through), every quad carries the
full payload
weight, and the neighbours' thrust pushes quad i up. There is no payload state.

- R4: alpha_j = alpha^d and beta_j = beta_j^d (nothing in the model defines them otherwise).
- R5: which input forms F_x and F_y is set by ``fx_src`` / ``fy_src``: by default the input
  of the channel that controls that axis ("channel" mapping; u3 -> F_x, u2 -> F_y under the
  standard pairing of R7); the printed reading u2 -> F_x, u3 -> F_y is the "literal" switch.
- R6: the forces depend on the neighbours' current inputs, so the engine computes every quad's
  input first and then calls :func:`paper_forces`.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Literal

import numpy as np
from pydantic import Field

from quadpayload.config.parts import PlantConfig
from quadpayload.core import layout as L
from quadpayload.core.dispatch import environment_forces
from quadpayload.core.numerics import kernel
from quadpayload.core.plants.quadrotor import (
    TRIG_WIDTH,
    attitude_trig,
    initial_quad_states,
    quad_params,
    quads_derivative,
)
from quadpayload.core.stages import Plant, register

PaperParams = namedtuple("PaperParams", [
    "n",            # quads
    "quad",         # QuadParams of every quad
    "has_payload",  # False: P1 has no payload state
    "sin_alpha",    # sin(alpha^d) (R4)
    "weight",       # m_L g [N], carried by every quad (eq. 8)
    "fx_src",       # R5: input (0-based: 1 = u2, 2 = u3) whose neighbours' values form F_x
    "fy_src",       # R5: the same for F_y
    "beta_cs",      # (N, 2) cos, sin of the desired azimuths beta_j^d (R4)
])
PaperWork = namedtuple("PaperWork", ["trig", "fext", "pay_force"])


@kernel(inline="always")
def paper_forces(u, p, fext):
    """External forces of eq. 8 on every quad: ``fext[i] = (-F_xi, -F_yi, +F_zi)`` [N].

    Parameters
    ----------
    u : (N, 4) inputs of all quads.
    p : :data:`PaperParams`.
    fext : (N, 3) output.
    """
    n = u.shape[0]
    beta_cs = p.beta_cs
    src_x = p.fx_src
    src_y = p.fy_src
    sin_alpha = p.sin_alpha
    weight = p.weight
    sum_x = 0.0
    sum_y = 0.0
    sum_z = 0.0
    for j in range(n):
        sum_x += beta_cs[j, 0] * u[j, src_x]
        sum_y += beta_cs[j, 1] * u[j, src_y]
        sum_z += u[j, 0]
    for i in range(n):
        # sum over j != i: the full sum minus quad i's own term
        fext[i, 0] = -(sum_x - beta_cs[i, 0] * u[i, src_x])
        fext[i, 1] = -(sum_y - beta_cs[i, 1] * u[i, src_y])
        fext[i, 2] = sin_alpha * (sum_z - u[i, 0]) - weight


@kernel(forceinline=True)
def _prepare(p, y, work):
    attitude_trig(y, p.n, work.trig)


@kernel(forceinline=True)
def _forces(p, t, y, u, work):
    paper_forces(u, p, work.fext)


@kernel(forceinline=True)
def _derivative(p, env, t, y, u, work, dy):
    """R6: all inputs are known before the interconnection forces are formed."""
    paper_forces(u, p, work.fext)
    environment_forces(env, t, y, work.fext, work.pay_force)
    quads_derivative(p.quad, y, work.trig, u, work.fext, p.n, dy)


@kernel(forceinline=True)
def _diagnostics(p, y, u, work, out):
    pass


def channel_sources(force_mapping: str, pairing: str) -> tuple[int, int]:
    """R5: the inputs (0-based) whose neighbours' values form F_x and F_y of eq. 8.

    "channel" takes each from the input of the channel that controls that axis (u3 -> F_x and
    u2 -> F_y under the standard pairing of R7); "literal" is the printed u2 -> F_x, u3 -> F_y.
    """
    if force_mapping == "literal":
        return 1, 2
    x_channel_input = 2 if pairing == "standard" else 1
    return x_channel_input, 3 - x_channel_input


class PaperPlantConfig(PlantConfig):
    """``plant`` with ``model: paper``: eq. 8's force mapping (R5)."""

    force_mapping: Literal["channel", "literal"] = Field(
        "channel", description="R5 (P1): the input of the channel that controls the axis, or "
                               "the printed u2 -> F_x, u3 -> F_y")


class PaperPlant(Plant):
    """P1: N quadrotors coupled by eq. 8 (no payload state)."""

    kind = "paper"
    section = PaperPlantConfig
    label = "P1, the paper's interconnection (eq. 8)"
    params_type = PaperParams
    has_payload = False
    forces_depend_on_inputs = True

    def params(self, scenario, context):
        s = scenario
        fx, fy = channel_sources(s.plant.force_mapping, getattr(s.controller, "pairing",
                                                                "standard"))
        beta = context["beta"]
        return PaperParams(
            n=s.formation.n, quad=quad_params(s.quadrotor, s.plant), has_payload=False,
            sin_alpha=float(np.sin(s.formation.alpha)),
            weight=float(s.payload.mass * s.quadrotor.gravity), fx_src=fx, fy_src=fy,
            beta_cs=np.ascontiguousarray(np.stack([np.cos(beta), np.sin(beta)], axis=-1)))

    def dense_input_coupling(self, scenario):
        return scenario.plant.force_mapping == "literal"

    def hover_thrust(self, scenario):
        """Eq. 8 at hover: u1 = m g + m_L g - sin(alpha) (N - 1) u1, so (m + m_L) g /
        (1 + (N - 1) sin alpha) per quad (7.84 N for the paper's values, less than a quad's own
        weight: the model as printed)."""
        s = scenario
        q = s.quadrotor
        return ((q.mass + s.payload.mass) * q.gravity
                / (1.0 + (s.formation.n - 1) * math.sin(s.formation.alpha)))

    def work(self, scenario, context):
        n = scenario.formation.n
        return PaperWork(trig=np.zeros((n, TRIG_WIDTH)), fext=np.zeros((n, 3)),
                         pay_force=np.zeros(3))

    def n_states(self, scenario):
        return L.NX * scenario.formation.n

    def initial_states(self, scenario, context):
        return initial_quad_states(scenario, context)

    def prepare_kernel(self):
        return _prepare

    def forces_kernel(self):
        return _forces

    def derivative_kernel(self):
        return _derivative

    def diagnostics_kernel(self):
        return _diagnostics


PAPER = register(PaperPlant())
