"""The files of a finished field study: ``runs.parquet``, ``leaderboard.csv`` (per controller
and cell, ranked within each cell), ``overall.csv`` (every cell pooled, ranked), ``worst.csv``
(each controller's worst run, replayable), ``figures/`` and the report (``report.md``,
``report.html``), and ``gains.csv`` (tuned against hand-set gains, paired) where contestants
ran with both; each written atomically."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from quadpayload.sim.store import atomic_write, atomic_write_text
from quadpayload.study.field.leaderboard import gains_comparison, leaderboard, overall, rank
from quadpayload.study.field.plan import FieldPlan
from quadpayload.sweep.store import STATUS_COMPLETED


def worst_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """Each controller's worst run: a run that did not complete (the earliest end first),
    else the largest payload RMS error; one row per controller, in the table's order."""
    rows = []
    for _, own in runs.groupby("controller", sort=False):
        failed = own[own["status"] != STATUS_COMPLETED]
        if len(failed):
            pick = failed.sort_values(["t_end_s", "run_id"]).iloc[0]
        else:
            pick = own.sort_values(["payload_rms_m", "run_id"], ascending=[False, True]).iloc[0]
        rows.append(pick)
    return pd.DataFrame(rows).reset_index(drop=True)


def tables(runs: pd.DataFrame, reference: str | None) -> dict[str, pd.DataFrame]:
    """The ranked leaderboard per cell, the ranked overall table, the worst runs and, where
    contestants ran with tuned and hand-set gains, the comparison of the two (``gains``)."""
    ranked = rank(overall(runs, reference))
    made = {"leaderboard": rank(leaderboard(runs, reference)), "overall": ranked,
            "worst": worst_runs(runs)}
    gains = gains_comparison(runs, ranked)
    if len(gains):
        made["gains"] = gains
    return made


def write_field_files(out: Path, runs: pd.DataFrame, plan: FieldPlan,
                      report: bool = True) -> dict[str, Path]:
    """Every file of the finished study ``plan`` with runs table ``runs`` into ``out``."""
    from quadpayload.study.field.study import reference_of
    from quadpayload.viz.field_plots import write_field_figures

    made = tables(runs, reference_of(plan))
    files = {"runs": atomic_write(out / "runs.parquet",
                                  lambda p: runs.to_parquet(p, index=False))}
    for name, table in made.items():
        files[name] = atomic_write_text(out / f"{name}.csv", table.to_csv(index=False))
    figures = write_field_figures(runs, out / "figures")
    if report:
        from quadpayload.study import render
        from quadpayload.study.field.report import PAGE_TITLE, build_field_report

        doc = build_field_report(plan, runs, made, [p.relative_to(out) for p in figures])
        files["report_md"] = atomic_write_text(out / "report.md", render.markdown(doc))
        files["report_html"] = atomic_write_text(out / "report.html",
                                                 render.html(doc, out, PAGE_TITLE))
    return files
