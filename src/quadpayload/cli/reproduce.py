"""``quadpayload reproduce --out DIR``: the paper's section-4 study (quadpayload.study): every
run, the figures, summary.csv and the report; prints the summary and the claims' verdicts."""

from __future__ import annotations

import argparse
import os
import sys

from quadpayload.cli.app import EXIT_OK, CliError
from quadpayload.cli.arguments import (
    FIGURE_FORMATS,
    figure_formats,
    make_out_folder,
    out_path,
    positive_float,
    positive_int,
)


def add_reproduce(commands) -> None:
    p = commands.add_parser(
        "reproduce", help="run the paper's study: all runs, figures, summary.csv, report",
        description="Run the paper's section-4 study: the three paper-* scenarios, their cable-* "
                    "counterparts, the chattering study (100 Hz zero-order hold, eta = eps = "
                    "50), with --literal one run per printed choice that docs/errata.md "
                    "corrects, and with --field the controllers under field conditions "
                    "(rotor limits and lag, wind, sensor noise: the field-* scenarios). "
                    "Writes DIR/<run>/result.nc + metrics.json, DIR/figures/, DIR/summary.csv, "
                    "DIR/report.md and a self-contained DIR/report.html, and prints the "
                    "summary. Diverged runs are reported, not errors (exit code 0).")
    p.add_argument("--out", required=True, metavar="DIR", type=out_path, help="output folder")
    p.add_argument("--no-cable", action="store_true", help="skip the cable-plant (P2) runs")
    p.add_argument("--no-beyond", action="store_true",
                   help="skip the controllers beyond the paper (tilt, integral, super-twisting)")
    p.add_argument("--literal", action="store_true",
                   help="add the paper-literal variants (R7, R14, R13, R2, R5)")
    p.add_argument("--field", action="store_true",
                   help="add the field-* runs: rotor limits and lag, wind, sensor noise")
    p.add_argument("--t-final", type=positive_float, default=None, metavar="T",
                   help="shorten every run to T seconds (default: the scenarios' 120 s)")
    p.add_argument("--jobs", type=positive_int, default=min(2, os.cpu_count() or 1),
                   metavar="J", help="worker processes (default: 2, or 1 on a 1-core machine)")
    p.add_argument("--only", action="append", default=[], metavar="RUN[,RUN]",
                   help="only these run ids (may repeat), e.g. --only paper-nsmc")
    p.add_argument("--all-figures", action="store_true",
                   help="draw every figure of every run (default: the lean set of the report)")
    p.add_argument("--formats", type=figure_formats, default=FIGURE_FORMATS, metavar="LIST",
                   help="figure formats, comma-separated (default: png,pdf,svg; the report "
                        "needs png)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args: argparse.Namespace) -> int:
    from quadpayload.study.reproduce.study import reproduce

    only = [r.strip() for item in args.only for r in item.split(",") if r.strip()]
    make_out_folder(args.out)
    command = " ".join(["quadpayload reproduce --out", str(args.out)]
                       + (["--no-cable"] if args.no_cable else [])
                       + (["--no-beyond"] if args.no_beyond else [])
                       + (["--literal"] if args.literal else [])
                       + (["--field"] if args.field else [])
                       + ([f"--t-final {args.t_final:g}"] if args.t_final else [])
                       + [f"--jobs {args.jobs}"] + [f"--only {r}" for r in only])
    try:
        study = reproduce(args.out, cable=not args.no_cable, beyond=not args.no_beyond,
                          literal=args.literal,
                          field_runs=args.field,
                          t_final=args.t_final, jobs=args.jobs, only=only or None,
                          formats=args.formats, all_figures=args.all_figures,
                          progress=not args.quiet, command=command)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    except OSError as exc:
        raise CliError(f"--out {args.out}: cannot write the study: {exc}") from None
    from quadpayload.study.reproduce.summary import summary_table_text

    print(summary_table_text(study.records))
    print()
    print("claims of the paper (errata, paper claims):")
    for c in study.claims:
        print(f"  {c.verdict:<18} {c.claim}")
    for problem in study.problems:
        print(f"warning: {problem}", file=sys.stderr)
    print()
    for key in ("summary", "report_md", "report_html"):
        print(f"written  {study.files[key]}")
    print(f"figures  {args.out / 'figures'}")
    print(f"wall time {study.wall_time_s:.1f} s")
    return EXIT_OK
