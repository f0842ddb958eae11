"""One scenario gives one result whatever the numba cache holds and however the package is
installed: one scenario per combination of parts, run three ways, logs equal bit for bit.

- ``fresh``: each scenario alone, from an empty cache;
- ``after others``: all scenarios in turn in one cache, so each finds what the ones before it
  compiled (a kernel compiled first under another caller, say);
- ``wheel``: the package built as a wheel and installed into a folder of its own (``pip install
  --target``, imported ahead of the development tree), with a cache filled in the reverse order.

Every logged variable of ``result.nc`` (the states, the inputs, every diagnostic) is compared
as bytes. Slow: about 40 runs, most of them compiling.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from quadpayload.config.scenario import load_scenario, shipped_ids
from quadpayload.study.field.plan import plan_field

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[1]
T_FINAL = "1.0"
# the field study's run of the geometric controller on the circle under the field conditions
# (rotors, mocap, Dryden wind): the run whose numbers once depended on the cache's history
FIELD_RUN = 1717


def _one_per_combination(tmp: Path) -> list[str]:
    """A shipped scenario per combination of parts, and the field study's run FIELD_RUN."""
    chosen: dict[tuple, str] = {}
    for sid in shipped_ids():
        s = load_scenario(sid)
        key = (s.plant.model, s.controller.kind, s.sensors.model, s.actuators.model,
               s.environment.model)
        chosen.setdefault(key, sid)
    field = tmp / "field-run.yaml"
    field.write_text(plan_field("small", 1).show_run(FIELD_RUN))
    return [*chosen.values(), str(field)]


def _run(sid: str, out: Path, cache: Path, pythonpath: str | None) -> None:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    env.pop("PYTHONPATH", None)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    done = subprocess.run([sys.executable, "-m", "quadpayload", "run", sid, "--set",
                           f"sim.t_final={T_FINAL}", "--out", str(out), "--quiet"], env=env,
                          capture_output=True, text=True)
    assert done.returncode in (0, 1), f"{sid}: {done.stderr[-2000:]}"


def _logs(folder: Path) -> dict[str, bytes]:
    with xr.open_dataset(folder / "result.nc") as ds:
        return {name: np.ascontiguousarray(ds[name].values).tobytes()
                for name in ds.data_vars}


def _pip(*args: str) -> None:
    done = subprocess.run([sys.executable, "-m", "pip", *args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]


def _wheel_tree(tmp: Path) -> Path:
    wheels, target = tmp / "wheels", tmp / "installed"
    _pip("wheel", "--no-deps", "-w", str(wheels), str(REPO))
    (wheel,) = wheels.glob("quadpayload-*.whl")
    _pip("install", "--no-deps", "--target", str(target), str(wheel))
    return target


def test_every_combination_gives_the_same_logs_whatever_the_cache_and_the_install(tmp_path):
    scenarios = _one_per_combination(tmp_path)
    installed = _wheel_tree(tmp_path)
    here = str(REPO / "src")
    shared, reverse = tmp_path / "cache-shared", tmp_path / "cache-wheel"
    for k, sid in enumerate(scenarios):
        _run(sid, tmp_path / "fresh" / str(k), tmp_path / f"cache-{k}", here)
        _run(sid, tmp_path / "after-others" / str(k), shared, here)
    for k, sid in reversed(list(enumerate(scenarios))):
        _run(sid, tmp_path / "wheel" / str(k), reverse, str(installed))
    differing = []
    for k, sid in enumerate(scenarios):
        fresh = _logs(tmp_path / "fresh" / str(k))
        for way in ("after-others", "wheel"):
            other = _logs(tmp_path / way / str(k))
            assert other.keys() == fresh.keys(), (sid, way)
            differing += [(Path(sid).stem, way, name) for name in fresh
                          if other[name] != fresh[name]]
    assert differing == []
