"""The stress test (``quadpayload study stress``, docs/field-study.md "Pushed until it fails"):
the bisection on synthetic success rates, determinism and whole output on a tiny budget, and
the refusal of bad options."""

from __future__ import annotations

import pandas as pd
import pytest

from quadpayload.cli.app import main
from quadpayload.study.stress.bisection import Search, bisect
from quadpayload.study.stress.plan import plan_stress
from quadpayload.study.stress.study import run_stress


def _threshold(at: float, n: int = 8):
    """A monotone success rate: every draw succeeds below ``at``, none at or above."""
    return lambda level: (n if level < at else 0, n)


@pytest.mark.parametrize("at", [0.013, 0.37, 0.5001, 0.99])
def test_bisection_brackets_the_threshold(at):
    s = bisect(_threshold(at), 0.0, 1.0, 6)
    assert s.verdict == "found"
    assert s.passed < at <= s.failed
    assert s.failed - s.passed == pytest.approx(1.0 / 2 ** 6)
    assert s.level == s.passed and s.at_level == (8, 8)
    assert len(s.tried) == 2 + 6


def test_bisection_at_half_passes_and_below_half_fails():
    # 4 of 8 is a pass (>= 50 %), 3 of 8 a fail
    s = bisect(lambda level: (4 if level < 0.6 else 3, 8), 0.0, 1.0, 4)
    assert s.passed < 0.6 <= s.failed


def test_bisection_fails_at_lo_and_passes_at_hi():
    below = bisect(_threshold(-1.0), 0.0, 1.0, 5)
    assert (below.verdict, below.level, below.failed, below.tried) == ("below", 0.0, 0.0,
                                                                       [(0.0, 0, 8)])
    above = bisect(_threshold(2.0), 0.0, 1.0, 5)
    assert (above.verdict, above.level, above.passed) == ("above", 1.0, 1.0)
    assert [t[0] for t in above.tried] == [0.0, 1.0]


def test_bisection_snaps_to_the_quantum_and_stops_when_the_bracket_is_one_step():
    s = bisect(_threshold(0.037), 0.0, 0.1, 20, quantum=0.005)
    assert (s.passed, s.failed) == (0.035, 0.04)
    assert all(abs(level / 0.005 - round(level / 0.005)) < 1e-9 for level, _, _ in s.tried)
    assert len(s.tried) < 2 + 20        # stopped early: no level left between the ends


def test_bisection_on_a_log_scale():
    s = bisect(_threshold(30.0), 1.0, 300.0, 8, log=True)
    assert s.passed < 30.0 <= s.failed and s.failed / s.passed < 300.0 ** (1 / 2 ** 8) + 1e-9


def test_a_search_refuses_an_empty_range():
    with pytest.raises(ValueError, match="lo < hi"):
        Search(1.0, 1.0, 3)


TINY = {"controllers": ("geometric",), "conditions": ("delay",), "repetitions": 2,
        "steps": 1, "t_final": 15.0, "gains": "default"}


@pytest.mark.slow   # a stress test of two controllers
def test_same_seed_same_table_and_the_folder_is_whole(tmp_path):
    plan = plan_stress(3, **TINY)
    first = run_stress(plan, tmp_path / "a", progress=False)
    second = run_stress(plan, tmp_path / "b", progress=False)
    a, b = (pd.read_csv(tmp_path / d / "stress.csv") for d in ("a", "b"))
    pd.testing.assert_frame_equal(a, b)
    assert first.runs["seed"].tolist() == second.runs["seed"].tolist()
    # paired draws: the same seeds at every level tried
    seeds = first.runs.groupby("level")["seed"].apply(tuple)
    assert seeds.nunique() == 1 and len(seeds) == len(a["tried"][0].split("; "))
    for name in ("stress.csv", "stress.md", "stress.png", "stress.svg"):
        assert (tmp_path / "a" / name).stat().st_size > 0
    assert not list((tmp_path / "a").glob(".*.tmp"))
    assert len(a) == 1 and a["condition"][0] == "delay"
    assert "| `geometric` |" in (tmp_path / "a" / "stress.md").read_text()


def test_tuned_gains_put_each_contestant_beside_its_twin():
    plan = plan_stress(3, **{**TINY, "gains": "tuned"})
    assert [c.label for c in plan.controllers] == ["geometric", "geometric (tuned)"]
    assert "--controllers geometric --gains tuned" in plan.cli_options()


def test_another_seed_draws_other_seeds():
    assert plan_stress(3, **TINY).draw_seed(0) != plan_stress(4, **TINY).draw_seed(0)


@pytest.mark.parametrize(("options", "named"), [
    (["--conditions", "gravity"], "--conditions: unknown gravity; allowed: turbulence"),
    (["--controllers", "lqr"], "--controllers: unknown lqr; allowed:"),
    (["--axes", "wind"], "--axes is an option of the other study"),
    (["--size", "small"], "--size is an option of the other study"),
])
def test_bad_options_are_refused_in_one_line(options, named, capsys, tmp_path):
    code = main(["study", "stress", *options, "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and named in err
    assert not (tmp_path / "s" / "stress.csv").exists()


def test_field_refuses_the_stress_options(capsys, tmp_path):
    assert main(["study", "field", "--steps", "3", "--out", str(tmp_path / "f")]) == 2
    assert "--steps is an option of the other study" in capsys.readouterr().err


def test_the_delay_quantum_is_the_field_conditions_control_period():
    from quadpayload.config.scenario import load_scenario
    from quadpayload.study.field.plan import FIELD
    from quadpayload.study.stress.conditions import CONDITIONS

    sim = load_scenario(FIELD).sim
    assert sim.control == "sampled"
    assert CONDITIONS["delay"].quantum == pytest.approx(1.0 / sim.control_rate)
    # every level the search may try is a delay the scenario accepts
    plan = plan_stress(1, controllers=("geometric",), conditions=("delay",))
    for level in (0.005, 0.035, 0.1):
        s = plan.scenario(plan.controllers[0], CONDITIONS["delay"], level, 0)
        assert s.sim.delay_samples == round(level * 200)
