"""``quadpayload sweep SWEEP.yaml --out DIR``: a parameter sweep or Monte Carlo study on the
batch kernel, in-process or on a Dask cluster (quadpayload.sweep)."""

from __future__ import annotations

import argparse
from pathlib import Path

from quadpayload.cli.app import EXIT_OK, CliError
from quadpayload.cli.arguments import (
    CHUNKS_KEPT,
    add_chunked_run_arguments,
    make_out_folder,
    writing_out,
)


def add_sweep(commands) -> None:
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
    add_chunked_run_arguments(p)
    p.add_argument("--no-plots", action="store_true", help="skip DIR/figures")
    p.set_defaults(func=cmd_sweep)


def cmd_sweep(args: argparse.Namespace) -> int:
    from quadpayload.sweep import SweepError, load_sweep, run_sweep, summary_text

    try:
        plan = load_sweep(args.sweep)
        if args.show_run is not None:
            print(plan.show_run(args.show_run), end="")
            return EXIT_OK
        if args.out is None:
            raise CliError("sweep: --out DIR is required (unless --show-run K)")
        make_out_folder(args.out)
        with writing_out(args.out, CHUNKS_KEPT):
            outcome = run_sweep(plan, args.out, scheduler=args.scheduler,
                                workers=args.workers, chunk_size=args.chunk_size,
                                progress=not args.quiet, plots=not args.no_plots)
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
