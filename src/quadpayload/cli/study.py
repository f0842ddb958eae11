"""``quadpayload study field --out DIR``: the Monte Carlo field study (every controller under
every condition axis, paired draws) with its leaderboard, figures and report
(quadpayload.study.field, docs/field-study.md)."""

from __future__ import annotations

import argparse

from quadpayload.cli.app import EXIT_OK, CliError
from quadpayload.cli.arguments import make_out_folder, out_path, positive_int


def _labels(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(",") if t.strip())


def add_study(commands) -> None:
    from quadpayload.study.field_plan import SIZES

    p = commands.add_parser(
        "study", help="the field study: which controller carries the payload, how reliably",
        description="Run the Monte Carlo field study: every controller in its recommended "
                    "configuration, one condition axis varied at a time (payload mass, model "
                    "mismatch, wind, sensing, a rotor fault, N, the trajectory), paired draws. "
                    "Writes DIR/chunks/ as it goes (run it again to continue), then "
                    "DIR/runs.parquet, leaderboard.csv, overall.csv, worst.csv, figures/ and "
                    "report.md / report.html.")
    p.add_argument("which", choices=("field",), help="the study (field)")
    p.add_argument("--out", metavar="DIR", type=out_path, default=None,
                   help="output folder (required unless --show-run)")
    p.add_argument("--size", choices=tuple(SIZES), default="small",
                   help="small: 1890 runs of 60 s, minutes on 2 cores (default); standard: "
                        "5670 runs of 120 s; full: 18 900 runs of 120 s, for a Dask cluster")
    p.add_argument("--seed", type=int, default=1, help="the study's seed (default 1)")
    p.add_argument("--controllers", type=_labels, default=None, metavar="A,B",
                   help="only these controllers (study labels, e.g. nsmc,geometric)")
    p.add_argument("--axes", type=_labels, default=None, metavar="A,B",
                   help="only these condition axes (e.g. nominal,wind)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="Dask scheduler address, e.g. tcp://host:8786 (default: in-process)")
    p.add_argument("--workers", type=positive_int, default=None, metavar="N",
                   help="threads per chunk (default: all cores of the machine running it)")
    p.add_argument("--chunk-size", type=positive_int, default=None, metavar="C",
                   help="runs per chunk file (default: 32); keep it when resuming")
    p.add_argument("--show-run", type=int, default=None, metavar="K",
                   help="print run K's fully resolved scenario (YAML for 'quadpayload run') "
                        "and exit")
    p.add_argument("--no-report", action="store_true", help="skip report.md / report.html")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_study)


def cmd_study(args: argparse.Namespace) -> int:
    from quadpayload.study.field import run_field_study
    from quadpayload.study.field_plan import plan_field
    from quadpayload.sweep import SweepError

    try:
        plan = plan_field(args.size, args.seed, controllers=args.controllers,
                          axes_kept=args.axes)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.show_run is not None:
        try:
            print(plan.show_run(args.show_run), end="")
        except IndexError as exc:
            raise CliError(f"--show-run: {exc}") from None
        return EXIT_OK
    if args.out is None:
        raise CliError("study: --out DIR is required (unless --show-run K)")
    make_out_folder(args.out)
    try:
        outcome = run_field_study(plan, args.out, scheduler=args.scheduler,
                                  workers=args.workers, chunk_size=args.chunk_size,
                                  progress=not args.quiet, report=not args.no_report)
    except SweepError as exc:
        raise CliError(str(exc)) from None
    runs = outcome.runs
    print(f"study      {plan.name}: {len(runs)} runs ({int(runs['success'].sum())} succeeded), "
          f"{outcome.chunks_run} chunks run, {outcome.chunks_skipped} already done, "
          f"{outcome.wall_time_s:.1f} s")
    if "overall" in outcome.files:
        import pandas as pd

        from quadpayload.study.field_summary import leaderboard_text

        print()
        print(leaderboard_text(pd.read_csv(outcome.files["overall"])))
        print()
    for path in outcome.files.values():
        print(f"written    {path}")
    return EXIT_OK
