"""The command line's frame: the ``quadpayload`` parser, :func:`main`, the exit codes, the
one-line errors and the interrupt handling. Each command lives in its own module of
:mod:`quadpayload.cli` (``run``, ``scenarios``, ``show``, ``reproduce``, ``plot``, ``export``,
``sweep``, ``study``, ``tune``, ``keys``, ``animate``, ``view``); its shared arguments in
:mod:`quadpayload.cli.arguments`.

Exit codes: 0 success; 1 the simulation diverged (its files are still written); 2 bad input
(an invalid scenario, a bad argument, an unwritable output folder), with one line on stderr
that starts ``quadpayload: error:``; 3 an internal error (a bug: one line, the traceback in a
log file, or shown with ``quadpayload --debug``); 130 interrupted.

A command is two small functions in a module of its own: ``add_<name>(commands)``, which
builds its parser, and the command function, which it sets as ``func``::

    def add_plot(commands):
        p = commands.add_parser("plot", help="figures of a result")
        p.add_argument("result")
        p.set_defaults(func=cmd_plot)

    def cmd_plot(args) -> int:
        from quadpayload.viz.run_figures import write_run_figures   # the library, when it runs
        ...
        return EXIT_OK

The package's own commands are listed in :func:`_builtin_commands`; a command from elsewhere is
added with :func:`register_command` before :func:`main` runs. A command reports bad input by
raising :class:`~quadpayload.ScenarioError` or :class:`CliError`; :func:`main` turns either
into the one-line message and exit code 2.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Callable
from typing import Any, NoReturn

# Nothing heavy at module level, here or in a command's module: building the parser (``--help``)
# must stay fast, so every command imports what it needs (pydantic, numba, xarray, matplotlib,
# ...) inside its command function.

PROG = "quadpayload"
EXIT_OK, EXIT_DIVERGED, EXIT_USAGE, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class CliError(Exception):
    """Bad input found by a command (not by the scenario schema): exit code 2."""


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose usage errors become :class:`CliError` (one line, no usage
    block, no ``SystemExit`` out of :func:`main`)."""

    def error(self, message: str) -> NoReturn:
        raise CliError(f"{message} (see '{self.prog} --help')")


class _VersionAction(argparse.Action):
    """``--version``: looks the version up only when asked (``importlib.metadata`` is slow)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show program's version number and exit"):
        super().__init__(option_strings=option_strings, dest=dest, default=default, nargs=0,
                         help=help)

    def __call__(self, parser, namespace, values, option_string=None) -> NoReturn:
        from importlib.metadata import PackageNotFoundError, version

        try:
            number = version("quadpayload")
        except PackageNotFoundError:  # running from a source tree
            number = "0+unknown"
        parser._print_message(f"{parser.prog} {number}\n", sys.stdout)
        parser.exit()


def _usage_errors() -> tuple[type[Exception], ...]:
    """The exceptions :func:`main` reports as bad input. A :class:`~quadpayload.ScenarioError`
    can only have been raised once :mod:`quadpayload.config.scenario` (pydantic) was imported,
    a broken plugin's error once :mod:`quadpayload.core.plugins` was."""
    errors = [CliError]
    for module, name in (("quadpayload.config.scenario", "ScenarioError"),
                         ("quadpayload.core.plugins", "PluginError")):
        if module in sys.modules:
            errors.append(getattr(sys.modules[module], name))
    return tuple(errors)


def one_line(message: str) -> str:
    """A possibly multi-line message (e.g. a :class:`ScenarioError`) as one line."""
    return "; ".join(part.strip() for part in str(message).splitlines() if part.strip())


def error_line(message: str) -> str:
    return f"{PROG}: error: {one_line(message)}"


# --- parser and entry point ------------------------------------------------------------------

# commands added with register_command, after the package's own
_COMMANDS: list[Callable[[Any], None]] = []


def register_command(adder: Callable[[Any], None]) -> Callable[[Any], None]:
    """Add a command: ``adder(commands)`` calls ``commands.add_parser(...)`` and sets
    ``func=<callable(args) -> int>`` on it. Usable as a decorator."""
    if adder not in _COMMANDS:
        _COMMANDS.append(adder)
    return adder


def _builtin_commands() -> list[Callable[[Any], None]]:
    """The package's own commands, in the order ``--help`` lists them. Imported here, not at
    the top, because their modules import this one (the exit codes, :class:`CliError`)."""
    from quadpayload.cli import (
        animate,
        export,
        keys,
        plot,
        reproduce,
        run,
        scenarios,
        show,
        study,
        sweep,
        tune,
        view,
    )

    return [run.add_run, scenarios.add_scenarios, show.add_show, reproduce.add_reproduce,
            plot.add_plot, export.add_export, sweep.add_sweep, study.add_study, tune.add_tune,
            keys.add_keys,
            animate.add_animate, view.add_view]


def build_parser() -> argparse.ArgumentParser:
    """The ``quadpayload`` parser with every registered command."""
    parser = _Parser(prog=PROG, description="N quadrotors carrying a suspended payload: "
                                            "simulate the paper's controllers and a cable plant.")
    parser.add_argument("--version", action=_VersionAction)
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an internal error instead of a log file")
    commands = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND",
                                     parser_class=_Parser)
    for adder in _builtin_commands() + _COMMANDS:
        adder(commands)
    return parser


def _interrupt_once(signum, frame) -> None:
    """SIGINT: one KeyboardInterrupt; a second Ctrl-C during the clean-up is ignored, so it
    cannot escape as an uncaught interrupt."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (see the module docstring)."""
    import threading

    own = (threading.current_thread() is threading.main_thread()
           and signal.getsignal(signal.SIGINT) is signal.default_int_handler)
    if own:
        signal.signal(signal.SIGINT, _interrupt_once)
    try:
        return _main(argv)
    finally:
        if own:
            signal.signal(signal.SIGINT, signal.default_int_handler)


def _main(argv: list[str] | None) -> int:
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
    except _usage_errors() as exc:  # evaluated only once something was raised
        print(error_line(str(exc)), file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. 'quadpayload show ... | head'
        sys.stderr.close()
        return EXIT_OK
    except Exception as exc:  # not bad input, not a divergence: a bug
        if "--debug" in (sys.argv[1:] if argv is None else argv):
            raise
        return _internal_error(exc)


def _internal_error(exc: Exception) -> int:
    """One line naming the error as a bug; the traceback goes to a log file."""
    import tempfile
    import traceback

    fd, log = tempfile.mkstemp(prefix="quadpayload-error-", suffix=".log")
    with os.fdopen(fd, "w") as fh:
        traceback.print_exception(exc, file=fh)
    print(f"{PROG}: internal error (a bug, please report it): {type(exc).__name__}: "
          f"{one_line(str(exc))[:200]}; traceback in {log}", file=sys.stderr)
    return EXIT_INTERNAL


def _command_names(parser: argparse.ArgumentParser) -> list[str]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return list(action.choices)
    return []



if __name__ == "__main__":
    sys.exit(main())
