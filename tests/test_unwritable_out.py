"""An output folder that cannot take the results: a disk that fills during a run, a sweep chunk
or the field study, and a read-only folder. Each is one line and exit code 2, leaves no
temporary or partial file, and (for the disk) the same command continues once there is space.

The small disk is a tmpfs of its own, mounted for the test (root only: the tests skip
elsewhere), so a write fails as on a real full disk (ENOSPC). The read-only folder is a
read-only tmpfs as root (chmod does not stop root), and a folder without write permission for
anyone else.
"""

from __future__ import annotations

import math
import os
import subprocess
from pathlib import Path

import pandas as pd
import pytest
import yaml

from quadpayload import load_result
from quadpayload.cli.app import main
from quadpayload.sim.lock import LOCK
from quadpayload.sim.store import ResultError
from quadpayload.sweep import chunk_path

PAGE = 4096   # tmpfs counts whole pages of each file


def _mount(where: Path, options: str) -> None:
    where.mkdir(exist_ok=True)
    try:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)],
                              capture_output=True, text=True)
    except FileNotFoundError:
        pytest.skip("no mount command")
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")


class Disk:
    """A 1 MiB tmpfs at ``root``, filled up to ``leave(n)`` bytes by a file of zeros."""

    def __init__(self, root: Path):
        self.root = root
        self.filler = root / "filler"

    def free(self) -> int:
        st = os.statvfs(self.root)
        return st.f_bavail * st.f_frsize

    def leave(self, n: int) -> None:
        """Fill the disk so that ``n`` bytes (whole pages) are left."""
        with open(self.filler, "ab") as fh:
            fh.write(bytes(self.free() - n))

    def give_back(self) -> None:
        self.filler.unlink()


@pytest.fixture
def disk(tmp_path):
    root = tmp_path / "disk"
    _mount(root, "size=1m")
    yield Disk(root)
    subprocess.run(["umount", "-l", str(root)], check=True)


def _pages(*paths: Path) -> int:
    """Bytes the files take on a tmpfs."""
    return sum(math.ceil(p.stat().st_size / PAGE) * PAGE for p in paths)


def _one_line_exit_2(capsys, argv: list[str]) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("quadpayload: error: --out ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err


def _leftovers(folder: Path) -> list[str]:
    """Temporary files and the lock file anywhere under ``folder``."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                  if p.name.endswith(".tmp") or p.name == LOCK)


RUN = ["run", "paper-smc-unknown", "--set", "sim.t_final=0.2", "--quiet", "--out"]


@pytest.mark.parametrize("before", ["whole", "new"])
def test_a_run_onto_a_full_disk_exits_2_and_its_rerun_completes(disk, capsys, before):
    """Fills: the disk, leaving 16 KiB, less than result.nc (about 66 kB), into a folder that
    holds a whole run (``whole``: netCDF fails midway), or leaving only the lock file's page
    for a new folder (``new``: netCDF cannot start the file). Compares: exit 2 with one line
    naming result.nc and the full disk, no temporary file, the folder refused as a result (a
    whole run's manifest went first) or without result.nc; with the space given back, the same
    command writes a whole run."""
    out = disk.root / "run"
    if before == "whole":
        assert main([*RUN, str(out)]) == 0
        load_result(out)
        capsys.readouterr()
    disk.leave(4 * PAGE if before == "whole" else PAGE)
    err = _one_line_exit_2(capsys, [*RUN, str(out)])
    assert f"cannot write {out / 'result.nc'}: No space left on device" in err
    assert _leftovers(out) == []
    if before == "whole":
        with pytest.raises(ResultError, match="incomplete result folder"):
            load_result(out)
    else:
        assert list(out.iterdir()) == []
    disk.give_back()
    assert main([*RUN, str(out)]) == 0
    assert load_result(out).attrs["status"] == "completed" and _leftovers(out) == []


SWEEP = {"name": "full-disk", "base": "paper-smc-unknown", "controllers": ["smc_unknown"],
         "set": {"sim.t_final": 0.2}, "vary": {"payload.mass": [0.5, 0.7, 0.9]}}


def test_a_sweep_whose_disk_fills_at_a_chunk_exits_2_and_resumes(disk, tmp_path, capsys):
    """Fills: the disk, leaving room for the sweep's manifest and its first chunk file but not
    its second (sizes from an undisturbed run of the same sweep). Compares: exit 2 with one
    line naming chunk 1 and the full disk, chunk 0 kept, no temporary file and no runs.parquet;
    with the space given back, the same command runs the two other chunks and its runs.parquet
    equals the undisturbed run's."""
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump(SWEEP))
    argv = ["sweep", str(sweep), "--chunk-size", "1", "--workers", "1", "--quiet",
            "--no-plots", "--out"]
    whole = tmp_path / "whole"
    assert main([*argv, str(whole)]) == 0
    capsys.readouterr()
    out = disk.root / "sweep"
    disk.leave(PAGE + _pages(whole / "sweep.json", whole / "sweep.yaml", chunk_path(whole, 0))
               + PAGE)   # the lock file's page, then less than a chunk
    assert _pages(chunk_path(whole, 1)) > PAGE
    err = _one_line_exit_2(capsys, [*argv, str(out)])
    assert f"cannot write {chunk_path(out, 1)}: No space left on device" in err
    assert "run the same command again to continue" in err
    assert chunk_path(out, 0).is_file() and not chunk_path(out, 1).exists()
    assert _leftovers(out) == [] and not (out / "runs.parquet").exists()
    disk.give_back()
    assert main([*argv, str(out)]) == 0
    assert "2 chunks run, 1 already done" in capsys.readouterr().out
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"),
                                  pd.read_parquet(whole / "runs.parquet"))
    assert _leftovers(out) == []


