"""Search spaces and ``quadpayload tune`` (docs/tuning.md): every controller's declared space is
valid, the training draws and the field study's are disjoint, the objective ranks successes
first and divergence worst, bad input exits 2 before anything runs, and a tune killed and
run again ends with the same trials and best trial as an uninterrupted one."""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import pandas as pd
import pytest

from quadpayload.config.fields import PositiveFloat, quantity
from quadpayload.config.parts import ControllerSection, controller_sections
from quadpayload.config.scenario import load_scenario
from quadpayload.config.tunable import Tunable, check_space, search_space
from quadpayload.study.field.plan import CONTROLLERS, plan_field
from quadpayload.study.tune import tuner
from quadpayload.study.tune.objective import score
from quadpayload.study.tune.setup import active_space, contestant_of, make_setup

# a tune of seconds: the PID on the field conditions, one cell, 2 s runs
TINY = {"axes": ("nominal", "wind"), "repetitions": 1, "t_final": 2.0, "held_out": 1,
        "batch": 2}
TRIALS = 5


def test_every_registered_controller_declares_a_valid_space():
    sections = controller_sections()
    for kind, section in sections.items():
        check_space(kind, section)
    tunable = {k for k, s in sections.items() if search_space(s)}
    assert tunable >= {"nsmc", "smc_known", "smc_unknown", "geometric", "pid"}
    keys = {t.key for t in search_space(sections["nsmc"])}
    assert {"lambda", "eta", "gamma", "k_n", "tilt.filter_rate"} <= keys


def test_every_study_contestant_has_keys_to_tune_and_its_own_gains_as_the_default():
    for c in CONTROLLERS:
        space, defaults = active_space(c)
        assert space, c.label
        assert set(defaults) <= {t.key for t in space}
    space, defaults = active_space(contestant_of("nsmc-tilt-integral"))
    assert defaults["lambda"] == 1.0            # the contestant's override, not the section's
    assert "tilt.filter_rate" in {t.key for t in space}
    space, _ = active_space(contestant_of("nsmc"))
    assert "tilt.filter_rate" not in {t.key for t in space}   # tracking: paper


class _Plugin(ControllerSection):
    kind: Literal["plugin-test"] = "plugin-test"
    gain: PositiveFloat = quantity(2.0, "1/s", "a gain")
    tunable: ClassVar[tuple[Tunable, ...]] = (Tunable("gain", 0.5, 8.0, log=True),)


def test_a_bad_declaration_is_refused_naming_the_key():
    check_space("plugin-test", _Plugin)
    assert search_space(_Plugin)[0].contains(2.0)

    class Unknown(_Plugin):
        tunable: ClassVar[tuple[Tunable, ...]] = (Tunable("gian", 0.5, 8.0),)

    class Outside(_Plugin):
        tunable: ClassVar[tuple[Tunable, ...]] = (Tunable("gain", 3.0, 8.0),)

    with pytest.raises(ValueError, match="'gian' is not a key"):
        check_space("plugin-test", Unknown)
    with pytest.raises(ValueError, match="the default 2.0 lies outside"):
        check_space("plugin-test", Outside)
    with pytest.raises(ValueError, match="log scale needs low > 0"):
        Tunable("gain", 0.0, 1.0, log=True)


def test_keys_tunable_lists_every_space(run_cli):
    code, out, _ = run_cli("keys", "--tunable")
    assert code == 0
    assert "controller.kind: nsmc" in out and "controller.kind: pid" in out
    line = next(x for x in out.splitlines() if "controller.tilt.filter_rate" in x)
    assert "log" in line and "when tracking in tilt" in line


