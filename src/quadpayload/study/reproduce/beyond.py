"""Beyond the paper: the controllers that make the errors go to zero (docs/controllers.md),
their runs in the study, their claims (targets, not the paper's values) and the comparison of
every controller on P1 and P2.

The runs are data (:data:`BEYOND_RUNS`); :mod:`quadpayload.study.reproduce.study` turns them
into its run list, the report calls :func:`beyond_sections`. The comparison table is also written as
``comparison.csv``, which the README's comparison block is generated from
(:mod:`quadpayload.study.reproduce.readme_table`).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from collections.abc import Mapping, Sequence
from typing import Any

from quadpayload.sim.metrics import feasibility_text
from quadpayload.study.document import Paragraph, Section, claims_table, toned_table
from quadpayload.study.records import RunRecord
from quadpayload.study.reproduce.claim_figures import claim_figures
from quadpayload.study.reproduce.summary import (
    FEASIBILITY_COLUMNS,
    NOT_SETTLED,
    fmt,
    read_csv_rows,
    run_verdict,
    verdict_text,
    verdict_tone_of_run,
)
from quadpayload.study.verdicts import (
    DIFFERS,
    PARTLY,
    REPRODUCED,
    Claim,
    ClaimResult,
    Each,
    Facts,
    Part,
    Read,
    Text,
    at_most,
    judge,
    measure,
    worst,
    worst_each,
)

TILT = {"controller.tracking": "tilt"}
# the comparison table's plant column: the paper's P1, the cable plant P2, P2 with a rigid body
PLANT_NAMES = {"paper": "P1", "cable": "P2", "rigid": "P2 rigid"}
# a run of the chattering study: reproduce adds its overrides (100 Hz ZOH, eta = eps = 50)
CHATTER = "chatter"

# (run id, shipped scenario, overrides, label, purpose), in the order they are reported
BEYOND_RUNS: tuple[tuple[str, str, dict[str, Any], str, str], ...] = (
    ("tilt-smc-known", "paper-smc-known", TILT, "SMC known, tilt",
     "P1, tilt feed-forward without a force estimate"),
    ("tilt-smc-unknown", "paper-smc-unknown", TILT, "SMC unknown, tilt",
     "P1, tilt feed-forward without a force estimate"),
    ("tilt-nsmc", "paper-nsmc", TILT, "NSMC, tilt",
     "P1, tilt feed-forward without a force estimate"),
    ("cable-smc-known-tilt", "cable-smc-known",
     {**TILT, "controller.tilt.force_estimate": "model"}, "SMC known, tilt (model force)",
     "P2, tilt feed-forward with the known cable force"),
    ("cable-nsmc-tilt", "cable-nsmc-tilt", {}, "NSMC residual, tilt (network force)",
     "P2, hybrid NSMC whose force estimate sets the tilt"),
    ("cable-nsmc-tilt-smooth", "cable-nsmc-tilt", {"reference.smooth_start": 5.0},
     "NSMC residual, tilt, 5 s smooth start", "P2, the hybrid NSMC from a smooth start"),
    ("cable-smc-unknown-integral", "cable-smc-unknown-integral", {},
     "SMC unknown, integral surfaces", "P2, integral sliding surfaces"),
    ("cable-geometric", "cable-geometric", {}, "geometric (Lee, Sreenath, Kumar)",
     "P2, cooperative geometric control of the payload, 5 s smooth start"),
    ("cable-pid", "cable-pid", {}, "cascaded PID", "P2, the practitioner's cascade, 5 s smooth "
                                                   "start"),
    ("paper-pid", "cable-pid", {"plant.model": "paper"}, "cascaded PID",
     "P1, the practitioner's cascade, 5 s smooth start"),
    ("rigid-geometric", "rigid-geometric", {}, "rigid geometric (Lee 2018), 1 kg box",
     "the rigid plant: four quads carry a 1 kg box by its corners, its pose controlled"),
    ("chatter-smc-unknown-sign", "paper-smc-unknown",
     {CHATTER: True, "controller.switching": "sign"},
     "SMC unknown, sign", "100 Hz ZOH, eta = eps = 50, sign switching"),
    ("chatter-smc-unknown-st", "paper-smc-unknown-st", {CHATTER: True},
     "SMC unknown, super-twisting", "100 Hz ZOH, eta = eps = 50, super-twisting"),
)
BEYOND_FIGURES = ("position_error", "inputs")

NSMC_TILT_KEYS = {"controller.tracking": "tilt", "controller.tilt.force_estimate": "network",
                  "controller.network.mode": "residual"}
# the controllers beyond the paper under field conditions (reproduce --field)
FIELD_RUNS: tuple[tuple[str, str, dict[str, Any], str, str], ...] = (
    ("field-nsmc-tilt", "field-nsmc", NSMC_TILT_KEYS, "NSMC residual, tilt",
     "the hybrid NSMC with tilt under field conditions"),
    ("field-nsmc-tilt-integral", "field-nsmc",
     {**NSMC_TILT_KEYS, "controller.surface": "integral", "controller.lambda": 1.0},
     "NSMC residual, tilt, integral (lambda = 1)",
     "the hybrid NSMC with tilt and integral surfaces under field conditions"),
    ("field-geometric", "field-nsmc",
     {"controller.kind": "geometric", "reference.smooth_start": 5.0},
     "geometric", "cooperative geometric control under field conditions, 5 s smooth start"),
    ("field-geometric-integral", "field-nsmc",
     {"controller.kind": "geometric", "reference.smooth_start": 5.0,
      "controller.payload_integral": True},
     "geometric, payload integral", "the geometric controller with an integral in its payload "
                                    "loop under field conditions"),
    ("field-pid", "field-nsmc", {"controller.kind": "pid", "reference.smooth_start": 5.0},
     "cascaded PID", "the cascaded PID under field conditions, 5 s smooth start"),
)

# the runs of the comparison figure of the controllers that carry the payload on P2
# (``compare-carrying_payload``); with reproduce --field, the field runs get one of their own
CARRYING_RUNS = ("cable-nsmc-tilt", "cable-smc-known-tilt", "cable-smc-unknown-integral",
                 "cable-geometric", "cable-pid")
CARRYING_FIGURE = "figures/compare-carrying_payload.png"

TILT_P1 = ("tilt-smc-known", "tilt-smc-unknown", "tilt-nsmc")
ST, SAT, SIGN = "chatter-smc-unknown-st", "chatter-smc-unknown", "chatter-smc-unknown-sign"


def _all_at_most(name: str, key: str):
    """Every run's value (a by-run mapping) <= tol[key]."""
    return lambda f: bool(f[name]) and max(f[name].values()) <= f.tol[key]


