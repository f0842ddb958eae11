"""The report's key findings, generated from the evaluated claims: per family of claims (the
paper's, those beyond the paper) the count of each verdict, then one line per evaluated claim,
the ones that hold first: its verdict, the claim (linked to its row of the claims table), the
reasons of the parts that fail, and a link to its first figure."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from quadpayload.study.document import Findings, claim_anchor, link
from quadpayload.study.verdicts import DIFFERS, NOT_EVALUATED, PARTLY, REPRODUCED, ClaimResult

TITLE = "Key findings"


def verdict_counts(results: Sequence[ClaimResult], verdicts: Sequence[str]) -> str:
    """"1 reproduced, 4 partly reproduced, 0 differs": every one of ``verdicts`` (the
    holding one first), then any other verdict the results have ("not evaluated")."""
    order = list(verdicts) + sorted({r.verdict for r in results} - set(verdicts))
    return ", ".join(f"{sum(r.verdict == v for r in results)} {v}" for v in order)


def finding(result: ClaimResult, figures: Sequence[str]) -> str:
    """One line: the verdict, the claim linked to its row, what fails, its first figure."""
    line = f"**{result.verdict}**: {link(result.claim, '#' + claim_anchor(result.id))}"
    failed = [reason for held, reason in result.parts if not held]
    if failed:
        line += " — " + "; ".join(failed)
    if figures:
        line += f" ({link('figure', figures[0])})"
    return line


def family(title: str, results: Sequence[ClaimResult], verdicts: Sequence[str],
           figures: Mapping[str, Sequence[str]]) -> list[str]:
    """The count line of a family of claims and one line per evaluated claim, in the order of
    ``verdicts`` (best first)."""
    if not results:
        return []
    lines = [f"**{title}**: {verdict_counts(results, verdicts)} (of {len(results)})."]
    rank = {v: k for k, v in enumerate(verdicts)}
    evaluated = [r for r in results if r.verdict != NOT_EVALUATED]
    for r in sorted(evaluated, key=lambda r: rank.get(r.verdict, len(rank))):
        lines.append(finding(r, figures.get(r.id, ())))
    return lines


PAPER_VERDICTS = (REPRODUCED, PARTLY, DIFFERS)


def key_findings(paper: Sequence[ClaimResult], beyond: Sequence[ClaimResult],
                 figures: Mapping[str, Sequence[str]],
                 beyond_verdicts: Sequence[str]) -> Findings:
    """The box: the paper's claims, then the targets beyond the paper (``beyond_verdicts``,
    best first: met, partly met, not met); ``figures`` maps a claim id to its figures."""
    return Findings(TITLE, (*family("Claims of the paper (section 4)", paper, PAPER_VERDICTS,
                                    figures),
                            *family("Targets beyond the paper (the project's)", beyond,
                                    beyond_verdicts, figures)))
