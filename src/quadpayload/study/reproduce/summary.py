"""The summary of the study's runs: one flat row per run (``summary.csv``, one line of the
printed table), built from each run's record and metrics."""

from __future__ import annotations

import csv
import io
import math
from typing import Any

from quadpayload.sim.metrics import INPUTS, headline
from quadpayload.study.document import BAD
from quadpayload.study.records import RunRecord, overrides_text

SUMMARY_COLUMNS = [
    "run", "group", "scenario", "overrides", "plant", "controller", "status", "status_message",
    "status_time_s", "t_end_s", "wall_time_s", "compile_time_s", "run_time_s", "verdict",
    "verdict_reason",
    "steady_ex_m", "steady_ey_m", "steady_ez_m", "rms_ex_m", "rms_ey_m", "rms_ez_m",
    "peak_u1", "peak_u2", "peak_u3", "peak_u4",
    "steady_mean_u1", "steady_mean_u2", "steady_mean_u3", "steady_mean_u4",
    "steady_mean_abs_u1", "steady_mean_abs_u2", "steady_mean_abs_u3", "steady_mean_abs_u4",
    "tv_u1_per_s", "tv_u2_per_s", "tv_u3_per_s", "tv_u4_per_s",
    "hf_u1_share", "hf_u2_share", "hf_u3_share", "hf_u4_share",
    "min_quad_distance_m", "min_quad_payload_distance_m", "max_tension_n",
    "actuators", "negative_thrust_share", "min_thrust_n", "rotor_out_of_range_share",
    "min_rotor_demand_n", "max_rotor_demand_n",
]
# the columns of text (every other one is a number or empty)
SUMMARY_TEXT_COLUMNS = frozenset({"run", "group", "scenario", "overrides", "plant", "controller",
                                  "status", "status_message", "verdict", "verdict_reason",
                                  "actuators"})
# the columns that describe a steady state: empty for a run that does not settle
STEADY_COLUMNS = ("steady_ex_m", "steady_ey_m", "steady_ez_m",
                  *(f"steady_mean_u{k}" for k in range(1, 5)),
                  *(f"steady_mean_abs_u{k}" for k in range(1, 5)))
FEASIBILITY_COLUMNS = ("actuators", "negative_thrust_share", "min_thrust_n",
                       "rotor_out_of_range_share", "min_rotor_demand_n", "max_rotor_demand_n")
SUMMARY_UNITS = {
    "status_time_s": "time of divergence [s]", "t_end_s": "last logged time [s]",
    "wall_time_s": "simulation wall time, compilation included [s]",
    "compile_time_s": "compiling the run's kernels or loading them from the cache [s]",
    "run_time_s": "the simulation without compilation [s]",
    "steady_e": "worst quad's |mean error| over the last 20 s [m]",
    "rms_e": "worst quad's RMS error over the run [m]",
    "peak_u": "worst quad's peak |u| [N; u4 N m]",
    "verdict": "settled, not settled (a limit cycle, growing errors or quads inside the "
               "safety distance: no steady values), diverged, or short (not judged)",
    "steady_mean_u": "the signed mean of u over the last 20 s, of the quad where it is "
                     "largest in magnitude [N; u4 N m]",
    "steady_mean_abs_u": "worst quad's mean |u| over the last 20 s [N; u4 N m]",
    "negative_thrust_share": "share of samples in which a quad's commanded u1 < 0",
    "min_thrust_n": "smallest commanded u1 [N]",
    "rotor_out_of_range_share": "share of samples in which a rotor force that eq. 2 needs for "
                                "the commanded inputs is outside [0, f_max]",
    "min_rotor_demand_n": "smallest rotor force demanded [N]",
    "max_rotor_demand_n": "largest rotor force demanded [N]",
    "tv_u": "chattering: total variation of u per second after 20 s [N/s; u4 N m/s]",
    "hf_u": "chattering: share of u's variance above 5 Hz after 20 s [-]",
    "min_quad_distance_m": "smallest distance between two quads over the run [m]",
    "min_quad_payload_distance_m": "smallest quad-payload distance (cable plant) [m]",
    "max_tension_n": "largest cable tension [N]",
}


def fmt(value: Any, digits: int = 3) -> str:
    """A number for a table: fixed digits, 'n/a' for missing."""
    if value is None:
        return "n/a"
    if isinstance(value, float):
        if not math.isfinite(value):
            return "n/a"
        if value != 0.0 and (abs(value) >= 1e5 or abs(value) < 10 ** -digits):
            return f"{value:.3g}"
        return f"{value:.{digits}f}"
    return str(value)


