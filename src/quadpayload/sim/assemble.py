"""From a validated scenario to the bundles of the compiled integrator, built once per run.

Every stage's part (stages.py) builds its own parameter bundle, scratch arrays and initial states
from the scenario; this module only composes them:

- ``Loop``: the six stages' parameter bundles,
- ``LoopWork``: the engine's own scratch arrays and the stages' works,
- ``Sizes``: the state-vector and log-row layout of the run.

The state vector is ``[plant (n_plant) | controller (n_z) | actuators (n_act)]`` (stages.py);
the logged row of a quad is ``[u (4) | reference (NREF) | plant diagnostics | controller
diagnostics | actuators diagnostics | sensors diagnostics]``; :attr:`Assembly.columns` names
its blocks.
"""

from __future__ import annotations

import functools
from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from quadpayload.config.registry import selected_parts
from quadpayload.core import compile_cache
from quadpayload.core import layout as L
from quadpayload.core.plants.quadrotor import TRIG_WIDTH
from quadpayload.core.reference import scenario_context
from quadpayload.core.stages import STAGES, Diagnostic, Part

Loop = namedtuple("Loop", STAGES)
# ref: (N + 1, NREF) reference rows (stages.Reference: the quads', then the payload's); u:
# inputs of a continuous evaluation; u_held, rate_held: the held inputs and controller-state
# rates of sampled control; u_scratch, rate_scratch: an evaluation whose outputs are not
# applied (logging between samples, or the fresh input of a delayed sample); u_ring: the
# inputs of the last sim.delay_samples samples (engine._delay_input; one unused slot without
# delay); stages, ytmp: RK4 stages
# meas, meas_trig: the measured plant state (and the 3 N values after it, stages.Sensors)
# and its trig, u_applied: the applied inputs (unused
# where the sensors or actuators pass their input through); act_rate_scratch: the actuators'
# rates of an evaluation outside the integrator's stages (a log row of the RK45 path);
# held_ready (1,): 1 while the hold in u_held was evaluated ahead of the integrator's next
# sample step (engine.evaluate_sample, a stepped run of quadpayload.envs), else 0
LoopWork = namedtuple("LoopWork", [
    "ref", "u", "u_held", "u_scratch", "u_ring", "rate_held", "rate_scratch", "stages", "ytmp",
    "meas", "meas_trig", "u_applied", "act_rate_scratch", "held_ready", *STAGES])
# n: quads; n_plant: plant states; n_z: controller states; n_act: actuator states (after the
# controller's); has_payload: the plant has payload position states after the quads'; d_plant,
# d_ctrl, d_act, d_sens: first log column of the plant's, the controller's, the actuators' and
# the sensors' diagnostics; d_width: log columns per quad
Sizes = namedtuple("Sizes", ["n", "n_plant", "n_z", "n_act", "has_payload", "d_plant", "d_ctrl",
                             "d_act", "d_sens", "d_width"])

D_U = 0                 # log columns of the applied inputs u1..u4
D_REF = 4               # and of the reference row (layout R_*)
D_STAGES = D_REF + L.NREF

INPUT_DIAGNOSTIC = Diagnostic("u", 4, units="N, N, N, N m",
                              long_name="u1 thrust, u2 = F4 - F2, u3 = F3 - F1, u4 yaw torque",
                              dim="input", coords=("u1", "u2", "u3", "u4"))