@pytest.mark.slow   # plans every training and study draw
def test_the_training_draws_and_the_study_draws_are_disjoint():
    study = {plan_field("small", seed, repetitions=3).draw(c, r)[0]
             for seed in range(5) for c in range(21) for r in range(3)}
    for seed in range(5):
        training = make_setup("nsmc", 1, axes=("nominal", "wind", "payload_mass",
                                                "trajectory", "sensing"),
                              repetitions=3, seed=seed).training
        seeds = {training.draw(c, r)[0] for c in range(len(training.cells))
                 for r in range(training.repetitions)}
        assert len(seeds) == len(training.cells) * training.repetitions
        assert not seeds & study


def _runs(status, rms, success):
    return pd.DataFrame({"status": status, "payload_rms_m": rms, "success": success})


def test_the_score_ranks_successes_first_then_the_error_and_divergence_worst():
    one_success_far = score(_runs(["completed"] * 2, [0.4, 50.0], [True, False]))
    none_close = score(_runs(["completed"] * 2, [0.6, 0.6], [False, False]))
    diverged = score(_runs(["diverged", "completed"], [math.nan, 50.0], [False, False]))
    assert one_success_far["score"] > none_close["score"] > diverged["score"] > 0.0
    assert score(_runs(["diverged"] * 2, [math.nan] * 2, [False] * 2))["score"] == 0.0
    closer = score(_runs(["completed"] * 2, [0.55, 0.6], [False, False]))
    assert closer["score"] > none_close["score"]     # no plateau without successes
    assert diverged["not_completed"] == 1 and one_success_far["successes"] == 1


@pytest.mark.parametrize(("argv", "message"), [
    (("lqr", "--trials", "3"), "'lqr' is neither a field-study label"),
    (("nsmc", "--trials", "0"), "--trials: must be >= 1, got 0"),
    (("none", "--trials", "3"), "declares no tunable key"),
    (("pid", "--trials", "3", "--keys", "gain"), "--keys: gain not tunable"),
    (("pid", "--trials", "3", "--axes", "gravity"), "--axes: unknown gravity"),
    (("pid", "--trials", "3", "--sampler", "grid"), "--sampler: invalid choice"),
])
def test_bad_tune_input_exits_2_with_one_line_before_anything_runs(run_cli, no_simulation,
                                                                   tmp_path, argv, message):
    code, _, err = run_cli("tune", *argv, "--out", str(tmp_path / "t"))
    assert code == 2
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "t").exists()


