"""Sweeps: local vs Dask, resume, replay of one run, bad files, partial divergence, CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from quadpayload.cli.app import main
from quadpayload.config.scenario import load_scenario
from quadpayload.sim.metrics import headline
from quadpayload.sweep import (
    METRIC_COLUMNS,
    SweepError,
    chunk_path,
    load_sweep,
    plan_sweep,
    run_sweep,
)

SWEEP = {
    "name": "tiny",
    "base": "paper-smc-unknown",
    "controllers": ["smc_known", "nsmc"],
    "runs": 3,
    "seed": 5,
    "set": {"sim.t_final": 1.0},
    "vary": {"controller.lambda": [0.6, 0.9],
             "payload.mass": {"uniform": {"low": 0.2, "high": 1.4}},
             "controller.nominal.mass": {"normal": {"mean": 1.1, "std": 0.1}}},
}
CHUNK = 4   # 12 runs: 3 chunks


def _write(tmp: Path, data: dict, name: str = "sweep.yaml") -> Path:
    path = tmp / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("local")
    plan = load_sweep(_write(tmp, SWEEP))
    outcome = run_sweep(plan, tmp / "out", workers=2, chunk_size=CHUNK, progress=False)
    return plan, outcome, tmp


def test_table_layout(local):
    plan, outcome, tmp = local
    t = pd.read_parquet(tmp / "out" / "runs.parquet")
    pd.testing.assert_frame_equal(t, outcome.table)
    assert plan.n_runs == 12 and len(t) == 12
    assert list(t["run_id"]) == list(range(12))
    assert list(t.columns[:7]) == ["run_id", "sample", "controller", "plant",
                                   "controller.lambda", "payload.mass", "controller.nominal.mass"]
    assert set(METRIC_COLUMNS) <= set(t.columns)
    assert (t["status"] == "completed").all()
    # every sample is run once per controller, with the same draws and seed
    for _, g in t.groupby("sample"):
        assert list(g["controller"]) == ["smc_known", "nsmc"]
        assert g["payload.mass"].nunique() == 1 and g["seed"].nunique() == 1
    assert t["seed"].nunique() == 6
    assert sorted(t["controller.lambda"].unique()) == [0.6, 0.9]
    assert t["payload.mass"].between(0.2, 1.4).all()
    assert (tmp / "out" / "summary.csv").is_file()
    figs = sorted(p.name for p in (tmp / "out" / "figures").glob("*.png"))
    assert figs == ["overview.png", "param-controller_lambda.png",
                    "param-controller_nominal_mass.png", "param-payload_mass.png"]
    s = pd.read_csv(tmp / "out" / "summary.csv")
    assert set(s["group"]) == {"smc_known", "nsmc"}
    assert {"median", "p95", "failure_rate"} <= set(s.columns)


@pytest.mark.slow   # starts a Dask cluster
def test_local_and_dask_give_identical_tables(local, tmp_path):
    from dask.distributed import LocalCluster

    plan, outcome, _ = local
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        remote = run_sweep(plan, tmp_path / "dask", scheduler=cluster.scheduler_address,
                           workers=1, chunk_size=CHUNK, progress=False, plots=False)
    assert remote.complete and remote.chunks_run == 3
    pd.testing.assert_frame_equal(remote.table, outcome.table)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "dask" / "runs.parquet"),
                                  outcome.table)


def test_interrupted_sweep_resumes_to_the_same_table(local, tmp_path):
    plan, outcome, _ = local
    out = tmp_path / "resume"
    first = run_sweep(plan, out, workers=1, chunk_size=CHUNK, max_chunks=1, progress=False)
    assert not first.complete and first.chunks_run == 1 and len(first.table) == CHUNK
    assert chunk_path(out, 0).is_file() and not chunk_path(out, 1).is_file()
    assert not (out / "runs.parquet").exists()
    stamp = chunk_path(out, 0).stat().st_mtime_ns
    # what a write killed midway leaves: a temporary file beside the chunk, never the chunk
    (out / "chunks" / ".chunk-00001.parquet.abc123.tmp").write_bytes(b"PAR1 half a file")
    second = run_sweep(plan, out, workers=2, chunk_size=CHUNK, progress=False, plots=False)
    assert second.complete and second.chunks_skipped == 1 and second.chunks_run == 2
    assert chunk_path(out, 0).stat().st_mtime_ns == stamp   # not rerun
    pd.testing.assert_frame_equal(second.table, outcome.table)
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"), outcome.table)
    # a third call has nothing left to do and gives the same table
    third = run_sweep(plan, out, chunk_size=CHUNK, progress=False, plots=False)
    assert third.chunks_run == 0
    pd.testing.assert_frame_equal(third.table, outcome.table)


def test_a_sweep_beyond_the_run_limit_is_refused_at_plan_time(tmp_path):
    big = {**SWEEP, "vary": {"payload.mass": {"start": 0.1, "stop": 1.5, "num": 100_000},
                             "controller.lambda": {"start": 0.4, "stop": 1.2, "num": 100_000}}}
    with pytest.raises(SweepError, match="60,000,000,000 runs .* at most 1,000,000"):
        load_sweep(_write(tmp_path, big))


def test_a_corrupt_chunk_is_set_aside_and_run_again(local, tmp_path, capsys):
    plan, outcome, _ = local
    out = tmp_path / "corrupt"
    run_sweep(plan, out, workers=2, chunk_size=CHUNK, progress=False, plots=False)
    path = chunk_path(out, 1)
    path.write_bytes(path.read_bytes()[:100])            # truncated, as a full disk leaves it
    again = run_sweep(plan, out, workers=2, chunk_size=CHUNK, progress=False, plots=False)
    assert again.complete and again.chunks_run == 1
    assert path.with_name(path.name + ".corrupt").is_file()
    assert "does not read back" in capsys.readouterr().err
    pd.testing.assert_frame_equal(again.table, outcome.table)


def test_resume_refuses_another_sweep_or_chunk_size(local, tmp_path):
    plan, _, _ = local
    out = tmp_path / "x"
    run_sweep(plan, out, chunk_size=CHUNK, max_chunks=1, progress=False)
    with pytest.raises(SweepError, match="--chunk-size 4"):
        run_sweep(plan, out, chunk_size=5, progress=False)
    other = plan_sweep({**SWEEP, "seed": 6})
    with pytest.raises(SweepError, match="different sweep"):
        run_sweep(other, out, chunk_size=CHUNK, progress=False)


def test_replaying_run_k_alone_reproduces_its_row(local, tmp_path, capsys):
    plan, outcome, tmp = local
    k = 7
    assert main(["sweep", str(tmp / "sweep.yaml"), "--show-run", str(k)]) == 0
    text = capsys.readouterr().out
    scenario_file = tmp_path / "run7.yaml"
    scenario_file.write_text(text)
    assert main(["run", str(scenario_file), "--out", str(tmp_path / "run7"), "--quiet"]) == 0
    metrics = json.loads((tmp_path / "run7" / "metrics.json").read_text())
    row = outcome.table.iloc[k]
    h = headline(metrics)
    for name in METRIC_COLUMNS[2:]:
        want = h[name]
        if want is None:
            assert np.isnan(row[name])
        else:
            assert row[name] == want, name
    data = yaml.safe_load(text)
    assert data["sim"]["seed"] == row["seed"]
    assert data["payload"]["mass"] == row["payload.mass"]
    assert data["controller"]["kind"] == row["controller"]


def test_seeds_come_from_seed_sequence_spawn(local):
    plan, outcome, _ = local
    children = np.random.SeedSequence(SWEEP["seed"]).spawn(plan.n_samples)
    for s, child in enumerate(children):
        seed = int(child.generate_state(1, np.uint32)[0])
        assert outcome.table.loc[outcome.table["sample"] == s, "seed"].iloc[0] == seed
    # a run rebuilt from a fresh plan draws the same values
    again = plan_sweep(SWEEP)
    assert again.draws(4) == plan.draws(4)
    assert again.draws(4) != plan.draws(5)


def test_a_list_item_is_varied_by_index():
    data = {"name": "start", "base": "paper-smc-known", "set": {"sim.t_final": 1.0},
            "vary": {"initial.quad_positions.0.1": [4.0, 6.0]}}
    plan = plan_sweep(data)
    assert [plan.scenario(k).initial.quad_positions[0] for k in range(2)] == \
        [(0.0, 4.0, 0.0), (0.0, 6.0, 0.0)]
    assert plan.scenario(1).initial.quad_positions[1:] == \
        load_scenario("paper-smc-known").initial.quad_positions[1:]


def test_partly_diverging_sweep_records_statuses(tmp_path):
    # seed 0 draws payload masses 0.733, 0.542 (lyapunov: completed), 0.583 (paper: diverges
    # at about 1.2 s) and -0.011 (invalid)
    data = {"name": "diverge", "base": "paper-nsmc", "seed": 0, "runs": 2,
            "set": {"sim.t_final": 1.5},
            "vary": {"controller.adaptation_sign": ["lyapunov", "paper"],
                     "payload.mass": {"normal": {"mean": 0.3, "std": 0.3}}}}
    plan = plan_sweep(data)
    assert plan.controllers == ["nsmc"] and plan.n_runs == 4
    outcome = run_sweep(plan, tmp_path / "d", chunk_size=3, progress=False)
    t = outcome.table
    assert outcome.complete and len(t) == 4
    assert list(t["status"]) == ["completed", "completed", "diverged", "invalid"]
    diverged = t[t["status"] == "diverged"]
    assert (diverged["controller.adaptation_sign"] == "paper").all()
    assert diverged["message"].str.startswith("diverged").all()
    assert (diverged["t_end_s"] < 1.5).all()
    invalid = t[t["status"] == "invalid"]
    assert (invalid["payload.mass"] <= 0).all()
    assert invalid["message"].str.contains("payload.mass").all()
    s = outcome.summary
    rate = s.loc[s["metric"] == "rms_e_m", "failure_rate"].iloc[0]
    assert rate == (t["status"] != "completed").mean()
    assert (tmp_path / "d" / "figures" / "param-controller_adaptation_sign.png").is_file()


BAD = [
    ({"vary": {"payload.mass": {"uniform": {"low": 1.5, "high": 0.1}}}},
     "vary.payload.mass.uniform: high (0.1) must be greater than low (1.5)"),
    ({"vary": {"controller.kappa": {"loguniform": {"low": 0.0, "high": 1.0}}}},
     "low must be > 0 for a log-uniform distribution"),
    ({"vary": {"payload.mass": {"normal": {"mean": 0.5, "std": -1}}}}, "std must be > 0"),
    ({"vary": {"payload.mass": {"gauss": {"mu": 1}}}}, "vary.payload.mass: must be a list"),
    ({"vary": {"payload.mass": []}}, "payload.mass: an empty list of values"),
    ({"vary": {"payload.mas": [0.1, 0.2]}}, "vary.payload.mas: not a scenario field: 'mas'"),
    ({"vary": {"payload.mass": {"start": 0.1, "stop": 1.0}}}, "vary.payload.mass.num: missing"),
    ({"vary": {"payload.mass": [0.5, -1.0]}}, "payload.mass: Input should be greater than 0"),
    ({"runz": 3}, "runz: unknown key"),
    ({"runs": 0}, "runs: Input should be greater than or equal to 1"),
    ({"controllers": ["smc", "nsmc"]}, "controllers: 'smc' is not a registered controller"),
    ({"controllers": ["nsmc", "nsmc"]}, "controllers must be distinct"),
    ({"vary": {"controller.kind": ["nsmc"]}, "controllers": ["nsmc"]},
     "controller.kind is set by 'controllers'"),
    ({"set": {"payload.mass": 1.0}, "vary": {"payload.mass": [0.5]}},
     "payload.mass: both in 'set' and in 'vary'"),
    ({"set": {"payload.color": "red"}}, "payload.color: unknown key"),
    ({"base": "no-such-scenario"}, "no such file, and not a shipped id"),
]


@pytest.mark.parametrize(("change", "message"), BAD)
def test_bad_sweep_files_are_refused(tmp_path, change, message):
    data = {k: v for k, v in SWEEP.items() if k != "vary"}
    data.update(change)
    path = _write(tmp_path, data)
    with pytest.raises(SweepError) as err:
        load_sweep(path)
    assert message in str(err.value)
    assert str(path) in str(err.value)


def test_cli_sweep_refuses_bad_file_with_exit_2(tmp_path, capsys):
    path = _write(tmp_path, {"base": "paper-nsmc", "vary": {"payload.mass":
                                                           {"uniform": {"low": 2, "high": 1}}}})
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("quadpayload: error:") and "high (1.0) must be greater" in err
    assert main(["sweep", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert main(["sweep", str(_write(tmp_path, SWEEP, "ok.yaml"))]) == 2
    assert "--out DIR is required" in capsys.readouterr().err


def test_cli_sweep_prints_the_comparison(tmp_path, capsys):
    data = {**SWEEP, "runs": 1, "vary": {"payload.mass": [0.3, 1.2]}}
    path = _write(tmp_path, data)
    out = tmp_path / "cli"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "1", "--chunk-size", "3",
                 "--quiet", "--no-plots"]) == 0
    text = capsys.readouterr().out
    assert "4 runs (0 failed)" in text
    assert "median / p95" in text and "rms_e_m" in text and "smc_known" in text
    assert (out / "runs.parquet").is_file() and (out / "summary.csv").is_file()
    assert not (out / "figures").exists()
    assert len(list((out / "chunks").glob("chunk-*.parquet"))) == 2


def test_mixed_value_kinds_become_text_cells(tmp_path):
    data = {"name": "mixed", "base": "paper-smc-unknown", "controllers": ["smc_unknown"],
            "set": {"sim.t_final": 0.2},
            "vary": {"controller.eta": [5.0, [4.0, 5.0, 5.0, 6.0]],
                     "controller.switching": {"choice": ["sat", "tanh"]},
                     "controller.kappa": [0.3, 1]}}
    plan = plan_sweep(data)
    assert plan.text_keys == ["controller.eta"]
    outcome = run_sweep(plan, tmp_path / "m", progress=False, plots=False)
    t = pd.read_parquet(tmp_path / "m" / "runs.parquet")
    pd.testing.assert_frame_equal(t, outcome.table)
    assert sorted(set(t["controller.eta"])) == ["5.0", "[4.0, 5.0, 5.0, 6.0]"]
    assert set(t["controller.switching"]) <= {"sat", "tanh"}
    assert t["controller.kappa"].dtype.kind == "f"
    assert (t["status"] == "completed").all()


@pytest.mark.slow   # kills a sweep command and runs it twice more
def test_killed_command_continues_to_the_same_table(tmp_path):
    """SIGKILL the 'quadpayload sweep' process once its first chunk is on disk, run the same
    command again: the remaining chunks run, the first is kept, the table equals a fresh run's."""
    import os
    import signal
    import subprocess
    import sys
    import time

    data = {"name": "killed", "base": "paper-nsmc", "runs": 6, "seed": 3,
            "set": {"sim.t_final": 4.0, "controller.hidden_units": 150},
            "vary": {"payload.mass": {"uniform": {"low": 0.3, "high": 1.0}}}}
    path = _write(tmp_path, data)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "quadpayload", "sweep", str(path), "--out", str(out),
           "--chunk-size", "1", "--workers", "1", "--quiet", "--no-plots"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 240
        while not chunk_path(out, 0).is_file() and proc.poll() is None:
            assert time.monotonic() < deadline, "no chunk written in time"
            time.sleep(0.02)
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    done = sorted(p.name for p in (out / "chunks").glob("chunk-*.parquet"))
    assert 1 <= len(done) < 6 and not (out / "runs.parquet").exists()
    stamp = chunk_path(out, 0).stat().st_mtime_ns
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    assert chunk_path(out, 0).stat().st_mtime_ns == stamp
    resumed = pd.read_parquet(out / "runs.parquet")
    fresh = run_sweep(plan_sweep(data), tmp_path / "fresh", chunk_size=1, progress=False,
                      plots=False)
    pd.testing.assert_frame_equal(resumed, fresh.table)


