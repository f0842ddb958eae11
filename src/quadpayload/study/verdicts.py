"""How a claim is judged: the record type of a claim and the two steps that give its verdict.

A :class:`Claim` is a record: the paper's words and values, the runs it needs, the numbers it
reads from them (:class:`Read`, plus derivations from the runs' scenarios), the tolerances,
its parts (each a small named rule with the reason it gives when it holds and when it fails)
and the rule that turns the parts into a verdict. Evaluating a claim is two steps:
:func:`measure` reads the numbers from the runs (a :class:`Measurement`, which ``claims.json``
stores), :func:`judge` applies the rules to them. The paper's claims are the records of
:mod:`quadpayload.study.reproduce.claims`; a later study (an extension, a Monte Carlo field
study) writes its own records with the same pieces, adding a :class:`Read` kind, a derivation
or a rule where it needs one.

Reason and "ours" templates are ``str.format`` templates over the measured values, the paper's
values as ``paper_<key>`` and the tolerances as ``tol_<key>``; a list of numbers formats each
number with the field's spec and joins them with ", ".
"""

from __future__ import annotations

import json
import string
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from quadpayload.study.records import RunRecord

REPRODUCED, PARTLY, DIFFERS, NOT_EVALUATED = ("reproduced", "partly reproduced", "differs",
                                              "not evaluated")
VERDICTS = (REPRODUCED, PARTLY, DIFFERS, NOT_EVALUATED)

Values = dict[str, Any]


# --- what a claim reads ----------------------------------------------------------------------

@dataclass(frozen=True)
class Read:
    """A number a claim reads from ``metrics.json``: ``reduce`` is ``worst`` (the largest |value|
    over the quads and ``components``), ``per_quad`` (a list, one component), ``quads`` (the
    number of quads), ``top`` (a top-level number, ``metric`` its key) or ``payload`` (the norm
    of the payload block's ``metric``, None without a payload), of the first of ``runs`` that
    ran, or with ``by_run`` as ``{run: value}`` over every one of ``runs`` that ran."""

    name: str
    runs: tuple[str, ...]
    metric: str = ""
    components: tuple[str, ...] = ()
    reduce: str = "worst"
    by_run: bool = False

    def __post_init__(self):
        if self.reduce not in REDUCE:
            raise ValueError(f"read {self.name}: unknown reduce {self.reduce!r} (known: "
                             f"{', '.join(REDUCE)})")

    def value(self, records: Mapping[str, RunRecord]) -> Any:
        """The value, or None when no run of it has metrics."""
        have = [records[r] for r in self.runs if r in records and records[r].has_metrics]
        reduce = REDUCE[self.reduce]
        if self.by_run:
            return {r.run_id: reduce(self, r) for r in have}
        return reduce(self, have[0]) if have else None


# the kinds of Read.reduce: a number (or list) from one run's metrics
REDUCE: dict[str, Callable[[Read, RunRecord], Any]] = {
    "worst": lambda read, rec: rec.worst(read.metric, *read.components),
    "per_quad": lambda read, rec: rec.per_quad(read.metric, read.components[0]),
    "quads": lambda read, rec: len(rec.metrics["quads"]),
    "top": lambda read, rec: rec.metrics.get(read.metric),
    "payload": lambda read, rec: rec.payload_error(read.metric),
}


def worst(name: str, run: str, metric: str, *components: str) -> Read:
    return Read(name, (run,), metric, components)


def per_quad(name: str, run: str, metric: str, component: str) -> Read:
    return Read(name, (run,), metric, (component,), "per_quad")


def quad_count(name: str, run: str) -> Read:
    return Read(name, (run,), reduce="quads")


def worst_each(name: str, runs: Sequence[str], metric: str, *components: str) -> Read:
    return Read(name, tuple(runs), metric, components, by_run=True)


# a derivation: more values computed from the needed runs (their scenarios, extras)
Derive = Callable[[Mapping[str, RunRecord]], Values]


# --- what a claim says -----------------------------------------------------------------------

@dataclass(frozen=True)
class Text:
    """A piece of the "ours" text, shown only when the values in ``needs`` were read."""

    template: str
    needs: tuple[str, ...] = ()


@dataclass(frozen=True)
class Each:
    """One ``item`` (a template over ``run`` and ``value``) per entry of a ``by_run`` value,
    joined by ``sep`` after ``prefix``; nothing when no run of it ran."""

    over: str
    item: str
    prefix: str = ""
    sep: str = ", "


