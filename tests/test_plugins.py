"""A part from an installed package: examples/extending is a package whose entry point (group
``quadpayload.parts``) names pd_hover.py. Installed into a folder of its own (``pip install
--target``), it is found by every fresh process, without an import by the user: ``run`` and
``sweep`` take ``controller.kind: pd_hover``, its integrator goes into the disk cache, and an
edit to its kernel recompiles it (core/plugins.py)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
PLUGIN = REPO / "examples" / "extending"
HOVER = ["--set", "controller.kind=pd_hover", "--set", "leader.kind=hover",
         "--set", "sim.t_final=0.3"]
# prints the run's last x of quad 1 and the integrator's cache hits in this process
PROBE = """
import quadpayload as qp
from quadpayload.core import stages
from quadpayload.sim.engine import integrator
s = qp.load_scenario("cable-smc-known", {"controller.kind": "pd_hover", "leader.kind": "hover",
                                         "sim.t_final": 0.3})
r = qp.simulate(s)
print(stages.get("controller", "pd_hover").is_cacheable,
      sum(integrator(True).stats.cache_hits.values()), repr(float(r.states[-1, 0])))
"""


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The plugin installed into a folder of its own, and a fresh numba cache."""
    root = tmp_path_factory.mktemp("plugin")
    source = root / "source"   # a copy: the build writes beside the sources
    shutil.copytree(PLUGIN, source, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    done = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--target",
                           str(root / "site"), str(source)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    return root


def _env(root: Path) -> dict:
    path = os.pathsep.join([str(root / "site"), str(REPO / "src")])
    return dict(os.environ, PYTHONPATH=path, NUMBA_CACHE_DIR=str(root / "cache"))


def _quadpayload(root: Path, *argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "quadpayload", *argv], env=_env(root),
                          capture_output=True, text=True)


def _probe(root: Path) -> tuple[str, int, float]:
    done = subprocess.run([sys.executable, "-c", PROBE], env=_env(root), capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    cacheable, hits, x = done.stdout.split()
    return cacheable, int(hits), float(x)


@pytest.mark.slow   # pip-installs the example package
def test_run_and_sweep_find_the_installed_controller(installed, tmp_path):
    done = _quadpayload(installed, "run", "cable-smc-known", *HOVER, "--out",
                        str(tmp_path / "run"), "--quiet")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "run" / "result.nc").exists()
    sweep = {"name": "pd", "base": "cable-smc-known", "controllers": ["pd_hover"],
             "set": {"sim.t_final": 0.3, "leader.kind": "hover"},
             "vary": {"payload.mass": [0.3, 0.6]}}
    spec = tmp_path / "pd.yaml"
    spec.write_text(yaml.safe_dump(sweep))
    done = _quadpayload(installed, "sweep", str(spec), "--out", str(tmp_path / "sweep"),
                        "--quiet")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "sweep" / "runs.parquet").exists()


@pytest.mark.slow   # pip-installs the example package
def test_its_integrator_is_disk_cached_and_an_edit_recompiles_it(installed):
    first = _probe(installed)
    second = _probe(installed)
    assert first[0] == "True"
    assert second[1] >= 1 and second[2] == first[2]   # loaded from the cache, same numbers
    module = installed / "site" / "pd_hover.py"
    text = module.read_text()
    edit = "r[L.R_ACC + k] + p.kp * "   # in the helper the control kernel calls
    assert edit in text
    module.write_text(text.replace(edit, "r[L.R_ACC + k] + 4.0 * p.kp * "))
    edited = _probe(installed)
    assert edited[2] != first[2]   # a stale integrator would repeat the old numbers


@pytest.mark.slow   # pip-installs the example package
def test_a_broken_plugin_is_one_line_and_exit_2(installed, tmp_path):
    broken = tmp_path / "site"
    (broken / "broken_part.py").parent.mkdir(parents=True)
    (broken / "broken_part.py").write_text("raise RuntimeError('no rotors here')\n")
    info = broken / "quadpayload_broken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: quadpayload-broken\n"
                                   "Version: 0.1\n")
    (info / "entry_points.txt").write_text("[quadpayload.parts]\nbroken = broken_part\n")
    env = dict(_env(installed), PYTHONPATH=os.pathsep.join([str(broken), str(REPO / "src")]))
    done = subprocess.run([sys.executable, "-m", "quadpayload", "run", "cable-smc-known",
                           "--out", str(tmp_path / "out"), "--quiet"], env=env,
                          capture_output=True, text=True)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "part plugin 'broken'" in lines[0]
    assert "no rotors here" in lines[0]


# the field study with the installed controller as a contestant, on the workers of a Dask
# LocalCluster (processes that import quadpayload and find the plugin on their own)
FIELD_PROBE = """
import sys
import pandas as pd
from dask.distributed import Client, LocalCluster
from quadpayload.study.field.plan import plan_field
from quadpayload.study.field.study import run_field_study
plan = plan_field("small", controllers=("pd_hover", "pid"), axes_kept=("nominal",),
                  repetitions=1, t_final=1.0, gains="default")
with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                  dashboard_address=None) as cluster, Client(cluster) as client:
    outcome = run_field_study(plan, sys.argv[1], scheduler=client, workers=1, progress=False,
                              report=False)
runs = pd.read_parquet(sys.argv[1] + "/runs.parquet")
print(outcome.complete, sorted(runs["controller"]), int(runs["status"].eq("completed").sum()))
"""


@pytest.mark.slow   # a Dask LocalCluster and two field-condition loops compiled from cold
def test_the_field_study_takes_the_installed_controller_on_dask_workers(installed, tmp_path):
    done = subprocess.run([sys.executable, "-c", FIELD_PROBE, str(tmp_path / "field")],
                          env=_env(installed), capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    line = done.stdout.strip().splitlines()[-1]
    assert line.startswith("True ['pd_hover', 'pid']"), line
