"""The field study's report as a :class:`~quadpayload.study.document.Document`: the setup, the
findings stated as claims with their numbers (the best controller, where the paper's NSMC is
better and where it is not, where every controller fails), the overall leaderboard, one table
per condition axis, the worst run of each controller with the command that replays it, and the
figures. Every number comes from the study's runs table."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from quadpayload.sim.names import AXES, MEASURES
from quadpayload.sim.outcomes import SAFETY_DISTANCE_M, SUCCESS_PAYLOAD_RMS_M, windows
from quadpayload.study.document import BAD, GOOD, Document, Figure, Paragraph, Section, Table
from quadpayload.study.field.plan import FieldPlan
from quadpayload.study.field.summary import significant

TITLE = "Field study: which controller carries the payload, and how reliably"
PAGE_TITLE = "quadpayload field study"


def _rate(row) -> str:
    return (f"{row['successes']}/{row['runs']} = {row['success_rate']:.0%} "
            f"[{row['success_low']:.0%}, {row['success_high']:.0%}]")


def _median(row, measure: str) -> str:
    m = row[f"{measure}_median"]
    if not math.isfinite(m):
        return "–"
    return (f"{significant(m)} [{significant(row[f'{measure}_low'])}, "
            f"{significant(row[f'{measure}_high'])}]")


def _setup(plan: FieldPlan, runs: pd.DataFrame) -> Section:
    transient, steady = windows(plan.t_final)
    axes = list(dict.fromkeys(runs["axis"]))
    text = (f"{plan.n_runs} runs: {len(plan.controllers)} controllers × {len(plan.cells)} cells "
            f"({len(axes)} condition axes) × {plan.repetitions} repetitions, {plan.t_final:g} s "
            f"each, seed {plan.seed}. Every run starts from the field conditions of "
            f"`field-nsmc` (the cable plant, the 1 kg frame, rotors with limits and lag, mocap "
            f"sensing, moderate Dryden turbulence over a 2 m/s mean wind, control at 200 Hz) and "
            f"varies one axis. Repetition r of a cell gives every controller the same draws "
            f"(sensor noise, turbulence, the time of a rotor fault): the comparison is paired.")
    rule = (f"A run succeeds when it completes, the payload's RMS position error after the "
            f"transient (the first {transient:g} s) is at most {SUCCESS_PAYLOAD_RMS_M:g} m, and no "
            f"two quads come closer than {SAFETY_DISTANCE_M:g} m after it; the steady window is "
            f"the last {plan.t_final - steady:g} s. Rates carry 95 % Wilson intervals, medians "
            f"95 % bootstrap intervals (docs/field-study.md).")
    contestants = Table(("controller", "configuration"),
                        [(c.label, c.description) for c in plan.controllers])
    return Section("Setup", [Paragraph(text), Paragraph(rule), contestants])


def _overall_table(overall: pd.DataFrame) -> Table:
    header = ("rank", "tier", "controller", "success (95 % CI)", "payload RMS [m]",
              "formation RMS [m]", "min separation [m]", "rotor saturation", "chattering [N/s]")
    rows, tones = [], []
    for _, r in overall.iterrows():
        rows.append((str(r["rank"]), str(r["tier"]), r["controller"], _rate(r),
                     _median(r, "payload_rms_m"), _median(r, "formation_rms_m"),
                     _median(r, "min_separation_m"), _median(r, "saturation_share"),
                     _median(r, "chattering")))
        tone = GOOD if r["rank"] == 1 else (BAD if r["successes"] == 0 else "")
        tones.append(("", "", "", tone, "", "", "", "", ""))
    return Table(header, rows, tones)


def findings(plan: FieldPlan, runs: pd.DataFrame, board: pd.DataFrame,
             overall: pd.DataFrame, reference: str | None) -> list[str]:
    """The study's findings as sentences with their numbers."""
    out = []
    best = overall.iloc[0]
    out.append(f"Overall, **{best['controller']}** ranks first: success {_rate(best)}; "
               f"median payload RMS {significant(best['payload_rms_m_median'])} m.")
    cells = board.groupby(["axis", "condition"], sort=False)
    failing = [f"{a} {c}" for (a, c), g in cells if g["successes"].sum() == 0]
    if failing:
        out.append(f"Every controller fails in {len(failing)} of {cells.ngroups} cells: "
                   f"{', '.join(failing)}.")
    else:
        out.append(f"In every one of the {cells.ngroups} cells at least one controller "
                   f"succeeds at least once.")
    if reference is not None:
        ref = overall[overall["controller"] == reference].iloc[0]
        out.append(f"The paper's NSMC ({reference}): success {_rate(ref)}, rank "
                   f"{ref['rank']} of {len(overall)}.")
        mine = board[board["controller"] != reference]
        better, worse = [], []
        for label, own in mine.groupby("controller", sort=False):
            lower = int((own["payload_rms_m_diff_high"] < 0.0).sum())
            higher = int((own["payload_rms_m_diff_low"] > 0.0).sum())
            if higher:
                better.append(f"{label} in {higher} of {len(own)} cells")
            if lower:
                worse.append(f"{label} in {lower} of {len(own)} cells")
        paired = ("payload RMS error, paired by draw, the 95 % interval of the median "
                  "difference excluding 0")
        out.append(f"Where the paper's NSMC is better (a lower {paired}): against "
                   + ("; ".join(better) or "no controller") + ".")
        out.append("Where it is not (a higher one): against "
                   + ("; ".join(worse) or "no controller") + ".")
        ref_rows = board[board["controller"] == reference]
        top = ref_rows[ref_rows["rank"] == 1]
        out.append("Cells where the paper's NSMC ranks first: "
                   + (", ".join(f"{a} {c}" for a, c in zip(top["axis"], top["condition"],
                                                            strict=True)) or "none") + ".")
    for measure, what in (("chattering", "chattering"), ("saturation_share", "rotor saturation")):
        finite = overall[overall[f"{measure}_median"].notna()]
        if len(finite):
            low = finite.loc[finite[f"{measure}_median"].idxmin()]
            value = low[f"{measure}_median"]
            shown = (f"{value:.1%} of the samples" if MEASURES[measure].unit == "1"
                     else f"{significant(value)} {MEASURES[measure].unit}")
            out.append(f"The least {what}: {low['controller']} (median {shown} over its "
                       f"completed runs; success {low['success_rate']:.0%}).")
    return out


