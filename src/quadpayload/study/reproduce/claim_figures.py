"""The figures that show a claim: for each number the claim reads, in order, the figure of that
number (the position errors for an error, the inputs for a thrust or a chattering measure, ...)
of each of its runs that drew one. The report's claims tables link them, its key findings the
first."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from quadpayload.study.records import RunRecord
from quadpayload.study.verdicts import Claim, Read

# the per-run figure (viz.run_figures name) that shows a metric of metrics.json
FIGURE_OF_METRIC = {
    "steady_error_m": "position_error", "rms_error_m": "position_error",
    "peak_abs_u": "inputs", "steady_abs_u": "inputs", "chattering_tv_per_s": "inputs",
    "min_quad_distance_m": "formation", "min_quad_distance_after_transient_m": "formation",
    "min_quad_payload_distance_m": "formation", "max_tension_n": "tension",
}
# a read of the payload's block is shown by the payload's figure
FIGURE_OF_REDUCE = {"payload": "payload_error"}


def _figure_name(read: Read) -> str | None:
    return FIGURE_OF_REDUCE.get(read.reduce) or FIGURE_OF_METRIC.get(read.metric)


def claim_figure_paths(claim: Claim, records: Mapping[str, RunRecord]) -> list[str]:
    """The paths (relative to the study folder) of the PNGs that show ``claim``, each once,
    in the order of its reads; empty when no run it reads drew one."""
    paths: list[str] = []
    for read in claim.reads:
        name = _figure_name(read)
        for run in read.runs if name else ():
            path = f"figures/{run}_{name}.png"
            if run in records and path in records[run].figures and path not in paths:
                paths.append(path)
    return paths


def claim_figures(claims: Sequence[Claim],
                  records: Mapping[str, RunRecord]) -> dict[str, list[str]]:
    """Claim id -> the paths of its figures, for the claims that have one."""
    found = {c.id: claim_figure_paths(c, records) for c in claims}
    return {k: v for k, v in found.items() if v}