def summary_row(rec: RunRecord) -> dict[str, Any]:
    """One flat row: identity, status, headline metrics of ``metrics.headline`` and the
    high-frequency shares (worst quad), safety figures."""
    row: dict[str, Any] = {c: None for c in SUMMARY_COLUMNS}
    s = rec.scenario
    row.update(run=rec.run_id, group=rec.group, scenario=rec.source,
               overrides=overrides_text(rec.overrides),
               plant=s.plant.model if s else None, controller=s.controller.kind if s else None,
               status=rec.status, status_message=rec.message,
               status_time_s=None if rec.completed or not math.isfinite(rec.status_time_s)
               else rec.status_time_s,
               t_end_s=rec.t_end_s, wall_time_s=rec.wall_time_s,
               compile_time_s=rec.compile_time_s, run_time_s=rec.run_time_s)
    m = rec.metrics
    row["verdict"], row["verdict_reason"] = run_verdict(rec)
    if rec.has_metrics:
        h = headline(m)
        h.pop("status", None)
        row.update({k: v for k, v in h.items() if k in row})
        for name in INPUTS:
            row[f"hf_{name}_share"] = max(q["chattering_hf_share"][name] for q in m["quads"])
        row["max_tension_n"] = m.get("max_tension_n")
        row.update({k: v for k, v in (m.get("feasibility") or {}).items() if k in row})
    if row["verdict"] == NOT_SETTLED:
        row.update(dict.fromkeys(STEADY_COLUMNS))
    return row


SETTLED, NOT_SETTLED, SHORT = "settled", "not settled", "short"


def run_verdict(rec: RunRecord) -> tuple[str, str]:
    """(verdict, reason) of a run: ``diverged`` (or its status) with its message, ``settled``,
    ``not settled`` with the reasons of its metrics' ``settling`` block, or ``short`` (too
    short for the steady window: not judged)."""
    if not rec.completed:
        return rec.status, rec.message
    settled = (rec.metrics.get("settling") or {}).get("settled")
    if settled is None:
        return SHORT, "shorter than the steady window: not judged"
    if settled:
        return SETTLED, ""
    return NOT_SETTLED, "; ".join(rec.metrics["settling"]["reasons"])


def verdict_text(verdict: str, reason: str | None) -> str:
    """A table cell for a run's verdict (:func:`run_verdict`): the word, with its reason where
    it has one (a diverged run's message names what diverged)."""
    if not reason or verdict == SHORT:
        return verdict
    return reason if reason.startswith(verdict) else f"{verdict}: {reason}"


def verdict_tone_of_run(text: str) -> str:
    """The tone of a verdict cell: none for a settled (or short) run, bad otherwise."""
    return "" if text in (SETTLED, SHORT) else BAD




def summary_rows(records: list[RunRecord]) -> list[dict[str, Any]]:
    return [summary_row(r) for r in records]


def tv_max(row: dict[str, Any]) -> float | None:
    """The largest total variation per second of u1..u3 in a summary row (None if missing)."""
    vals = [row.get(f"tv_u{k}_per_s") for k in (1, 2, 3)]
    vals = [v for v in vals if v is not None]
    return max(vals) if vals else None


def read_csv_rows(text: str, text_columns) -> list[dict[str, Any]]:
    """The rows of a CSV table this study writes (``summary.csv``, ``comparison.csv``): the
    ``text_columns`` as text, every other cell as a float, empty cells as None."""
    return [{k: None if v in ("", None) else v if k in text_columns else float(v)
             for k, v in raw.items()} for raw in csv.DictReader(io.StringIO(text))]


def summary_csv_text(records: list[RunRecord]) -> str:
    """``summary.csv``: the columns of :data:`SUMMARY_COLUMNS`, numbers to 6 significant
    digits, missing values empty."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=SUMMARY_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in summary_rows(records):
        writer.writerow({k: ("" if v is None else (f"{v:.6g}" if isinstance(v, float) else v))
                         for k, v in row.items()})
    return buf.getvalue()


# (summary column, printed heading, digits; 0: as text)
PRINT_COLUMNS = [("run", "run", 0), ("verdict", "verdict", 0), ("t_end_s", "t_end", 1),
                 ("steady_ex_m", "|mean ex|", 3), ("steady_ey_m", "|mean ey|", 3),
                 ("steady_ez_m", "|mean ez|", 3), ("rms_ex_m", "rms ex", 3),
                 ("rms_ez_m", "rms ez", 3), ("peak_u1", "pk u1", 1),
                 ("steady_mean_u1", "mean u1", 2),
                 ("peak_u4", "pk u4", 1), ("tv_max", "TV u1-3", 1),
                 ("min_quad_distance_m", "dmin qq", 2),
                 ("min_quad_payload_distance_m", "dmin qp", 2),
                 ("compile_time_s", "compile s", 2), ("run_time_s", "run s", 2)]


def summary_table_text(records: list[RunRecord]) -> str:
    """The printed summary: a fixed-width table of the headline numbers, one run per line."""
    cells = []
    for row in summary_rows(records):
        row = dict(row, tv_max=tv_max(row))
        cells.append([str(row[k]) if d == 0 else fmt(row[k], d) for k, _, d in PRINT_COLUMNS])
    heads = [h for _, h, _ in PRINT_COLUMNS]
    widths = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h)
              for i, h in enumerate(heads)]
    line = "  ".join(h.ljust(w) if i < 2 else h.rjust(w)
                     for i, (h, w) in enumerate(zip(heads, widths, strict=True)))
    out = [line, "-" * len(line)]
    for c in cells:
        out.append("  ".join(v.ljust(w) if i < 2 else v.rjust(w)
                             for i, (v, w) in enumerate(zip(c, widths, strict=True))))
    return "\n".join(out)