def _twisting_smooth(f: Facts) -> bool:
    """Super-twisting's total variation at least tol[ratio] times below sat's and sign's."""
    return f["tv_st"] * f.tol["ratio"] <= min(f["tv_sat"], f["tv_sign"])


def _twisting_accurate(f: Facts) -> bool:
    """Its steady errors no worse than the better of sat and sign (1 % or 1 mm slack)."""
    return f["e_st"] <= min(f["e_sat"], f["e_sign"]) * 1.01 + 1e-3


TILT_REMOVES_OFFSET = Claim(
    id="tilt-p1",
    text="tracking: tilt removes the structural offset on P1 for all three controllers",
    paper="steady |e_x|, |e_y| <= 0.01 m (the paper's surfaces: 0.91 m, 0.27 m)",
    tolerance={"xy": 0.01},
    needs=TILT_P1,
    reads=(worst_each("exy", TILT_P1, "steady_error_m", "x", "y"),),
    ours=(Each("exy", "{run} {value:.4f} m", prefix="worst steady |e_x|, |e_y|: "),),
    parts=(Part(_all_at_most("exy", "xy"),
                "the desired roll and pitch balance the drag at the desired velocity under the "
                "commanded thrust (force_estimate: none); on P1 the neighbours' inputs act "
                "horizontally only while they are non-zero, so no force estimate is needed",
                "an offset above {tol_xy:g} m remains"),),
)

def _top(name: str, run: str, key: str) -> Read:
    """A top-level number of a run's metrics (e.g. its closest approach)."""
    return Read(name, (run,), key, reduce="top")


def _payload(name: str, run: str) -> Read:
    """The norm of the payload's steady position error of a run (P2)."""
    return Read(name, (run,), "steady_error_m", reduce="payload")


