"""Every shipped scenario through the command line, shortened to 2 s: it completes, writes a whole
run folder, and its metrics are finite (the full 120 s runs: ``pytest -m slow``)."""

import json
import math

import pytest

from quadpayload import shipped_ids
from quadpayload.cli import main


def _finite(value) -> bool:
    if isinstance(value, dict):
        return all(_finite(v) for v in value.values())
    if isinstance(value, list):
        return all(_finite(v) for v in value)
    return not isinstance(value, float) or math.isfinite(value)


# the field and rigid scenarios each compile a loop of parts of their own: under -m slow
@pytest.mark.parametrize("sid", [
    pytest.param(sid, marks=pytest.mark.slow if sid.startswith(("field-", "rigid-")) else ())
    for sid in shipped_ids()])
def test_shipped_scenario_runs(sid, tmp_path):
    out = tmp_path / sid
    assert main(["run", sid, "--out", str(out), "--set", "sim.t_final=2", "--quiet"]) == 0
    assert {p.name for p in out.iterdir()} == {"result.nc", "metrics.json", "manifest.json"}
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "completed"
    assert _finite(metrics["quads"])
