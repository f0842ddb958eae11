"""The field study's overall leaderboard in short form: as text (``quadpayload study field``
prints it) and as the README's Markdown block.

``python -m quadpayload.study.field.summary STUDY_DIR [--check] [--readme README.md]``
rewrites the block between ``<!-- field:start -->`` / ``<!-- field:end -->`` of the README from
the study's ``overall.csv``, or with ``--check`` exits 1 when it is out of date.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence

import pandas as pd

from quadpayload.study.document import Table
from quadpayload.study.render import markdown_blocks, update_blocks_main

BLOCK = "field"
HEADER = ("rank", "controller", "success", "95 % CI", "median payload RMS [m]",
          "median min separation [m]", "median rotor saturation")


def significant(value: float | None, digits: int = 3) -> str:
    """A number of the field study's tables to ``digits`` significant digits; "–" for none."""
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def leaderboard_rows(overall: pd.DataFrame) -> list[tuple[str, ...]]:
    """One row per controller of a ranked overall table (``overall.csv``)."""
    return [(str(r["rank"]), r["controller"], f"{int(r['successes'])}/{int(r['runs'])}",
             f"{r['success_low']:.0%}–{r['success_high']:.0%}",
             significant(r["payload_rms_m_median"]), significant(r["min_separation_m_median"]),
             significant(r["saturation_share_median"], 2)) for _, r in overall.iterrows()]


def leaderboard_text(overall: pd.DataFrame) -> str:
    """The ranked overall table as aligned text."""
    rows = [HEADER, *leaderboard_rows(overall)]
    widths = [max(len(r[k]) for r in rows) for k in range(len(HEADER))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
                     for r in rows)


def leaderboard_markdown(overall: pd.DataFrame) -> str:
    """The ranked overall table as the README's Markdown table."""
    return markdown_blocks([Table(HEADER, leaderboard_rows(overall))])


def main(argv: Sequence[str] | None = None) -> int:
    return update_blocks_main(
        argv, "python -m quadpayload.study.field.summary",
        "rewrite the README's field-study leaderboard from a study's overall.csv",
        "the output folder of `quadpayload study field`",
        lambda folder: {BLOCK: lambda: leaderboard_markdown(pd.read_csv(folder / "overall.csv"))})


if __name__ == "__main__":
    sys.exit(main())
