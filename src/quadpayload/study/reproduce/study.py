"""The paper's section-4 study end to end: which runs, in what order, the files they write, the
summary and the report (``quadpayload reproduce``).

Runs (ids are the folder names under the output folder):

- ``paper-smc-known``, ``paper-smc-unknown``, ``paper-nsmc``: the paper's three simulations on
  its interconnection model P1;
- ``cable-smc-known``, ``cable-smc-unknown``, ``cable-nsmc``: the same on the cable plant P2
  (``cable=False`` skips them);
- ``chatter-smc-known``, ``chatter-smc-unknown``, ``chatter-nsmc``: the chattering study of
  errata, paper claims, the three paper scenarios with a 100 Hz zero-order-hold controller and the
  ``paper-magnitudes`` gains (eta = eps = 50);
- ``tilt-*``, ``cable-*-tilt``, ``cable-smc-unknown-integral``, ``chatter-smc-unknown-sign``,
  ``chatter-smc-unknown-st``: the controllers beyond the paper
  (:mod:`quadpayload.study.reproduce.beyond`; ``beyond=False`` skips them);
- with ``literal=True``, one ``literal-*`` run per printed choice that docs/errata.md corrects (R7,
R14,
  R13, R2, R5), each ``paper-nsmc`` with only that choice switched back to the print (the
  overrides and texts are those of :mod:`quadpayload.study.reproduce.errata`).

The worker tasks are in :mod:`quadpayload.study.reproduce.tasks`, the files of the summary and
the report in :mod:`quadpayload.study.reproduce.report`.

Output folder::

    DIR/<run>/result.nc, metrics.json     every run (Result.save; atomic)
    DIR/<run>/view.html                   its interactive viewer (viz.viewer), which loads
    DIR/plotly.min.js                     the one plotly.js the viewers share
    DIR/figures/cable-nsmc_animation.gif  a short animation of the cable-plant NSMC run
    DIR/figures/<run>_<figure>.png|.pdf|.svg   per-run figures (viz.run_figures.RUN_FIGURES)
    DIR/figures/compare-<group>_<q>.png|.pdf|.svg  the group's runs overlaid per quantity
    DIR/figures/compare-carrying_payload.png|...   the controllers that carry the payload on P2
                                          (and compare-carrying-field_payload with --field)
    DIR/summary.csv                       one row per run (summary.SUMMARY_COLUMNS)
    DIR/claims.json                       the claims table with what each claim read
    DIR/report.md, DIR/report.html        the report (HTML self-contained)

Every file is written through a temporary file and ``os.replace``, so re-running into the same
folder replaces files and a killed run never leaves half a file. A run that diverges is a result
with its status (never an exception): it is saved, summarised and reported like any other; a
run that fails for another reason is reported with status ``error``.

Speed: the first simulation of a process compiles the numba kernels (cached on disk after).
With ``jobs > 1`` a pool of worker processes runs the tasks: each task simulates one run, saves
it and draws its figures, and each comparison figure is one task. Runs that compile the same
closed loop (:func:`~quadpayload.sim.simulation.compile_signature`) wait for the first of them,
so the workers compile different loops side by side and none compiles one twice. Figures
are lean (decimated to ``viz.style.MAX_POINTS`` points per line) and the default per-run
figure sets are chosen so that the whole default study stays within seconds once compiled;
``all_figures=True`` draws every figure of every run.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadpayload.config.scenario import load_scenario, scenario_yaml
from quadpayload.sim.simulation import compile_signature
from quadpayload.sim.store import package_version
from quadpayload.study.records import RunRecord
from quadpayload.study.reproduce.beyond import (
    BEYOND_FIGURES,
    BEYOND_RUNS,
    CARRYING_RUNS,
    CHATTER,
    FIELD_RUNS,
)
from quadpayload.study.reproduce.claims import evaluate_claims
from quadpayload.study.reproduce.errata import BY_ID, Erratum
from quadpayload.study.reproduce.report import write_report
from quadpayload.study.reproduce.summary import summary_table_text
from quadpayload.study.reproduce.tasks import compare_task, run_task, share_plotly_js

CHATTER_OVERRIDES: dict[str, Any] = {"sim.control": "sampled", "sim.control_rate": 100,
                                     "controller.gains": "paper-magnitudes",
                                     "sim.log_interval": 0.01}
CONTROLLER_LABELS = {"smc-known": "SMC known", "smc-unknown": "SMC unknown", "nsmc": "NSMC"}
LITERAL_BASE = "paper-nsmc"
# the printed choices the literal runs restore, in the order they are run and reported
LITERAL_VARIANTS: tuple[Erratum, ...] = tuple(BY_ID[r] for r in ("R7", "R14", "R13", "R2",
                                                                  "R5"))
GROUP_TITLES = {"paper": "paper (P1)", "cable": "cable plant (P2)", "beyond": "beyond the paper",
                "chatter": "100 Hz ZOH, eta = eps = 50", "field": "field conditions",
                "carrying": "controllers that carry the payload (P2)",
                "carrying-field": "controllers that carry the payload, field conditions"}

# per-run figures of the default study (a lean set; all_figures=True draws all of them).
# The paper's own runs get the paper's figure set; the other groups are compared in overlays.
CABLE_FIGURES = ("formation", "tension", "payload_error")
DEFAULT_FIGURES: dict[str, tuple[str, ...]] = {
    "paper-smc-known": ("position_error", "inputs", "surfaces", "formation"),
    "paper-smc-unknown": ("position_error", "inputs", "lumped", "surfaces", "formation"),
    "paper-nsmc": ("position_error", "inputs", "attitude_error", "trajectory", "weights",
                   "lumped", "surfaces", "formation"),
    "cable-smc-known": ("trajectory", *CABLE_FIGURES),
    "cable-smc-unknown": ("trajectory", *CABLE_FIGURES),
    "cable-nsmc": ("trajectory", "lumped", *CABLE_FIGURES),
    "chatter-smc-known": ("inputs",),
    "chatter-smc-unknown": ("inputs",),
    "chatter-nsmc": ("inputs",),
}
LITERAL_FIGURES = ("position_error", "inputs")
FIELD_FIGURES = ("position_error", "inputs", "trajectory")
COMPARISON_FIGURES: dict[str, tuple[str, ...]] = {
    "paper": ("position_error", "inputs", "attitude_error", "lyapunov"),
    "cable": ("position_error", "inputs", "tension", "lyapunov"),
    "chatter": ("position_error", "inputs"),
    "carrying": ("payload",),
    "carrying-field": ("payload",),
}


@dataclass(frozen=True)
class RunSpec:
    """One run of the study: a shipped scenario plus overrides."""

    run_id: str
    source: str
    overrides: dict[str, Any] = field(default_factory=dict)
    group: str = "paper"
    label: str = ""
    purpose: str = ""
    resolution: str | None = None
    figures: tuple[str, ...] | None = None    # None: every figure that applies
    animation: bool = False                   # a short GIF for the report (tasks._views)


def study_runs(*, cable: bool = True, literal: bool = False, field_runs: bool = False,
               beyond: bool = True) -> list[RunSpec]:
    """The runs of the study in the order they are reported."""
    runs: list[RunSpec] = []
    for key, label in CONTROLLER_LABELS.items():
        runs.append(RunSpec(f"paper-{key}", f"paper-{key}", {}, "paper", label,
                            f"paper's simulation: {label} on P1"))
    if cable:
        for key, label in CONTROLLER_LABELS.items():
            runs.append(RunSpec(f"cable-{key}", f"cable-{key}", {}, "cable", label,
                                f"{label} on the cable plant P2", animation=key == "nsmc"))
    for key, label in CONTROLLER_LABELS.items():
        runs.append(RunSpec(f"chatter-{key}", f"paper-{key}", dict(CHATTER_OVERRIDES), "chatter",
                            label, f"chattering study: {label}, 100 Hz zero-order hold, "
                                   f"eta = eps = 50"))
    if beyond:
        for run_id, source, over, label, purpose in BEYOND_RUNS:
            if over.get(CHATTER):
                over = {**CHATTER_OVERRIDES, **{k: v for k, v in over.items() if k != CHATTER}}
            if cable or not run_id.startswith("cable-"):
                runs.append(RunSpec(run_id, source, dict(over), "beyond", label, purpose,
                                    figures=BEYOND_FIGURES))
    if literal:
        for e in LITERAL_VARIANTS:
            runs.append(RunSpec(e.literal.run_id, LITERAL_BASE, dict(e.literal.override),
                                "literal", f"{e.id} as printed", e.printed, e.id,
                                LITERAL_FIGURES))
    if field_runs:
        for key, label in CONTROLLER_LABELS.items():
            runs.append(RunSpec(f"field-{key}", f"field-{key}", {}, "field", label,
                                f"{label} under field conditions", figures=FIELD_FIGURES))
        for run_id, source, over, label, purpose in FIELD_RUNS:
            runs.append(RunSpec(run_id, source, dict(over), "field", label, purpose,
                                figures=FIELD_FIGURES))
    return [_with_figures(r) for r in runs]


def _with_figures(spec: RunSpec) -> RunSpec:
    if spec.figures is not None or spec.run_id not in DEFAULT_FIGURES:
        return spec
    return RunSpec(**{**spec.__dict__, "figures": DEFAULT_FIGURES[spec.run_id]})


# --- the study ---------------------------------------------------------------------------------

@dataclass
class Study:
    """What :func:`reproduce` returns."""

    out: Path
    records: list[RunRecord]
    comparison_figures: dict[str, list[str]]
    problems: list[str]
    wall_time_s: float
    files: dict[str, Path]
    timings: dict[str, Any] = field(default_factory=dict)

    @property
    def claims(self):
        return evaluate_claims({r.run_id: r for r in self.records})


class _Progress:
    """A tqdm bar over the study's tasks (or nothing)."""

    def __init__(self, enabled: bool, total: int):
        self.bar = None
        if enabled:
            import tqdm as _tqdm
            from tqdm.auto import tqdm

            _tqdm.tqdm.monitor_interval = 0   # no monitor thread: the pool forks after this

            self.bar = tqdm(total=total, desc="reproduce", unit="task", leave=True,
                            file=sys.stderr, dynamic_ncols=True,
                            bar_format="{desc}: {n}/{total} {bar} [{elapsed}<{remaining}] "
                                       "{postfix}")

    def step(self, text: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(text[:60], refresh=False)
            self.bar.update(1)

    def note(self, text: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(text[:60])

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def reproduce(out: str | Path, *, cable: bool = True, literal: bool = False,
              field_runs: bool = False, beyond: bool = True, t_final: float | None = None,
              jobs: int = 2, only: Sequence[str] | None = None,
              runs: Sequence[RunSpec] | None = None,
              formats: Sequence[str] = ("png", "pdf", "svg"),
              all_figures: bool = False, progress: bool = False, command: str = "",
              echo: Callable[[str], None] | None = None) -> Study:
    """Run the study into ``out`` (see the module docstring) and return what it did.

    Parameters
    ----------
    cable, literal, field_runs, beyond : include the cable-plant runs / the paper-literal
        variants / the field-* runs (the controllers under field conditions) / the controllers
        beyond the paper.
    t_final : shortens every run (``sim.t_final``), e.g. for tests; default the scenarios' 120 s.
    jobs : worker processes (1: everything in this process).
    only : restrict to these run ids (after ``cable`` / ``literal`` selection).
    runs : a custom run list instead of :func:`study_runs`.
    formats : figure formats.
    all_figures : draw every figure of every run (not the lean default set).
    """
    start = time.perf_counter()
    out = Path(out)
    specs = list(runs) if runs is not None else study_runs(cable=cable, literal=literal,
                                                           field_runs=field_runs, beyond=beyond)
    if only:
        unknown = sorted(set(only) - {s.run_id for s in specs})
        if unknown:
            raise ValueError(f"unknown run id(s) {', '.join(unknown)} (this study has: "
                             f"{', '.join(s.run_id for s in specs)})")
        specs = [s for s in specs if s.run_id in set(only)]
    if all_figures:
        specs = [RunSpec(**{**s.__dict__, "figures": None}) for s in specs]
    # validate everything before the first simulation
    scenarios = {}
    for s in specs:
        over = dict(s.overrides)
        if t_final is not None:
            over["sim.t_final"] = float(t_final)
        sc = load_scenario(s.source, over)
        scenarios[s.run_id] = sc.model_copy(update={"name": s.run_id})
    out.mkdir(parents=True, exist_ok=True)
    (out / "figures").mkdir(exist_ok=True)
    share_plotly_js(out)   # before the runs: their viewers load it

    groups: dict[str, list[RunSpec]] = {}
    for s in specs:
        if s.group in COMPARISON_FIGURES:
            groups.setdefault(s.group, []).append(s)
    # the carrying controllers across their groups (viz.compare.carrying_figure)
    groups["carrying"] = [s for s in specs if s.run_id in CARRYING_RUNS]
    groups["carrying-field"] = [s for s in specs if s.group == "field"]
    compare_jobs = {g: list(COMPARISON_FIGURES[g]) for g, members in groups.items()
                    if len(members) > 1}
    n_tasks = len(specs) + sum(len(v) for v in compare_jobs.values())
    bar = _Progress(progress, n_tasks)
    records_raw: dict[str, dict[str, Any]] = {}
    comparison: dict[str, list[str]] = {g: [] for g in compare_jobs}
    problems: list[str] = []
    submitted: set[str] = set()
    timings: dict[str, Any] = {"start": time.time()}

    def ready_groups() -> list[str]:
        """Groups whose runs have all finished and whose comparisons are not yet submitted."""
        ready = [g for g in compare_jobs if g not in submitted
                 and all(s.run_id in records_raw for s in groups[g])]
        submitted.update(ready)
        return ready

    def compare_args(group):
        return [(s.run_id, s.label or s.run_id) for s in groups[group]
                if records_raw.get(s.run_id, {}).get("status") in ("completed", "diverged")]

    # run order: slow runs (NSMC) first so the pool stays balanced
    order = sorted(specs, key=lambda s: 0 if scenarios[s.run_id].controller.kind == "nsmc"
                   else 1)
    try:
        if jobs <= 1 or len(specs) <= 1:
            for s in order:
                bar.note(f"running {s.run_id}")
                rec = run_task(s, scenarios[s.run_id], str(out), formats)
                records_raw[s.run_id] = rec
                bar.step(f"{s.run_id}: {rec['status']}")
            for g, names in compare_jobs.items():
                for name in names:
                    res = compare_task(g, compare_args(g), name, str(out), formats,
                                       GROUP_TITLES.get(g, g))
                    comparison[g] += res["figures"]
                    problems += res["problems"]
                    bar.step(f"compare-{g}_{name}")
        else:
            # the first run of each compiled loop goes first; the others of that loop follow
            # it once it is done, and load what it compiled from the disk cache
            signature = {s.run_id: compile_signature(scenarios[s.run_id]) for s in order}
            followers: dict[tuple, list[RunSpec]] = {}
            first: list[RunSpec] = []
            for s in order:
                # (a loop outside the disk cache is compiled by every worker that runs it)
                if signature[s.run_id] in followers and signature[s.run_id][1]:
                    followers[signature[s.run_id]].append(s)
                else:
                    followers[signature[s.run_id]] = []
                    first.append(s)
            bar.note("compiling the kernels, or loading them from the cache")
            import matplotlib.figure  # noqa: F401  (imported once, inherited by the workers)
            import plotly.io  # noqa: F401  (the viewers')

            from quadpayload.viz import animate, compare, run_figures, viewer  # noqa: F401

            ctx = multiprocessing.get_context("fork") if sys.platform.startswith("linux") \
                else None
            with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
                futures: dict[Future, tuple[str, Any]] = {}

                def submit_runs(runs: list[RunSpec]) -> None:
                    for s in runs:
                        futures[pool.submit(run_task, s, scenarios[s.run_id], str(out),
                                            tuple(formats))] = ("run", s)

                submit_runs(first)
                while futures:
                    done, _ = wait(list(futures), return_when=FIRST_COMPLETED)
                    for fut in done:
                        kind, what = futures.pop(fut)
                        try:
                            res = fut.result()
                        except Exception as exc:  # a worker died
                            if kind == "run":
                                res = {"run_id": what.run_id, "status": "error",
                                       "message": f"{type(exc).__name__}: {exc}",
                                       "metrics": {}, "extras": {}, "figures": [],
                                       "problems": []}
                            else:
                                res = {"group": what[0], "figures": [],
                                       "problems": [f"compare-{what[0]}_{what[1]}: {exc}"]}
                        if kind == "run":
                            records_raw[what.run_id] = res
                            submit_runs(followers.pop(signature[what.run_id], []))
                            bar.step(f"{what.run_id}: {res['status']}")
                            for g in ready_groups():
                                for name in compare_jobs[g]:
                                    fut = pool.submit(compare_task, g, compare_args(g), name,
                                                      str(out), tuple(formats),
                                                      GROUP_TITLES.get(g, g))
                                    futures[fut] = ("compare", (g, name))
                        else:
                            timings[f"compare-{what[0]}_{what[1]}"] = res.get("timing_s")
                            comparison[what[0]] += res["figures"]
                            problems += res["problems"]
                            bar.step(f"compare-{what[0]}_{what[1]}")
    finally:
        bar.close()

    records = []
    for s in specs:
        raw = records_raw.get(s.run_id, {"status": "error", "message": "not run"})
        problems += raw.get("problems", [])
        records.append(RunRecord(
            run_id=s.run_id, group=s.group, label=s.label, source=s.source,
            overrides=dict(s.overrides) | ({"sim.t_final": float(t_final)} if t_final else {}),
            purpose=s.purpose, resolution=s.resolution, status=raw.get("status", "error"),
            message=raw.get("message", ""), status_time_s=raw.get("status_time_s", float("nan")),
            t_end_s=raw.get("t_end_s", 0.0), wall_time_s=raw.get("wall_time_s", float("nan")),
            compile_time_s=raw.get("compile_time_s", float("nan")),
            run_time_s=raw.get("run_time_s", float("nan")),
            metrics=raw.get("metrics", {}), scenario_yaml=scenario_yaml(scenarios[s.run_id]),
            figures=raw.get("figures", []), views=raw.get("views", []),
            extras=raw.get("extras", {})))
    comparison = {GROUP_TITLES.get(g, g): sorted(v, key=_figure_order) for g, v in
                  comparison.items()}
    files = write_report(out, records, {
        "package_version": package_version(), "command": command or "reproduce()",
        "jobs": jobs, "wall_time_s": time.perf_counter() - start,
        "comparison_figures": comparison})
    timings.update({r: raw.get("timing_s") for r, raw in records_raw.items()})
    study = Study(out, records, comparison, problems, time.perf_counter() - start, files,
                  timings)
    if echo is not None:
        echo(summary_table_text(records))
    return study


def _figure_order(path: str) -> tuple[int, str]:
    name = Path(path).stem.split("_", 1)[-1]
    order = ["position_error", "inputs", "attitude_error", "tension", "lyapunov"]
    return (order.index(name) if name in order else len(order), path)
