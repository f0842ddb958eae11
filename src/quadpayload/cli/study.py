"""``quadpayload study field --out DIR``: the Monte Carlo field study (every controller under
every condition axis, paired draws) with its leaderboard, figures and report
(quadpayload.study.field.study, docs/field-study.md)."""

from __future__ import annotations

import argparse

from quadpayload.cli.app import EXIT_OK, CliError
from quadpayload.cli.arguments import (
    CHUNKS_KEPT,
    add_chunked_run_arguments,
    make_out_folder,
    writing_out,
)


def _labels(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(",") if t.strip())


def add_study(commands) -> None:
    from quadpayload.study.field.sizes import SIZES  # plain data: --help stays fast

    p = commands.add_parser(
        "study", help="the field study: which controller carries the payload, how reliably",
        description="Run the Monte Carlo field study: every controller in its recommended "
                    "configuration, one condition axis varied at a time (payload mass, model "
                    "mismatch, wind, sensing, a rotor fault, N, the trajectory), paired draws. "
                    "Writes DIR/chunks/ as it goes (run it again to continue), then "
                    "DIR/runs.parquet, leaderboard.csv, overall.csv, worst.csv, figures/ and "
                    "report.md / report.html.")
    p.add_argument("which", choices=("field",), help="the study (field)")
    add_chunked_run_arguments(p)
    sizes = "; ".join(f"{name}: {size.repetitions} repetitions per cell of {size.t_final:g} s"
                      for name, size in SIZES.items())
    p.add_argument("--size", choices=tuple(SIZES), default="small",
                   help=f"{sizes} (default: small, minutes on 2 cores; full is for a Dask "
                        f"cluster)")
    p.add_argument("--seed", type=int, default=1, help="the study's seed (default 1)")
    p.add_argument("--controllers", type=_labels, default=None, metavar="A,B",
                   help="only these controllers: study labels (e.g. nsmc,geometric) or any "
                        "registered controller kind, a plug-in's included")
    p.add_argument("--axes", type=_labels, default=None, metavar="A,B",
                   help="only these condition axes (e.g. nominal,wind)")
    p.add_argument("--gains", choices=("tuned", "default"), default="tuned",
                   help="tuned (default): every controller with a shipped tuned gain set runs "
                        "twice on the same draws, with its hand-set and its tuned gains "
                        "(docs/tuning.md); default: the hand-set gains only")
    p.add_argument("--no-report", action="store_true", help="skip report.md / report.html")
    p.set_defaults(func=cmd_study)


def cmd_study(args: argparse.Namespace) -> int:
    from quadpayload.study.field.plan import plan_field
    from quadpayload.study.field.study import run_field_study
    from quadpayload.sweep import SweepError

    try:
        plan = plan_field(args.size, args.seed, controllers=args.controllers,
                          axes_kept=args.axes, gains=args.gains)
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
        with writing_out(args.out, CHUNKS_KEPT):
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
        from quadpayload.study.field.summary import leaderboard_text, read_tables

        print()
        print(leaderboard_text(*read_tables(outcome.files["overall"].parent)))
        print()
    for path in outcome.files.values():
        print(f"written    {path}")
    return EXIT_OK
