"""The report as data: a :class:`Document` of nested :class:`Section` s (each with a unique
anchor), holding blocks — :class:`Paragraph`, :class:`BulletList`, :class:`Table` (cells may
carry a tone: a verdict's colour in HTML), :class:`Figure`, :class:`Links` (to files of the
study folder), :class:`Findings` (the boxed key findings) — and the claims table
(:func:`claims_table`). :mod:`quadpayload.study.render` turns it into Markdown and HTML.

Text may hold three inline marks, ```code```, ``**strong**`` and ``[text](target)``, a link:
to a file of the study folder (a figure of the document is linked where the page shows it, in
HTML) or to an anchor ``#id`` of the HTML page (plain text in Markdown); everything else is
plain text.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import PurePosixPath
from typing import ClassVar

from quadpayload.study.verdicts import ClaimResult

# tones of a table cell (the HTML colours them)
GOOD, PARTLY, BAD = "good", "partly", "bad"
# a table of more columns than this is wide: its cells do not wrap, and in HTML it scrolls
WIDE_COLUMNS = 10


def link(text: str, target: str) -> str:
    """The inline mark of a link (see the module docstring)."""
    return f"[{text}]({target})"


@dataclass(frozen=True)
class Paragraph:
    text: str
    kind: ClassVar[str] = "paragraph"


@dataclass(frozen=True)
class BulletList:
    items: tuple[str, ...]
    kind: ClassVar[str] = "list"

    def __post_init__(self):
        object.__setattr__(self, "items", tuple(str(i) for i in self.items))


@dataclass(frozen=True)
class Table:
    """A table of text cells; ``tones`` (same shape as ``rows``) marks cells GOOD, PARTLY, BAD
    or "" and ``row_ids`` gives rows an anchor (both optional)."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    tones: tuple[tuple[str, ...], ...] = ()
    row_ids: tuple[str, ...] = ()
    kind: ClassVar[str] = "table"

    def __post_init__(self):
        object.__setattr__(self, "header", tuple(self.header))
        object.__setattr__(self, "rows", tuple(tuple(str(c) for c in r) for r in self.rows))
        for row in self.rows:
            if len(row) != len(self.header):
                raise ValueError(f"table row {row!r} has {len(row)} cells, the header "
                                 f"{len(self.header)}")
        if not self.tones:
            object.__setattr__(self, "tones", tuple(("",) * len(r) for r in self.rows))

    @property
    def wide(self) -> bool:
        """More than :data:`WIDE_COLUMNS` columns: cells on one line, scrolled sideways."""
        return len(self.header) > WIDE_COLUMNS

    def cells(self) -> Iterator[tuple[str, tuple[tuple[str, str], ...]]]:
        """(row id, ((text, tone), ...)) per row, for the templates."""
        ids = self.row_ids or ("",) * len(self.rows)
        for rid, row, tones in zip(ids, self.rows, self.tones, strict=True):
            yield rid, tuple(zip(row, tones, strict=True))


def toned_table(header: Sequence[str], rows: Sequence[Sequence[str]],
                tone_of: Mapping[str, Callable[[str], str]], **kwargs) -> Table:
    """A table whose cells in the columns named in ``tone_of`` get the tone it gives them."""
    tones = [tuple(tone_of[h](str(c)) if h in tone_of else "" for h, c in zip(header, row,
                                                                             strict=True))
             for row in rows]
    return Table(tuple(header), tuple(tuple(r) for r in rows), tuple(tones), **kwargs)


def verdict_tone(text: str) -> str:
    """The tone of a verdict ("reproduced", "partly reproduced", "differs", "as expected", a
    target "met", "partly met", "not met", a status, ...)."""
    if text.startswith(("reproduced", "as expected", "met")):
        return GOOD
    if text.startswith("partly"):
        return PARTLY
    if (text.startswith(("differs", "diverged", "does not", "not met"))
            or "diverged" in text[:12]):
        return BAD
    return ""


def status_tone(text: str) -> str:
    """BAD for a run that did not complete."""
    return "" if text == "completed" else BAD


@dataclass(frozen=True)
class Figure:
    """A PNG (or an animated GIF) of the study folder (``path`` relative to it) with its
    caption; the PDF beside a PNG has the same name."""

    path: str
    caption: str
    kind: ClassVar[str] = "figure"

    @property
    def anchor(self) -> str:
        """The figure's anchor in the HTML page (from its file name)."""
        return figure_anchor(self.path)

    @property
    def pdf(self) -> str | None:
        """The PDF of the same figure (None for an animation, which has none)."""
        p = PurePosixPath(self.path)
        return str(p.with_suffix(".pdf")) if p.suffix == ".png" else None


