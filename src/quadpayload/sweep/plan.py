"""The plan of a sweep: run ids, the varied values of each run and its seed.

Grid keys form a Cartesian product (in file order); at every grid point ``runs`` samples draw the
random keys; every sample runs once per controller. Sample ``s`` (``s = g * runs + replicate``)
draws from ``numpy.random.SeedSequence(seed).spawn(...)[s]`` (built alone as
``SeedSequence(seed, spawn_key=(s,))``), which also gives its ``sim.seed``; run id
``k = s * len(controllers) + c``. So run ``k`` can be rebuilt alone (:meth:`SweepPlan.scenario`,
``quadpayload sweep FILE --show-run K``) and replayed with ``quadpayload run``.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadpayload.config.scenario import (
    ScenarioError,
    dotted_slot,
    load_scenario,
    scenario_yaml,
    set_dotted,
    validate,
)
from quadpayload.config.schema import Scenario
from quadpayload.sweep.spec import (
    MAX_RUNS,
    Choice,
    GridRange,
    Normal,
    SweepError,
    SweepSpec,
    Uniform,
    parse_spec,
    read_sweep_file,
)


def scenario_seed_sequence(seed: int, sample: int) -> np.random.SeedSequence:
    """Sample ``sample``'s seed sequence: equal to ``SeedSequence(seed).spawn(n)[sample]``."""
    return np.random.SeedSequence(seed, spawn_key=(sample,))


