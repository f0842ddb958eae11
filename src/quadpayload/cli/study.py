"""``quadpayload study field --out DIR``: the Monte Carlo field study (every controller under
every condition axis, paired draws) with its leaderboard, figures and report
(quadpayload.study.field.study, docs/field-study.md); ``quadpayload study stress --out DIR``:
each controller pushed along each continuous condition until it fails
(quadpayload.study.stress)."""

from __future__ import annotations

import argparse

from quadpayload.cli.app import EXIT_OK, CliError
from quadpayload.cli.arguments import (
    CHUNKS_KEPT,
    add_chunked_run_arguments,
    make_out_folder,
    non_negative_int,
    positive_float,
    positive_int,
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
                    "report.md / report.html. 'study stress' pushes every controller along "
                    "each continuous condition until it fails (bisection on paired draws) and "
                    "writes DIR/stress.csv, stress.md and stress.png / .svg.")
    p.add_argument("which", choices=("field", "stress"),
                   help="field: the leaderboard study; stress: the largest level of each "
                        "continuous condition at which each controller still succeeds in at "
                        "least half of the paired draws, by bisection")
    add_chunked_run_arguments(p)
    sizes = "; ".join(f"{name}: {size.repetitions} repetitions per cell of {size.t_final:g} s"
                      for name, size in SIZES.items())
    p.add_argument("--size", choices=tuple(SIZES), default=None,
                   help=f"{sizes} (default: small, minutes on 2 cores; full is for a Dask "
                        f"cluster)")
    p.add_argument("--seed", type=int, default=1, help="the study's seed (default 1)")
    p.add_argument("--controllers", type=_labels, default=None, metavar="A,B",
                   help="only these controllers: study labels (e.g. nsmc,geometric) or any "
                        "registered controller kind, a plug-in's included")
    p.add_argument("--axes", type=_labels, default=None, metavar="A,B",
                   help="only these condition axes (e.g. nominal,wind); payload (the point mass "
                        "against the rigid box) runs only when named")
    p.add_argument("--gains", choices=("tuned", "default"), default="tuned",
                   help="tuned (default): every controller with a shipped tuned gain set runs "
                        "twice on the same draws, with its hand-set and its tuned gains "
                        "(docs/tuning.md); default: the hand-set gains only")
    p.add_argument("--policy", action="append", default=None, metavar="SPEC",
                   help="add a learned policy as a contestant (repeatable): a saved policy "
                        "(.json, quadpayload.envs.policy.LinearPolicy.save) or "
                        "module:attribute; it runs through the environment on the same draws "
                        "(docs/learning.md)")
    p.add_argument("--no-report", action="store_true", help="skip report.md / report.html")
    stress = p.add_argument_group("stress only")
    stress.add_argument("--conditions", type=_labels, default=None, metavar="A,B",
                        help="only these conditions (turbulence, wind, payload_mass, mismatch, "
                             "noise, delay; default: all)")
    stress.add_argument("--repetitions", type=positive_int, default=None, metavar="R",
                        help="paired draws per level (default 8)")
    stress.add_argument("--steps", type=non_negative_int, default=None, metavar="S",
                        help="bisection steps after the range's ends (default 5)")
    stress.add_argument("--t-final", type=positive_float, default=None, metavar="T",
                        help="seconds per run (default 60)")
    p.set_defaults(func=cmd_study)


# the options of one study that the other does not take
_STRESS_ONLY = ("conditions", "repetitions", "steps", "t_final")
_FIELD_ONLY = ("size", "axes", "show_run", "chunk_size", "policy")


def _refuse_foreign(args: argparse.Namespace) -> None:
    foreign = _FIELD_ONLY if args.which == "stress" else _STRESS_ONLY
    given = [f"--{name.replace('_', '-')}" for name in foreign
             if getattr(args, name) is not None]
    if args.which == "stress" and args.no_report:
        given.append("--no-report")
    if given:
        raise CliError(f"study {args.which}: {', '.join(given)} is an option of the other "
                       f"study; allowed here: see 'quadpayload study --help'")


def cmd_study(args: argparse.Namespace) -> int:
    _refuse_foreign(args)
    if args.which == "stress":
        return cmd_stress(args)
    from quadpayload.study.field.plan import plan_field
    from quadpayload.study.field.study import run_field_study
    from quadpayload.sweep import SweepError

    try:
        plan = plan_field(args.size or "small", args.seed, controllers=args.controllers,
                          axes_kept=args.axes, gains=args.gains,
                          policies=tuple(args.policy or ()))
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


def cmd_stress(args: argparse.Namespace) -> int:
    from quadpayload.study.stress.plan import plan_stress
    from quadpayload.study.stress.study import run_stress
    from quadpayload.sweep import SweepError

    given = {k: getattr(args, k) for k in ("repetitions", "steps", "t_final")
             if getattr(args, k) is not None}
    try:
        plan = plan_stress(args.seed, controllers=args.controllers, conditions=args.conditions,
                           gains=args.gains, **given)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.out is None:
        raise CliError("study stress: --out DIR is required")
    make_out_folder(args.out)
    try:
        with writing_out(args.out, CHUNKS_KEPT):
            outcome = run_stress(plan, args.out, scheduler=args.scheduler,
                                 workers=args.workers, progress=not args.quiet)
    except SweepError as exc:
        raise CliError(str(exc)) from None
    print(f"stress     {len(outcome.runs)} runs in {outcome.rounds} rounds, "
          f"{outcome.wall_time_s:.1f} s")
    report = outcome.files["report"].read_text().split("\n\n")
    print()
    print(next(block for block in report if block.startswith("| controller")))
    print()
    for path in outcome.files.values():
        print(f"written    {path}")
    return EXIT_OK