@dataclass(frozen=True)
class Links:
    """Links to files of the study folder: (text, path relative to it) per item, after an
    optional lead-in."""

    items: tuple[tuple[str, str], ...]
    lead: str = ""
    kind: ClassVar[str] = "links"

    def __post_init__(self):
        object.__setattr__(self, "items", tuple((str(t), str(p)) for t, p in self.items))
        for _, path in self.items:
            if "://" in path or path.startswith(("/", "\\")) or ".." in PurePosixPath(path).parts:
                raise ValueError(f"{path!r}: a link goes to a file inside the study folder")


def figure_anchor(path: str) -> str:
    """The anchor of the figure ``path`` in the HTML page: ``figure-`` and its name's slug."""
    return "figure-" + slug(PurePosixPath(path).stem)


@dataclass(frozen=True)
class Findings:
    """The key findings: a titled box of one line per finding (``id="key-findings"`` in
    HTML, a quoted block in Markdown)."""

    title: str
    items: tuple[str, ...]
    kind: ClassVar[str] = "findings"

    def __post_init__(self):
        object.__setattr__(self, "items", tuple(str(i) for i in self.items))


Block = Paragraph | BulletList | Table | Figure | Links | Findings


@dataclass
class Section:
    """A titled part of the document; ``anchor`` is given by :class:`Document` unless set."""

    title: str
    blocks: list[Block] = field(default_factory=list)
    sections: list[Section] = field(default_factory=list)
    anchor: str = ""


def slug(text: str) -> str:
    """An anchor from a title: lower case, runs of other characters as one hyphen."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "section"


@dataclass
class Document:
    """The title, the blocks before the first section, the sections. Every section gets a
    unique anchor (its title's :func:`slug`, numbered on a repeat); "contents" is the table of
    contents' own."""

    title: str
    intro: list[Block] = field(default_factory=list)
    sections: list[Section] = field(default_factory=list)
    RESERVED: ClassVar[tuple[str, ...]] = ("contents", "top")

    def __post_init__(self):
        taken = set(self.RESERVED)
        for section in self.walk():
            base = section.anchor or slug(section.title)
            anchor, k = base, 2
            while anchor in taken:
                anchor, k = f"{base}-{k}", k + 1
            section.anchor = anchor
            taken.add(anchor)

    def walk(self) -> Iterator[Section]:
        """Every section, depth first, in document order."""
        stack = list(reversed(self.sections))
        while stack:
            s = stack.pop()
            yield s
            stack += reversed(s.sections)

    def figures(self) -> list[Figure]:
        blocks = list(self.intro) + [b for s in self.walk() for b in s.blocks]
        return [b for b in blocks if isinstance(b, Figure)]


CLAIM_COLUMNS = {"claim": "claim (section 4)", "paper": "paper", "ours": "ours",
                 "verdict": "verdict", "reason": "reason", "figure": "figures"}


def claim_anchor(claim_id: str) -> str:
    """The anchor of a claim's row in the HTML page."""
    return f"claim-{claim_id}"


def figure_link(path: str) -> str:
    """A link to the figure ``path`` named after it: ``figures/a-b_inputs.png`` reads
    "a-b inputs"."""
    return link(PurePosixPath(path).stem.replace("_", " "), path)


def claims_table(results: Sequence[ClaimResult],
                 columns: Sequence[str] = ("claim", "paper", "ours", "verdict", "reason"),
                 headings: Mapping[str, str] = CLAIM_COLUMNS,
                 figures: Mapping[str, Sequence[str]] | None = None) -> Table:
    """The claims table: one row per claim (anchor ``claim-<id>``), the verdicts toned; with
    ``figures`` (claim id -> figure paths) a last column links each claim to its figures."""
    header = [headings.get(c, c) for c in columns]
    rows = [[getattr(r, c) for c in columns] for r in results]
    if figures is not None:
        header.append(headings.get("figure", "figure"))
        for row, r in zip(rows, results, strict=True):
            row.append(", ".join(figure_link(p) for p in figures.get(r.id, ())) or "-")
    tone_of = {headings.get("verdict", "verdict"): verdict_tone}
    return toned_table(header, rows, tone_of,
                       row_ids=tuple(claim_anchor(r.id) for r in results))
