"""The files of a finished stress test, each written atomically and only once every search is
done: ``stress.csv`` (one row per controller and condition: the level found, its bracket, the
success at the level with its Wilson interval, the levels tried with their successes),
``stress.md`` (the table controllers x conditions) and the figure ``stress.png`` /
``stress.svg`` (``viz.stress_plots``)."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from quadpayload.sim.store import atomic_write, atomic_write_text
from quadpayload.study.field.intervals import wilson_interval
from quadpayload.study.field.summary import significant
from quadpayload.study.stress.bisection import PASS_RATE, Search
from quadpayload.study.stress.plan import StressPlan

CSV_COLUMNS = ["controller", "condition", "unit", "lo", "hi", "verdict", "level",
               "bracket_low", "bracket_high", "successes", "draws", "success_rate",
               "wilson_low", "wilson_high", "tried"]


def stress_table(plan: StressPlan, searches: dict[tuple[str, str], Search]) -> pd.DataFrame:
    """One row per controller and condition, in the plan's order. The bracket is [last level
    passed, first level failed] (NaN where the search has no such level); ``tried`` lists
    ``level:successes/draws`` in the order run."""
    rows = []
    for c in plan.controllers:
        for cond in plan.conditions:
            s = searches[c.label, cond.name]
            k, n = s.at_level
            low, high = wilson_interval(k, n)
            rows.append({
                "controller": c.label, "condition": cond.name, "unit": cond.unit,
                "lo": cond.lo, "hi": cond.hi, "verdict": s.verdict, "level": s.level,
                "bracket_low": math.nan if s.passed is None else s.passed,
                "bracket_high": math.nan if s.failed is None else s.failed,
                "successes": k, "draws": n, "success_rate": k / n,
                "wilson_low": low, "wilson_high": high,
                "tried": "; ".join(f"{lv:g}:{a}/{b}" for lv, a, b in s.tried)})
    return pd.DataFrame(rows, columns=CSV_COLUMNS)


def level_text(row) -> str:
    """A cell of the report's table: the level found with its bracket, or "< lo" / ">= hi"."""
    unit = "" if row["unit"] in ("1", "x") else f" {row['unit']}"
    if row["verdict"] == "below":
        return f"< {row['lo']:g}{unit}"
    if row["verdict"] == "above":
        return f"≥ {row['hi']:g}{unit}"
    level, low, high = (significant(row[k]) for k in ("level", "bracket_low", "bracket_high"))
    return f"{level}{unit} [{low}, {high})"


def stress_markdown(table: pd.DataFrame, plan: StressPlan, conditions_text: list[str]) -> str:
    """The report: how the test ran, what each condition means, the table of levels."""
    names = list(dict.fromkeys(table["condition"]))
    lines = ["# Stress test: pushed until it fails", "",
             f"The largest level of each condition at which a controller succeeds in at least "
             f"{PASS_RATE:.0%} of {plan.repetitions} paired draws, found by bisection "
             f"({plan.steps} steps after the range's ends), {plan.t_final:g} s runs from the "
             f"field conditions, seed {plan.seed}; success as in the field study. A cell gives "
             f"the level and its bracket [last level passed, first level failed); `<` fails "
             f"at the range's low end, `≥` passes at its high end. Options: "
             f"`{plan.cli_options()}`.", "", *conditions_text, "",
             "| controller | " + " | ".join(names) + " |",
             "|---|" + "---:|" * len(names)]
    for label, own in table.groupby("controller", sort=False):
        cells = {row["condition"]: level_text(row) for _, row in own.iterrows()}
        lines.append(f"| `{label}` | " + " | ".join(cells[n] for n in names) + " |")
    lines += ["", "Success at the level found, with its 95 % Wilson interval:", "",
              "| controller | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
    for label, own in table.groupby("controller", sort=False):
        cells = {row["condition"]: f"{row['successes']}/{row['draws']} "
                                   f"[{row['wilson_low']:.2f}, {row['wilson_high']:.2f}]"
                 for _, row in own.iterrows()}
        lines.append(f"| `{label}` | " + " | ".join(cells[n] for n in names) + " |")
    return "\n".join(lines) + "\n"


def write_stress_files(out: Path, plan: StressPlan,
                       searches: dict[tuple[str, str], Search]) -> dict[str, Path]:
    from quadpayload.viz.stress_plots import stress_figure
    from quadpayload.viz.style import save_figure

    table = stress_table(plan, searches)
    conditions_text = [f"- `{c.name}` [{c.lo:g}, {c.hi:g}] {c.unit}: {c.meaning}"
                       for c in plan.conditions]
    files = {"csv": atomic_write(out / "stress.csv", lambda p: table.to_csv(p, index=False)),
             "report": atomic_write_text(out / "stress.md",
                                         stress_markdown(table, plan, conditions_text))}
    fig = stress_figure(table)
    for path in save_figure(fig, out / "stress", ("png", "svg")):
        files[path.suffix[1:]] = path
    fig.clear()
    return files
