"""The README's examples run as written, shortened: every ``quadpayload`` command of its shell
blocks (in order, in one folder, since later commands read what earlier ones wrote) and its
Python block. Runs get ``sim.t_final`` = 0.5 s; the sweep examples run in full only under
``-m slow``; the cluster commands need a Dask scheduler (the local/cluster equality is
tests/test_sweep.py's)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
SHORT = "0.5"


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", README.read_text(), re.S | re.M)


def _commands() -> list[str]:
    commands = []
    for block in _blocks("bash"):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            command = line.rsplit("&& ", 1)[-1]
            if command.startswith("quadpayload "):
                commands.append(command)
    return commands


def _shortened(command: str) -> str | None:
    """The command as the test runs it; None for one the default suite leaves out."""
    words = command.split()
    sub = words[1]
    if "--scheduler" in words:
        return None
    if sub == "run":
        return f"{command} --set sim.t_final={SHORT} --quiet"
    if sub == "reproduce":
        return f"{command} --t-final {SHORT} --only paper-smc-known --no-cable --quiet"
    if sub in ("sweep", "study") and "--show-run" not in words:
        return None
    return command


def _shell(command: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    return subprocess.run(command, shell=True, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=600)


def test_the_readme_has_the_examples_this_test_runs():
    subs = {c.split()[1] for c in _commands()}
    assert {"reproduce", "scenarios", "show", "keys", "run", "plot", "export", "sweep"} <= subs
    assert len(_blocks("python")) == 1


@pytest.mark.slow   # runs every shell example of the README
def test_shell_examples_run(tmp_path):
    # the sweep files are named relative to the repository root
    (tmp_path / "examples").symlink_to(README.parent / "examples")
    ran = 0
    for command in _commands():
        shortened = _shortened(command)
        if shortened is None:
            continue
        done = _shell(shortened, tmp_path)
        assert done.returncode == 0, f"{shortened}\n{done.stderr[-2000:]}"
        ran += 1
    assert ran >= 8
    assert (tmp_path / "out/nsmc/metrics.json").is_file()
    assert (tmp_path / "run45/result.nc").is_file()


def test_python_example_runs(tmp_path, monkeypatch):
    code = _blocks("python")[0]
    shortened = code.replace('"sim.t_final": 30', f'"sim.t_final": {SHORT}')
    assert shortened != code
    monkeypatch.chdir(tmp_path)
    exec(compile(shortened, str(README), "exec"), {})
    assert (tmp_path / "out/nsmc5/manifest.json").is_file()


@pytest.mark.slow
def test_sweep_examples_run_in_full(tmp_path):
    (tmp_path / "examples").symlink_to(README.parent / "examples")
    for command in _commands():
        words = command.split()
        if words[1] == "sweep" and "--show-run" not in words and "--scheduler" not in words:
            done = _shell(command + " --quiet", tmp_path)
            assert done.returncode == 0, f"{command}\n{done.stderr[-2000:]}"
