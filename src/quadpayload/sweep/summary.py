"""The statistics of a sweep's table: per controller (and plant, where several) the runs, the
failures, and the median and 95th percentile of each headline metric; and their printed form."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from quadpayload.sweep.store import STATUS_COMPLETED

SUMMARY_METRICS = ("steady_e_m", "rms_e_m", "peak_u1", "steady_mean_u1", "tv_u1_per_s",
                   "peak_u2", "tv_u2_per_s", "peak_u4", "tv_u4_per_s", "min_quad_distance_m",
                   "min_quad_payload_distance_m")


def group_label(controller: str, plant: str, several_plants: bool) -> str:
    return f"{controller}/{plant}" if several_plants else controller


def summarize(table: pd.DataFrame) -> pd.DataFrame:
    """Per controller (and plant, where several): runs, failures, and the median and 95th
    percentile of each headline metric over the completed runs (long form)."""
    rows = []
    if table.empty:
        return pd.DataFrame(columns=["group", "controller", "plant", "metric", "runs", "failed",
                                     "failure_rate", "median", "p95"])
    several = table["plant"].nunique() > 1
    for (controller, plant), g in table.groupby(["controller", "plant"], sort=False):
        ok = g[g["status"] == STATUS_COMPLETED]
        nfail = int(len(g) - len(ok))
        for metric in SUMMARY_METRICS:
            vals = ok[metric].dropna().to_numpy(dtype=float)
            rows.append({"group": group_label(controller, plant, several),
                         "controller": controller, "plant": plant, "metric": metric,
                         "runs": len(g), "failed": nfail, "failure_rate": nfail / len(g),
                         "median": float(np.median(vals)) if vals.size else float("nan"),
                         "p95": float(np.percentile(vals, 95)) if vals.size else float("nan")})
    return pd.DataFrame(rows)


def summary_text(summary: pd.DataFrame) -> str:
    """The printed comparison: one row per metric, 'median / p95' per controller (and plant)."""
    if summary.empty:
        return "(no runs)"
    groups = list(dict.fromkeys(summary["group"]))
    first = summary.drop_duplicates("group").set_index("group")
    table = [["runs (failed)"] + [f"{int(first.loc[g, 'runs'])} ({int(first.loc[g, 'failed'])})"
                                  for g in groups]]
    for metric in dict.fromkeys(summary["metric"]):
        sub = summary[summary["metric"] == metric].set_index("group")
        cells = [metric]
        for g in groups:
            med, p95 = sub.loc[g, "median"], sub.loc[g, "p95"]
            cells.append("-" if math.isnan(med) else f"{med:.3g} / {p95:.3g}")
        table.append(cells)
    head = [["metric"] + groups, [""] + ["median / p95"] * len(groups)]
    rows = head + table
    widths = [max(len(r[i]) for r in rows) for i in range(len(groups) + 1)]
    return "\n".join(f"{r[0]:<{widths[0]}}" + "".join(f"  {c:>{w}}" for c, w in
                                                       zip(r[1:], widths[1:], strict=True))
                     for r in rows)
