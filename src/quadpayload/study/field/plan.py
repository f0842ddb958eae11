"""The plan of the field study (``quadpayload study field``): which controllers, under which
conditions, how many repetitions, and the scenario of every run.

A *cell* is one level of one condition axis (``wind: severe``); every controller runs in every
cell ``repetitions`` times. Repetition r of cell c draws from
``numpy.random.SeedSequence(seed, spawn_key=(*stream, c, r))`` — its ``sim.seed`` (sensor noise,
turbulence, the network's fixed weights) and any random level (the time of a rotor fault) — so
every controller of a cell meets the same draws (a paired comparison). The field study's
``stream`` is empty; ``quadpayload tune`` draws its training set from
:data:`TRAINING_STREAM`, a spawn key no study uses, so that its draws and every study's are
disjoint whatever the seeds. Run id
``k = (c * repetitions + r) * n_controllers + controller``; :meth:`FieldPlan.scenario` rebuilds
run k alone (``quadpayload study field --show-run K``). docs/field-study.md.

With ``gains="tuned"`` every contestant that has a shipped tuned gain set
(``study/tune/gains/<label>.yaml``, made by ``quadpayload tune`` with one budget for all) runs
twice on the same draws: as ``<label>`` with its hand-set gains and as ``<label> (tuned)``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadpayload.config.scenario import load_scenario, scenario_yaml
from quadpayload.config.schema import Scenario
from quadpayload.core.stages import kinds
from quadpayload.sim.names import AXES, TUNED_SUFFIX
from quadpayload.study.field.sizes import SIZES
from quadpayload.study.tune.gains import shipped, tuned_base, tuned_overrides

# the field conditions every run starts from (docs/model.md): the cable plant, the 1 kg frame,
# rotors with limits and lag, mocap sensing, moderate Dryden turbulence over a 2 m/s mean wind,
# control sampled at 200 Hz
FIELD = "field-nsmc"
TILT = {"controller.tracking": "tilt", "controller.tilt.force_estimate": "network",
        "controller.network.mode": "residual"}
SMOOTH = {"reference.smooth_start": 5.0}


@dataclass(frozen=True)
class StudyController:
    """One contestant: a label, the shipped scenario it starts from and its overrides; with
    ``policy`` (quadpayload.envs.policy.Policy) a policy acting through the environment on that
    scenario (:func:`policy_contestant`)."""

    label: str
    base: str
    overrides: dict
    description: str
    policy: Any = None


# every controller that applies to the cable plant, in its recommended configuration
# (docs/controllers.md, docs/baselines.md)
CONTROLLERS = (
    StudyController("nsmc", "field-nsmc", {}, "the paper's NSMC (eqs. 23-27, R12-R14)"),
    StudyController("nsmc-tilt", "field-nsmc", TILT,
                    "NSMC, residual network, tilt feed-forward with the network's force"),
    StudyController("nsmc-tilt-integral", "field-nsmc",
                    {**TILT, "controller.surface": "integral", "controller.lambda": 1.0},
                    "NSMC, residual network, tilt, integral surfaces (lambda = 1)"),
    StudyController("smc-known", "field-smc-known", {}, "the paper's SMC, known dynamics"),
    StudyController("smc-unknown", "field-smc-unknown", {},
                    "the paper's SMC, unknown dynamics"),
    StudyController("smc-unknown-integral", "field-smc-unknown",
                    {"controller.surface": "integral"},
                    "SMC, unknown dynamics, integral surfaces"),
    StudyController("smc-unknown-st", "field-smc-unknown",
                    {"controller.switching": "super_twisting"},
                    "SMC, unknown dynamics, super-twisting switching"),
    StudyController("geometric", FIELD, {"controller.kind": "geometric", **SMOOTH,
                                         "controller.payload_integral": True},
                    "cooperative geometric control with a payload integral, 5 s smooth start"),
    StudyController("pid", FIELD, {"controller.kind": "pid", **SMOOTH},
                    "cascaded PID, 5 s smooth start"),
)
REFERENCE = "nsmc"          # the paired differences are against the paper's NSMC
GAINS = ("tuned", "default")
# the first element of the spawn key of the tuning's training draws (study/tune): the
# study's own draws have none, so the two sets of draws share no seed sequence
TRAINING_STREAM = (0x7E57,)


def registered_contestant(kind: str) -> StudyController:
    """A registered controller that is not one of :data:`CONTROLLERS` (a plug-in's, say) as a
    contestant: the field conditions with ``controller.kind: kind``, its own defaults and the
    baselines' 5 s smooth start."""
    return StudyController(kind, FIELD, {"controller.kind": kind, **SMOOTH},
                           f"the registered controller {kind!r} with its defaults, 5 s smooth "
                           f"start")


def policy_contestant(spec) -> StudyController:
    """The contestant of a policy (``--policy``: a saved policy, ``module:attribute`` or a
    Policy; quadpayload.envs.policy.load_policy). Its environment is checked on the field
    conditions, and the policy's actions on one observation, before any run (ValueError)."""
    from quadpayload.envs.episodes import Episodes
    from quadpayload.envs.policy import load_policy

    policy = load_policy(spec)
    episodes = Episodes(policy.base, dict(policy.overrides), action=policy.action,
                        residual_scale=policy.residual_scale)
    episodes.worlds.close()
    n, width = episodes.n, episodes.obs.shape[-1]
    actions = np.asarray(policy(np.zeros((1, n, width), np.float32)))
    if actions.shape != (1, n, 4) or not np.isfinite(actions).all():
        raise ValueError(f"--policy {policy.label}: its actions of observations (1, {n}, "
                         f"{width}) must be finite, of shape (1, {n}, 4); got shape "
                         f"{actions.shape}")
    return StudyController(policy.label, policy.base, dict(policy.overrides),
                           f"policy {policy.label}: {policy.action} actions on {policy.base}",
                           policy=policy)


def tuned_contestant(contestant: StudyController) -> StudyController | None:
    """``contestant`` with its shipped tuned gains (None: no gain set is shipped for it). The
    gain set holds the contestant's whole configuration on its base, its tuned keys included."""
    if contestant.label not in shipped():
        return None
    base = tuned_base(contestant.label)
    if base != contestant.base:
        raise ValueError(f"the tuned gains of {contestant.label!r} extend {base!r}, but the "
                         f"contestant starts from {contestant.base!r}")
    return StudyController(f"{contestant.label}{TUNED_SUFFIX}", contestant.base,
                           tuned_overrides(contestant.label),
                           f"{contestant.description}; gains tuned by quadpayload tune")


def with_gains(picked: tuple[StudyController, ...], gains: str) -> tuple[StudyController, ...]:
    """The contestants of a study with ``gains`` (:data:`GAINS`): the hand-set ones, and with
    "tuned" after each the same with its tuned gains where a set is shipped."""
    if gains not in GAINS:
        raise ValueError(f"--gains: {gains!r}; allowed: {', '.join(GAINS)}")
    if gains == "default":
        return picked
    out: list[StudyController] = []
    for contestant in picked:
        tuned = tuned_contestant(contestant)
        out += [contestant] if tuned is None else [contestant, tuned]
    return tuple(out)


@dataclass(frozen=True)
class Level:
    """One level of a condition axis: its name, numeric value (NaN: none) and overrides; a
    ``fault_window`` (s) draws a rotor fault's time uniformly in it per repetition."""

    name: str
    value: float
    overrides: dict
    fault_window: tuple[float, float] | None = None


WIND_LEVELS = ("none", "light", "moderate", "severe")
AXIS_NAMES = tuple(name for name, axis in AXES.items() if axis.by_default)   # the default


def _wind(intensity: str) -> dict:
    if intensity == "none":   # still air, on the same part (no other compiled loop)
        return {"environment.wind.mean": [0.0, 0.0, 0.0],
                "environment.wind.turbulence": "none"}
    return {"environment.wind.mean": [2.0, 0.0, 0.0], "environment.wind.turbulence": "dryden",
            "environment.wind.intensity": intensity}


def _sensing(preset: str) -> dict:
    # the perfect preset on the noisy part: the true state, through the same compiled loop
    return {"sensors.preset": preset, "sensors.model": "noisy"}


def _circle() -> dict:
    return {"leader": {"kind": "circle", "center": [0.0, 0.0], "altitude": 8.0, "radius": 6.0,
                       "angular_rate": 0.15}}


def _waypoints(t_final: float) -> dict:
    # a square of 8 m sides at 8 m height, a stop at every corner
    leg = max(t_final / 5.0, 4.0)
    corners = [[8.0, 0.0, 8.0], [8.0, 8.0, 8.0], [0.0, 8.0, 8.0], [0.0, 0.0, 8.0]]
    points = [{"t": 0.0, "position": [0.0, 0.0, 8.0]}]
    points += [{"t": leg * (k + 1), "position": c} for k, c in enumerate(corners)]
    return {"leader": {"kind": "waypoints", "points": points}}


def axes(t_final: float, nominal: Scenario) -> dict[str, tuple[Level, ...]]:
    """The condition axes and their levels, each varying one thing from the field conditions
    (``nominal``: the field scenario). The payload masses are totals; the mismatch scales the
    controllers' nominal mass and inertias."""
    q = nominal.quadrotor

    def mismatch(factor: float) -> dict:
        return {"controller.nominal.mass": q.mass * factor,
                "controller.nominal.ix": q.ix * factor, "controller.nominal.iy": q.iy * factor,
                "controller.nominal.iz": q.iz * factor}

    fault_at = (0.25 * t_final, 0.75 * t_final)
    return {
        "nominal": (Level("field", float("nan"), {}),),
        "payload_mass": tuple(Level(f"{m:g} kg", m, {"payload.mass": m})
                              for m in (0.2, 0.5, 1.0, 1.5)),
        "mismatch": (Level("-30 %", -0.3, mismatch(0.7)), Level("+30 %", 0.3, mismatch(1.3))),
        "wind": tuple(Level(w, float(i), _wind(w)) for i, w in enumerate(WIND_LEVELS)),
        "sensing": tuple(Level(p, float(i), _sensing(p))
                         for i, p in enumerate(("perfect", "mocap", "gps"))),
        "rotor_fault": (Level("60 %", 0.6, {}, fault_window=fault_at),),
        "n_quads": tuple(Level(f"N = {n}", float(n), {"formation.n": n}) for n in (3, 4, 6)),
        "trajectory": (Level("ramp", float("nan"), {}),
                       Level("circle", float("nan"), _circle()),
                       Level("waypoints", float("nan"), _waypoints(t_final))),
        # the same mass as a rigid box, its attachment points on a circle, the formation
        # placed about them (plant.model: rigid, docs/model.md)
        "payload": (Level("point", float("nan"), {}),
                    Level("rigid", float("nan"), {"plant.model": "rigid",
                                                  "initial.quad_positions": None})),
    }


@dataclass(frozen=True)
class Cell:
    axis: str
    level: Level


@dataclass
class FieldPlan:
    """A field study's runs (picklable plain data, so it travels to Dask workers)."""

    size: str
    seed: int
    controllers: tuple[StudyController, ...]
    cells: tuple[Cell, ...]
    repetitions: int
    t_final: float
    stream: tuple[int, ...] = ()   # prefix of every draw's spawn key (module docstring)
    gains: str = "default"         # :data:`GAINS`: which gain sets the contestants carry
    policy_specs: tuple[str, ...] = ()   # the --policy options of the policy contestants

    kind = "study"

    @property
    def name(self) -> str:
        return f"field-{self.size}"

    @property
    def n_runs(self) -> int:
        return len(self.cells) * self.repetitions * len(self.controllers)

    def description(self) -> dict:
        out = {"study": "field", "size": self.size, "seed": self.seed,
               "repetitions": self.repetitions, "t_final": self.t_final,
               "controllers": {c.label: {"base": c.base, "overrides": c.overrides}
                               | ({} if c.policy is None
                                  else {"policy": c.policy.fingerprint()})
                               for c in self.controllers},
               "cells": [{"axis": c.axis, "level": c.level.name,
                          "overrides": c.level.overrides} for c in self.cells]}
        if self.stream:   # absent for the study's own draws: their fingerprints stay
            out["stream"] = list(self.stream)
        return out

    def cli_options(self) -> str:
        """The ``quadpayload study field`` options that give this plan (and its run ids)."""
        options = [f"--size {self.size}", f"--seed {self.seed}"]
        labels = list(dict.fromkeys(c.label.removesuffix(TUNED_SUFFIX)
                                    for c in self.controllers if c.policy is None))
        if labels != [c.label for c in CONTROLLERS]:
            options.append(f"--controllers {','.join(labels)}")
        if self.gains != "tuned":
            options.append(f"--gains {self.gains}")
        axes_run = list(dict.fromkeys(c.axis for c in self.cells))
        if axes_run != list(AXIS_NAMES):
            options.append(f"--axes {','.join(axes_run)}")
        options += [f"--policy {spec}" for spec in self.policy_specs]
        return " ".join(options)

    def fingerprint(self) -> str:
        text = json.dumps(self.description(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def locate(self, k: int) -> tuple[int, int, StudyController]:
        """(cell index, repetition, controller) of run k."""
        if not 0 <= k < self.n_runs:
            raise IndexError(f"run {k} is not a run of this study (0..{self.n_runs - 1})")
        sample, c = divmod(k, len(self.controllers))
        cell, rep = divmod(sample, self.repetitions)
        return cell, rep, self.controllers[c]

    def draw(self, cell: int, rep: int) -> tuple[int, dict]:
        """The seed and the random overrides of repetition ``rep`` of cell ``cell`` (the same
        for every controller)."""
        sequence = np.random.SeedSequence(self.seed, spawn_key=(*self.stream, cell, rep))
        seed = int(sequence.generate_state(1)[0])
        rng = np.random.default_rng(sequence)
        level = self.cells[cell].level
        extra: dict[str, Any] = {}
        if level.fault_window is not None:
            n = self.cells[cell].level.overrides.get("formation.n", 3)
            extra["faults"] = [{"kind": "rotor", "quad": int(rng.integers(1, n + 1)),
                                "rotor": int(rng.integers(1, 5)), "efficiency": level.value,
                                "at": float(rng.uniform(*level.fault_window))}]
        return seed, extra

    def overrides(self, k: int) -> tuple[StudyController, Cell, int, dict]:
        """Run k's controller, cell, repetition and scenario overrides (on its base)."""
        c, rep, controller = self.locate(k)
        seed, extra = self.draw(c, rep)
        cell = self.cells[c]
        over = {**controller.overrides, **cell.level.overrides, **extra,
                "sim.t_final": self.t_final, "sim.seed": seed,
                "name": f"{self.name}-run{k:05d}",
                "description": f"run {k} of the {self.name} study: {controller.label}, "
                               f"{cell.axis} {cell.level.name}, repetition {rep}"}
        return controller, cell, rep, over

    def scenario(self, k: int) -> Scenario:
        """The validated scenario of run k."""
        controller, _, _, over = self.overrides(k)
        return load_scenario(controller.base, over)

    def show_run(self, k: int) -> str:
        """Run k's fully resolved scenario as YAML (loadable by ``quadpayload run``)."""
        return scenario_yaml(self.scenario(k))


def plan_field(size: str = "small", seed: int = 1, *,
               controllers: tuple[str, ...] | None = None,
               axes_kept: tuple[str, ...] | None = None, repetitions: int | None = None,
               t_final: float | None = None, gains: str = "tuned",
               policies: tuple = ()) -> FieldPlan:
    """The plan of a field study of ``size`` (:data:`SIZES`). ``controllers`` picks labels of
    :data:`CONTROLLERS` or registered controller kinds (:func:`registered_contestant`; default:
    every one of :data:`CONTROLLERS`), ``axes_kept`` condition axes (default: :data:`AXIS_NAMES`,
    every one but ``payload``); ``repetitions`` and ``t_final`` replace the size's;
    ``gains`` (:data:`GAINS`) adds the tuned contestants (:func:`with_gains`); ``policies``
    adds a contestant per policy
    (:func:`policy_contestant`), after the controllers."""
    spec = SIZES[size]
    known = {c.label: c for c in CONTROLLERS}
    registered = [k for k in kinds("controller") if k not in known]
    unknown = [c for c in controllers or () if c not in known and c not in registered]
    if unknown:
        raise ValueError(f"--controllers: unknown {', '.join(unknown)}; allowed: the study's "
                         f"{', '.join(known)}, or a registered controller kind "
                         f"({', '.join(registered) or 'none besides'})")
    picked = (tuple(known[c] if c in known else registered_contestant(c) for c in controllers)
              if controllers else CONTROLLERS)
    picked = with_gains(picked, gains)
    taken = {c.label for c in picked}
    for spec in policies:
        contestant = policy_contestant(spec)
        if contestant.label in taken:
            raise ValueError(f"--policy {spec}: the label {contestant.label!r} is taken; "
                             f"give the policy another label")
        taken.add(contestant.label)
        picked += (contestant,)
    t_final = float(t_final or spec.t_final)
    levels = axes(t_final, load_scenario(FIELD))
    unknown = [a for a in axes_kept or () if a not in levels]
    if unknown:
        raise ValueError(f"--axes: unknown {', '.join(unknown)}; allowed: {', '.join(levels)}")
    cells = tuple(Cell(axis, level) for axis, group in levels.items()
                  if axis in (axes_kept or AXIS_NAMES) for level in group)
    return FieldPlan(size=size, seed=seed, controllers=picked, cells=cells,
                     repetitions=int(repetitions or spec.repetitions), t_final=t_final,
                     gains=gains, policy_specs=tuple(str(p) for p in policies
                                                     if isinstance(p, (str, Path))))