def _gains_section(gains: pd.DataFrame) -> Section:
    """Tuned against hand-set gains, per contestant, paired over every cell."""
    from quadpayload.study.tune.gains import provenance

    rows, tones = [], []
    for _, g in gains.iterrows():
        tuned = (f"{g['tuned_successes']}/{g['tuned_runs']} [{g['tuned_low']:.0%}, "
                 f"{g['tuned_high']:.0%}]")
        hand = (f"{g['default_successes']}/{g['default_runs']} [{g['default_low']:.0%}, "
                f"{g['default_high']:.0%}]")
        diff = (f"{g['success_diff']:+.0%} ({g['wins']} won, {g['losses']} lost, McNemar "
                f"p = {g['mcnemar_p']:.2g})")
        rms = ("–" if not math.isfinite(g["payload_rms_m_diff"]) else
               f"{significant(g['payload_rms_m_diff'])} "
               f"[{significant(g['payload_rms_m_diff_low'])}, "
               f"{significant(g['payload_rms_m_diff_high'])}]")
        budget = provenance(g["controller"]).get("budget", "–")
        rows.append((g["controller"], f"{g['tuned_rank']} / {g['default_rank']}", tuned, hand,
                     diff, rms, "yes" if g["not_worse"] else "no", budget))
        tones.append(("", "", "", "", GOOD if g["success_diff"] > 0 else
                      (BAD if g["success_diff"] < 0 else ""), "", "" if g["not_worse"] else BAD,
                      ""))
    return Section("Tuned and hand-set gains", [Paragraph(
        "Each contestant with a shipped tuned gain set (`quadpayload tune`, the same budget for "
        "every one; docs/tuning.md) ran twice on the same draws: with its hand-set gains and "
        "as `<label> (tuned)`. The tune scored its trials on training draws that share no "
        "seed with this study's. Paired over every cell: the difference of the success rates "
        "with the draws won and lost, and the median paired difference of the payload RMS "
        "error (tuned − hand-set, 95 % bootstrap interval). \"Not worse\": the tuned success "
        "rate is at least the hand-set one minus the half-width of its Wilson interval."),
        Table(("controller", "rank tuned / hand-set", "tuned success", "hand-set success",
               "tuned − hand-set success", "payload RMS tuned − hand-set [m]", "not worse",
               "tuning budget"), rows, tones)])


def gains_findings(gains: pd.DataFrame) -> list[str]:
    """What tuning changed, with its numbers."""
    better = gains[gains["success_diff"] > 0]
    worse = gains[~gains["not_worse"]]
    out = [f"Tuning raises the success rate of {len(better)} of {len(gains)} contestants "
           f"(paired over every cell): "
           + ("; ".join(f"{g['controller']} {g['default_rate']:.0%} → {g['tuned_rate']:.0%}"
                        for _, g in better.iterrows()) or "none") + "."]
    if len(worse):
        out.append("Tuned gains do worse than the hand-set ones beyond the interval for: "
                   + "; ".join(f"{g['controller']} {g['default_rate']:.0%} → "
                               f"{g['tuned_rate']:.0%}" for _, g in worse.iterrows()) + ".")
    return out


