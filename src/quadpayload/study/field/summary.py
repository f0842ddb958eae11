"""The field study's overall leaderboard in short form: as text (``quadpayload study field``
prints it) and as the README's Markdown block. Where contestants ran with tuned and hand-set
gains, one row per contestant, its tuned numbers ranked, the hand-set ones beside them with
the paired difference.

``python -m quadpayload.study.field.summary STUDY_DIR [--check] [--readme README.md]``
rewrites the block between ``<!-- field:start -->`` / ``<!-- field:end -->`` of the README from
the study's ``overall.csv`` (and ``gains.csv``), or with ``--check`` exits 1 when it is out of
date.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from quadpayload.sim.names import untuned
from quadpayload.study.document import Table
from quadpayload.study.field.leaderboard import headline
from quadpayload.study.render import markdown_blocks, update_blocks_main

BLOCK = "field"
HEADER = ("rank", "controller", "success", "95 % CI", "median payload RMS [m]",
          "median min separation [m]", "median rotor saturation")
GAINS_HEADER = ("rank", "controller", "tuned success", "95 % CI", "hand-set success", "95 % CI",
                "tuned − hand-set (won / lost)", "median payload RMS [m]",
                "median min separation [m]", "median rotor saturation")


def significant(value: float | None, digits: int = 3) -> str:
    """A number of the field study's tables to ``digits`` significant digits; "–" for none."""
    return "–" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def _rate(successes, runs) -> str:
    return f"{int(successes)}/{int(runs)}"


def _interval(low: float, high: float) -> str:
    return f"{low:.0%}–{high:.0%}"


def leaderboard_rows(overall: pd.DataFrame,
                     gains: pd.DataFrame | None = None) -> tuple[tuple[str, ...], list]:
    """The header and one row per contestant of a ranked overall table (``overall.csv``);
    with the tuned-against-hand-set table (``gains.csv``), the contestants' headline rows
    (:func:`~quadpayload.study.field.leaderboard.headline`) with the hand-set success and the
    paired difference beside."""
    if gains is None or gains.empty:
        return HEADER, [(str(r["rank"]), r["controller"], _rate(r["successes"], r["runs"]),
                         _interval(r["success_low"], r["success_high"]),
                         significant(r["payload_rms_m_median"]),
                         significant(r["min_separation_m_median"]),
                         significant(r["saturation_share_median"], 2))
                        for _, r in overall.iterrows()]
    paired = gains.set_index("controller")
    rows = []
    for _, r in headline(overall).iterrows():
        label = untuned(r["controller"])
        if label in paired.index:
            g = paired.loc[label]
            hand = (_rate(g["default_successes"], g["default_runs"]),
                    _interval(g["default_low"], g["default_high"]),
                    f"{g['success_diff']:+.0%} ({int(g['wins'])} / {int(g['losses'])})")
        else:
            hand = ("–", "–", "– (none tuned)")
        rows.append((str(r["rank"]), label, _rate(r["successes"], r["runs"]),
                     _interval(r["success_low"], r["success_high"]), *hand,
                     significant(r["payload_rms_m_median"]),
                     significant(r["min_separation_m_median"]),
                     significant(r["saturation_share_median"], 2)))
    return GAINS_HEADER, rows


def leaderboard_text(overall: pd.DataFrame, gains: pd.DataFrame | None = None) -> str:
    """The ranked overall table as aligned text."""
    header, body = leaderboard_rows(overall, gains)
    rows = [header, *body]
    widths = [max(len(r[k]) for r in rows) for k in range(len(header))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
                     for r in rows)


def leaderboard_markdown(overall: pd.DataFrame, gains: pd.DataFrame | None = None) -> str:
    """The ranked overall table as the README's Markdown table."""
    return markdown_blocks([Table(*leaderboard_rows(overall, gains))])


def read_tables(folder: Path) -> tuple[pd.DataFrame, pd.DataFrame | None]:
    """A finished study's ``overall.csv`` and, where it has one, ``gains.csv``."""
    gains = folder / "gains.csv"
    return (pd.read_csv(folder / "overall.csv"),
            pd.read_csv(gains) if gains.exists() else None)


def main(argv: Sequence[str] | None = None) -> int:
    return update_blocks_main(
        argv, "python -m quadpayload.study.field.summary",
        "rewrite the README's field-study leaderboard from a study's overall.csv and gains.csv",
        "the output folder of `quadpayload study field`",
        lambda folder: {BLOCK: lambda: leaderboard_markdown(*read_tables(Path(folder)))})


if __name__ == "__main__":
    sys.exit(main())