def _payload_attitude(records: Mapping[str, RunRecord]) -> dict[str, float]:
    """The rigid payload's tilt and attitude error after the transient (RMS, deg)."""
    block = records["rigid-geometric"].metrics.get("payload_attitude") or {}
    return {k: block[key] for k, key in (("tilt", "tilt_rms_after_transient_deg"),
                                         ("tilt_max", "tilt_max_after_transient_deg"))
            if key in block}


def _at_least(name: str, key: str):
    return lambda f: f[name] is not None and f[name] >= f.tol[key]


NSMC_TILT = Claim(
    id="nsmc-tilt-p2",
    text="hybrid NSMC with tilt from its force estimate carries the payload on P2",
    paper="steady |e_x|, |e_y| <= 0.08 m, |e_z| <= 0.01 m; quads >= 2.9 m apart over the whole "
          "run (design side 3.46 m)",
    tolerance={"xy": 0.08, "z": 0.01, "distance": 2.9},
    needs=("cable-nsmc-tilt", "cable-nsmc"),
    reads=(worst("exy", "cable-nsmc-tilt", "steady_error_m", "x", "y"),
           worst("ez", "cable-nsmc-tilt", "steady_error_m", "z"),
           worst("exy_paper", "cable-nsmc", "steady_error_m", "x", "y"),
           _top("after", "cable-nsmc-tilt", "min_quad_distance_after_transient_m"),
           _top("whole", "cable-nsmc-tilt", "min_quad_distance_m"),
           _top("whole_smooth", "cable-nsmc-tilt-smooth", "min_quad_distance_m")),
    ours=("worst steady |e_x|, |e_y| {exy:.3f} m, |e_z| {ez:.4f} m (the paper's surfaces: "
          "{exy_paper:.2f} m); closest approach over the whole run {whole:.2f} m, after 20 s "
          "{after:.2f} m",
          Text(" ({whole_smooth:.2f} m over the whole run with a 5 s smooth start)",
               needs=("whole_smooth",))),
    parts=(Part(at_most("exy", "xy"), "x, y within {tol_xy:g} m",
                "x, y: {exy:.3f} m above {tol_xy:g} m"),
           Part(at_most("ez", "z"), "z within {tol_z:g} m", "z: {ez:.4f} m above {tol_z:g} m"),
           Part(_at_least("whole", "distance"),
                "the quads keep {tol_distance:g} m apart over the whole run",
                "the quads come within {whole:.2f} m of each other in the transient, though "
                "they keep {after:.2f} m apart after it: nothing in the sliding-mode laws keeps "
                "them apart during the reaching phase from the paper's scattered start, and a "
                "smooth start's straight paths from that start cross"),),
    noted=("cable-nsmc-tilt",),
)

GEOMETRIC = Claim(
    id="geometric-p2",
    text="cooperative geometric control carries the payload on P2 and holds the formation",
    paper="payload steady |e| <= 0.05 m; quads within 0.1 m of their design positions; quads "
          ">= 2.9 m apart over the whole run",
    tolerance={"payload": 0.05, "quads": 0.1, "distance": 2.9},
    needs=("cable-geometric",),
    reads=(_payload("payload", "cable-geometric"),
           worst("quads", "cable-geometric", "steady_error_m", "x", "y", "z"),
           _top("whole", "cable-geometric", "min_quad_distance_m")),
    ours=("payload steady |e| {payload:.2g} m; quads' worst steady error {quads:.3f} m; closest "
          "approach {whole:.2f} m (5 s smooth start)",),
    parts=(Part(lambda f: f["payload"] <= f.tol["payload"], "payload within {tol_payload:g} m",
                "payload: {payload:.3f} m above {tol_payload:g} m"),
           Part(at_most("quads", "quads"), "quads within {tol_quads:g} m of the formation",
                "quads: {quads:.3f} m from the formation"),
           Part(_at_least("whole", "distance"), "quads at least {tol_distance:g} m apart",
                "quads came within {whole:.2f} m")),
    noted=("cable-geometric",),
)

