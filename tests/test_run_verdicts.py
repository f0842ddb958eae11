"""The two verdicts every run gets (sim/metrics.py): what its commanded inputs ask of the
rotors (``feasibility``) and whether a completed run settles (``settling``), on hand-made
arrays whose answers are known, and in closed loop: the geometric controller on P2 asks for
rotor forces far outside [0, f_max] while the cables go taut, the PID on P1 limit-cycles."""

from __future__ import annotations

import numpy as np
import pytest

from quadpayload import load_scenario, simulate
from quadpayload.sim.metrics import compute_metrics, feasibility_text, safety_distance
from quadpayload.study.records import RunRecord
from quadpayload.study.reproduce.summary import (
    NOT_SETTLED,
    SETTLED,
    STEADY_COLUMNS,
    run_verdict,
    summary_row,
)

TIME = np.linspace(0.0, 60.0, 6001)   # 100 Hz: a steady window of 20 s and one before it
N = 3


def _run(error=None, position=None, commanded=None, demand=None, f_max=5.0, t=TIME):
    n_t = t.size
    if position is None:    # an equilateral triangle of side 3 m
        ang = np.arange(N) * 2 * np.pi / N
        position = np.broadcast_to(np.stack([np.cos(ang), np.sin(ang), 0 * ang], 1)
                                   * 3 / np.sqrt(3), (n_t, N, 3)).copy()
    error = np.zeros((n_t, N, 3)) if error is None else error
    u = np.zeros((n_t, N, 4))
    u[:, :, 0] = 10.0
    commanded = u if commanded is None else commanded
    demand = np.full((n_t, N, 4), 2.5) if demand is None else demand
    return compute_metrics(t, position, error, u, commanded=commanded, rotor_demand=demand,
                           f_max=f_max, actuators="ideal", safety=0.84)


def test_feasibility_counts_the_samples_and_finds_the_worst_demand():
    commanded = np.zeros((TIME.size, N, 4))
    commanded[:, :, 0] = 10.0
    commanded[:1500, 1, 0] = -6.4            # quad 2 asks for a pull in the first quarter
    demand = np.full((TIME.size, N, 4), 2.5)
    demand[3000:3600, 0, 2] = 7.0            # quad 1, rotor 3 above f_max for 6 s
    demand[3300:3900, 2, 1] = -1.5           # quad 3, rotor 2 below zero, overlapping it
    m = _run(commanded=commanded, demand=demand)
    f = m["feasibility"]
    assert f["negative_thrust_share"] == pytest.approx(1500 / TIME.size)
    assert f["min_thrust_n"] == -6.4
    assert f["rotor_out_of_range_share"] == pytest.approx(900 / TIME.size)  # the union
    assert (f["min_rotor_demand_n"], f["max_rotor_demand_n"]) == (-1.5, 7.0)
    assert f["feasible"] is False and f["actuators"] == "ideal"
    q1, q2, q3 = m["quads"]
    assert q1["rotor_out_of_range_share"] == pytest.approx(600 / TIME.size)
    assert q2["negative_thrust_share"] == pytest.approx(1500 / TIME.size)
    assert q3["min_rotor_demand_n"] == -1.5 and q1["negative_thrust_share"] == 0.0
    text = feasibility_text(dict(f))
    assert "u1 < 0 in 25 %" in text and "-6.4 N" in text and "ideal actuators" in text
    assert _run()["feasibility"]["feasible"] is True
    assert feasibility_text(_run()["feasibility"]) == "ok"


def test_a_settled_run_is_settled():
    error = np.zeros((TIME.size, N, 3))
    error[:, :, 0] = 0.9 + np.exp(-TIME)[:, None]          # a steady offset is settled
    s = _run(error=error)["settling"]
    assert s["settled"] is True and s["reasons"] == []


def test_a_limit_cycle_growth_and_a_close_pass_are_not_settled():
    cycle = np.zeros((TIME.size, N, 3))
    cycle[:, 1, 2] = 8.0 * np.sin(2 * np.pi * 0.3 * TIME)
    s = _run(error=cycle)["settling"]
    assert s["settled"] is False and s["oscillation_m"] == pytest.approx(16.0, rel=1e-3)
    assert s["reasons"][0].startswith("limit cycle")
    # a slow drift, 0.19 m over the window (inside the band) but doubling its RMS
    growing = np.zeros((TIME.size, N, 3))
    growing[:, 0, 0] = 0.19 * (TIME / 20.0) ** 4 / 81.0
    s = _run(error=growing)["settling"]
    assert s["settled"] is False and s["reasons"] == [s["reasons"][0]]
    assert s["reasons"][0].startswith("errors growing")
    close = np.zeros((TIME.size, N, 3))
    close[:, 1] = [0.3, 0.0, 0.0]
    s = _run(position=close)["settling"]
    assert s["settled"] is False and "inside the safety distance 0.84 m" in s["reasons"][0]


def test_a_short_run_is_not_judged_and_a_diverged_one_has_no_settling():
    t = np.linspace(0.0, 1.5, 151)
    assert _run(t=t)["settling"]["settled"] is None
    m = compute_metrics(TIME, np.zeros((TIME.size, 1, 3)), np.zeros((TIME.size, 1, 3)),
                        np.zeros((TIME.size, 1, 4)), status="diverged")
    assert "settling" not in m and "feasibility" not in m


