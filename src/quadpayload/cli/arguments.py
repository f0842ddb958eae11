"""Arguments that several commands share: the scenario with its ``--set`` overrides, an output
folder, a result file, positive numbers and figure formats, each parsed or checked once here."""

from __future__ import annotations

import argparse
from contextlib import contextmanager
from pathlib import Path

from quadpayload.cli.app import CliError

FIGURE_FORMATS = ("png", "pdf", "svg")


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """``SCENARIO`` and repeatable ``--set KEY=VALUE``, as every scenario command takes them."""
    parser.add_argument("scenario", metavar="SCENARIO",
                        help="a shipped id (see 'quadpayload scenarios') or a YAML file")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="override a field by its dotted key (see 'quadpayload keys'), "
                             "value parsed as YAML (e.g. --set controller.eta=[5,5,5,5]); "
                             "may repeat")


def scenario_from_args(args: argparse.Namespace):
    """The validated scenario named by :func:`add_scenario_arguments`' arguments."""
    from quadpayload.config.scenario import load_scenario, parse_overrides

    return load_scenario(args.scenario, parse_overrides(args.overrides))


def add_chunked_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of a command that runs many runs in resumable chunks (``sweep``,
    ``study``): ``--out``, ``--scheduler``, ``--workers``, ``--chunk-size``, ``--show-run``,
    ``--quiet``."""
    parser.add_argument("--out", metavar="DIR", type=out_path, default=None,
                        help="output folder (required unless --show-run)")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="Dask scheduler address, e.g. tcp://host:8786 (default: "
                             "in-process)")
    parser.add_argument("--workers", type=positive_int, default=None, metavar="N",
                        help="threads per chunk (default: all cores of the machine running it)")
    parser.add_argument("--chunk-size", type=positive_int, default=None, metavar="C",
                        help="runs per chunk file (default: 32); keep it when resuming")
    parser.add_argument("--show-run", type=int, default=None, metavar="K",
                        help="print run K's fully resolved scenario (YAML for 'quadpayload "
                             "run') and exit")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


# after the message of a failed write of a chunked command: what it kept
CHUNKS_KEPT = "; the chunks written so far are kept: run the same command again to continue"


def out_path(text: str) -> Path:
    """An ``--out`` path; an empty one (which would mean the current folder) is refused."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path; name the output folder")
    return Path(text)


def out_file(*suffixes: str):
    """An ``--out`` file type whose name must end in one of ``suffixes`` (the first names the
    kind in the message), for ``argparse``'s ``type=``."""
    def parse(text: str) -> Path:
        path = out_path(text)
        if path.suffix.lower() not in suffixes:
            raise argparse.ArgumentTypeError(
                f"the file name ends in {' or '.join(suffixes)}, got {text!r}")
        return path
    return parse


def make_out_folder(out: Path) -> None:
    """Create the ``--out`` folder (and its parents) before any work, so that a bad one does not
    cost a run."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"--out {out}: cannot create the folder: {exc.strerror or exc}") from None


@contextmanager
def writing_out(out: Path, hint: str = ""):
    """Hold the ``--out`` folder's writer lock (:mod:`quadpayload.sim.lock`) around a command's
    work, taken before anything runs. A folder another process is writing, one that cannot be
    written (read-only, no permission) and a write that fails (a full disk) are each one line,
    exit code 2; ``hint`` follows the message of a failed write."""
    from quadpayload.sim.lock import FolderBusy, folder_lock

    try:
        with folder_lock(out):
            yield
    except FolderBusy as exc:
        raise CliError(f"--out {exc}") from None
    except BrokenPipeError:   # stdout or stderr closed: main's, not the folder's
        raise
    except OSError as exc:
        where = "in the folder" if exc.filename in (None, str(out)) else exc.filename
        raise CliError(f"--out {out}: cannot write {where}: {exc.strerror or exc}"
                       f"{hint}") from None


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


def non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def figure_formats(text: str) -> tuple[str, ...]:
    """``--formats png,pdf``: a comma-separated subset of :data:`FIGURE_FORMATS`."""
    fmts = tuple(f.strip().lower() for f in text.split(",") if f.strip())
    bad = [f for f in fmts if f not in FIGURE_FORMATS]
    if not fmts or bad:
        raise argparse.ArgumentTypeError(f"formats are a comma-separated subset of "
                                         f"{', '.join(FIGURE_FORMATS)}; got {text!r}")
    return fmts


def open_run(path: Path):
    """The dataset of a run named on the command line by its folder (the ``--out`` of 'run', a
    run folder of 'reproduce') or by its ``result.nc``."""
    if path.is_dir():
        if not (path / "result.nc").is_file():
            raise CliError(f"{path}: not a run folder (no result.nc in it)")
        path = path / "result.nc"
    return open_result(path)


def open_result(path: Path):
    """The dataset of a ``result.nc`` named on the command line; a missing, unreadable or
    foreign file is bad input."""
    from quadpayload.sim.store import ResultError, load_result

    if not path.is_file():
        raise CliError(f"{path}: no such file")
    try:
        ds = load_result(path)
    except ResultError as exc:  # temporary, incomplete, foreign or mixed
        raise CliError(str(exc)) from None
    except Exception as exc:  # not a NetCDF file
        raise CliError(f"{path}: cannot read the result: {exc}") from None
    missing = [v for v in ("time", "position", "position_error", "u") if v not in ds]
    if missing or "scenario" not in ds.attrs:
        raise CliError(f"{path}: not a quadpayload result (no {(missing or ['scenario'])[0]})")
    return ds