INTEGRAL = Claim(
    id="integral-p2",
    text="integral sliding surfaces remove the offset of the SMC with unknown dynamics on P2",
    paper="steady |e_x|, |e_y| <= 0.03 m",
    tolerance={"xy": 0.03},
    needs=("cable-smc-unknown-integral",),
    reads=(worst("exy", "cable-smc-unknown-integral", "steady_error_m", "x", "y"),
           worst("ez", "cable-smc-unknown-integral", "steady_error_m", "z")),
    ours=("worst steady |e_x|, |e_y| {exy:.4f} m (|e_z| {ez:.3f} m: integral.z is off)",),
    parts=(Part(at_most("exy", "xy"), "x, y within {tol_xy:g} m",
                "x, y: {exy:.3f} m above {tol_xy:g} m"),),
    noted=("cable-smc-unknown-integral",),
)

TWISTING = Claim(
    id="super-twisting",
    text="super-twisting is continuous where sign and sat chatter (100 Hz ZOH, eta = eps = 50)",
    paper="TV of u1..u3 >= 10x below sat's and sign's; u1..u3 hold still after the transient "
          "(standard deviation <= 1 N over the last 20 s); steady errors no worse",
    tolerance={"ratio": 10.0, "std": 1.0},
    needs=(ST, SAT, SIGN),
    reads=(worst("tv_st", ST, "chattering_tv_per_s", "u1", "u2", "u3"),
           worst("tv_sat", SAT, "chattering_tv_per_s", "u1", "u2", "u3"),
           worst("tv_sign", SIGN, "chattering_tv_per_s", "u1", "u2", "u3"),
           worst("std_st", ST, "steady_std_u", "u1", "u2", "u3"),
           worst("std_sat", SAT, "steady_std_u", "u1", "u2", "u3"),
           worst("e_st", ST, "steady_error_m", "x", "y", "z"),
           worst("e_sat", SAT, "steady_error_m", "x", "y", "z"),
           worst("e_sign", SIGN, "steady_error_m", "x", "y", "z")),
    ours=("TV of u1..u3: super-twisting {tv_st:.3g} N/s, sat {tv_sat:.3g}, sign {tv_sign:.3g}; "
          "standard deviation of u1..u3 over the last 20 s {std_st:.3g} N (sat {std_sat:.3g} "
          "N); worst steady |e| {e_st:.3f} / {e_sat:.3f} / {e_sign:.3f} m",),
    parts=(Part(_twisting_smooth, "at least {tol_ratio:g}x smoother",
                "less than {tol_ratio:g}x smoother"),
           Part(lambda f: f["std_st"] <= f.tol["std"], "its inputs hold still",
                "its inputs still swing, {std_st:.3g} N about their mean, a limit cycle of "
                "the sampled loop: smoother than sat, not continuous"),
           Part(_twisting_accurate, "steady errors no worse",
                "steady errors worse than sat's or sign's")),
)

RIGID = Claim(
    id="rigid-geometric",
    text="geometric control of the payload's pose carries a rigid 1 kg box under four quads "
         "and keeps it level",
    paper="payload steady |e| <= 0.05 m; the box's tilt <= 2 deg RMS after the transient; "
          "quads at least the field study's safety distance (1 m) apart",
    tolerance={"payload": 0.05, "tilt": 2.0, "distance": 1.0},
    needs=("rigid-geometric",),
    reads=(_payload("payload", "rigid-geometric"),
           _top("whole", "rigid-geometric", "min_quad_distance_m")),
    derive=(_payload_attitude,),
    ours=("payload steady |e| {payload:.2g} m; tilt of the box {tilt:.2g} deg RMS after the "
          "transient (at most {tilt_max:.2g} deg); closest approach {whole:.2f} m",),
    parts=(Part(lambda f: f["payload"] <= f.tol["payload"], "payload within {tol_payload:g} m",
                "payload: {payload:.3f} m above {tol_payload:g} m"),
           Part(lambda f: f.values.get("tilt", math.inf) <= f.tol["tilt"],
                "the box level within {tol_tilt:g} deg",
                "the box stays {tilt:.2g} deg off level: the attitude moment asks the stiff "
                "cables for tension differences of about 0.01 N, which they turn into "
                "micrometres of length (docs/baselines.md)"),
           Part(_at_least("whole", "distance"), "quads at least {tol_distance:g} m apart",
                "quads came within {whole:.2f} m")),
    noted=("rigid-geometric",),
)