@dataclass(frozen=True)
class Facts:
    """What a rule sees: the measured values, the claim's paper values and tolerances, and the
    outcomes of the counted parts before it."""

    values: Values
    paper: Mapping[str, float]
    tol: Mapping[str, float]
    held: tuple[bool, ...] = ()

    def __getitem__(self, name: str) -> Any:
        return self.values[name]


Rule = Callable[[Facts], bool]


@dataclass(frozen=True)
class Part:
    """One part of a claim: ``rule`` decides whether it holds (None: a note that always holds),
    ``holds`` / ``fails`` are the reasons it gives (``fails`` None: the same text). A part that
    does not ``count`` adds its reason but not to the verdict; a part whose ``needs`` were not
    read is left out."""

    rule: Rule | None
    holds: str
    fails: str | None = None
    counts: bool = True
    needs: tuple[str, ...] = ()


# rule kinds: each gives a rule on named values, the paper's values and the tolerances

def near(name: str, key: str) -> Rule:
    """|value - paper[key]| <= tol[key]."""
    def rule(f: Facts) -> bool:
        return abs(f[name] - f.paper[key]) <= f.tol[key]
    return rule


def near_relative(name: str, key: str) -> Rule:
    """|value - paper[key]| <= tol[key] x paper[key]."""
    def rule(f: Facts) -> bool:
        return abs(f[name] - f.paper[key]) <= f.tol[key] * f.paper[key]
    return rule


def every_in_band(name: str, key: str) -> Rule:
    """Every value within tol[key] of the band paper[key_low] .. paper[key_high]."""
    def rule(f: Facts) -> bool:
        low = f.paper[f"{key}_low"] - f.tol[key]
        high = f.paper[f"{key}_high"] + f.tol[key]
        return all(low <= v <= high for v in f[name])
    return rule


def above(name: str, key: str) -> Rule:
    """value > tol[key] (a threshold)."""
    return lambda f: f[name] > f.tol[key]


def at_most(*names_and_key: str) -> Rule:
    """Every named value <= tol[key] (the last argument)."""
    *names, key = names_and_key
    return lambda f: max(f[n] for n in names) <= f.tol[key]


def below(name: str, key: str) -> Rule:
    """value < paper[key] (the paper's bound)."""
    return lambda f: f[name] < f.paper[key]


def earlier_parts_hold(f: Facts) -> bool:
    return all(f.held)


def all_parts(held: Sequence[bool]) -> str:
    """Reproduced when every part holds, partly when some do, differs when none does."""
    if all(held):
        return REPRODUCED
    return PARTLY if any(held) else DIFFERS


def first_part_decides(held: Sequence[bool]) -> str:
    """Reproduced when the first part holds, partly when only a later one does."""
    if held[0]:
        return REPRODUCED
    return PARTLY if any(held[1:]) else DIFFERS


@dataclass(frozen=True)
class Claim:
    """One claim and the rules that give its verdict (see the module docstring)."""

    id: str
    text: str                              # the claim as the report states it
    paper: str                             # the paper's values, in words
    needs: tuple[str, ...]                 # runs without which it is "not evaluated"
    reads: tuple[Read, ...]
    ours: tuple[str | Text | Each, ...]    # what we found (templates)
    parts: tuple[Part, ...]
    paper_values: Mapping[str, float] = field(default_factory=dict)
    tolerance: Mapping[str, float] = field(default_factory=dict)
    derive: tuple[Derive, ...] = ()
    verdict: Callable[[Sequence[bool]], str] = all_parts
    noted: tuple[str, ...] = ()            # runs whose status is appended when not completed

    @property
    def runs(self) -> tuple[str, ...]:
        """Every run the claim reads, the needed ones first."""
        out = list(self.needs)
        for r in self.reads:
            out += [run for run in r.runs if run not in out]
        return tuple(out)


@dataclass(frozen=True)
class Measurement:
    """What :func:`measure` read for one claim (``claims.json`` stores it): the values, the
    needed runs that are missing, and the status notes of the noted runs."""

    values: Values
    missing: tuple[str, ...] = ()
    notes: str = ""

    def to_json(self) -> dict[str, Any]:
        return {"values": self.values, "missing": list(self.missing), "notes": self.notes}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Measurement:
        return cls(dict(data["values"]), tuple(data["missing"]), data["notes"])


