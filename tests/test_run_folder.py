"""A run folder is one unit: whole or refused, never a mixed pair, never a temporary file that
loads; interrupts and kills during a run or its write leave nothing that lies."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from quadpayload import load_result, load_scenario, simulate
from quadpayload.sim.lock import FolderBusy
from quadpayload.sim.store import LOCK, MANIFEST, ResultError

SHORT = {"sim.t_final": 0.2}


@pytest.fixture(scope="module")
def two_runs():
    return (simulate(load_scenario("paper-smc-unknown", SHORT)),
            simulate(load_scenario("paper-smc-unknown", {**SHORT, "payload.mass": 0.8})))


def test_a_saved_folder_loads_and_a_mixed_pair_is_refused(two_runs, tmp_path):
    a, b = two_runs
    a.save(tmp_path / "a")
    b.save(tmp_path / "b")
    assert load_result(tmp_path / "a").attrs["status"] == "completed"
    # b's metrics beside a's result: the manifest no longer matches
    (tmp_path / "a" / "metrics.json").write_bytes((tmp_path / "b" / "metrics.json").read_bytes())
    with pytest.raises(ResultError, match="does not match"):
        load_result(tmp_path / "a" / "result.nc")


def test_an_interrupted_folder_and_a_temporary_file_are_refused(two_runs, tmp_path):
    a, _ = two_runs
    a.save(tmp_path)
    tmp = tmp_path / ".result.nc.x1.tmp"
    tmp.write_bytes((tmp_path / "result.nc").read_bytes())
    with pytest.raises(ResultError, match="temporary file"):
        load_result(tmp)
    (tmp_path / MANIFEST).unlink()
    with pytest.raises(ResultError, match="incomplete result folder"):
        load_result(tmp_path)
    a.save(tmp_path)                      # a new save clears the stale temporary file
    assert not list(tmp_path.glob(".*.tmp"))
    load_result(tmp_path)


def test_a_second_writer_is_refused_while_the_first_holds_the_lock(two_runs, tmp_path):
    import fcntl

    a, _ = two_runs
    with open(tmp_path / LOCK, "w") as held:              # another writer's lock
        fcntl.flock(held, fcntl.LOCK_EX)
        with pytest.raises(FolderBusy, match="is writing this folder"):
            a.save(tmp_path)
    assert not (tmp_path / MANIFEST).exists()
    tmp_path.joinpath(LOCK).write_text("999999999")       # left by a killed writer: no lock
    a.save(tmp_path)
    assert not tmp_path.joinpath(LOCK).exists()
    load_result(tmp_path)
    tmp_path.joinpath(LOCK).write_text("999999999")       # beside a whole run, it is whole
    load_result(tmp_path)


def _interrupted_runs(tmp_path: Path, count: int, sig: int, seed: int) -> list[str]:
    """Start ``quadpayload run`` with a large log ``count`` times into one folder that holds a
    whole run, and send ``sig`` at a random moment; returns what was wrong, if anything."""
    rng = random.Random(seed)
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "quadpayload", "run", "paper-smc-unknown", "--set",
           "sim.t_final=40", "--set", "sim.log_interval=0.001", "--out", str(out), "--quiet"]
    subprocess.run(cmd, check=True, capture_output=True, timeout=300)   # the previous run
    problems = []
    for k in range(count):
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        time.sleep(rng.uniform(0.3, 3.0))
        proc.send_signal(sig)
        sent = time.perf_counter()
        try:
            rc = proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            problems.append(f"try {k}: hung")
            continue
        if time.perf_counter() - sent > 2.0:
            problems.append(f"try {k}: exited {time.perf_counter() - sent:.1f} s after the "
                            f"signal")
        # 130 from our handler; -SIGINT (a shell's 130 too) if it lands before the
        # interpreter has imported anything
        if sig == signal.SIGINT and rc not in (0, 130, -signal.SIGINT):
            problems.append(f"try {k}: exit {rc}: {proc.stderr.read()[-300:]!r}")
        proc.stderr.close()
        try:
            load_result(out)                  # whole: its manifest matches its files
        except ResultError:
            pass                              # refused: nothing that lies
        for tmp in out.glob(".*.tmp"):
            if sig == signal.SIGINT:
                problems.append(f"try {k}: {tmp.name} left after an interrupt")
            with pytest.raises(ResultError):
                load_result(tmp)
    return problems


@pytest.mark.slow   # interrupts and kills command processes mid-run
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["interrupt", "kill"])
def test_interrupts_and_kills_leave_nothing_that_lies(tmp_path, sig):
    assert _interrupted_runs(tmp_path, 3, sig, seed=1) == []


@pytest.mark.slow
# the kill by default; the interrupt (a second command process) under -m slow
@pytest.mark.parametrize("sig", [pytest.param(signal.SIGINT, marks=pytest.mark.slow),
                                 signal.SIGKILL], ids=["interrupt", "kill"])
def test_twenty_interrupts_and_kills(tmp_path, sig):
    assert _interrupted_runs(tmp_path, 20, sig, seed=2) == []