def test_a_run_that_does_not_settle_has_no_steady_values_in_the_tables():
    error = np.zeros((TIME.size, N, 3))
    error[:, 0, 0] = 8.0 * np.sin(TIME)
    rec = RunRecord("pid", "beyond", "PID", "cable-pid", {}, status="completed",
                    message="completed", metrics=_run(error=error))
    verdict, reason = run_verdict(rec)
    assert verdict == NOT_SETTLED and reason.startswith("limit cycle")
    row = summary_row(rec)
    assert row["verdict"] == NOT_SETTLED
    assert all(row[c] is None for c in STEADY_COLUMNS)
    assert row["rms_ex_m"] == pytest.approx(8.0 / np.sqrt(2), rel=1e-2)   # kept
    rec.metrics = _run()
    assert run_verdict(rec) == (SETTLED, "") and summary_row(rec)["steady_ex_m"] == 0.0


def test_the_safety_distance_is_four_arm_lengths():
    assert safety_distance(0.21) == pytest.approx(0.84)


def test_the_pid_on_the_paper_plant_is_labelled_not_settled():
    # P1's neighbour inputs drive the cascade into a limit cycle of about +-8 m from the start
    r = simulate(load_scenario("cable-pid", {"plant.model": "paper", "sim.t_final": 25.0}))
    assert r.completed
    s = r.metrics()["settling"]
    assert s["settled"] is False and s["oscillation_m"] > 5.0


def test_a_claim_about_the_whole_run_is_judged_on_the_whole_run():
    # the hybrid NSMC keeps the formation after the transient (3.23 m) but its quads pass
    # within 1.68 m during it: the distance target is over the whole run, so it is not met
    from quadpayload.study.reproduce.beyond import NSMC_TILT
    from quadpayload.study.verdicts import Measurement, judge

    values = {"exy": 0.036, "ez": 0.0007, "exy_paper": 1.67, "after": 3.23, "whole": 1.68,
              "whole_smooth": 1.15}
    row = judge(NSMC_TILT, Measurement(values))
    assert row.verdict == "partly reproduced"
    assert "within 1.68 m" in row.reason and "3.23 m apart after it" in row.reason
    assert "over the whole run 1.68 m, after 20 s 3.23 m" in row.ours and "1.15 m" in row.ours
    assert judge(NSMC_TILT, Measurement({**values, "whole": 3.0})).verdict == "reproduced"


def test_super_twisting_is_judged_on_the_input_it_makes():
    # 27x smoother than sat by total variation, yet u2 swings with a standard deviation of
    # 19 N over the last 20 s: smoother, not continuous
    from quadpayload.study.reproduce.beyond import TWISTING
    from quadpayload.study.verdicts import Measurement, judge

    values = {"tv_st": 2.7e3, "tv_sat": 7.2e4, "tv_sign": 7.3e4, "std_st": 19.2,
              "std_sat": 533.0, "e_st": 0.911, "e_sat": 0.916, "e_sign": 0.911}
    row = judge(TWISTING, Measurement(values))
    assert row.verdict == "partly reproduced" and "still swing, 19.2 N" in row.reason
    assert judge(TWISTING, Measurement({**values, "std_st": 0.2})).verdict == "reproduced"


def test_the_docs_table_of_runs_is_current_and_labels_the_limit_cycle():
    # docs/reproduction.md's table is the stored full study's summary.csv (rewrite it with
    # `python -m quadpayload.study.reproduce.readme_table RESULTS_DIR --readme
    # docs/reproduction.md`)
    from pathlib import Path

    from quadpayload.study import render
    from quadpayload.study.reproduce.readme_table import RUNS_BLOCK, runs_table

    root = Path(__file__).resolve().parents[1]
    table = runs_table((root / "tests" / "data" / "reproduce-summary.csv").read_text())
    page = (root / "docs" / "reproduction.md").read_text(encoding="utf-8")
    assert render.replace_block(page, RUNS_BLOCK, table) == page
    pid = next(line for line in table.splitlines() if line.startswith("| paper-pid |"))
    cells = [c.strip() for c in pid.split(" | ")]
    assert cells[1].startswith("not settled: limit cycle") and cells[2:5] == ["n/a"] * 3
    geometric = next(line for line in table.splitlines() if line.startswith("| cable-geometric"))
    assert "rotor outside [0, f_max]" in geometric and "ideal actuators" in geometric


def test_the_inputs_figure_marks_where_the_rotors_are_asked_too_much():
    # the synthetic u1 swings 10 +- 50 N: negative in every other sample, so the red band runs
    # along the u1 panels and the subtitle says how often; inputs within [0, f_max] get none
    from matplotlib.collections import PolyCollection
    from synthetic_runs import synthetic_run

    from quadpayload.viz.run_figures import inputs
    from quadpayload.viz.style import SAFETY_COLOR

    def bands(fig):
        first_row = fig.axes[:2]
        return [c for ax in first_row for c in ax.collections
                if isinstance(c, PolyCollection)
                and np.allclose(c.get_facecolor()[0][:3], _rgb(SAFETY_COLOR))]

    ds = synthetic_run()
    fig = inputs(ds)
    assert len(bands(fig)) == 2                       # transient and whole-run columns
    text = " ".join(t.get_text() for t in fig.texts)
    assert "rotor demand (red band): u1 < 0 in 50 %" in text and "ideal actuators" in text
    calm = ds.copy(deep=True)
    calm["u"].values[:] = [10.8, 0.0, 0.0, 0.0]
    assert bands(inputs(calm)) == []


def _rgb(hex_color: str) -> tuple[float, float, float]:
    return tuple(int(hex_color[k:k + 2], 16) / 255 for k in (1, 3, 5))