@dataclass(frozen=True)
class ClaimResult:
    """One row of the claims table."""

    id: str
    claim: str
    paper: str
    ours: str
    verdict: str      # one of VERDICTS
    reason: str
    runs: tuple[str, ...]
    measurement: Measurement
    # (whether it held, its reason) per counted part that gives a reason, in order
    parts: tuple[tuple[bool, str], ...] = ()


# --- evaluation ------------------------------------------------------------------------------

class _Formatter(string.Formatter):
    """``str.format`` with lists of numbers: each formatted with the spec, joined by ", "."""

    def format_field(self, value: Any, format_spec: str) -> str:
        if isinstance(value, list | tuple):
            return ", ".join(format(v, format_spec) for v in value)
        return format(value, format_spec)


_FORMAT = _Formatter()


def _context(claim: Claim, values: Values) -> Values:
    return {**{f"paper_{k}": v for k, v in claim.paper_values.items()},
            **{f"tol_{k}": v for k, v in claim.tolerance.items()}, **values}


def measure(claim: Claim, records: Mapping[str, RunRecord]) -> Measurement:
    """Read the claim's numbers from the runs (nothing when a needed run has no metrics)."""
    missing = tuple(r for r in claim.needs if r not in records or not records[r].has_metrics)
    if missing:
        return Measurement({}, missing)
    values: Values = {}
    for read in claim.reads:
        v = read.value(records)
        if v is not None:
            values[read.name] = v
    for derive in claim.derive:
        values.update(derive(records))
    notes = "".join(records[r].status_note() for r in claim.noted if r in records)
    return Measurement(values, (), notes)


def judge(claim: Claim, m: Measurement) -> ClaimResult:
    """The claim's verdict and reason from what :func:`measure` read."""
    if m.missing:
        return ClaimResult(claim.id, claim.text, claim.paper, "n/a", NOT_EVALUATED,
                           f"needs the runs {', '.join(m.missing)} (not part of this study)",
                           claim.needs, m)
    ctx = _context(claim, m.values)
    held: list[bool] = []
    reasons: list[str] = []
    outcomes: list[tuple[bool, str]] = []
    for part in claim.parts:
        if any(n not in m.values for n in part.needs):
            continue
        ok = True if part.rule is None else bool(
            part.rule(Facts(m.values, claim.paper_values, claim.tolerance, tuple(held))))
        if part.counts:
            held.append(ok)
        text = part.holds if ok or part.fails is None else part.fails
        if text:
            reasons.append(_FORMAT.format(text, **ctx))
            if part.counts:
                outcomes.append((ok, reasons[-1]))
    ours = "".join(_ours_piece(p, m.values, ctx) for p in claim.ours) + m.notes
    return ClaimResult(claim.id, claim.text, claim.paper, ours, claim.verdict(held),
                       "; ".join(reasons), claim.runs, m, tuple(outcomes))


def _ours_piece(piece: str | Text | Each, values: Values, ctx: Values) -> str:
    if isinstance(piece, str):
        return _FORMAT.format(piece, **ctx)
    if isinstance(piece, Text):
        if any(n not in values for n in piece.needs):
            return ""
        return _FORMAT.format(piece.template, **ctx)
    entries = values.get(piece.over) or {}
    if not entries:
        return ""
    return piece.prefix + piece.sep.join(_FORMAT.format(piece.item, run=run, value=v)
                                         for run, v in entries.items())


def claims_json(results: Sequence[ClaimResult]) -> str:
    """``claims.json``: every row of the claims table with what it read, so the verdicts can be
    given again from the file without the runs (:func:`judge_stored`)."""
    rows = [{"id": r.id, "claim": r.claim, "paper": r.paper, "ours": r.ours,
             "verdict": r.verdict, "reason": r.reason, "runs": list(r.runs),
             "measurement": r.measurement.to_json()} for r in results]
    return json.dumps({"claims": rows}, indent=1, ensure_ascii=False) + "\n"


def judge_stored(claims: Sequence[Claim], text: str) -> list[ClaimResult]:
    """``claims`` judged again, by their current rules, from the measurements of a
    ``claims.json``; a claim the file lacks is "not evaluated"."""
    stored = {row["id"]: Measurement.from_json(row["measurement"])
              for row in json.loads(text)["claims"]}
    return [judge(c, stored.get(c.id, Measurement({}, c.needs))) for c in claims]
