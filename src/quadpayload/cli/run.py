"""``quadpayload run SCENARIO --out DIR``: simulate one scenario, write result.nc and
metrics.json, print a short summary; exit code 1 if the run diverged."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from quadpayload.cli.app import EXIT_DIVERGED, EXIT_OK, PROG
from quadpayload.cli.arguments import (
    add_scenario_arguments,
    make_out_folder,
    out_path,
    scenario_from_args,
    writing_out,
)

# the summary lists every quad's steady error up to ALL_QUADS quads, beyond them the
# WORST_QUADS quads of the largest |steady error| on any axis and how many are left out
ALL_QUADS = 12
WORST_QUADS = 5


def add_run(commands) -> None:
    p = commands.add_parser("run", help="simulate one scenario and save result.nc + metrics.json",
                            description="Simulate one scenario; write result.nc and metrics.json "
                                        "into --out and print a summary with each quad's steady "
                                        f"error (beyond {ALL_QUADS} quads: the {WORST_QUADS} "
                                        "largest and a count; metrics.json holds every quad). "
                                        "Exit code 1 if the run diverged.")
    add_scenario_arguments(p)
    p.add_argument("--out", required=True, metavar="DIR", type=out_path,
                   help="folder for result.nc and metrics.json (created if missing)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)


def cmd_run(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    out: Path = args.out
    make_out_folder(out)
    with writing_out(out):   # a second run into the folder is refused before it simulates
        from quadpayload.sim.simulation import simulate

        result = simulate(scenario, progress=not args.quiet)
        metrics = result.metrics()   # once: the summary reads what save writes
        written = result.save(out, metrics=metrics)
    print(run_summary(scenario.name, result.message, result.wall_time_s,
                      float(result.time[-1]) if result.time.size else 0.0, written, metrics))
    if metrics.get("short_run") and result.completed:
        w = metrics["windows_s"]
        print(f"{PROG}: warning: the run ({metrics['t_end_s']:g} s) is shorter than the metrics' "
              f"windows (steady {w['steady']:g} s, transient {w['transient']:g} s): "
              f"metrics.json's windows_used_s says which samples each metric uses",
              file=sys.stderr)
    if not result.completed:
        print(result.message, file=sys.stderr)
        return EXIT_DIVERGED
    return EXIT_OK


def run_summary(name: str, message: str, wall_time_s: float, t_end_s: float,
                written: tuple[Path, ...], metrics: dict[str, Any]) -> str:
    """The few lines ``quadpayload run`` prints: status, time, files, steady errors per quad
    (at most :data:`ALL_QUADS` rows: beyond them the :data:`WORST_QUADS` worst and a count)."""
    lines = [f"scenario   {name}",
             f"status     {message}",
             f"wall time  {wall_time_s:.2f} s for {t_end_s:.2f} s simulated"]
    for k, fault in enumerate(metrics.get("faults", [])):
        when = "fired" if fault["fired"] else "did not fire (the run ended before)"
        lines.append(f"{'faults' if k == 0 else '':<10} {fault['label']}: {when}")
    lines += [f"{'written' if k == 0 else '':<10} {path}" for k, path in enumerate(written)]
    lines += verdict_lines(metrics)
    quads = metrics.get("quads", [])
    settled = (metrics.get("settling") or {}).get("settled")
    if quads and settled is not False:
        shown = quads if len(quads) <= ALL_QUADS else worst_quads(quads, WORST_QUADS)
        lines.append(f"steady error [m] {'x':>10} {'y':>10} {'z':>10}")
        for q in shown:
            e = q["steady_error_m"]
            lines.append(f"  quad {q['quad']:<10d}" + "".join(f" {e[a]:>+10.4f}" for a in "xyz"))
        if shown is not quads:
            lines.append(f"  ... {len(quads) - len(shown)} more quads, none with a larger "
                         f"|steady error| (metrics.json holds every quad)")
    return "\n".join(lines)


def verdict_lines(metrics: dict[str, Any]) -> list[str]:
    """A completed run's verdict (settled or not, and why; none when too short to judge) and,
    where the commanded inputs ask the rotors for what they cannot give, how often."""
    lines = []
    settling = metrics.get("settling") or {}
    if settling.get("settled") is True:
        lines.append("verdict    settled")
    elif settling.get("settled") is False:
        lines.append(f"verdict    not settled: {'; '.join(settling['reasons'])} (no steady "
                     f"values)")
    f = metrics.get("feasibility")
    if f and not f["feasible"]:
        from quadpayload.sim.metrics import feasibility_text

        lines.append(f"demand     {feasibility_text(f)}")
    return lines


def worst_quads(quads: list[dict[str, Any]], k: int) -> list[dict[str, Any]]:
    """The ``k`` quads of metrics.json's ``quads`` with the largest |steady error| on any
    axis, largest first (ties in quad order)."""
    def size(q):
        return max(abs(v) for v in q["steady_error_m"].values())

    return sorted(quads, key=size, reverse=True)[:k]
