"""The study's claims as data, the document model and its rendering, the errata table and the
generated blocks of the README and the docs — without running a study (the study's own files
are checked in test_reproduce.py).

The stored ``tests/data/reproduce-claims.json`` is the ``claims.json`` of the full default
study, written by ``quadpayload reproduce --out DIR --jobs 2 --quiet`` (then copied from
``DIR/claims.json``), the same run as ``tests/data/reproduce-summary.csv``.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import re
from pathlib import Path

import pytest
from html_checks import check_self_contained, markdown_links

from quadpayload.study import render
from quadpayload.study.document import (
    BulletList,
    Document,
    Figure,
    Findings,
    Paragraph,
    Section,
    Table,
    claims_table,
)
from quadpayload.study.records import RunRecord
from quadpayload.study.reproduce.claims import (
    CLAIMS,
    STEADY_ERRORS,
    evaluate_claims,
    judge_stored_claims,
)
from quadpayload.study.reproduce.errata import BY_ID, ERRATA, TYPOS, docs_block
from quadpayload.study.reproduce.readme_table import (
    BLOCK,
    COMPARISON_BLOCK,
    main,
    readme_claims_table,
    readme_comparison_table,
)
from quadpayload.study.reproduce.study import LITERAL_VARIANTS, study_runs
from quadpayload.study.verdicts import (
    NOT_EVALUATED,
    Claim,
    Each,
    Part,
    Text,
    above,
    near,
    worst,
    worst_each,
)

ROOT = Path(__file__).parent.parent
DATA = Path(__file__).parent / "data"


def _record(run_id: str, ex: list[float], ey: list[float] | None = None,
            status: str = "completed") -> RunRecord:
    """A run with hand-written steady errors (and zeros elsewhere), no scenario."""
    ey = ey or [0.0] * len(ex)
    quads = [{"steady_error_m": {"x": x, "y": y, "z": 0.0}, "peak_abs_u": {"u1": 10.0 + i}}
             for i, (x, y) in enumerate(zip(ex, ey, strict=True))]
    return RunRecord(run_id, "paper", run_id, "", {}, status=status,
                     message="diverged at t = 3 s" if status != "completed" else "",
                     metrics={"quads": quads})


# --- claims -----------------------------------------------------------------------------------

def test_the_paper_claims_are_records_in_spec_order():
    assert [c.id for c in CLAIMS] == ["smc-known-steady-errors", "smc-known-thrust",
                                      "u4-peaks", "smc-unknown-chattering",
                                      "nsmc-errors-thrust-chattering"]
    assert len({c.id for c in CLAIMS}) == len(CLAIMS)
    for c in CLAIMS:
        assert set(c.needs) <= set(c.runs)
        assert c.parts and all(p.holds is not None for p in c.parts)


def test_steady_error_claim_from_hand_written_metrics():
    # x within 0.84-1 m (+-0.1) for every quad, y not the paper's ~0, 0.5, 0.5: partly
    records = {"paper-smc-known": _record("paper-smc-known", [0.91, 0.9, 0.92],
                                          [0.27, 0.27, 0.27])}
    row = evaluate_claims(records, [STEADY_ERRORS])[0]
    assert row.verdict == "partly reproduced"
    assert row.ours == "|e_x| = 0.91, 0.90, 0.92 m, |e_y| = 0.27, 0.27, 0.27 m (quads 1..3)"
    assert row.reason.startswith("x: in the band")
    assert "y: 0.27, 0.27, 0.27 m, not ~0, 0.5, 0.5 m" in row.reason
    assert [held for held, _ in row.parts] == [True, False]
    # the paper's pattern in y as well: reproduced; x of 1.2 m outside 1.1: differs in x
    records["paper-smc-known"] = _record("paper-smc-known", [0.9, 0.9, 0.9], [0.1, 0.45, 0.6])
    assert evaluate_claims(records, [STEADY_ERRORS])[0].verdict == "reproduced"
    records["paper-smc-known"] = _record("paper-smc-known", [1.2, 0.9, 0.9], [0.1, 0.45, 0.6])
    row = evaluate_claims(records, [STEADY_ERRORS])[0]
    assert row.verdict == "partly reproduced"
    assert "x: 1.20, 0.90, 0.90 m, outside 0.84-1 m ± 0.1 m" in row.reason


def test_optional_runs_and_status_notes():
    records = {"paper-smc-known": _record("paper-smc-known", [0.9] * 3, status="diverged"),
               "paper-nsmc": _record("paper-nsmc", [0.5, 0.7, 0.6])}
    row = evaluate_claims(records, [STEADY_ERRORS])[0]
    assert row.ours.endswith("(quads 1..3); worst |e_x| of paper-nsmc 0.70 m"
                             " [paper-smc-known diverged: diverged at t = 3 s]")
    assert row.runs == ("paper-smc-known", "paper-smc-unknown", "paper-nsmc")


def test_a_missing_run_is_not_evaluated():
    for records in ({}, {"paper-smc-known": RunRecord("paper-smc-known", "paper", "", "", {},
                                                      status="error")}):
        row = evaluate_claims(records, [STEADY_ERRORS])[0]
        assert row.verdict == NOT_EVALUATED and row.ours == "n/a"
        assert row.reason == "needs the runs paper-smc-known (not part of this study)"


def test_a_new_claim_is_one_record():
    """A claim of another study built from the same pieces: a read, a rule, templates."""
    claim = Claim(
        id="thrust-peak", text="peak u1 about 11 N", paper="~11 N",
        paper_values={"peak": 11.0}, tolerance={"peak": 0.5, "busy": 1.0},
        needs=("a",), reads=(worst("peak", "a", "peak_abs_u", "u1"),
                             worst_each("others", ("b", "c"), "peak_abs_u", "u1")),
        ours=("peak {peak:.1f} N", Each("others", "{run} {value:.1f} N", prefix="; ", sep=", "),
              Text(" (never shown)", needs=("missing",))),
        parts=(Part(near("peak", "peak"), "within {tol_peak:g} N of {paper_peak:g} N",
                    "{peak:.1f} N is not {paper_peak:g} N"),
               Part(above("peak", "busy"), "busy", counts=False)))
    records = {"a": _record("a", [0.0, 0.0]), "c": _record("c", [0.0, 0.0, 0.0])}
    row = evaluate_claims(records, [claim])[0]     # quads peak at 10 and 11 N
    assert (row.verdict, row.ours, row.reason) == ("reproduced", "peak 11.0 N; c 12.0 N",
                                                   "within 0.5 N of 11 N; busy")
    records["a"] = _record("a", [0.0, 0.0, 0.0, 0.0])   # 13 N
    row = evaluate_claims(records, [claim])[0]
    assert row.verdict == "differs" and row.reason == "13.0 N is not 11 N; busy"


# a formula in ASCII: an operator inside parentheses, "(a4/a2)", "(m + m_L) g / (1 + ...)"
_ASCII_MATH = re.compile(r"\([^()]*[+/*^][^()]*\)")


def test_reasons_are_short_and_in_plain_words():
    """The full study's reasons, judged again from its stored numbers: a sentence a reader
    takes in at a glance (at most 55 words), no formula written out in ASCII, and the numbers
    still there (they come from the runs)."""
    rows = {r.id: r for r in judge_stored_claims((DATA / "reproduce-claims.json").read_text())}
    for r in rows.values():
        assert len(r.reason.split()) <= 55, (r.id, len(r.reason.split()))
        assert not _ASCII_MATH.search(r.reason), (r.id, _ASCII_MATH.search(r.reason)[0])
    values = rows["smc-known-thrust"].measurement.values
    for key in ("hover_p1", "hover_p2", "weight"):
        assert f"{values[key]:.2f} N" in rows["smc-known-thrust"].reason
    assert f"{rows['smc-unknown-chattering'].measurement.values['index']:.2f}" in \
        rows["smc-unknown-chattering"].reason


def test_stored_claims_are_judged_again_by_the_current_rules():
    stored = (DATA / "reproduce-claims.json").read_text()
    rows = judge_stored_claims(stored)
    saved = json.loads(stored)["claims"]
    assert [r.id for r in rows] == [s["id"] for s in saved] == [c.id for c in CLAIMS]
    for r, s in zip(rows, saved, strict=True):
        assert (r.ours, r.verdict, r.reason) == (s["ours"], s["verdict"], s["reason"]), r.id
    # another band of the paper changes the verdict without the runs (0.91 m below 1.05 - 0.1)
    other = dataclasses.replace(STEADY_ERRORS, paper_values={
        **STEADY_ERRORS.paper_values, "x_low": 1.05, "x_high": 1.1})
    row = judge_stored_claims(stored, [other])[0]
    assert row.verdict == "differs" and "outside 1.05-1.1 m ± 0.1 m" in row.reason


_SUMMARY_COLUMN = {"steady_error_m": "steady_e{}_m", "peak_abs_u": "peak_{}",
                   "steady_mean_u": "steady_mean_{}", "chattering_tv_per_s": "tv_{}_per_s"}


def test_stored_claims_agree_with_the_stored_summary():
    """The stored claim inputs come from the same runs as the stored full-study summary: every
    worst-quad number a claim reads equals its summary column (6 significant digits)."""
    with (DATA / "reproduce-summary.csv").open() as fh:
        summary = {row["run"]: row for row in csv.DictReader(fh)}
    stored = {c["id"]: c["measurement"]["values"] for c in
              json.loads((DATA / "reproduce-claims.json").read_text())["claims"]}
    compared = 0
    for claim in CLAIMS:
        for read in claim.reads:
            col = _SUMMARY_COLUMN.get(read.metric)
            if col is None or read.name not in stored[claim.id]:
                continue
            value = stored[claim.id][read.name]
            values = value if isinstance(value, dict) else {read.runs[0]: value}
            for run, v in values.items():
                want = max(float(summary[run][col.format(c)]) for c in read.components)
                got = max(v) if isinstance(v, list) else v
                assert got == pytest.approx(want, rel=1e-5, abs=1e-12), (claim.id, read.name)
                compared += 1
    assert compared >= 20


def test_readme_claims_block_is_current():
    """README.md's block between <!-- claims:start --> and <!-- claims:end --> is the table
    of the stored full study's claims (rewrite it with
    ``python -m quadpayload.study.reproduce.readme_table RESULTS_DIR``)."""
    table = readme_claims_table(judge_stored_claims((DATA / "reproduce-claims.json")
                                                    .read_text()))
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert render.replace_block(readme, BLOCK, table) == readme
    assert table.splitlines()[0] == "| paper claim (section 4) | ours | verdict |"
    assert len(table.splitlines()) == 2 + len(CLAIMS)


def test_readme_comparison_block_is_current():
    """README.md's comparison block is the table of the stored full study's comparison.csv."""
    table = readme_comparison_table((DATA / "reproduce-comparison.csv").read_text())
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert render.replace_block(readme, COMPARISON_BLOCK, table) == readme
    runs = {line.split(" | ")[0].strip("| ") for line in table.splitlines()[2:]}
    assert {"paper-nsmc", "cable-nsmc", "tilt-nsmc", "cable-nsmc-tilt"} <= runs


def test_readme_table_entry_point(tmp_path, capsys):
    results = tmp_path / "results"
    results.mkdir()
    (results / "claims.json").write_text((DATA / "reproduce-claims.json").read_text())
    (results / "comparison.csv").write_text((DATA / "reproduce-comparison.csv").read_text())
    readme = tmp_path / "README.md"
    readme.write_text("# x\n\n<!-- claims:start -->\nstale table\n<!-- claims:end -->\n\n"
                      "<!-- comparison:start -->\n<!-- comparison:end -->\n\nrest\n")
    assert main([str(results), "--readme", str(readme), "--check"]) == 1
    assert "out of date" in capsys.readouterr().err
    assert main([str(results), "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert "stale table" not in text and text.endswith("<!-- comparison:end -->\n\nrest\n")
    assert "| cable-nsmc-tilt | P2 |" in text
    assert main([str(results), "--readme", str(readme), "--check"]) == 0
    readme.write_text("no markers\n")
    assert main([str(results), "--readme", str(readme)]) == 2


# --- errata ----------------------------------------------------------------------------------

def test_errata_ids_are_unique_and_the_literal_runs_come_from_them():
    assert len(BY_ID) == len(ERRATA) and TYPOS
    literal = [r for r in study_runs(literal=True) if r.group == "literal"]
    assert len(literal) == len(LITERAL_VARIANTS)
    for run in literal:
        e = BY_ID[run.resolution]
        assert (run.run_id, run.overrides, run.purpose) == (e.literal.run_id,
                                                            dict(e.literal.override), e.printed)
        assert e.switch_text == ", ".join(f"`{k}: {v}`" for k, v in run.overrides.items())


def test_docs_errata_block_is_current():
    """docs/conventions.md's errata table is the errata records' (rewrite it with
    ``python -m quadpayload.study.reproduce.errata``)."""
    docs = (ROOT / "docs" / "conventions.md").read_text(encoding="utf-8")
    assert render.replace_block(docs, "errata", docs_block()) == docs
    for e in ERRATA:
        assert f"| {e.id} | " in docs


# --- document and rendering -------------------------------------------------------------------

def _document() -> Document:
    return Document("Title `x`", [Paragraph("intro **bold** <b>")], [
        Section("Setup", [Table(("a", "b|c"), [("1", "x|y")]), BulletList(["one", "two"])]),
        Section("Setup", [Paragraph("again")], [Section("Sub: part (1)",
                                                        [Figure("f/p.png", "cap")])]),
        Section("Contents")])


def test_anchors_are_unique():
    doc = _document()
    assert [s.anchor for s in doc.walk()] == ["setup", "setup-2", "sub-part-1", "contents-2"]


def test_table_rows_must_match_the_header():
    with pytest.raises(ValueError, match="2 cells"):
        Table(("a",), [("1", "2")])


def test_markdown_rendering():
    assert render.markdown(_document()) == (
        "# Title `x`\n\nintro **bold** <b>\n\n## Setup\n\n| a | b\\|c |\n|---|---|\n"
        "| 1 | x\\|y |\n\n- one\n- two\n\n## Setup\n\nagain\n\n### Sub: part (1)\n\n"
        "![cap](f/p.png)\n\n*cap* ([PDF](f/p.pdf))\n\n## Contents\n")


def test_html_rendering_is_escaped_self_contained_and_linked(tmp_path):
    (tmp_path / "f").mkdir()
    (tmp_path / "f" / "p.png").write_bytes(b"\x89PNG\r\n\x1a\nfake")
    page = render.html(_document(), tmp_path, "t <1>")
    parsed = check_self_contained(page)
    assert parsed.toc == ["#setup", "#setup-2", "#sub-part-1", "#contents-2"]
    assert "<title>t &lt;1&gt;</title>" in page
    assert "intro <strong>bold</strong> &lt;b&gt;" in page and "<code>x</code>" in page
    assert "<td>x|y</td>" in page
    # a missing figure is said, not referenced
    page = render.html(_document(), tmp_path / "elsewhere", "t")
    assert "figure missing: f/p.png" in page and "<img" not in page


def test_claims_table_rows_carry_anchors_and_tones():
    rows = evaluate_claims({"paper-smc-known": _record("paper-smc-known", [0.9] * 3,
                                                       [0.0, 0.5, 0.5])}, CLAIMS)
    table = claims_table(rows)
    assert table.row_ids[0] == "claim-smc-known-steady-errors"
    assert [t[3] for t in table.tones] == ["good", "", "", "", ""]   # reproduced, not evaluated
    assert table.header == ("claim (section 4)", "paper", "ours", "verdict", "reason")


def test_replace_block():
    text = "a\n<!-- x:start -->\nold\n<!-- x:end -->\nb\n"
    assert render.replace_block(text, "x", "new") == "a\n<!-- x:start -->\nnew\n<!-- x:end -->\nb\n"
    with pytest.raises(ValueError, match="markers"):
        render.replace_block("a\n", "x", "new")


def _tilt_record(run_id: str, ex: float) -> RunRecord:
    quad = {"steady_error_m": {"x": ex, "y": 0.0, "z": 0.0}}
    return RunRecord(run_id=run_id, group="beyond", label=run_id, source=run_id, overrides={},
                     status="completed", metrics={"quads": [quad, quad]})


def test_a_target_beyond_the_paper_is_met_or_not_met():
    from quadpayload.study.reproduce.beyond import TILT_P1, evaluate_beyond

    records = {r: _tilt_record(r, 0.004) for r in TILT_P1}
    row = evaluate_beyond(records)[0]
    assert row.id == "tilt-p1" and row.verdict == "met"
    records["tilt-nsmc"] = _tilt_record("tilt-nsmc", 0.02)   # above the 0.01 m target
    row = evaluate_beyond(records)[0]
    assert row.verdict == "not met" and "tilt-nsmc 0.0200 m" in row.ours
    assert evaluate_beyond({})[0].verdict == "not evaluated"


# --- links, wide tables, the key findings -----------------------------------------------------

def _linked_document() -> Document:
    wide = Table(tuple(f"c{k}" for k in range(12)), [tuple(str(k) for k in range(12))])
    return Document("T", [Findings("Key findings", ["**one**: [the row](#claim-a) "
                                                    "([figure](f/p.png))"])], [
        Section("Claims", [Table(("claim", "figure"), [("a", "[f p](f/p.png)")],
                                 row_ids=("claim-a",)),
                           Paragraph("see `[not](f/p.png)` and [the PDF](f/p.pdf)")]),
        Section("Numbers", [wide, Table(("a", "b"), [("1", "2")])]),
        Section("Figures", [Figure("f/p.png", "cap")])])


def test_a_link_goes_to_the_figure_in_html_and_to_its_file_in_markdown(tmp_path):
    (tmp_path / "f").mkdir()
    (tmp_path / "f" / "p.png").write_bytes(b"\x89PNG\r\n\x1a\nfake")
    (tmp_path / "f" / "p.pdf").write_bytes(b"%PDF-")
    doc = _linked_document()
    page = render.html(doc, tmp_path, "t")
    parsed = check_self_contained(page)          # every #link goes to an element
    assert '<figure id="figure-p">' in page
    assert parsed.anchors.count("#figure-p") == 2 and "#claim-a" in parsed.anchors
    assert "<code>[not](f/p.png)</code>" in page  # no link inside code
    assert '<a href="f/p.pdf">the PDF</a>' in page
    md = render.markdown(doc)
    assert "[f p](f/p.png)" in md and "> - **one**: the row ([figure](f/p.png))" in md
    assert markdown_links(md, tmp_path) == ["f/p.png", "f/p.png", "f/p.pdf", "f/p.pdf"]


def test_the_link_checks_fail_on_a_link_that_goes_nowhere(tmp_path):
    doc = Document("T", [Paragraph("[gone](#nowhere)")], [Section("S")])
    with pytest.raises(AssertionError, match="#nowhere"):
        check_self_contained(render.html(doc, tmp_path, "t"))
    with pytest.raises(AssertionError, match="no file"):
        markdown_links("[missing](figures/x.png)", tmp_path)


def test_wide_tables_scroll_in_a_box_of_their_own(tmp_path):
    page = render.html(_linked_document(), tmp_path, "t")
    assert page.count('<div class="table-scroll">') == 3
    assert page.count('<table class="wide">') == 1 and page.count("<table>") == 2
    css = page.split("<style>", 1)[1].split("</style>", 1)[0]
    assert ".table-scroll{overflow-x:auto" in css
    assert "table.wide th,table.wide td{white-space:nowrap}" in css


def test_the_findings_box_comes_before_the_contents(tmp_path):
    page = render.html(_linked_document(), tmp_path, "t")
    assert page.index('<aside id="key-findings" class="findings">') < page.index(
        '<nav id="contents">')
    md = render.markdown(_linked_document())
    assert md.startswith("# T\n\n> **Key findings**\n>\n> - ")


def test_key_findings_count_the_verdicts_and_name_what_fails():
    from quadpayload.study.reproduce.beyond import TARGET_VERDICTS, TILT_P1, evaluate_beyond
    from quadpayload.study.reproduce.findings import key_findings

    paper = evaluate_claims({"paper-smc-known": _record("paper-smc-known", [0.91] * 3,
                                                        [0.27] * 3)})
    beyond = evaluate_beyond({r: _tilt_record(r, 0.004) for r in TILT_P1})
    box = key_findings(paper, beyond, {"smc-known-steady-errors": ["figures/a.png",
                                                                   "figures/b.png"]},
                       tuple(TARGET_VERDICTS.values()))
    lines = box.items
    assert lines[0] == ("**Claims of the paper (section 4)**: 0 reproduced, 1 partly "
                        "reproduced, 0 differs, 4 not evaluated (of 5).")
    steady = lines[1]
    assert steady.startswith("**partly reproduced**: [SMC known: steady x errors")
    assert "(#claim-smc-known-steady-errors)" in steady
    assert "y: 0.27, 0.27, 0.27 m, not ~0, 0.5, 0.5 m" in steady      # the part that fails
    assert "x: in the band" not in steady                                # not the one that holds
    assert steady.endswith("([figure](figures/a.png))")
    beyond_lines = [ln for ln in lines if "beyond the paper" in ln.lower()]
    assert beyond_lines == ["**Targets beyond the paper (the project's)**: 1 met, 0 partly met, "
                            "0 not met, 5 not evaluated (of 6)."]
    assert "**met**: [tracking: tilt removes the structural offset" in lines[-1]
    assert len(lines) == 4      # the claims not evaluated have no line of their own


def _figured(run_id: str, *names: str) -> RunRecord:
    rec = _record(run_id, [0.9] * 3)
    rec.figures = [f"figures/{run_id}_{n}.{ext}" for n in names for ext in ("png", "pdf")]
    return rec


def test_a_claim_links_the_figures_of_the_runs_it_reads():
    from quadpayload.study.reproduce.claim_figures import claim_figure_paths, claim_figures
    from quadpayload.study.reproduce.claims import CHATTERING

    records = {"paper-smc-known": _figured("paper-smc-known", "position_error", "inputs"),
               "paper-nsmc": _figured("paper-nsmc", "position_error"),
               "paper-smc-unknown": _figured("paper-smc-unknown", "inputs")}
    assert claim_figure_paths(STEADY_ERRORS, records) == [
        "figures/paper-smc-known_position_error.png", "figures/paper-nsmc_position_error.png"]
    figures = claim_figures(CLAIMS, records)
    assert "u4-peaks" in figures and CHATTERING.id in figures
    assert figures["u4-peaks"] == ["figures/paper-smc-known_inputs.png",
                                   "figures/paper-smc-unknown_inputs.png"]
    table = claims_table(evaluate_claims(records, [STEADY_ERRORS]), figures=figures)
    assert table.header[-1] == "figures"
    assert table.rows[0][-1] == ("[paper-smc-known position error](figures/paper-smc-known_"
                                 "position_error.png), [paper-nsmc position error](figures/"
                                 "paper-nsmc_position_error.png)")


def test_the_report_opens_on_its_findings_and_links_each_claim(tmp_path):
    """A report from one run's record (its scenario, metrics of the pinned set, a figure): the
    findings box under the title, each evaluated claim linking its figure, in Markdown to the
    file and in HTML to the figure in the page; compile and run time in their own columns."""
    from quadpayload.config.scenario import load_scenario, scenario_yaml
    from quadpayload.study.reproduce.report import write_report

    metrics = json.loads((DATA / "metrics-pinned.json").read_text())["five-quads"]
    rec = RunRecord("paper-smc-known", "paper", "SMC known", "paper-smc-known", {},
                    status="completed", metrics=metrics,
                    scenario_yaml=scenario_yaml(load_scenario("paper-smc-known")),
                    figures=["figures/paper-smc-known_position_error.png"],
                    wall_time_s=13.25, compile_time_s=12.5, run_time_s=0.75)
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "paper-smc-known_position_error.png").write_bytes(
        b"\x89PNG\r\n\x1a\nfake")
    (tmp_path / "figures" / "paper-smc-known_position_error.pdf").write_bytes(b"%PDF-")
    write_report(tmp_path, [rec], {"comparison_figures": {}})
    md = (tmp_path / "report.md").read_text()
    assert md.index("> **Key findings**") < md.index("## Setup")
    assert "[figure](figures/paper-smc-known_position_error.png)" in md
    markdown_links(md, tmp_path)
    page = check_self_contained((tmp_path / "report.html").read_text())
    assert "#figure-paper-smc-known-position-error" in page.anchors
    assert "#claim-smc-known-steady-errors" in page.anchors
    summary = md.split("## Summary of the runs", 1)[1]
    header = summary.split("\n")[2]
    assert "| compile [s] | run [s] |" in header and "wall" not in header
    assert "| 12.50 | 0.75 |" in summary
