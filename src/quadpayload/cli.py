"""Command line: ``quadpayload run | scenarios | show``. Thin: parse, call the library, print.

Exit codes: 0 success; 1 the simulation diverged (its files are still written); 2 bad input
(an invalid scenario, a bad argument, an unwritable output folder), with one line on stderr
that starts ``quadpayload: error:``; 130 interrupted.

Adding a command (``reproduce``, ``plot``, ``export``, ``sweep``) takes two small functions and
one registration, in this module or in another one imported before :func:`main` runs::

    def _add_plot(commands):
        p = commands.add_parser("plot", help="figures of a result")
        p.add_argument("result")
        p.set_defaults(func=_cmd_plot)

    def _cmd_plot(args) -> int:
        ...
        return 0

    register_command(_add_plot)

A command reports bad input by raising :class:`~quadpayload.ScenarioError` or :class:`CliError`;
:func:`main` turns either into the one-line message and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

from .scenario import ScenarioError, load_scenario, parse_overrides, scenario_yaml, shipped_ids

PROG = "quadpayload"
EXIT_OK, EXIT_DIVERGED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class CliError(Exception):
    """Bad input found by a command (not by the scenario schema): exit code 2."""


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose usage errors become :class:`CliError` (one line, no usage
    block, no ``SystemExit`` out of :func:`main`)."""

    def error(self, message: str) -> NoReturn:
        raise CliError(f"{message} (see '{self.prog} --help')")


def one_line(message: str) -> str:
    """A possibly multi-line message (e.g. a :class:`ScenarioError`) as one line."""
    return "; ".join(part.strip() for part in str(message).splitlines() if part.strip())


def error_line(message: str) -> str:
    return f"{PROG}: error: {one_line(message)}"


# --- shared arguments ------------------------------------------------------------------------

def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """``SCENARIO`` and repeatable ``--set KEY=VALUE``, as every scenario command takes them."""
    parser.add_argument("scenario", metavar="SCENARIO",
                        help="a shipped id (see 'quadpayload scenarios') or a YAML file")
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="override a field by its dotted key, value parsed as YAML "
                             "(e.g. --set controller.eta=[5,5,5,5]); may repeat")


def scenario_from_args(args: argparse.Namespace):
    """The validated scenario named by :func:`add_scenario_arguments`' arguments."""
    return load_scenario(args.scenario, parse_overrides(args.overrides))


# --- run -------------------------------------------------------------------------------------

