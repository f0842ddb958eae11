"""The files of a finished tune: ``trials.parquet`` (every trial's parameters and its whole
score), ``best.yaml`` (the best trial's gains as a scenario, loadable by ``quadpayload run``,
by another file's ``extends:``, or as the ``--set`` line in the report), the held-out
comparison of the best and the default gains on the field study's own draws (paired),
``figures/`` and ``report.md``. docs/tuning.md.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from quadpayload.sim.store import atomic_write, atomic_write_text
from quadpayload.study.field.intervals import wilson_interval
from quadpayload.study.field.leaderboard import paired_differences
from quadpayload.study.field.plan import StudyController
from quadpayload.study.field.study import COLUMNS, run_field_chunk
from quadpayload.study.tune.objective import RMS_SCALE_M
from quadpayload.study.tune.setup import TuneSetup
from quadpayload.sweep.execute import run_chunks

SCORE_COLUMNS = ("score", "successes", "runs", "success_rate", "capped_rms_mean",
                 "payload_rms_median_m", "not_completed")


def trials_table(study) -> pd.DataFrame:
    """One row per finished trial: number, the default flag, its score's parts, its
    parameters (``param.<key>``) and its duration."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        if not t.state.is_finished():
            continue
        row: dict[str, Any] = {"number": t.number, "state": t.state.name,
                               "default": bool(t.user_attrs.get("default", False))}
        row.update({k: t.user_attrs.get(k, math.nan) for k in SCORE_COLUMNS})
        row.update({f"param.{k}": v for k, v in t.params.items()})
        row["duration_s"] = (t.duration.total_seconds() if t.duration is not None
                             else math.nan)
        rows.append(row)
    return pd.DataFrame(rows)


def importances(study) -> dict[str, float]:
    """Each key's share of the training score's variance (fANOVA where scikit-learn is
    installed, else PED-ANOVA); ``{}`` with too few trials to tell."""
    import optuna

    try:
        evaluator = optuna.importance.FanovaImportanceEvaluator(seed=0)
        return dict(optuna.importance.get_param_importances(study, evaluator=evaluator))
    except ImportError:
        pass
    except (ValueError, RuntimeError):
        return {}
    try:
        evaluator = optuna.importance.PedAnovaImportanceEvaluator()
        return dict(optuna.importance.get_param_importances(study, evaluator=evaluator))
    except (ValueError, RuntimeError, ZeroDivisionError):
        return {}


def nested(overrides: dict[str, Any]) -> dict[str, Any]:
    """Dotted overrides as the nested mapping of a scenario file."""
    out: dict[str, Any] = {}
    for key, value in overrides.items():
        node = out
        *parents, last = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[last] = value
    return out


def best_yaml(setup: TuneSetup, best, command: str | None, held: dict | None = None) -> str:
    """The best trial as a scenario file: the contestant's base, its overrides and the tuned
    keys, with a comment recording the budget, the command and the held-out result."""
    c = setup.contestant
    params = {k: float(v) if isinstance(v, float) else v for k, v in best.params.items()}
    data = {"extends": c.base, "name": f"{c.label}-tuned",
            "description": f"{c.label} with the gains of quadpayload tune (best of "
                           f"{setup.trials} trials)",
            **nested({**c.overrides, **setup.overrides(params)})}
    head = [f"# tuned gains of {c.label}: best trial {best.number} of {setup.trials}, training "
            f"score {best.value:.4f} ({best.user_attrs.get('successes')} of "
            f"{best.user_attrs.get('runs')} training runs succeeded)",
            f"# budget: {setup.trials} trials x {setup.training.n_runs} runs of "
            f"{setup.training.t_final:g} s"]
    if command:
        head.append(f"# made by: {command}")
    if held is not None:
        d, t, p = held["default"], held["tuned"], held["paired"]
        head.append(f"# held-out (field study seed {setup.held_out.seed}, paired): success "
                    f"{t['successes']}/{t['runs']} tuned, {d['successes']}/{d['runs']} "
                    f"default ({p['wins']} draws won, {p['losses']} lost)")
    return "\n".join(head) + "\n" + yaml.safe_dump(data, sort_keys=False)


def held_out_runs(setup: TuneSetup, best, out: Path, *, scheduler=None, workers=None,
                  chunk_size=None) -> pd.DataFrame | None:
    """The default and the best gains on the held-out draws (the field study's own seed, so
    draws the tune never scored), paired: one run_chunks job in ``out/held-out/``."""
    if setup.held_out is None:
        return None
    c = setup.contestant
    tuned = {**c.overrides, **setup.overrides(dict(best.params))}
    plan = replace(setup.held_out, controllers=(
        StudyController("default", c.base, dict(c.overrides), f"{c.label}, default gains"),
        StudyController("tuned", c.base, tuned, f"{c.label}, tuned gains")))
    done = run_chunks(plan, run_field_chunk, COLUMNS, out / "held-out", scheduler=scheduler,
                      workers=workers, chunk_size=chunk_size, progress=False)
    return done.table


def held_out_summary(runs: pd.DataFrame) -> dict[str, Any]:
    """Success of each, its Wilson interval, the paired success difference (tuned − default,
    wins, losses, McNemar's p) and the paired median difference of the payload RMS."""
    out: dict[str, Any] = {}
    for label in ("default", "tuned"):
        own = runs[runs["controller"] == label]
        k, n = int(own["success"].sum()), len(own)
        out[label] = {"successes": k, "runs": n, "rate": k / n if n else math.nan,
                      "interval": wilson_interval(k, n)}
    success = paired_differences(runs, "default", "success", by=()).iloc[0]
    rms = paired_differences(runs, "default", "payload_rms_m", by=()).iloc[0]
    out["paired"] = {"pairs": int(success["pairs"]), "rate_diff": float(success["rate_diff"]),
                     "wins": int(success["wins"]), "losses": int(success["losses"]),
                     "mcnemar_p": float(success["mcnemar_p"]),
                     "rms_pairs": int(rms["pairs"]), "rms_median_diff_m": float(rms["median"]),
                     "rms_low_m": float(rms["low"]), "rms_high_m": float(rms["high"])}
    return out


