"""The README's generated tables: the claims (claim | ours | verdict), judged again from a
study's ``claims.json``, and the comparison of every controller, from its ``comparison.csv``.

``python -m quadpayload.study.readme_table RESULTS_DIR [--check] [--readme README.md]`` rewrites
the blocks between ``<!-- claims:start -->`` / ``<!-- claims:end -->`` and
``<!-- comparison:start -->`` / ``<!-- comparison:end -->`` of the README from what
``quadpayload reproduce`` wrote to RESULTS_DIR, or with ``--check`` exits 1 when one is out of
date.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from quadpayload.study.beyond import read_comparison_csv
from quadpayload.study.claims import judge_stored_claims
from quadpayload.study.document import Table, claims_table
from quadpayload.study.render import markdown_blocks, update_blocks_main
from quadpayload.study.summary import fmt
from quadpayload.study.verdicts import ClaimResult

BLOCK = "claims"
COMPARISON_BLOCK = "comparison"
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
    rows = [[r["run"], r["plant"], r["controller"], r["status"],
             "/".join(fmt(r[f"steady_e{a}_m"], 3) for a in "xyz"),
             fmt(r["payload_steady_m"], 3), fmt(r["min_quad_distance_m"], 2),
             fmt(r["min_quad_distance_after_transient_m"], 2), fmt(r["peak_u1_n"], 1),
             fmt(r["tv_u123_per_s"], 3)] for r in read_comparison_csv(csv_text)]
    header = ("run", "plant", "controller", "status", "steady |e| x/y/z [m]",
              "payload steady |e| [m]", "min quad-quad [m]", "after 20 s [m]",
              "peak u1 [N]", "TV u1..u3 [N/s]")
    return markdown_blocks([Table(header, rows)])


def readme_comparison_block(results_dir: str | Path) -> str:
    """The README's comparison block for the study in ``results_dir``."""
    return readme_comparison_table(
        (Path(results_dir) / "comparison.csv").read_text(encoding="utf-8"))


def main(argv: Sequence[str] | None = None) -> int:
    return update_blocks_main(
        argv, "python -m quadpayload.study.readme_table",
        "rewrite the claims and comparison tables of the README from a study's claims.json "
        "and comparison.csv", "the output folder of `quadpayload reproduce`",
        lambda folder: {BLOCK: readme_block(folder),
                        COMPARISON_BLOCK: readme_comparison_block(folder)})


if __name__ == "__main__":
    sys.exit(main())
