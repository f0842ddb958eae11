"""``quadpayload plot RUN_DIR --out DIR``: every figure that applies to one run
(quadpayload.viz)."""

from __future__ import annotations

import argparse
from pathlib import Path

from quadpayload.cli.app import EXIT_OK, CliError
from quadpayload.cli.arguments import FIGURE_FORMATS, figure_formats, open_run, out_path


def add_plot(commands) -> None:
    p = commands.add_parser("plot", help="redraw the figures of one run",
                            description="Draw every figure that applies to one run (position, "
                                        "attitude errors, inputs, 3D trajectories, surfaces and "
                                        "Lyapunov function, lumped dynamics, network weights, "
                                        "cable tensions) as PNG, PDF and SVG into --out.")
    p.add_argument("result", metavar="RUN_DIR", type=Path,
                   help="a run folder (of 'run' or 'reproduce') or its result.nc")
    p.add_argument("--out", required=True, metavar="DIR", type=out_path, help="output folder")
    p.add_argument("--formats", type=figure_formats, default=FIGURE_FORMATS, metavar="LIST",
                   help="comma-separated subset of png, pdf, svg (default: all three)")
    p.add_argument("--prefix", default=None, help="file name prefix (default: the run's name)")
    p.set_defaults(func=cmd_plot)


def cmd_plot(args: argparse.Namespace) -> int:
    ds = open_run(args.result)
    from quadpayload.viz.run_figures import write_run_figures

    try:
        written = write_run_figures(ds, args.out, prefix=args.prefix, formats=args.formats)
    except OSError as exc:
        raise CliError(f"--out {args.out}: cannot write the figures: {exc}") from None
    for path in written:
        print(f"written  {path}")
    return EXIT_OK
