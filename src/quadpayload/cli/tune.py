"""``quadpayload tune LABEL|KIND --trials N --out DIR``: a controller's gains searched with Optuna
on training draws of the field conditions, the best judged against the default on held-out
draws (quadpayload.study.tune, docs/tuning.md)."""

from __future__ import annotations

import argparse

from quadpayload.cli.app import EXIT_OK, CliError
from quadpayload.cli.arguments import (
    CHUNKS_KEPT,
    make_out_folder,
    out_path,
    positive_float,
    positive_int,
    writing_out,
)


def _labels(text: str) -> tuple[str, ...]:
    return tuple(t.strip() for t in text.split(",") if t.strip())


def _count(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def add_tune(commands) -> None:
    p = commands.add_parser(
        "tune", help="tune a controller's gains with Optuna on training draws",
        description="Search the keys a controller declares tunable ('quadpayload keys "
                    "--tunable') with Optuna (seeded TPE, or CMA-ES): every trial scored on "
                    "the same training draws of the field conditions (cells x repetitions "
                    "from draws no field study uses), in batches on the batch kernel, here or "
                    "on Dask. The journal in DIR lets a killed tune continue (run it again). "
                    "Writes DIR/best.yaml, trials.parquet, figures/ and report.md with the "
                    "best and the default gains compared on held-out draws.")
    p.add_argument("name", metavar="LABEL|KIND",
                   help="a field-study contestant (e.g. nsmc-tilt-integral) or a registered "
                        "controller kind")
    p.add_argument("--scenario", metavar="ID", default=None,
                   help="tune on this scenario (shipped id or path) instead of the "
                        "contestant's field conditions")
    p.add_argument("--trials", type=_count, required=True, metavar="N",
                   help="the budget: trials (the first is the default gains)")
    p.add_argument("--out", metavar="DIR", type=out_path, required=True,
                   help="output folder (the journal: run again to continue)")
    p.add_argument("--sampler", choices=("tpe", "cmaes"), default="tpe",
                   help="Optuna's sampler (default tpe)")
    p.add_argument("--seed", type=int, default=0,
                   help="the sampler's and the training draws' seed (default 0)")
    p.add_argument("--axes", type=_labels, default=None, metavar="A,B",
                   help="the training cells' condition axes (default: "
                        "nominal,wind,payload_mass,trajectory)")
    p.add_argument("--repetitions", type=positive_int, default=2, metavar="R",
                   help="training draws per cell (default 2)")
    p.add_argument("--t-final", type=positive_float, default=60.0, metavar="S",
                   help="run length [s] (default 60, the small field study's)")
    p.add_argument("--held-out", type=_count, default=2, metavar="R",
                   help="held-out draws per cell for the default-vs-best comparison "
                        "(the field study's seed 1; 0: none; default 2)")
    p.add_argument("--keys", type=_labels, default=None, metavar="A,B",
                   help="only these of the declared keys (below controller., e.g. lambda,eta)")
    p.add_argument("--batch", type=positive_int, default=1, metavar="K",
                   help="trials asked together and run in one batch (default 1)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="Dask scheduler address, e.g. tcp://host:8786 (default: in-process)")
    p.add_argument("--workers", type=positive_int, default=None, metavar="N",
                   help="threads per chunk (default: all cores of the machine running it)")
    p.add_argument("--chunk-size", type=positive_int, default=None, metavar="C",
                   help="runs per chunk file (default: 32); keep it when resuming")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_tune)


def command_line(args: argparse.Namespace, axes: tuple[str, ...]) -> str:
    """The canonical command of this tune (recorded in best.yaml and the report)."""
    parts = ["quadpayload tune", args.name, f"--trials {args.trials}", f"--seed {args.seed}",
             f"--sampler {args.sampler}", f"--axes {','.join(axes)}",
             f"--repetitions {args.repetitions}", f"--t-final {args.t_final:g}",
             f"--held-out {args.held_out}", f"--batch {args.batch}"]
    if args.scenario:
        parts.append(f"--scenario {args.scenario}")
    if args.keys:
        parts.append(f"--keys {','.join(args.keys)}")
    return " ".join(parts) + " --out DIR"


def cmd_tune(args: argparse.Namespace) -> int:
    from quadpayload.study.tune.setup import TRAINING_AXES, make_setup
    from quadpayload.study.tune.tuner import run_tune
    from quadpayload.sweep import SweepError

    axes = args.axes or TRAINING_AXES
    try:
        setup = make_setup(args.name, args.trials, scenario=args.scenario, keys=args.keys,
                           axes=axes, repetitions=args.repetitions, t_final=args.t_final,
                           held_out=args.held_out, sampler=args.sampler, seed=args.seed,
                           batch=args.batch)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    make_out_folder(args.out)
    try:
        with writing_out(args.out, CHUNKS_KEPT):
            outcome = run_tune(setup, args.out, scheduler=args.scheduler,
                               workers=args.workers, chunk_size=args.chunk_size,
                               progress=not args.quiet, command=command_line(args, axes))
    except SweepError as exc:
        raise CliError(str(exc)) from None
    best = outcome.best
    print(f"tune       {setup.contestant.label}: {len(outcome.trials)} of {setup.trials} "
          f"trials finished ({outcome.trials_run} run now), {outcome.wall_time_s:.1f} s")
    if best is not None:
        params = ", ".join(f"{k} = {v:.4g}" for k, v in best["params"].items())
        print(f"best       trial {best['number']}: score {best['score']:.4f} ({params})")
    for path in outcome.files.values():
        print(f"written    {path}")
    return EXIT_OK