BEYOND_CLAIMS: tuple[Claim, ...] = (TILT_REMOVES_OFFSET, NSMC_TILT, INTEGRAL, TWISTING,
                                    GEOMETRIC, RIGID)
CLAIM_HEADINGS = {"claim": "claim (beyond the paper)", "paper": "target", "ours": "ours",
                  "verdict": "verdict", "reason": "reason"}


# a claim of this section states a target: its verdict says whether the target is met
TARGET_VERDICTS = {REPRODUCED: "met", PARTLY: "partly met", DIFFERS: "not met"}


def evaluate_beyond(records: Mapping[str, RunRecord]) -> list[ClaimResult]:
    """The claims of this section from the runs (missing runs: "not evaluated")."""
    out = []
    for c in BEYOND_CLAIMS:
        r = judge(c, measure(c, records))
        out.append(dataclasses.replace(r, verdict=TARGET_VERDICTS.get(r.verdict, r.verdict)))
    return out


# --- the comparison of every controller ---------------------------------------------------------

COMPARISON_COLUMNS = (
    "run", "plant", "controller", "status", "verdict", "steady_ex_m", "steady_ey_m",
    "steady_ez_m", "rms_ex_m", "rms_ey_m", "rms_ez_m", "payload_steady_m", "payload_rms_m",
    "min_quad_distance_m", "min_quad_distance_after_transient_m", "peak_u1_n",
    "steady_mean_u1_n", "tv_u123_per_s", *FEASIBILITY_COLUMNS)
COMPARISON_HEADINGS = (
    "run", "plant", "controller", "verdict", "|mean e_x| [m]", "|mean e_y| [m]",
    "|mean e_z| [m]", "RMS e_x [m]", "RMS e_y [m]", "RMS e_z [m]", "payload |mean e| [m]",
    "payload RMS |e| [m]", "min quad-quad [m]", "min quad-quad after 20 s [m]", "peak u1 [N]",
    "mean u1 [N]", "TV u1..u3 [N/s]", "rotor demand")
# the columns of a steady state, empty for a run that does not settle
COMPARISON_STEADY = ("steady_ex_m", "steady_ey_m", "steady_ez_m", "payload_steady_m",
                     "steady_mean_u1_n")
TEXT_COLUMNS = ("run", "plant", "controller", "status", "verdict", "actuators")
COMPARED_GROUPS = ("paper", "cable", "beyond")


def comparison_rows(records: Sequence[RunRecord]) -> list[dict[str, Any]]:
    """One row per continuous-time run of the paper, cable and beyond groups (the sampled
    chattering runs are compared in the super-twisting claim instead)."""
    rows = []
    for r in records:
        if r.group not in COMPARED_GROUPS or not r.has_metrics:
            continue
        s = r.scenario
        if s is not None and s.sim.control == "sampled":
            continue
        m = r.metrics
        verdict, reason = run_verdict(r)
        feasibility = m.get("feasibility") or {}
        rows.append({
            "run": r.run_id, "plant": PLANT_NAMES.get(s.plant.model if s is not None else "",
                                                      "P2"),
            "controller": r.label, "status": r.status,
            "verdict": verdict_text(verdict, reason),
            "steady_ex_m": r.worst("steady_error_m", "x"),
            "steady_ey_m": r.worst("steady_error_m", "y"),
            "steady_ez_m": r.worst("steady_error_m", "z"),
            "rms_ex_m": r.worst("rms_error_m", "x"), "rms_ey_m": r.worst("rms_error_m", "y"),
            "rms_ez_m": r.worst("rms_error_m", "z"),
            "payload_steady_m": r.payload_error("steady_error_m"),
            "payload_rms_m": r.payload_error("rms_error_m"),
            "min_quad_distance_m": m.get("min_quad_distance_m"),
            "min_quad_distance_after_transient_m": m.get("min_quad_distance_after_transient_m"),
            "peak_u1_n": r.worst("peak_abs_u", "u1"),
            "steady_mean_u1_n": max((q["steady_mean_u"]["u1"] for q in m["quads"]), key=abs),
            "tv_u123_per_s": r.worst("chattering_tv_per_s", "u1", "u2", "u3"),
            **{c: feasibility.get(c) for c in FEASIBILITY_COLUMNS}})
        if verdict == NOT_SETTLED:
            rows[-1].update(dict.fromkeys(COMPARISON_STEADY))
    return rows