@pytest.mark.slow   # compiles a field loop
def test_a_sweep_over_the_field_keys_replays_each_row(tmp_path, capsys):
    # issue: everything is sweepable; turbulence comes from per-run streams of the run's seed,
    # so a row replays exactly alone
    spec = {"name": "windy", "base": "field-smc-unknown", "controllers": ["smc_unknown"],
            "runs": 2, "seed": 11,
            "set": {"sim.t_final": 0.5, "sim.log_interval": 0.05},
            "vary": {"environment.wind.mean.0": {"uniform": {"low": 0.0, "high": 4.0}},
                     "actuators.thrust_to_weight": [1.8, 2.5]}}
    path = _write(tmp_path, spec)
    outcome = run_sweep(load_sweep(path), tmp_path / "out", chunk_size=CHUNK, progress=False,
                        plots=False)
    assert len(outcome.table) == 4 and set(outcome.table["status"]) <= {"completed", "diverged"}
    k = 3
    assert main(["sweep", str(path), "--show-run", str(k)]) == 0
    text = capsys.readouterr().out
    (tmp_path / "run.yaml").write_text(text)
    assert main(["run", str(tmp_path / "run.yaml"), "--out", str(tmp_path / "run"),
                 "--quiet"]) == 0
    h = headline(json.loads((tmp_path / "run" / "metrics.json").read_text()))
    row = outcome.table.iloc[k]
    for name in METRIC_COLUMNS[2:]:
        if h[name] is None:
            assert np.isnan(row[name])
        else:
            assert row[name] == h[name], name
    data = yaml.safe_load(text)
    assert data["environment"]["wind"]["mean"][0] == row["environment.wind.mean.0"]
