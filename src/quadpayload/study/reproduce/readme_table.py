"""The README's generated tables: the claims (claim | ours | verdict), judged again from a
study's ``claims.json``, and the comparison of every controller, from its ``comparison.csv``.

``python -m quadpayload.study.reproduce.readme_table RESULTS_DIR [--check] [--readme
README.md]`` rewrites the blocks between ``<!-- claims:start -->`` / ``<!-- claims:end -->`` and
``<!-- comparison:start -->`` / ``<!-- comparison:end -->`` of the README from what
``quadpayload reproduce`` wrote to RESULTS_DIR, or with ``--check`` exits 1 when one is out of
date; with ``--readme docs/reproduction.md``, that page's table of every run
(``<!-- runs:start -->`` / ``<!-- runs:end -->``, from ``summary.csv``). A file gets the blocks
whose markers it has.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from quadpayload.sim.metrics import feasibility_text, percent
from quadpayload.study.document import Table, claims_table
from quadpayload.study.render import markdown_blocks, update_blocks_main
from quadpayload.study.reproduce.beyond import read_comparison_csv
from quadpayload.study.reproduce.claims import judge_stored_claims
from quadpayload.study.reproduce.summary import (
    SUMMARY_TEXT_COLUMNS,
    fmt,
    read_csv_rows,
    tv_max,
    verdict_text,
)
from quadpayload.study.verdicts import ClaimResult

BLOCK = "claims"
COMPARISON_BLOCK = "comparison"
RUNS_BLOCK = "runs"
README_HEADINGS = {"claim": "paper claim (section 4)", "ours": "ours", "verdict": "verdict"}


def readme_claims_table(claims: Sequence[ClaimResult]) -> str:
    """The claims as a Markdown table: claim | ours | verdict."""
    return markdown_blocks([claims_table(claims, ("claim", "ours", "verdict"),
                                         README_HEADINGS)])


def readme_block(results_dir: str | Path) -> str:
    """The README's claims block for the study in ``results_dir``."""
    text = (Path(results_dir) / "claims.json").read_text(encoding="utf-8")
    return readme_claims_table(judge_stored_claims(text))


def readme_comparison_table(csv_text: str) -> str:
    """The comparison of every controller (a study's ``comparison.csv``) as a compact Markdown
    table: steady errors, payload error, closest approach, peak thrust, chattering."""
    rows = [[r["run"], r["plant"], r["controller"], r["verdict"].split(":")[0],
             "/".join(fmt(r[f"steady_e{a}_m"], 3) for a in "xyz"),
             fmt(r["payload_steady_m"], 3), fmt(r["min_quad_distance_m"], 2),
             fmt(r["min_quad_distance_after_transient_m"], 2), fmt(r["peak_u1_n"], 1),
             fmt(r["tv_u123_per_s"], 3), _demand(r)] for r in read_comparison_csv(csv_text)]
    header = ("run", "plant", "controller", "verdict", "|mean e| x/y/z [m]",
              "payload |mean e| [m]", "min quad-quad [m]", "after 20 s [m]",
              "peak u1 [N]", "TV u1..u3 [N/s]", "rotor demand outside [0, f_max]")
    return markdown_blocks([Table(header, rows)])


def runs_table(csv_text: str) -> str:
    """Every run of a study (its ``summary.csv``) as a Markdown table: verdict, steady errors
    (none for a run that does not settle), peaks, chattering, closest approach and what the
    inputs ask of the rotors."""
    rows = []
    for num in read_csv_rows(csv_text, SUMMARY_TEXT_COLUMNS):
        rows.append([num["run"], verdict_text(num["verdict"], num["verdict_reason"]),
                     *(fmt(num[f"steady_e{a}_m"], 3) for a in "xyz"),
                     *(fmt(num[f"rms_e{a}_m"], 3) for a in "xyz"),
                     fmt(num["peak_u1"], 1), fmt(num["steady_mean_u1"], 2),
                     fmt(num["steady_mean_abs_u1"], 2), fmt(num["peak_u4"], 2),
                     fmt(tv_max(num), 1), fmt(num["min_quad_distance_m"], 2),
                     feasibility_text(num)])
    header = ("run", "verdict", "|mean e_x| [m]", "|mean e_y| [m]",
              "|mean e_z| [m]", "RMS e_x [m]", "RMS e_y [m]", "RMS e_z [m]",
              "peak u1 [N]", "mean u1 [N]", "mean |u1| [N]", "peak u4 [N m]",
              "TV u1..u3 [N/s]", "min quad-quad [m]", "rotor demand")
    return markdown_blocks([Table(header, rows)])


def _demand(row) -> str:
    """The share of samples in which the commanded inputs ask a rotor for a force outside
    [0, f_max] ("0 %": never)."""
    share = row.get("rotor_out_of_range_share")
    return "n/a" if share is None else f"{percent(share)} %"


def readme_comparison_block(results_dir: str | Path) -> str:
    """The README's comparison block for the study in ``results_dir``."""
    return readme_comparison_table(
        (Path(results_dir) / "comparison.csv").read_text(encoding="utf-8"))


def main(argv: Sequence[str] | None = None) -> int:
    return update_blocks_main(
        argv, "python -m quadpayload.study.reproduce.readme_table",
        "rewrite the claims and comparison tables of the README from a study's claims.json "
        "and comparison.csv", "the output folder of `quadpayload reproduce`",
        lambda folder: {BLOCK: lambda: readme_block(folder),
                        COMPARISON_BLOCK: lambda: readme_comparison_block(folder),
                        RUNS_BLOCK: lambda: runs_table(
                            (Path(folder) / "summary.csv").read_text(encoding="utf-8"))})


if __name__ == "__main__":
    sys.exit(main())
