"""``quadpayload view RUN_DIR --out view.html``: an interactive 3D viewer of one run, one
self-contained page (quadpayload.viz.viewer)."""

from __future__ import annotations

import argparse
from pathlib import Path

from quadpayload.cli.app import EXIT_OK, CliError
from quadpayload.cli.arguments import open_run, out_file, positive_int


def add_view(commands) -> None:
    p = commands.add_parser(
        "view", help="an interactive 3D viewer of one run (one self-contained HTML page)",
        description="Write an interactive 3D viewer of one run: the scene in the frame that "
                    "follows the leader (ground, design polygon, quads and paths, desired "
                    "positions, payload, cables coloured by tension), a time slider with a play "
                    "button, and the position errors, thrusts and cable tensions with a cursor "
                    "linked to the slider. One HTML file with "
                    "plotly.js inside: it opens in a browser with no network.")
    p.add_argument("run", metavar="RUN_DIR", type=Path,
                   help="a run folder (of 'run' or 'reproduce') or its result.nc")
    p.add_argument("--out", required=True, metavar="FILE", type=out_file(".html", ".htm"),
                   help="the page, e.g. view.html")
    p.add_argument("--frames", type=positive_int, default=None, metavar="N",
                   help="at most N instants on the slider, dense in the transient "
                        "(default: 300)")
    p.set_defaults(func=cmd_view)


def cmd_view(args: argparse.Namespace) -> int:
    ds = open_run(args.run)
    from quadpayload.viz.viewer import MAX_FRAMES, write_view

    try:
        written = write_view(ds, args.out, max_frames=args.frames or MAX_FRAMES)
    except OSError as exc:
        raise CliError(f"--out {args.out}: cannot write the viewer: "
                       f"{exc.strerror or exc}") from None
    print(f"written  {written}")
    return EXIT_OK
