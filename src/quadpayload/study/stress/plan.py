"""The plan of a stress test: which controllers (the field study's contestants,
``study.field.plan``), which conditions (:mod:`.conditions`), how many paired draws per level,
and the scenario of every run.

Draw r has ``sim.seed`` from ``numpy.random.SeedSequence(seed, spawn_key=(*STRESS_STREAM, r))``,
the field study's scheme (``study.field.plan``) under a stream of its own, so every controller
at every level of every condition meets the same draws (paired) and none is a draw of the field
study or of the tuning's training set. A :class:`StressRound` is the runs of one bisection round
(one level per unfinished search, every draw): a job of the chunked runner
(``sweep.execute.run_chunks``), so a round runs in this process or on Dask and an interrupted
test continues where it stopped.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from quadpayload.config.scenario import load_scenario
from quadpayload.config.schema import Scenario
from quadpayload.sim.names import untuned
from quadpayload.study.field.plan import FIELD, StudyController, plan_field
from quadpayload.study.stress.conditions import CONDITIONS, Condition

# the first element of the stress test's spawn keys: no other study's draws start with it
STRESS_STREAM = (0x57E55,)
DEFAULT_CONDITIONS = ("turbulence", "wind", "payload_mass", "mismatch", "noise", "delay")


@dataclass(frozen=True)
class StressPlan:
    """A stress test's parameters (picklable plain data, so it travels to Dask workers)."""

    seed: int
    controllers: tuple[StudyController, ...]
    conditions: tuple[Condition, ...]
    repetitions: int
    t_final: float
    steps: int
    gains: str = "tuned"     # field.plan.GAINS: the contestants' gain sets

    def description(self) -> dict:
        return {"study": "stress", "seed": self.seed, "repetitions": self.repetitions,
                "t_final": self.t_final, "steps": self.steps,
                "controllers": {c.label: {"base": c.base, "overrides": c.overrides}
                                for c in self.controllers},
                "conditions": {c.name: [c.lo, c.hi] for c in self.conditions}}

    def cli_options(self) -> str:
        """The ``quadpayload study stress`` options that give this plan."""
        labels = dict.fromkeys(untuned(c.label) for c in self.controllers)
        return (f"--controllers {','.join(labels)} --gains {self.gains} "
                f"--conditions {','.join(c.name for c in self.conditions)} "
                f"--repetitions {self.repetitions} --steps {self.steps} "
                f"--t-final {self.t_final:g} --seed {self.seed}")

    def draw_seed(self, rep: int) -> int:
        sequence = np.random.SeedSequence(self.seed, spawn_key=(*STRESS_STREAM, rep))
        return int(sequence.generate_state(1)[0])

    def scenario(self, controller: StudyController, condition: Condition, level: float,
                 rep: int) -> Scenario:
        """The validated scenario of draw ``rep`` of ``controller`` at ``level``."""
        over = {**controller.overrides,
                **condition.overrides(level, _nominal()),
                "sim.t_final": self.t_final, "sim.seed": self.draw_seed(rep),
                "name": f"stress-{controller.label}-{condition.name}-{level:g}-{rep}",
                "description": f"stress test: {controller.label}, {condition.name} = {level:g} "
                               f"{condition.unit}, draw {rep}"}
        return load_scenario(controller.base, over)


_NOMINAL: list[Scenario] = []


def _nominal() -> Scenario:
    """The field scenario (validated once per process)."""
    if not _NOMINAL:
        _NOMINAL.append(load_scenario(FIELD))
    return _NOMINAL[0]


@dataclass(frozen=True)
class StressRound:
    """The runs of one bisection round: run k is draw ``k % repetitions`` of evaluation
    ``k // repetitions`` (controller label, condition name, level)."""

    plan: StressPlan
    index: int
    evaluations: tuple[tuple[str, str, float], ...]

    kind = "stress"

    @property
    def name(self) -> str:
        return f"stress-round-{self.index}"

    @property
    def n_runs(self) -> int:
        return len(self.evaluations) * self.plan.repetitions

    def description(self) -> dict:
        return {**self.plan.description(), "round": self.index,
                "evaluations": [list(e) for e in self.evaluations]}

    def fingerprint(self) -> str:
        text = json.dumps(self.description(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def locate(self, k: int) -> tuple[StudyController, Condition, float, int]:
        evaluation, rep = divmod(k, self.plan.repetitions)
        label, condition, level = self.evaluations[evaluation]
        controller = next(c for c in self.plan.controllers if c.label == label)
        return controller, CONDITIONS[condition], level, rep


def plan_stress(seed: int = 1, *, controllers: tuple[str, ...] | None = None,
                conditions: tuple[str, ...] | None = None, repetitions: int = 8,
                t_final: float = 60.0, steps: int = 5, gains: str = "tuned") -> StressPlan:
    """A stress test's plan. ``controllers``: labels of the field study's contestants or
    registered controller kinds (default: every contestant), with ``gains`` as ``study
    field`` resolves them (tuned: each contestant with its hand-set and its tuned gains);
    ``conditions``: names of :data:`CONDITIONS` (default: every one)."""
    picked = plan_field(controllers=controllers, axes_kept=("nominal",), gains=gains).controllers
    unknown = [c for c in conditions or () if c not in CONDITIONS]
    if unknown:
        raise ValueError(f"--conditions: unknown {', '.join(unknown)}; allowed: "
                         f"{', '.join(CONDITIONS)}")
    for name, value, least in (("--repetitions", repetitions, 1), ("--steps", steps, 0)):
        if value < least:
            raise ValueError(f"{name}: must be at least {least}, got {value}")
    if not t_final > 0.0:
        raise ValueError(f"--t-final: must be > 0 s, got {t_final}")
    chosen = tuple(CONDITIONS[c] for c in (conditions or DEFAULT_CONDITIONS))
    return StressPlan(seed=seed, controllers=tuple(picked), conditions=chosen,
                      repetitions=int(repetitions), t_final=float(t_final), steps=int(steps),
                      gains=gains)
