"""The field study (``quadpayload study field``): its plan and paired draws, the outcome
measures, the run end to end and its resumption, the command line, the README's leaderboard."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from quadpayload import load_scenario
from quadpayload.sim.outcomes import MEASURES, settle_time, windows
from quadpayload.study.field.plan import AXIS_NAMES, CONTROLLERS, FIELD, axes, plan_field
from quadpayload.study.field.study import run_field_chunk, run_field_study
from quadpayload.study.field.summary import BLOCK, leaderboard_markdown
from quadpayload.study.render import markers

DATA = Path(__file__).parent / "data"
README = Path(__file__).resolve().parents[1] / "README.md"
# a short study on one loop the default suite compiles anyway (field-smc-unknown's: the two
# variants differ in their switching only)
TINY = {"controllers": ("smc-unknown", "smc-unknown-st"),
        "axes_kept": ("nominal", "rotor_fault"), "repetitions": 2, "t_final": 3.0}


# --- the plan -----------------------------------------------------------------------------------

def test_every_controller_meets_the_same_draws_in_a_cell():
    plan = plan_field("small", controllers=("nsmc", "geometric", "pid"),
                      axes_kept=("rotor_fault", "wind"))
    by_draw: dict[tuple, set] = {}
    for k in range(plan.n_runs):
        controller, cell, rep, over = plan.overrides(k)
        drawn = (over["sim.seed"], repr(over.get("faults")))
        by_draw.setdefault((cell.axis, cell.level.name, rep), set()).add(drawn)
    assert all(len(v) == 1 for v in by_draw.values())   # one draw per (cell, repetition)
    seeds = [next(iter(v))[0] for v in by_draw.values()]
    assert len(set(seeds)) == len(seeds)                  # and a new one for every other
    faulted = [k for k in range(plan.n_runs) if plan.overrides(k)[1].axis == "rotor_fault"]
    lo, hi = axes(plan.t_final, load_scenario(FIELD))["rotor_fault"][0].fault_window
    for k in faulted:
        [fault] = plan.overrides(k)[3]["faults"]
        assert lo <= fault["at"] <= hi and fault["efficiency"] == 0.6


def test_run_ids_locate_and_replay_their_scenario():
    plan = plan_field("small", gains="default")
    assert plan.n_runs == len(plan.cells) * 10 * len(CONTROLLERS) == 1890
    assert list(dict.fromkeys(c.axis for c in plan.cells)) == list(AXIS_NAMES)
    k = 7 * plan.repetitions * len(CONTROLLERS) + 2 * len(CONTROLLERS) + 4
    cell, rep, controller = plan.locate(k)
    assert (cell, rep, controller.label) == (7, 2, CONTROLLERS[4].label)
    replayed = load_scenario(__import__("yaml").safe_load(plan.show_run(k)))
    assert replayed.sim.seed == plan.scenario(k).sim.seed
    assert replayed.controller.kind == plan.scenario(k).controller.kind
    with pytest.raises(IndexError):
        plan.locate(plan.n_runs)


def test_tuned_contestants_run_beside_their_hand_set_twins_on_the_same_draws():
    from quadpayload.study.tune.gains import shipped, tuned_overrides

    plan = plan_field("small", controllers=("nsmc-tilt-integral", "pid"),
                      axes_kept=("nominal", "wind"), repetitions=2)
    labels = [c.label for c in plan.controllers]
    expected = [x for label in ("nsmc-tilt-integral", "pid")
                for x in ([label, f"{label} (tuned)"] if label in shipped() else [label])]
    assert labels == expected
    assert plan_field("small", gains="default").n_runs == 1890
    assert "--gains" not in plan.cli_options()
    assert "--gains default" in plan_field("small", gains="default").cli_options()
    lam = tuned_overrides("nsmc-tilt-integral")["controller.lambda"]
    seeds: dict[tuple, dict] = {}
    for k in range(plan.n_runs):
        controller, cell, rep, over = plan.overrides(k)
        seeds.setdefault((cell.level.name, rep), {})[controller.label] = over["sim.seed"]
        if controller.label == "nsmc-tilt-integral (tuned)":
            assert plan.scenario(k).controller.lambda_ == lam
        elif controller.label == "nsmc-tilt-integral":
            assert plan.scenario(k).controller.lambda_ == 1.0
    assert all(len(set(by.values())) == 1 for by in seeds.values())
    with pytest.raises(ValueError, match="--gains: 'best'; allowed: tuned, default"):
        plan_field("small", gains="best")


def test_the_gains_table_pairs_each_tuned_contestant_with_its_twin():
    from quadpayload.study.field.leaderboard import gains_comparison, overall, rank

    draws = range(6)
    rows = [{"controller": c, "axis": "nominal", "condition": "field", "level": np.nan,
             "draw": d, "status": "completed", "success": ok,
             **{m: 0.1 if ok else 1.0 for m in MEASURES}}
            for c, wins in (("a", {0}), ("a (tuned)", {0, 1, 2, 3}), ("b", {0, 1, 2}),
                            ("b (tuned)", {0}), ("c", set()))
            for d in draws for ok in [d in wins]]
    runs = pd.DataFrame(rows)
    gains = gains_comparison(runs, rank(overall(runs))).set_index("controller")
    assert list(gains.index) == ["a", "b"]       # by the tuned one's rank; c has no twin
    a, b = gains.loc["a"], gains.loc["b"]
    assert (a["wins"], a["losses"], a["success_diff"]) == (3, 0, 0.5)
    assert (b["wins"], b["losses"]) == (0, 2)
    assert a["not_worse"] and not b["not_worse"]   # 1/6 < 3/6 - half of [19 %, 81 %]
    assert (a["payload_rms_m_diff"], b["payload_rms_m_diff"]) == (-0.45, 0.0)   # medians


def test_every_run_of_the_plan_is_a_valid_scenario():
    plan = plan_field("small", repetitions=1)
    for k in range(plan.n_runs):
        plan.scenario(k)


def test_the_payload_axis_runs_only_when_named_and_gives_the_rigid_box():
    assert "payload" not in AXIS_NAMES
    assert "payload" not in {c.axis for c in plan_field("small", repetitions=1).cells}
    plan = plan_field("small", controllers=("nsmc", "geometric"), axes_kept=("payload",),
                      repetitions=1, gains="default")
    assert [c.level.name for c in plan.cells] == ["point", "rigid"]
    assert "--axes payload" in plan.cli_options()
    models = {plan.overrides(k)[1].level.name: plan.scenario(k).plant.model
              for k in range(plan.n_runs)}
    assert models == {"point": "cable", "rigid": "rigid"}
    rigid = plan.scenario(plan.n_runs - 1)
    assert rigid.formation.n == 3 and rigid.payload.mass == plan.scenario(0).payload.mass


@pytest.mark.slow   # compiles every contestant on the rigid plant
def test_every_contestant_carries_the_rigid_box_through_the_payload_axis():
    plan = plan_field("small", axes_kept=("payload",), repetitions=1, t_final=10.0,
                      gains="default")
    runs = run_field_chunk(plan, list(range(plan.n_runs)))
    assert (runs["status"] == "completed").all(), runs[["controller", "message"]]
    point, rigid = (runs[runs["condition"] == name].set_index("controller")
                    for name in ("point", "rigid"))
    assert (point["payload_rms_m"] != rigid["payload_rms_m"]).all()


# --- the measures -------------------------------------------------------------------------------

def test_the_settling_time_is_where_the_error_stays_within_the_bound():
    t = np.arange(10.0)
    assert settle_time(t, np.array([5, 4, 3, 0.4, 0.6, 0.3, 0.2, 0.1, 0.1, 0.1]), 0.5) == 5.0
    assert settle_time(t, np.full(10, 0.1), 0.5) == 0.0
    assert math.isnan(settle_time(t, np.linspace(0.0, 1.0, 10), 0.5))
    assert windows(60.0) == (20.0, 40.0)


# --- end to end ---------------------------------------------------------------------------------

@pytest.mark.slow   # compiles a field loop
def test_a_study_killed_and_resumed_gives_the_same_leaderboard(tmp_path):
    plan = plan_field("small", **TINY)   # with the tuned gains: each contestant twice
    whole = run_field_study(plan, tmp_path / "whole", chunk_size=4, progress=False)
    assert whole.complete and len(whole.runs) == plan.n_runs == 16
    for name in ("runs.parquet", "leaderboard.csv", "overall.csv", "worst.csv", "gains.csv",
                 "report.md", "report.html", "figures/field-success.png"):
        assert (tmp_path / "whole" / name).stat().st_size > 0, name
    first = run_field_study(plan, tmp_path / "resumed", chunk_size=4, max_chunks=1,
                            progress=False)
    assert not first.complete and not (tmp_path / "resumed" / "leaderboard.csv").exists()
    again = run_field_study(plan, tmp_path / "resumed", chunk_size=4, progress=False)
    assert again.complete and again.chunks_skipped == 1
    for name in ("leaderboard.csv", "overall.csv"):
        assert ((tmp_path / "resumed" / name).read_text()
                == (tmp_path / "whole" / name).read_text())
    runs = pd.read_parquet(tmp_path / "whole" / "runs.parquet")
    assert set(runs["controller"]) == {"smc-unknown", "smc-unknown-st", "smc-unknown (tuned)",
                                       "smc-unknown-st (tuned)"}
    assert runs.groupby(["axis", "condition", "draw"])["seed"].nunique().eq(1).all()
    report = (tmp_path / "whole" / "report.md").read_text()
    assert ("--controllers smc-unknown,smc-unknown-st --axes nominal,rotor_fault --show-run"
            in report)
    assert "## Tuned and hand-set gains" in report


@pytest.mark.slow   # starts a Dask LocalCluster of two worker processes
def test_the_study_on_dask_gives_the_identical_leaderboard(tmp_path):
    from dask.distributed import Client, LocalCluster

    plan = plan_field("small", **TINY)
    run_field_study(plan, tmp_path / "local", chunk_size=2, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster, \
            Client(cluster) as client:
        run_field_study(plan, tmp_path / "dask", scheduler=client, workers=1, chunk_size=2,
                        progress=False)
    for name in ("leaderboard.csv", "overall.csv"):
        assert (tmp_path / "dask" / name).read_text() == (tmp_path / "local" / name).read_text()


@pytest.mark.slow   # a real kill of the command mid-study, and two more runs of it
def test_a_killed_study_command_resumes_to_the_same_leaderboard(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    argv = [sys.executable, "-m", "quadpayload", "study", "field", "--axes", "nominal",
            "--controllers", "nsmc,smc-unknown", "--chunk-size", "1", "--quiet", "--out"]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    subprocess.run([*argv, str(tmp_path / "whole")], check=True, env=env, capture_output=True)
    proc = subprocess.Popen([*argv, str(tmp_path / "killed")], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    chunks = tmp_path / "killed" / "chunks"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and len(list(chunks.glob("*.parquet"))) < 2:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (tmp_path / "killed" / "leaderboard.csv").exists()
    subprocess.run([*argv, str(tmp_path / "killed")], check=True, env=env, capture_output=True)
    for name in ("leaderboard.csv", "overall.csv"):
        assert ((tmp_path / "killed" / name).read_text()
                == (tmp_path / "whole" / name).read_text())


@pytest.mark.slow   # the whole small study: a few minutes
def test_the_small_study_gives_the_stored_leaderboard(tmp_path):
    outcome = run_field_study(plan_field("small"), tmp_path / "small", progress=False,
                              report=False)
    for name in ("overall", "gains"):
        stored = pd.read_csv(DATA / f"field-small-{name}.csv")
        fresh = pd.read_csv(outcome.files[name])
        pd.testing.assert_frame_equal(fresh, stored, rtol=1e-6)


def test_tuned_gains_are_not_worse_on_the_study_s_held_out_draws():
    """Issue 22: on the small study's draws, which no tune scored, every contestant's tuned
    success rate is at least its hand-set one minus the half-width of that one's Wilson
    interval (the stored study, regenerated with the shipped gains)."""
    gains = pd.read_csv(DATA / "field-small-gains.csv")
    assert sorted(gains["controller"]) == sorted(c.label for c in CONTROLLERS)
    half = (gains["default_high"] - gains["default_low"]) / 2
    assert (gains["tuned_rate"] >= gains["default_rate"] - half).all()
    assert gains["not_worse"].all()
    assert (gains["pairs"] == 210).all()


# --- the command line ---------------------------------------------------------------------------

@pytest.mark.parametrize(("argv", "message"), [
    (("--controllers", "nsmc,lqr"), "--controllers: unknown lqr; allowed: the study's nsmc"),
    (("--axes", "gravity"), "--axes: unknown gravity; allowed: nominal"),
    (("--size", "huge"), "--size: invalid choice: 'huge'"),
    (("--show-run", "99999"), "--show-run: run 99999 is not a run of this study"),
])
def test_bad_study_options_exit_2_with_one_line(run_cli, no_simulation, tmp_path, argv,
                                                message):
    code, _, err = run_cli("study", "field", "--out", str(tmp_path / "s"), *argv)
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1


def test_show_run_prints_a_scenario_quadpayload_run_takes(run_cli):
    code, out, _ = run_cli("study", "field", "--show-run", "5")
    assert code == 0
    assert load_scenario(__import__("yaml").safe_load(out)).name == "field-small-run00005"


# --- the README ---------------------------------------------------------------------------------

def test_the_readme_leaderboard_is_the_stored_small_study():
    start, end = markers(BLOCK)
    text = README.read_text(encoding="utf-8")
    block = re.search(re.escape(start) + r"\n(.*?)" + re.escape(end), text, re.S)
    assert block is not None, "README lacks the field block"
    overall = pd.read_csv(DATA / "field-small-overall.csv")
    gains = pd.read_csv(DATA / "field-small-gains.csv")
    assert block.group(1).strip() == leaderboard_markdown(overall, gains).strip()
    assert "| tuned success |" in block.group(1)
    assert "quadpayload study field --size small --out" in text


def test_the_readme_block_generator_rewrites_and_checks(tmp_path, capsys):
    from quadpayload.study.field.summary import main

    study = tmp_path / "study"
    study.mkdir()
    (study / "overall.csv").write_text((DATA / "field-small-overall.csv").read_text())
    (study / "gains.csv").write_text((DATA / "field-small-gains.csv").read_text())
    readme = tmp_path / "README.md"
    readme.write_text("# x\n<!-- field:start -->\nstale\n<!-- field:end -->\nrest\n")
    assert main([str(study), "--readme", str(readme), "--check"]) == 1
    assert "out of date" in capsys.readouterr().err
    assert main([str(study), "--readme", str(readme)]) == 0
    assert "| 1 | pid |" in readme.read_text() and "stale" not in readme.read_text()
    assert main([str(study), "--readme", str(readme), "--check"]) == 0
    assert main([str(tmp_path / "absent"), "--readme", str(readme)]) == 2
