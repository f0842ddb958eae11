"""One writer per output folder (quadpayload.sim.lock): a second ``run``, ``sweep`` or
``study`` into a folder another process is writing is refused in one line before it runs; a
killed writer leaves no lock that blocks the next one."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from quadpayload import load_result
from quadpayload.cli.app import main
from quadpayload.sim.lock import LOCK, FolderBusy, folder_lock

# holds DIR's lock in a process of its own until its stdin closes
HOLDER = ("import sys\nfrom quadpayload.sim.lock import folder_lock\n"
          "with folder_lock(sys.argv[1]):\n    print('held', flush=True)\n    sys.stdin.read()\n")


def _refuses(monkeypatch, capsys, argv: list[str]) -> str:
    """Run ``quadpayload argv`` in-process, failing the test if a simulation starts; returns
    its stderr after checking the exit code 2 and the one line."""
    def refuse(*args, **kwargs):
        raise AssertionError("a simulation started although the folder is busy")

    capsys.readouterr()
    with monkeypatch.context() as m:
        m.setattr("quadpayload.sim.simulation.simulate", refuse)
        m.setattr("quadpayload.sim.batch.simulate_batch", refuse)
        code = main(argv)
    text = capsys.readouterr().err
    assert code == 2, text
    assert text.startswith("quadpayload: error: --out ") and text.count("\n") == 1, text
    return text


def test_a_second_run_is_refused_while_another_process_runs_into_the_folder(
        tmp_path, monkeypatch, capsys):
    """Two ``quadpayload run --out SAME``: the first (a process of its own, a long run) holds
    the folder; the second (in-process) is refused in one line, exit 2, before it simulates.
    Then the first is killed (SIGKILL) mid-run: the lock file it leaves holds no lock, and a
    third run into the folder completes and loads as a whole result."""
    out = tmp_path / "run"
    first = subprocess.Popen(
        [sys.executable, "-m", "quadpayload", "run", "paper-smc-unknown", "--set",
         "sim.t_final=5000", "--set", "sim.log_interval=5", "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not _holder_is(out, first.pid):
            assert first.poll() is None and time.monotonic() < deadline, "no lock taken"
            time.sleep(0.02)
        err = _refuses(monkeypatch, capsys,
                       ["run", "paper-smc-unknown", "--out", str(out), "--quiet"])
        assert f"another quadpayload process (pid {first.pid}) is writing this folder" in err
        assert first.poll() is None, "the first run ended before the second was refused"
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    assert (out / LOCK).is_file()                       # left by the kill, unlocked
    assert main(["run", "paper-smc-unknown", "--set", "sim.t_final=0.2", "--out", str(out),
                 "--quiet"]) == 0
    assert load_result(out).attrs["status"] == "completed"
    assert not (out / LOCK).exists()


def _holder_is(out: Path, pid: int) -> bool:
    try:
        return (out / LOCK).read_text().strip() == str(pid)
    except FileNotFoundError:
        return False


SWEEP = {"name": "locked", "base": "paper-smc-unknown", "controllers": ["smc_unknown"],
         "set": {"sim.t_final": 0.2}, "vary": {"payload.mass": [0.5, 0.9]}}


@pytest.mark.parametrize("command", ["sweep", "study"])
def test_a_sweep_or_study_into_a_folder_another_process_writes_is_refused(
        tmp_path, monkeypatch, capsys, command):
    """Holds: the folder's lock, from a second process (the package's lock, as a running
    command holds it). Compares: ``quadpayload sweep`` / ``study`` into the folder exits 2 with
    one line before anything runs and writes nothing; once the holder has ended, the sweep
    runs, and the folder holds no lock file after it."""
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump(SWEEP))
    out = tmp_path / "out"
    out.mkdir()
    argv = {"sweep": ["sweep", str(sweep)],
            "study": ["study", "field", "--axes", "nominal", "--controllers", "smc-unknown"]}
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "held\n"
        err = _refuses(monkeypatch, capsys, [*argv[command], "--out", str(out), "--quiet"])
        assert f"(pid {holder.pid}) is writing this folder" in err
        assert sorted(p.name for p in out.iterdir()) == [LOCK]
    finally:
        holder.stdin.close()
        holder.wait()
    if command == "sweep":
        assert main([*argv[command], "--out", str(out), "--quiet", "--no-plots"]) == 0
        assert (out / "runs.parquet").is_file() and not (out / LOCK).exists()


def test_the_lock_is_reentrant_in_its_thread_and_refuses_another(tmp_path):
    """Holds: the lock in this thread (twice, as a command and the library's writer inside it
    do). Compares: another thread of the process is refused; the file goes with the last
    release."""
    refused = []

    def other():
        try:
            with folder_lock(tmp_path):
                pass
        except FolderBusy as exc:
            refused.append(str(exc))

    with folder_lock(tmp_path), folder_lock(tmp_path):
        assert (tmp_path / LOCK).read_text().strip() == str(os.getpid())
        thread = threading.Thread(target=other)
        thread.start()
        thread.join()
    assert refused and "another thread of this process" in refused[0]
    assert not (tmp_path / LOCK).exists()