def _pct(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{100 * x:.0f} %"


def report_text(setup: TuneSetup, best, table: pd.DataFrame, held: dict | None,
                importance: dict[str, float], command: str | None) -> str:
    c = setup.contestant
    tr = setup.training
    cells = len(tr.cells)
    default = table[table["default"]]
    lines = [f"# Tune: {c.label}", "",
             f"{c.description} (base `{c.base}`). Sampler {setup.sampler.upper()}, seed "
             f"{setup.seed}, {setup.trials} trials in batches of {setup.batch}; every trial "
             f"scored on the same {tr.n_runs} training runs ({cells} cells of the axes "
             f"{', '.join(dict.fromkeys(x.axis for x in tr.cells))} x {tr.repetitions} draws, "
             f"{tr.t_final:g} s each, drawn from a spawn key no field study uses).", ""]
    if command:
        lines += [f"Command: `{command}`", ""]
    lines += ["Objective (maximised): (successes + q) / runs, q = 1 − mean(r / (r + "
              f"{RMS_SCALE_M:g} m)) over the payload RMS errors r, a run that did not "
              "complete counting 1.", "",
              "## Best trial", "",
              f"Trial {best.number}: score {best.value:.4f}, "
              f"{best.user_attrs.get('successes')} of {best.user_attrs.get('runs')} training "
              f"runs succeeded."]
    if len(default):
        d = default.iloc[0]
        lines.append(f"The default gains (trial {int(d['number'])}): score {d['score']:.4f}, "
                     f"{int(d['successes'])} of {int(d['runs'])}.")
    lines += ["", "| key | default | tuned |", "|---|---:|---:|"]
    for t in setup.space:
        value = best.params.get(t.key)
        dv = setup.defaults.get(t.key)
        lines.append(f"| `controller.{t.key}` | {'—' if dv is None else f'{dv:.4g}'} | "
                     f"{value:.4g} |")
    sets = " ".join(f"--set controller.{k}={v:.6g}" for k, v in best.params.items())
    lines += ["", f"As overrides: `{sets}`; as a file: `best.yaml` (`extends:` it, or "
              f"`quadpayload run best.yaml`).", ""]
    if held is not None:
        p = held["paired"]
        lines += ["## Held-out draws", "",
                  f"The field study's own draws (seed {setup.held_out.seed}, "
                  f"{setup.held_out.repetitions} per cell, the same cells), never scored by "
                  f"the tune; default and tuned gains meet the same draws.", "",
                  "| gains | success | 95 % Wilson |", "|---|---:|---:|"]
        for label in ("default", "tuned"):
            h = held[label]
            lo, hi = h["interval"]
            lines.append(f"| {label} | {h['successes']} / {h['runs']} ({_pct(h['rate'])}) | "
                         f"{_pct(lo)} – {_pct(hi)} |")
        verdict = ("beat" if p["wins"] > p["losses"] else
                   "tie with" if p["wins"] == p["losses"] else "lose to")
        lines += ["", f"Paired over {p['pairs']} draws: success difference "
                      f"{100 * p['rate_diff']:+.0f} points ({p['wins']} draws won, "
                      f"{p['losses']} lost, McNemar p = {p['mcnemar_p']:.3g}); payload RMS "
                      f"median difference {p['rms_median_diff_m']:+.3f} m (95 % "
                      f"{p['rms_low_m']:+.3f} to {p['rms_high_m']:+.3f}, {p['rms_pairs']} "
                      f"pairs both completed). The tuned gains {verdict} the default on "
                      f"these draws.", ""]
    if importance:
        lines += ["## Parameter importances", ""]
        lines += [f"- `controller.{k}`: {v:.2f}" for k, v in importance.items()]
        lines.append("")
    lines += ["Files: `trials.parquet` (every trial's score and parameters), `best.yaml`, "
              "`figures/history.png`, `figures/importances.png`"
              + (", `held-out/` (the paired runs)" if held is not None else "") + ".", ""]
    return "\n".join(lines)


def write_tune_files(setup: TuneSetup, study, table: pd.DataFrame, out: Path, *,
                     scheduler=None, workers=None, chunk_size=None,
                     command: str | None = None) -> dict[str, Path]:
    from quadpayload.viz.tune_plots import write_tune_figures

    best = study.best_trial
    files: dict[str, Path] = {}
    files["trials"] = atomic_write(out / "trials.parquet",
                                   lambda p: table.to_parquet(p, index=False))
    runs = held_out_runs(setup, best, out, scheduler=scheduler, workers=workers,
                         chunk_size=chunk_size)
    held = held_out_summary(runs) if runs is not None else None
    files["best"] = out / "best.yaml"
    atomic_write_text(files["best"], best_yaml(setup, best, command, held))
    importance = importances(study)
    for i, path in enumerate(write_tune_figures(table, importance, setup.contestant.label,
                                                out / "figures")):
        files[f"figure{i}"] = path
    files["report"] = out / "report.md"
    atomic_write_text(files["report"], report_text(setup, best, table, held, importance,
                                                   command))
    return files