@dataclass(frozen=True)
class Assembly:
    """Everything the integrator needs for one run."""

    loop: Loop
    sizes: Sizes
    y0: np.ndarray
    parts: dict[str, Part]
    scenario: object
    context: dict       # what several parts derive from the scenario (_context)

    @property
    def n(self) -> int:
        return self.sizes.n

    def series(self, times: np.ndarray) -> dict[str, tuple]:
        """Every part's team-level series at the log times (:meth:`Part.series`)."""
        out: dict[str, tuple] = {}
        for stage, part in self.parts.items():
            out.update(part.series(getattr(self.loop, stage), times))
        return out

    @property
    def n_plant(self) -> int:
        return self.sizes.n_plant

    @property
    def n_z(self) -> int:
        return self.sizes.n_z

    @property
    def n_act(self) -> int:
        return self.sizes.n_act

    @property
    def has_payload(self) -> bool:
        return self.sizes.has_payload

    @functools.cached_property
    def cacheable(self) -> bool:
        """Every part is one whose compiled code may be cached on disk, and so is every bundle
        its parameters hold (a trajectory's, core/trajectories)."""
        return all(p.is_cacheable for p in self.parts.values()) and _portable(self.loop)

    @property
    def columns(self) -> list[tuple[Diagnostic, int]]:
        """(diagnostic, first column) of the logged per-quad row, in column order."""
        out = [(INPUT_DIAGNOSTIC, D_U)]
        col = D_STAGES
        for stage in ("plant", "controller", "actuators", "sensors"):
            for d in self.parts[stage].diagnostics:
                out.append((d, col))
                col += d.width
        return out

    def make_work(self) -> LoopWork:
        """Fresh scratch arrays for one run (the hot loop never allocates)."""
        s, ctx = self.scenario, self.context
        n, ny = self.n, self.y0.size
        return LoopWork(
            ref=np.zeros((n + 1, L.NREF)), u=np.zeros((n, 4)), u_held=np.zeros((n, 4)),
            u_scratch=np.zeros((n, 4)),
            u_ring=np.zeros((max(1, s.sim.delay_samples), n, 4)), rate_held=np.zeros(self.n_z),
            rate_scratch=np.zeros(self.n_z), stages=np.zeros((4, ny)), ytmp=np.zeros(ny),
            meas=np.zeros(self.n_plant + 3 * n), meas_trig=np.zeros((n, TRIG_WIDTH)),
            u_applied=np.zeros((n, 4)), act_rate_scratch=np.zeros(self.n_act),
            held_ready=np.zeros(1, dtype=np.int64),
            **{stage: self.parts[stage].work(s, ctx) for stage in STAGES})


def _portable(bundle) -> bool:
    """Every named tuple in ``bundle`` is of a class that another process can import
    (:func:`~quadpayload.core.compile_cache.portable_module`)."""
    if not isinstance(bundle, tuple):
        return True
    if hasattr(bundle, "_fields") and not compile_cache.portable_module(type(bundle).__module__):
        return False
    return all(_portable(v) for v in bundle)


def parts_of(s) -> dict[str, Part]:
    """The registered part of every stage that scenario ``s`` selects."""
    parts = selected_parts(s)
    parts["controller"].check_plant(parts["plant"])  # also for a scenario built unvalidated
    return parts


def _context(s) -> dict:
    """Quantities that several parts derive from the scenario, computed once."""
    return scenario_context(s)


def assemble(s) -> Assembly:
    """The parameter bundles, sizes and initial state of scenario ``s``. A value so large or
    small that the parameters overflow is refused (``ScenarioError``)."""
    try:
        return _assemble(s)
    except (OverflowError, ZeroDivisionError) as exc:
        from quadpayload.config.scenario import ScenarioError

        raise ScenarioError(f"scenario '{s.name}': its parameters overflow ({exc}); a value "
                            f"is far outside a physical range") from None


def _assemble(s) -> Assembly:
    parts = parts_of(s)
    ctx = _context(s)
    loop = Loop(**{stage: parts[stage].params(s, ctx) for stage in STAGES})
    plant, ctrl, act = parts["plant"], parts["controller"], parts["actuators"]
    blocks = []
    for part in (plant, ctrl, act):  # the state vector's blocks, in order
        x0 = np.asarray(part.initial_states(s, ctx), dtype=float)
        if x0.shape != (part.n_states(s),):
            raise ValueError(f"{part.stage} {part.kind}: initial states of shape {x0.shape}; "
                             f"it declares {part.n_states(s)} states")
        blocks.append(x0)
    d_ctrl = D_STAGES + plant.diagnostic_width
    d_act = d_ctrl + ctrl.diagnostic_width
    d_sens = d_act + act.diagnostic_width
    sizes = Sizes(n=s.formation.n, n_plant=plant.n_states(s), n_z=ctrl.n_states(s),
                  n_act=act.n_states(s), has_payload=plant.has_payload, d_plant=D_STAGES,
                  d_ctrl=d_ctrl, d_act=d_act, d_sens=d_sens,
                  d_width=d_sens + parts["sensors"].diagnostic_width)
    return Assembly(loop=loop, sizes=sizes, y0=np.concatenate(blocks), parts=parts,
                    scenario=s, context=ctx)