# the study of tests/test_field_study.py's end-to-end check, on one axis: 4 runs, 2 chunks
TINY = {"repetitions": 2, "t_final": 3.0}
STUDY = ["study", "field", "--axes", "nominal", "--controllers", "smc-unknown,smc-unknown-st",
         "--chunk-size", "2", "--workers", "1", "--quiet", "--no-report", "--out"]


@pytest.fixture
def tiny_study(monkeypatch):
    """``quadpayload study field`` plans TINY's repetitions and run length."""
    import quadpayload.study.field.plan as field_plan

    real = field_plan.plan_field
    monkeypatch.setattr(field_plan, "plan_field", lambda *a, **k: real(*a, **k, **TINY))


@pytest.mark.slow   # three small studies, two of them with their figures (about 5 s each)
@pytest.mark.parametrize("where", ["chunk", "tables"])
def test_a_study_whose_disk_fills_exits_2_and_resumes(disk, tmp_path, capsys, tiny_study,
                                                      where):
    """Fills: the disk, leaving room for the study's manifest and its first chunk only
    (``chunk``), or for every chunk but not its tables and figures (``tables``). Compares: exit
    2 with one line naming the full disk, the chunks written kept, no temporary file and no
    leaderboard; with the space given back, the same command completes, and its
    leaderboard.csv and overall.csv equal those of an undisturbed run."""
    whole = tmp_path / "whole"
    assert main([*STUDY, str(whole)]) == 0
    capsys.readouterr()
    out = disk.root / "study"
    kept = [chunk_path(whole, 0)] if where == "chunk" else [chunk_path(whole, 0),
                                                            chunk_path(whole, 1)]
    disk.leave(PAGE + _pages(whole / "sweep.json", whole / "sweep.yaml", *kept) + PAGE)
    err = _one_line_exit_2(capsys, [*STUDY, str(out)])
    assert "No space left on device" in err and "run the same command again" in err
    if where == "chunk":
        assert f"cannot write {chunk_path(out, 1)}" in err
    assert [chunk_path(out, i).is_file() for i in range(2)] == [True, where == "tables"]
    assert _leftovers(out) == [] and not (out / "leaderboard.csv").exists()
    disk.give_back()
    assert main([*STUDY, str(out)]) == 0
    for name in ("leaderboard.csv", "overall.csv"):
        assert (out / name).read_text() == (whole / name).read_text()
    assert _leftovers(out) == []


@pytest.fixture
def read_only(tmp_path):
    """An existing folder that this process cannot write: on a tmpfs remounted read-only as
    root (EROFS), without write permission otherwise (EACCES)."""
    if os.geteuid() != 0:
        folder = tmp_path / "read-only"
        folder.mkdir()
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    root = tmp_path / "ro"
    _mount(root, "size=64k")
    (root / "out").mkdir()
    subprocess.run(["mount", "-o", "remount,ro", str(root)], check=True)
    yield root / "out"
    subprocess.run(["umount", "-l", str(root)], check=True)


@pytest.mark.parametrize("argv", [RUN, ["sweep", "SWEEP", "--quiet", "--out"],
                                  ["study", "field", "--quiet", "--out"]],
                         ids=["run", "sweep", "study"])
def test_a_read_only_out_folder_exits_2_before_anything_runs(read_only, tmp_path, capsys,
                                                             no_simulation, argv):
    """Makes read-only: the existing --out folder (a read-only filesystem as root). Compares:
    ``run``, ``sweep`` and ``study`` exit 2 with one line naming the folder and the reason
    before anything runs (a simulation fails the test), and a new folder inside it too."""
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump(SWEEP))
    argv = [str(sweep) if a == "SWEEP" else a for a in argv]
    reason = "Read-only file system" if os.geteuid() == 0 else "Permission denied"
    err = _one_line_exit_2(capsys, [*argv, str(read_only)])
    assert f"--out {read_only}: cannot write in the folder: {reason}" in err
    err = _one_line_exit_2(capsys, [*argv, str(read_only / "new")])
    assert f"--out {read_only / 'new'}: cannot create the folder: {reason}" in err
    assert list(read_only.iterdir()) == []