@dataclass
class SweepPlan:
    """A validated sweep: everything needed to rebuild any run alone (picklable, so that it can
    travel to Dask workers without the files it came from)."""

    spec: SweepSpec
    base: dict                      # the base scenario, 'set' applied, fully resolved (by alias)
    grid_keys: list[str]
    grid_values: list[list[Any]]
    random_keys: list[str]
    controllers: list[str]
    origin: str = "sweep"
    text_keys: list[str] = field(default_factory=list)  # table cells as text (sweep.store)

    @property
    def n_grid(self) -> int:
        return int(np.prod([len(v) for v in self.grid_values])) if self.grid_values else 1

    @property
    def n_samples(self) -> int:
        return self.n_grid * self.spec.runs

    @property
    def n_runs(self) -> int:
        return self.n_samples * len(self.controllers)

    kind = "sweep"

    @property
    def name(self) -> str:
        return self.spec.name

    def description(self) -> dict:
        """The sweep file as validated (``sweep.yaml`` of its folder)."""
        return self.spec.model_dump(mode="json")

    def fingerprint(self) -> str:
        text = json.dumps({"spec": self.spec.model_dump(mode="json"), "base": self.base},
                          sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def locate(self, k: int) -> tuple[int, int, str]:
        """(sample, grid point, controller) of run id k."""
        if not 0 <= k < self.n_runs:
            raise SweepError(f"run {k} does not exist: the sweep has runs 0 .. {self.n_runs - 1}")
        sample, c = divmod(k, len(self.controllers))
        return sample, sample // self.spec.runs, self.controllers[c]

    def draws(self, sample: int) -> tuple[dict[str, Any], int]:
        """The varied values of one sample (grid point and random draws) and its sim.seed."""
        g = sample // self.spec.runs
        values: dict[str, Any] = {}
        if self.grid_keys:
            sizes = [len(v) for v in self.grid_values]
            idx = np.unravel_index(g, sizes)
            for key, vals, i in zip(self.grid_keys, self.grid_values, idx, strict=True):
                values[key] = vals[int(i)]
        ss = scenario_seed_sequence(self.spec.seed, sample)
        rng = np.random.default_rng(ss)
        for key in self.random_keys:
            spec = self.spec.vary[key]
            if isinstance(spec, Choice):
                values[key] = spec.choice[int(rng.integers(len(spec.choice)))]
            elif isinstance(spec, Uniform):
                values[key] = float(rng.uniform(spec.uniform.low, spec.uniform.high))
            elif isinstance(spec, Normal):
                values[key] = float(rng.normal(spec.normal.mean, spec.normal.std))
            else:
                lo, hi = math.log(spec.loguniform.low), math.log(spec.loguniform.high)
                values[key] = float(math.exp(rng.uniform(lo, hi)))
        seed = int(ss.generate_state(1, np.uint32)[0])
        return {key: values[key] for key in self.spec.vary}, seed

    def scenario_data(self, k: int, values: dict[str, Any] | None = None
                      ) -> tuple[dict, dict[str, Any], int, str]:
        """Run k's scenario mapping (unvalidated), its varied values, seed and controller;
        ``values`` replaces the run's draws (keys left out keep the base value)."""
        sample, _, controller = self.locate(k)
        drawn, seed = self.draws(sample)
        values = drawn if values is None else values
        data = json.loads(json.dumps(self.base))  # a deep copy of plain data
        data["controller"]["kind"] = controller
        for key, value in values.items():
            set_dotted(data, key, value, create=False)
        data["sim"]["seed"] = seed
        data["name"] = f"{self.spec.name}-run{k:05d}"
        data["description"] = (f"run {k} of sweep '{self.spec.name}': {controller}, "
                               + ", ".join(f"{key} = {v}" for key, v in values.items()))
        return data, values, seed, controller

    def scenario(self, k: int) -> Scenario:
        """The validated scenario of run k (raises ScenarioError if its draws are invalid)."""
        data, *_ = self.scenario_data(k)
        return validate(data, f"{self.origin}: run {k}")

    def show_run(self, k: int) -> str:
        """Run k's fully resolved scenario as YAML (loadable by ``quadpayload run``)."""
        return scenario_yaml(self.scenario(k))


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _text_keys(spec: SweepSpec) -> list[str]:
    """Varied keys whose listed values are not all numbers or all strings: their table cells
    are text, so that a Parquet column has one type."""
    out = []
    for key, v in spec.vary.items():
        values = v if isinstance(v, list) else v.choice if isinstance(v, Choice) else None
        if values is not None and not (all(_is_number(x) for x in values)
                                       or all(isinstance(x, str) for x in values)):
            out.append(key)
    return out


def _vary_values(spec) -> list[Any] | None:
    if isinstance(spec, list):
        return list(spec)
    if isinstance(spec, GridRange):
        return spec.values()
    return None


def _typical(spec) -> list[Any]:
    if isinstance(spec, Choice):
        return list(spec.choice)
    if isinstance(spec, Normal):
        return [spec.normal.mean]
    return [spec.uniform.low if isinstance(spec, Uniform) else spec.loguniform.low]


def plan_sweep(data: dict, origin: str = "sweep", base_dir: Path | None = None) -> SweepPlan:
    """Validate a sweep mapping and resolve its base scenario."""
    spec = parse_spec(data, origin)
    base = spec.base
    if base_dir is not None and not Path(base).is_absolute() and (base_dir / base).is_file():
        base = str(base_dir / base)
    overrides = {"sim.log_interval": spec.log_interval}
    try:
        overrides.update(spec.set)
        scn = load_scenario(base, overrides)
    except ScenarioError as exc:
        raise SweepError(f"{origin}: base scenario with 'set' and log_interval: {exc}") from None
    resolved = scn.model_dump(mode="json", by_alias=True)
    if scn.sim.integrator != "rk4":
        raise SweepError(f"{origin}: sweeps run on the batch kernel: sim.integrator must be "
                         f"rk4, the base has {scn.sim.integrator}")
    for key in spec.vary:
        try:
            dotted_slot(resolved, key)
        except KeyError as exc:
            raise SweepError(f"{origin}: vary.{key}: not a scenario field: {exc.args[0]}") \
                from None
    sizes = [len(v) if isinstance(v, list) else v.num if isinstance(v, GridRange) else 1
             for v in spec.vary.values()]
    n_runs = math.prod(sizes) * spec.runs * len(spec.controllers or [None])
    if n_runs > MAX_RUNS:
        raise SweepError(f"{origin}: {n_runs:,} runs (grid {' x '.join(map(str, sizes))}, "
                         f"runs {spec.runs}, {len(spec.controllers or [None])} controllers); "
                         f"at most {MAX_RUNS:,} in one sweep")
    grid_keys, grid_values, random_keys = [], [], []
    for key, v in spec.vary.items():
        vals = _vary_values(v)
        if vals is None:
            random_keys.append(key)
        else:
            grid_keys.append(key)
            grid_values.append(vals)
    if "sim.integrator" in spec.vary:
        raise SweepError(f"{origin}: vary.sim.integrator: sweeps run RK4 only")
    controllers = list(spec.controllers or [resolved["controller"]["kind"]])
    plan = SweepPlan(spec=spec, base=resolved, grid_keys=grid_keys, grid_values=grid_values,
                     random_keys=random_keys, controllers=controllers, origin=origin,
                     text_keys=_text_keys(spec))
    _check_values(plan, origin)
    return plan


def _check_values(plan: SweepPlan, origin: str) -> None:
    """Validate every grid point with every controller, and every choice and a typical value of
    each distribution (low, mean): a wrong type or an impossible value fails here, before
    anything runs; a random draw outside a field's range becomes a row with status 'invalid'."""
    spec = plan.spec
    typical = {key: _typical(spec.vary[key]) for key in plan.random_keys}
    for g in range(plan.n_grid):
        values, _ = plan.draws(g * spec.runs)
        for c in range(len(plan.controllers)):
            k = g * spec.runs * len(plan.controllers) + c
            tries = [{key: v for key, v in values.items() if key in plan.grid_keys}]
            tries += [{**tries[0], key: v} for key, vals in typical.items() for v in vals]
            for values_try in tries:
                data, *_ = plan.scenario_data(k, values_try)
                try:
                    validate(data, f"{origin}: run {k}")
                except ScenarioError as exc:
                    what = ", ".join(f"{key} = {v!r}" for key, v in values_try.items())
                    msg = str(exc).replace("invalid scenario", f"invalid run ({what})")
                    raise SweepError(msg) from None


def load_sweep(path: str | Path) -> SweepPlan:
    """Read, validate and plan a sweep file."""
    path = Path(path)
    return plan_sweep(read_sweep_file(path), str(path), path.parent)