def _success_cell(row) -> str:
    """k/n, and how many of the n diverged or were invalid."""
    failed = int(row["runs"] - row["completed"])
    return f"{row['successes']}/{row['runs']}" + (f" ({failed} div.)" if failed else "")


def _axis_section(axis: str, board: pd.DataFrame) -> Section:
    own = board[board["axis"] == axis]
    conditions = list(dict.fromkeys(own["condition"]))
    header = ("controller", *(f"{c}: success" for c in conditions),
              *(f"{c}: payload RMS [m]" for c in conditions))
    rows = []
    for label, g in own.groupby("controller", sort=False):
        by = {r["condition"]: r for _, r in g.iterrows()}
        rows.append((label,
                     *(_success_cell(by[c]) for c in conditions),
                     *(significant(by[c]["payload_rms_m_median"]) for c in conditions)))
    return Section(f"Axis: {axis}", [Paragraph(
        "Successes of the runs (how many did not complete), and the median payload RMS error "
        "of the completed runs."), Table(header, rows)])


def _worst(plan: FieldPlan, worst: pd.DataFrame) -> Section:
    rows = []
    for _, r in worst.iterrows():
        what = (r["message"] if r["status"] != "completed"
                else f"payload RMS {significant(r['payload_rms_m'])} m")
        rows.append((r["controller"], f"{r['axis']} {r['condition']}, draw {r['draw']}", what,
                     f"`quadpayload study field {plan.cli_options()} "
                     f"--show-run {r['run_id']}`"))
    return Section("Worst run of each controller", [
        Paragraph("A diverged run first (the earliest), else the largest payload RMS error. "
                  "`--show-run K` prints the run's scenario, which `quadpayload run` replays."),
        Table(("controller", "cell", "outcome", "replay"), rows)])


def build_field_report(plan: FieldPlan, runs: pd.DataFrame, tables: dict[str, pd.DataFrame],
                       figures: Sequence[Path]) -> Document:
    """The report of a finished field study (``tables`` from :func:`field_files.tables`)."""
    from quadpayload.study.field.study import reference_of

    reference = reference_of(plan)
    board, overall = tables["leaderboard"], tables["overall"]
    claims = findings(plan, runs, board, overall, reference)
    gains = tables.get("gains")
    if gains is not None:
        claims += gains_findings(gains)
    sections = [
        _setup(plan, runs),
        Section("Findings", [Table(("finding",), [(c,) for c in claims])]),
        Section("Leaderboard", [Paragraph(
            "Every cell pooled; ranked by success rate, then by median payload RMS error; a "
            "tier groups the controllers whose success intervals do not separate. Medians over "
            "the completed runs with their 95 % intervals."), _overall_table(overall)]),
        *([_gains_section(gains)] if gains is not None else []),
        Section("By condition", [], [_axis_section(a, board)
                                     for a in dict.fromkeys(board["axis"])]),
        _worst(plan, tables["worst"]),
        Section("Figures", [Figure(str(p).replace("\\", "/"), _caption(p)) for p in figures
                            if str(p).endswith(".png")]),
        Section("Measures", [Table(("measure", "unit", "definition"),
                                   [(m, x.unit, x.description) for m, x in MEASURES.items()])]),
    ]
    return Document(TITLE, [Paragraph(
        "A Monte Carlo study the paper did not run: every controller of the package under the "
        "same field conditions, one condition axis varied at a time.")], sections)


def _caption(path: Path) -> str:
    """A figure's caption from its file name (viz.field_plots.write_field_figures)."""
    stem = Path(path).stem
    if stem == "field-success":
        return "Success rate per controller and cell (successful / all runs in each cell)"
    if stem.startswith("field-dist-"):
        measure = stem.removeprefix("field-dist-")
        m = MEASURES.get(measure)
        what, unit = (m.description, m.unit) if m is not None else (measure, "")
        return f"Distribution per controller and axis of the {what} [{unit}], completed runs"
    if stem.startswith("field-degradation-"):
        name = stem.removeprefix("field-degradation-")
        axis = AXES[name].words if name in AXES else name.replace("_", " ")
        return (f"Along the {axis} axis: success rate, and the median payload RMS error with "
                f"its interquartile range")
    return stem