def _add_run(commands) -> None:
    p = commands.add_parser("run", help="simulate one scenario and save result.nc + metrics.json",
                            description="Simulate one scenario; write result.nc and metrics.json "
                                        "into --out. Exit code 1 if the run diverged.")
    add_scenario_arguments(p)
    p.add_argument("--out", required=True, metavar="DIR", type=Path,
                   help="folder for result.nc and metrics.json (created if missing)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_run)


def _cmd_run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    out: Path = args.out
    try:  # before the simulation, so that a bad --out does not cost a run
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CliError(f"--out {out}: cannot create the folder: {exc.strerror or exc}") from None

    from .simulation import simulate

    result = simulate(scenario, progress=not args.quiet)
    try:
        written = result.save(out)
    except OSError as exc:
        raise CliError(f"--out {out}: cannot write the results: {exc}") from None
    metrics = json.loads(written[1].read_text())
    print(run_summary(scenario.name, result.message, result.wall_time_s,
                      float(result.time[-1]) if result.time.size else 0.0, written, metrics))
    if not result.completed:
        print(result.message, file=sys.stderr)
        return EXIT_DIVERGED
    return EXIT_OK


def run_summary(name: str, message: str, wall_time_s: float, t_end_s: float,
                written: tuple[Path, ...], metrics: dict[str, Any]) -> str:
    """The few lines ``quadpayload run`` prints: status, time, files, steady errors per quad."""
    lines = [f"scenario   {name}",
             f"status     {message}",
             f"wall time  {wall_time_s:.2f} s for {t_end_s:.2f} s simulated"]
    lines += [f"{'written' if k == 0 else '':<10} {path}" for k, path in enumerate(written)]
    quads = metrics.get("quads", [])
    if quads:
        lines.append(f"steady error [m] {'x':>10} {'y':>10} {'z':>10}")
        for q in quads:
            e = q["steady_error_m"]
            lines.append(f"  quad {q['quad']:<10d}" + "".join(f" {e[a]:>+10.4f}" for a in "xyz"))
    return "\n".join(lines)


# --- scenarios -------------------------------------------------------------------------------

def _add_scenarios(commands) -> None:
    p = commands.add_parser("scenarios", help="list the shipped scenario ids",
                            description="List the shipped scenario ids with their description.")
    p.set_defaults(func=_cmd_scenarios)


def _cmd_scenarios(args: argparse.Namespace) -> int:
    ids = shipped_ids()
    width = max(map(len, ids), default=0)
    for sid in ids:
        print(f"{sid:<{width}}  {load_scenario(sid).description}".rstrip())
    return EXIT_OK


# --- show ------------------------------------------------------------------------------------

def _add_show(commands) -> None:
    p = commands.add_parser("show", help="print the fully resolved scenario as YAML",
                            description="Print the scenario with extends and --set resolved and "
                                        "every default filled in, as YAML that loads back.")
    add_scenario_arguments(p)
    p.set_defaults(func=_cmd_show)


def _cmd_show(args: argparse.Namespace) -> int:
    print(scenario_yaml(scenario_from_args(args)), end="")
    return EXIT_OK


# --- parser and entry point ------------------------------------------------------------------

_COMMANDS: list[Callable[[Any], None]] = [_add_run, _add_scenarios, _add_show]


def register_command(adder: Callable[[Any], None]) -> Callable[[Any], None]:
    """Add a command: ``adder(commands)`` calls ``commands.add_parser(...)`` and sets
    ``func=<callable(args) -> int>`` on it. Usable as a decorator."""
    if adder not in _COMMANDS:
        _COMMANDS.append(adder)
    return adder


def build_parser() -> argparse.ArgumentParser:
    """The ``quadpayload`` parser with every registered command."""
    from .results import package_version

    parser = _Parser(prog=PROG, description="N quadrotors carrying a suspended payload: "
                                            "simulate the paper's controllers and a cable plant.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    commands = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND",
                                     parser_class=_Parser)
    for adder in _COMMANDS:
        adder(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (see the module docstring)."""
    parser = build_parser()
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help, --version
            return exc.code if isinstance(exc.code, int) else EXIT_OK
        func = getattr(args, "func", None)
        if func is None:
            raise CliError(f"choose a command: {', '.join(_command_names(parser))} "
                           f"(see '{PROG} --help')")
        return int(func(args))
    except (ScenarioError, CliError) as exc:
        print(error_line(str(exc)), file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. 'quadpayload show ... | head'
        sys.stderr.close()
        return EXIT_OK


def _command_names(parser: argparse.ArgumentParser) -> list[str]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return list(action.choices)
    return []



# --- sweep (quadpayload.sweep: batched Monte Carlo and parameter sweeps) ----------------------

def _sweep_count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text}")
    return value


def _add_sweep(commands) -> None:
    p = commands.add_parser(
        "sweep", help="run a parameter sweep / Monte Carlo study (locally or on Dask)",
        description="Run every run of a sweep file (base scenario, varied parameters, "
                    "controllers, seed; see examples/sweeps/) on the batch kernel, on all local "
                    "cores or, with --scheduler, on a Dask cluster. Writes DIR/chunks/ as it "
                    "goes (run it again to continue an interrupted sweep), then DIR/runs.parquet "
                    "(one row per run), DIR/summary.csv, DIR/figures/*.png, and prints the "
                    "median and 95th percentile of each headline metric per controller. "
                    "Diverged runs are rows with their status (exit code 0).")
    p.add_argument("sweep", metavar="SWEEP.yaml", type=Path, help="the sweep file")
    p.add_argument("--out", metavar="DIR", type=Path, default=None,
                   help="output folder (required unless --show-run)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="Dask scheduler address, e.g. tcp://host:8786 (default: in-process)")
    p.add_argument("--workers", type=_sweep_count, default=None, metavar="N",
                   help="threads per chunk (default: all cores of the machine running it)")
    p.add_argument("--chunk-size", type=_sweep_count, default=None, metavar="C",
                   help="runs per chunk file (default: 32); keep it when resuming")
    p.add_argument("--show-run", type=int, default=None, metavar="K",
                   help="print run K's fully resolved scenario (YAML for 'quadpayload run') "
                        "and exit")
    p.add_argument("--no-plots", action="store_true", help="skip DIR/figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import SweepError, load_sweep, run_sweep, summary_text

    try:
        plan = load_sweep(args.sweep)
        if args.show_run is not None:
            print(plan.show_run(args.show_run), end="")
            return EXIT_OK
        if args.out is None:
            raise CliError("sweep: --out DIR is required (unless --show-run K)")
        try:
            args.out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise CliError(f"--out {args.out}: cannot create the folder: "
                           f"{exc.strerror or exc}") from None
        outcome = run_sweep(plan, args.out, scheduler=args.scheduler, workers=args.workers,
                            chunk_size=args.chunk_size, progress=not args.quiet,
                            plots=not args.no_plots)
    except SweepError as exc:
        raise CliError(str(exc)) from None
    t = outcome.table
    failed = int((t["status"] != "completed").sum())
    print(f"sweep      {plan.spec.name}: {len(t)} runs ({failed} failed), "
          f"{outcome.chunks_run} chunks run, {outcome.chunks_skipped} already done, "
          f"{outcome.wall_time_s:.1f} s")
    print()
    print(summary_text(outcome.summary))
    print()
    for path in outcome.files.values():
        print(f"written    {path}")
    if outcome.figures:
        print(f"figures    {args.out / 'figures'} ({len(outcome.figures)} files)")
    return EXIT_OK


register_command(_add_sweep)


if __name__ == "__main__":
    sys.exit(main())
