"""The worked example of docs/learning.md (examples/learning/train_residual.py) end to end with a
small budget."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from quadpayload.study.field.plan import plan_field
from quadpayload.study.field.study import run_field_chunk

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "learning" / "train_residual.py"


@pytest.mark.slow
def test_the_residual_example_trains_and_compares_on_held_out_draws(tmp_path):
    spec = importlib.util.spec_from_file_location("train_residual", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    report = example.main(["--generations", "2", "--population", "4", "--draws", "2",
                           "--t-final", "1", "--out", str(tmp_path),
                           "--figure", str(tmp_path / "curve.png")])
    assert [c["generation"] for c in report["curve"]] == [1, 2]
    assert set(report["held_out"]) == {"policy", "nsmc"}
    assert "payload_rms_m" in report["held_out"]["nsmc"]
    assert json.loads((tmp_path / "learning.json").read_text())["curve"] == report["curve"]
    assert (tmp_path / "curve.png").stat().st_size > 0
    # the saved policy goes on the field study's leaderboard beside its base controller
    plan = plan_field("small", controllers=("nsmc",), axes_kept=("nominal",), repetitions=1,
                      t_final=1.0, gains="default", policies=(str(tmp_path / "policy.json"),))
    df = run_field_chunk(plan, list(range(plan.n_runs)))
    assert sorted(df["controller"]) == ["cma-residual", "nsmc"]
    assert (df["status"] == "completed").all()
