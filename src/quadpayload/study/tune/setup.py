"""What one ``quadpayload tune`` searches: the contestant (a field-study label or a registered
controller kind, on the field conditions or another shipped scenario), its active search space
(the keys its section declares, config/tunable.py, whose conditions hold), the training draws
(field cells x repetitions on :data:`~quadpayload.study.field.plan.TRAINING_STREAM`) and the
held-out draws (the field study's own). docs/tuning.md.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from quadpayload.config.scenario import load_scenario
from quadpayload.config.tunable import Tunable, check_space, search_space
from quadpayload.study.field.plan import (
    CONTROLLERS,
    TRAINING_STREAM,
    FieldPlan,
    StudyController,
    plan_field,
    registered_contestant,
)

SAMPLERS = ("tpe", "cmaes")
# the condition axes of the training set by default: the ones the hand-tuning shows
# the gains matter on (docs/tuning.md)
TRAINING_AXES = ("nominal", "wind", "payload_mass", "trajectory")
HELD_OUT_SEED = 1           # the field study's default seed: its draws are the held-out set


@dataclass(frozen=True)
class TuneSetup:
    """A tune's fixed inputs (plain data: it travels to Dask workers inside the batch plans)."""

    contestant: StudyController
    space: tuple[Tunable, ...]
    defaults: dict[str, Any]        # the contestant's own value of each key (trial 0)
    training: FieldPlan             # its controllers: the contestant alone
    held_out: FieldPlan | None      # None: no held-out evaluation
    trials: int
    sampler: str = "tpe"
    seed: int = 0
    batch: int = 1                  # trials asked before their runs start (one kernel batch)

    def description(self) -> dict:
        """Everything that fixes the tune's result (not its budget: ``trials`` may grow)."""
        return {"contestant": {"label": self.contestant.label, "base": self.contestant.base,
                               "overrides": self.contestant.overrides},
                "space": [{"key": t.key, "low": t.low, "high": t.high, "log": t.log,
                           "type": t.type, "choices": list(t.choices)} for t in self.space],
                "training": self.training.description(), "sampler": self.sampler,
                "seed": self.seed, "batch": self.batch}

    def fingerprint(self) -> str:
        text = json.dumps(self.description(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def overrides(self, params: dict[str, Any]) -> dict[str, Any]:
        """The scenario overrides of a trial's ``params`` (keys below ``controller.``)."""
        return {f"controller.{k}": v for k, v in params.items()}

    def trial_controller(self, number: int, params: dict[str, Any]) -> StudyController:
        c = self.contestant
        return StudyController(f"trial-{number:05d}", c.base,
                               {**c.overrides, **self.overrides(params)},
                               f"{c.label}, trial {number}")

    def batch_plan(self, trials: list[tuple[int, dict[str, Any]]]) -> FieldPlan:
        """The training runs of several trials, paired on the same draws (one run_chunks
        job)."""
        return replace(self.training,
                       controllers=tuple(self.trial_controller(n, p) for n, p in trials))

    def sampler_seed(self, number: int) -> int:
        """The sampler's seed before trial ``number`` is asked: a function of the tune's seed
        and the number alone, so a resumed tune asks what an uninterrupted one asks."""
        return int(np.random.SeedSequence([self.seed, number]).generate_state(1)[0])


def contestant_of(name: str, scenario: str | None = None) -> StudyController:
    """The contestant ``name``: a label of the field study's :data:`CONTROLLERS` or a
    registered controller kind; ``scenario`` (a shipped id or a path) replaces its base."""
    from quadpayload.core.stages import kinds

    known = {c.label: c for c in CONTROLLERS}
    if name in known:
        picked = known[name]
    elif name in kinds("controller"):
        picked = registered_contestant(name)
    else:
        raise ValueError(f"tune: {name!r} is neither a field-study label ({', '.join(known)}) "
                         f"nor a registered controller kind ({', '.join(kinds('controller'))})")
    if scenario is None:
        return picked
    overrides = dict(picked.overrides)
    if "controller.kind" not in overrides and name not in known:
        overrides["controller.kind"] = name
    return StudyController(picked.label, scenario, overrides,
                           f"{picked.description}, on {scenario}")


def active_space(contestant: StudyController,
                 keys: tuple[str, ...] | None = None) -> tuple[tuple[Tunable, ...], dict]:
    """The keys of the contestant's search space whose conditions hold for its configuration
    (``keys``: only these), and its own value of each (left out where null without an
    ``unset`` or outside the range: the default trial samples it)."""
    section = load_scenario(contestant.base, contestant.overrides).controller
    kind = section.kind
    check_space(kind, type(section))
    declared = search_space(type(section))
    space = tuple(t for t in declared if t.applies(section))
    if keys:
        allowed = [t.key for t in space]
        unknown = [k for k in keys if k not in allowed]
        if unknown:
            raise ValueError(f"--keys: {', '.join(unknown)} not tunable for {contestant.label} "
                             f"(controller.kind {kind}); allowed: {', '.join(allowed)}")
        space = tuple(t for t in space if t.key in keys)
    if not space:
        raise ValueError(f"tune: controller.kind {kind!r} ({contestant.label}) declares no "
                         f"tunable key that applies to its configuration "
                         f"('quadpayload keys --tunable')")
    defaults = {}
    for t in space:
        value = t.current(section)
        if value is not None and t.contains(value):
            defaults[t.key] = value
    return space, defaults


def make_setup(name: str, trials: int, *, scenario: str | None = None,
               keys: tuple[str, ...] | None = None, axes: tuple[str, ...] = TRAINING_AXES,
               repetitions: int = 2, t_final: float = 60.0, held_out: int = 2,
               held_out_seed: int = HELD_OUT_SEED, sampler: str = "tpe", seed: int = 0,
               batch: int = 1) -> TuneSetup:
    """A validated :class:`TuneSetup` (``ValueError`` naming the option otherwise), before
    anything runs. ``held_out``: repetitions per cell of the held-out comparison (0: none)."""
    if trials < 1:
        raise ValueError(f"--trials: must be >= 1, got {trials}")
    if repetitions < 1 or batch < 1 or held_out < 0:
        raise ValueError("--repetitions and --batch must be >= 1, --held-out >= 0")
    if sampler not in SAMPLERS:
        raise ValueError(f"--sampler: {sampler!r}; allowed: {', '.join(SAMPLERS)}")
    contestant = contestant_of(name, scenario)
    space, defaults = active_space(contestant, keys)
    training = plan_field("small", seed, controllers=None, axes_kept=axes,
                          repetitions=repetitions, t_final=t_final, gains="default")
    training = replace(training, controllers=(contestant,), stream=TRAINING_STREAM)
    test = None
    if held_out:
        test = plan_field("small", held_out_seed, axes_kept=axes, repetitions=held_out,
                          t_final=t_final, gains="default")
        test = replace(test, controllers=(contestant,))
    return TuneSetup(contestant=contestant, space=space, defaults=defaults, training=training,
                     held_out=test, trials=trials, sampler=sampler, seed=seed, batch=batch)