@pytest.fixture(scope="module", params=["tpe", "cmaes"])
def uninterrupted(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("tune") / "whole"
    setup = make_setup("pid", TRIALS, sampler=request.param, **TINY)
    return out, tuner.run_tune(setup, out, progress=False), setup


def _trials(table: pd.DataFrame) -> pd.DataFrame:
    return table.drop(columns=["duration_s"]).sort_values("number").reset_index(drop=True)


@pytest.mark.slow   # two tunes and a killed one
def test_a_killed_tune_resumes_to_the_same_trials_and_best_trial(uninterrupted, tmp_path,
                                                                 monkeypatch):
    whole_out, whole, setup = uninterrupted
    assert whole.complete and len(whole.trials) == TRIALS
    assert whole.trials["score"].nunique() > 1      # the trials differ: the test can tell
    out = tmp_path / "killed"
    evaluate = tuner._evaluate_batch
    calls = []

    def killed_on_the_second_batch(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:     # trials 2 and 3 asked, not told: as a kill leaves them
            raise KeyboardInterrupt
        return evaluate(*args, **kwargs)

    monkeypatch.setattr(tuner, "_evaluate_batch", killed_on_the_second_batch)
    with pytest.raises(KeyboardInterrupt):
        tuner.run_tune(setup, out, progress=False)
    monkeypatch.setattr(tuner, "_evaluate_batch", evaluate)
    partial = tuner.run_tune(setup, out, max_trials=1, progress=False, files=False)
    assert not partial.complete and len(partial.trials) == 3
    resumed = tuner.run_tune(setup, out, progress=False)
    assert resumed.complete and resumed.trials_run == 2
    pd.testing.assert_frame_equal(_trials(resumed.trials), _trials(whole.trials))
    assert resumed.best == whole.best
    assert (out / "best.yaml").read_text() == (whole_out / "best.yaml").read_text()


@pytest.mark.slow   # a tune of each sampler
def test_a_tune_writes_its_files_and_best_yaml_loads_as_the_best_gains(uninterrupted):
    out, outcome, _ = uninterrupted
    for name in ("best.yaml", "trials.parquet", "report.md", "figures/history.png",
                 "figures/importances.png", "journal.log"):
        assert (out / name).is_file(), name
    table = pd.read_parquet(out / "trials.parquet")
    assert list(table["number"]) == list(range(TRIALS)) and table["default"].iloc[0]
    assert table.loc[0, "param.position_bandwidth"] == 0.8      # trial 0: the default gains
    scenario = load_scenario(str(out / "best.yaml"))
    for key, value in outcome.best["params"].items():
        assert getattr(scenario.controller, key) == pytest.approx(value)
    report = (out / "report.md").read_text()
    assert "## Held-out draws" in report and "Paired over 5 draws" in report   # 5 cells
    assert (out / "held-out" / "chunks").is_dir()


@pytest.mark.slow   # a tune of each sampler
def test_a_folder_of_another_tune_is_refused(uninterrupted):
    out, _, setup = uninterrupted
    with pytest.raises(tuner.SweepError, match="holds another tune"):
        tuner.run_tune(make_setup("pid", TRIALS, **{**TINY, "repetitions": 2,
                                                    "sampler": setup.sampler}), out,
                       progress=False)


@pytest.mark.slow   # starts a Dask LocalCluster of two worker processes
def test_a_tune_on_dask_gives_the_same_trials_as_in_process(tmp_path):
    from dask.distributed import Client, LocalCluster

    setup = make_setup("pid", 4, **TINY)
    local = tuner.run_tune(setup, tmp_path / "local", chunk_size=2, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster, \
            Client(cluster) as client:
        dask = tuner.run_tune(setup, tmp_path / "dask", scheduler=client, workers=1,
                              chunk_size=2, progress=False)
    pd.testing.assert_frame_equal(_trials(dask.trials), _trials(local.trials))
    assert (tmp_path / "dask" / "report.md").read_text() == \
        (tmp_path / "local" / "report.md").read_text()


def test_a_shipped_gain_set_loads_records_its_budget_and_stays_in_its_space():
    from quadpayload.study.tune.gains import shipped, tuned_overrides

    files = shipped()
    assert "nsmc-tilt-integral" in files
    known = {c.label: c for c in CONTROLLERS}
    for label, path in files.items():
        text = path.read_text()
        assert "# budget: " in text and "# made by: quadpayload tune " + label in text
        contestant = known[label]
        overrides = tuned_overrides(label)
        space, _ = active_space(contestant)
        tuned = {f"controller.{t.key}" for t in space}
        assert set(overrides) - set(contestant.overrides) <= tuned   # only tuned keys added
        for key, value in contestant.overrides.items():   # the contestant's own kept
            assert key in tuned or overrides[key] == value, (label, key)
        scenario = load_scenario(str(path))
        assert scenario.controller == load_scenario(contestant.base, overrides).controller
        for t in space:
            assert t.contains(t.current(scenario.controller)), (label, t.key)


def test_every_study_controller_ships_gains_tuned_with_one_budget():
    """The field study's tuned contestants are comparable: one shipped set per contestant,
    each made by the same command but for its label (trials, training draws, run length,
    sampler, seed), so with the same budget."""
    from quadpayload.study.tune.gains import provenance, shipped

    files = shipped()
    assert sorted(files) == sorted(c.label for c in CONTROLLERS)
    budgets = {label: provenance(label)["budget"] for label in files}
    commands = {label: provenance(label)["made by"].replace(f"tune {label} ", "tune LABEL ")
                for label in files}
    assert len(set(budgets.values())) == 1, budgets
    assert len(set(commands.values())) == 1, commands
    assert "--trials 40 " in next(iter(commands.values()))