def comparison_csv_text(rows: Sequence[Mapping[str, Any]]) -> str:
    """``comparison.csv``: :data:`COMPARISON_COLUMNS`, numbers to 6 significant digits."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COMPARISON_COLUMNS)
    for row in rows:
        w.writerow(["" if row[c] is None else f"{row[c]:.6g}" if isinstance(row[c], float)
                    else row[c] for c in COMPARISON_COLUMNS])
    return buf.getvalue()


def read_comparison_csv(text: str) -> list[dict[str, Any]]:
    """The rows of a ``comparison.csv`` (numbers as floats, empty cells as None)."""
    return read_csv_rows(text, TEXT_COLUMNS)


def comparison_table(rows: Sequence[Mapping[str, Any]]):
    """The comparison as a document table (worst quad per column)."""
    body = [[row["run"], row["plant"], row["controller"], row["verdict"],
             *(fmt(row[c], 3) for c in COMPARISON_COLUMNS[5:15]),
             fmt(row["peak_u1_n"], 1), fmt(row["steady_mean_u1_n"], 2),
             fmt(row["tv_u123_per_s"], 3), feasibility_text(row)] for row in rows]
    return toned_table(COMPARISON_HEADINGS, body, {"verdict": verdict_tone_of_run})



def beyond_sections(records: Sequence[RunRecord]) -> list[Section]:
    """The report's "Beyond the paper" section (empty when none of its runs ran)."""
    if not any(r.group == "beyond" for r in records):
        return []
    by_id = {r.run_id: r for r in records}
    return [Section("Beyond the paper: controllers that carry the payload", [
        Paragraph("The paper's surfaces hold the desired roll and pitch at zero, so every quad "
                  "keeps the steady tilt it needs against drag and the interconnection or cable "
                  "force as a position error (errata, the structural offset). The opt-in "
                  "extensions of docs/controllers.md remove it: a tilt feed-forward through a "
                  "command filter (tracking: tilt), a hybrid NSMC whose residual network "
                  "estimates the external force (network.mode: residual), integral sliding "
                  "surfaces (surface: integral) and super-twisting switching. The targets are "
                  "the project's, not the paper's."),
        claims_table(evaluate_beyond(by_id), headings=CLAIM_HEADINGS,
                     figures=claim_figures(BEYOND_CLAIMS, by_id)),
        Paragraph("Every controller on P1 and P2 (worst quad per column; mean = the signed "
                  "mean over the last 20 s, none for a run that does not settle; the payload "
                  "columns are the norm of the payload's position error, P2 only; TV = total "
                  "variation per second after 20 s; rotor demand = the share of samples in "
                  "which the commanded thrust is negative or a rotor force that eq. 2 needs "
                  "is outside [0, f_max], applied as asked by the ideal actuators). "
                  "`comparison.csv` holds the same table."),
        comparison_table(comparison_rows(records)), *_carrying_figure(by_id)])]


def _carrying_figure(by_id: Mapping[str, RunRecord]) -> list:
    """The figure of the controllers that carry the payload on P2 and the paragraph that
    introduces it, where reproduce drew it (two or more of :data:`CARRYING_RUNS` ran)."""
    from quadpayload.sim.metrics import safety_distance
    from quadpayload.study.document import Figure
    from quadpayload.viz.captions import carrying_caption

    ran = [by_id[r] for r in CARRYING_RUNS if r in by_id
           and by_id[r].status in ("completed", "diverged")]
    if len(ran) < 2:
        return []
    s = ran[0].scenario
    safety = safety_distance(s.quadrotor.arm_length) if s is not None else None
    return [Paragraph("The controllers that carry the payload on P2, one line each: the "
                      "payload's position error, the team's closest quad-to-quad distance "
                      "with the safety distance (4 arm lengths) and the largest and smallest "
                      "cable tension, over the transient and the whole run."),
            Figure(CARRYING_FIGURE, carrying_caption({r.label or r.run_id: r.metrics
                                                      for r in ran}, safety))]
