"""``quadpayload animate RUN_DIR --out formation.mp4|.gif``: an animation of one run in the
frame that follows the leader (quadpayload.viz.animate)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from quadpayload.cli.app import EXIT_OK, CliError
from quadpayload.cli.arguments import open_run, out_file, positive_float, positive_int

SUFFIXES = (".mp4", ".gif")


def _time(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a time in seconds, got {text!r}") from None
    if not value >= 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0 s, got {text}")
    return value


def add_animate(commands) -> None:
    p = commands.add_parser(
        "animate", help="animate one run (MP4 or GIF) in the frame that follows the leader",
        description="Animate one run: top and side views in the frame that follows the "
                    "leader, with the quads and their recent paths, the desired positions, the "
                    "payload and the cables coloured by tension (dashed while slack), the time "
                    "and the key numbers of each instant. MP4 (H.264, through the ffmpeg of "
                    "imageio-ffmpeg) or GIF (Pillow), chosen by the suffix of --out.")
    p.add_argument("run", metavar="RUN_DIR", type=Path,
                   help="a run folder (of 'run' or 'reproduce') or its result.nc")
    p.add_argument("--out", required=True, metavar="FILE", type=out_file(*SUFFIXES),
                   help="the animation, formation.mp4 or formation.gif")
    p.add_argument("--start", type=_time, default=0.0, metavar="S",
                   help="first instant shown, s (default: 0)")
    p.add_argument("--end", type=_time, default=None, metavar="S",
                   help="last instant shown, s (default: the run's end)")
    p.add_argument("--speed", type=positive_float, default=4.0, metavar="X",
                   help="simulated seconds per second of video (default: 4)")
    p.add_argument("--fps", type=positive_float, default=15.0, metavar="F",
                   help="frames per second of video (default: 15)")
    p.add_argument("--width", type=positive_int, default=960, metavar="PX",
                   help="width in pixels, at least 160; the height is 9/16 of it "
                        "(default: 960)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_animate)


def cmd_animate(args: argparse.Namespace) -> int:
    if args.end is not None and args.end <= args.start:
        raise CliError(f"--end {args.end:g}: must be after --start ({args.start:g} s)")
    if args.width < 160:
        raise CliError(f"--width {args.width}: must be >= 160 pixels")
    ds = open_run(args.run)
    t_end = float(ds["time"].values[-1]) if ds.sizes["time"] else 0.0
    if args.start > t_end:
        raise CliError(f"--start {args.start:g}: after the run's end ({t_end:g} s)")
    from quadpayload.viz.animate import write_animation

    start = time.perf_counter()
    try:
        made = write_animation(ds, args.out, start=args.start, end=args.end, speed=args.speed,
                               fps=args.fps, width=args.width, progress=not args.quiet)
    except OSError as exc:
        raise CliError(f"--out {args.out}: cannot write the animation: "
                       f"{exc.strerror or exc}") from None
    print(f"written  {made.path}")
    print(f"frames   {made.frames} at {made.fps:g} fps, {made.width} x {made.height} px, "
          f"t = {made.start_s:g} to {made.end_s:g} s")
    print(f"time     {time.perf_counter() - start:.1f} s")
    return EXIT_OK
