"""``quadpayload reproduce``: every file of the study, the claims table, a self-contained HTML
report, a diverged run reported instead of breaking the command, atomic re-runs.

One reduced study (short horizon, a subset of the runs, both plants, the chattering runs that
claim 3 needs and one paper-literal run that diverges) is run once per module through the
command line with two worker processes; the re-run test copies it and runs again in-process.
The first simulation in a fresh process compiles the numba kernels (cached on disk after).
"""

from __future__ import annotations

import base64
import contextlib
import copy
import csv
import io
import json
import re
import shutil
import time
from pathlib import Path

import pytest
import xarray as xr
from html_checks import check_self_contained, markdown_links

from quadpayload import cli
from quadpayload.sim.store import load_result
from quadpayload.study.records import RunRecord
from quadpayload.study.reproduce.beyond import BEYOND_RUNS
from quadpayload.study.reproduce.claims import evaluate_claims, judge_stored_claims
from quadpayload.study.reproduce.study import CHATTER_OVERRIDES, LITERAL_VARIANTS, study_runs
from quadpayload.study.reproduce.summary import SUMMARY_COLUMNS

T_FINAL = 1.5
RUNS = ["paper-smc-known", "paper-nsmc", "cable-nsmc", "chatter-smc-known",
        "chatter-smc-unknown", "literal-adaptation-r14"]
DIVERGING = "literal-adaptation-r14"   # R14's printed sign diverges at about 1.2 s
VARIABLES = {"position", "velocity", "attitude", "angular_rate", "position_d", "velocity_d",
             "attitude_d", "position_error", "attitude_error", "u", "s", "f_true", "f_model",
             "lumped_true", "lumped_model", "theta_hat_norm", "lyapunov", "weight_energy",
             "payload_position_d"}
CABLE_VARIABLES = {"payload_position", "payload_velocity", "tension", "slack"}
QUAD_METRICS = {"quad", "steady_error_m", "rms_error_m", "rms_error_after_transient_m",
                "peak_abs_u", "steady_mean_u", "steady_mean_abs_u", "steady_rms_u",
                "steady_std_u",
                "chattering_tv_per_s", "chattering_hf_share", "negative_thrust_share",
                "min_thrust_n", "rotor_out_of_range_share", "min_rotor_demand_n",
                "max_rotor_demand_n"}
VERDICTS = {"reproduced", "partly reproduced", "differs", "not evaluated"}
# errata, paper claims, one claim per row, in order
PAPER_CLAIMS = ["x errors 0.84-1 m", "u1 about 250 N", "u4 about 55", "heavy chattering",
               "NSMC: errors"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "repro"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = cli.main(["reproduce", "--out", str(out), "--t-final", str(T_FINAL), "--literal",
                         "--only", ",".join(RUNS), "--jobs", "2", "--quiet",
                         "--formats", "png,pdf"])
    return out, code, buf.getvalue()


def _summary(out: Path) -> list[dict[str, str]]:
    with (out / "summary.csv").open() as fh:
        return list(csv.DictReader(fh))


def _table(markdown: str, heading: str) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the first table after ``heading`` in a Markdown text."""
    section = markdown.split(heading, 1)[1]
    lines = [ln for ln in section.splitlines() if ln.startswith("|")]
    rows, started = [], False
    for ln in section.splitlines():
        if ln.startswith("|"):
            started = True
            rows.append(ln)
        elif started:
            break
    cells = [[c.strip() for c in re.split(r"(?<!\\)\|", r)[1:-1]] for r in rows]
    assert lines and cells[1][0].startswith("---")
    return cells[0], cells[2:]


# --- the runs --------------------------------------------------------------------------------

def test_default_study_runs():
    runs = study_runs()
    ids = [r.run_id for r in runs]
    assert ids == ["paper-smc-known", "paper-smc-unknown", "paper-nsmc", "cable-smc-known",
                   "cable-smc-unknown", "cable-nsmc", "chatter-smc-known", "chatter-smc-unknown",
                   "chatter-nsmc", *(r[0] for r in BEYOND_RUNS)]
    for r in runs:
        if r.group == "beyond":
            assert r.run_id.startswith(("tilt-", "cable-", "chatter-", "paper-", "rigid-"))
            if r.run_id.startswith("chatter-"):
                assert CHATTER_OVERRIDES.items() <= r.overrides.items()
        elif r.group == "chatter":
            assert r.source == r.run_id.replace("chatter-", "paper-")
            assert r.overrides == CHATTER_OVERRIDES
        else:
            assert r.source == r.run_id and r.overrides == {}
    assert CHATTER_OVERRIDES == {"sim.control": "sampled", "sim.control_rate": 100,
                                 "controller.gains": "paper-magnitudes",
                                 "sim.log_interval": 0.01}
    assert [r.run_id for r in study_runs(cable=False)] == [i for i in ids if "cable" not in i]
    assert [r.run_id for r in study_runs(beyond=False)] == ids[:9]
    literal = [r for r in study_runs(literal=True) if r.group == "literal"]
    assert [r.resolution for r in literal] == ["R7", "R14", "R13", "R2", "R5"]
    assert len(literal) == len(LITERAL_VARIANTS)
    assert all(len(r.overrides) == 1 for r in literal)


def test_unknown_run_id_is_refused_before_running(tmp_path, capsys):
    code = cli.main(["reproduce", "--out", str(tmp_path / "x"), "--only", "no-such-run"])
    err = capsys.readouterr().err
    assert code == 2 and "no-such-run" in err and "paper-nsmc" in err
    assert not (tmp_path / "x" / "summary.csv").exists()


# --- files ---------------------------------------------------------------------------------------

def test_command_succeeds_and_prints_the_summary(study):
    out, code, stdout = study
    assert code == 0
    head = stdout.splitlines()[0]
    for col in ("run", "verdict", "|mean ex|", "pk u1", "mean u1", "TV u1-3", "dmin qq",
                "dmin qp", "compile s", "run s"):
        assert col in head
    for run in RUNS:
        assert re.search(rf"^{re.escape(run)}\s", stdout, re.M), run
    assert "claims of the paper" in stdout


def test_every_run_writes_result_and_metrics(study):
    out, _, _ = study
    for run in RUNS:
        ds = xr.load_dataset(out / run / "result.nc")
        expected = VARIABLES | (CABLE_VARIABLES if run.startswith("cable") else set())
        assert expected <= set(ds.data_vars), run
        assert ds.attrs["scenario_name"] == run
        assert ds.attrs["status"] in ("completed", "diverged")
        metrics = json.loads((out / run / "metrics.json").read_text())
        assert {"status", "message", "t_end_s", "windows_s", "quads", "min_quad_distance_m",
                "min_quad_payload_distance_m", "max_tension_n"} <= set(metrics)
        assert len(metrics["quads"]) == 3
        for q in metrics["quads"]:
            assert QUAD_METRICS <= set(q)
        if run == "cable-nsmc":
            assert metrics["min_quad_payload_distance_m"] > 0.0
        if run != DIVERGING:
            assert metrics["t_end_s"] == pytest.approx(T_FINAL)
        # the viewer beside the result leaves the folder whole (its manifest still matches)
        view = (out / run / "view.html").read_text(encoding="utf-8")
        assert 'src="../plotly.min.js"' in view and len(view) < 1_000_000
        load_result(out / run)
    # the viewers share one plotly.js beside the runs
    assert (out / "plotly.min.js").stat().st_size > 1_000_000


def test_the_report_animation_is_a_short_gif_of_cable_nsmc(study):
    from PIL import Image

    out, _, _ = study
    assert [p.name for p in (out / "figures").glob("*.gif")] == ["cable-nsmc_animation.gif"]
    with Image.open(out / "figures" / "cable-nsmc_animation.gif") as gif:
        # REPORT_ANIMATION: a frame every 2 / 8 s of the 1.5 s run: t = 0, 0.25, ..., 1.5
        assert (gif.n_frames, gif.size) == (7, (640, 360))


def test_figures_png_and_pdf(study):
    out, _, _ = study
    figs = out / "figures"
    expected = {
        "paper-smc-known": ["position_error", "inputs", "surfaces"],
        "paper-nsmc": ["position_error", "inputs", "attitude_error", "trajectory", "weights",
                       "lumped", "surfaces"],
        "cable-nsmc": ["trajectory", "lumped"],
        "chatter-smc-unknown": ["inputs"],
        DIVERGING: ["position_error", "inputs"],
        "compare-paper": ["position_error", "inputs", "attitude_error", "lyapunov"],
        "compare-chatter": ["position_error", "inputs"],
    }
    for prefix, names in expected.items():
        for name in names:
            png = figs / f"{prefix}_{name}.png"
            pdf = figs / f"{prefix}_{name}.pdf"
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
            assert pdf.read_bytes()[:5] == b"%PDF-", pdf
    assert not list(out.rglob("*.tmp"))


def test_summary_csv_one_row_per_run(study):
    out, _, _ = study
    rows = _summary(out)
    assert [r["run"] for r in rows] == RUNS
    with (out / "summary.csv").open() as fh:
        assert next(csv.reader(fh)) == SUMMARY_COLUMNS
    for r in rows:
        metrics = json.loads((out / r["run"] / "metrics.json").read_text())
        worst = max(abs(q["steady_error_m"]["x"]) for q in metrics["quads"])
        assert float(r["steady_ex_m"]) == pytest.approx(worst, rel=1e-5)
        assert float(r["min_quad_distance_m"]) == pytest.approx(
            metrics["min_quad_distance_m"], rel=1e-5)
        for col in ("rms_ez_m", "peak_u1", "steady_mean_u1", "tv_u2_per_s", "hf_u2_share",
                    "wall_time_s", "compile_time_s", "run_time_s", "negative_thrust_share",
                    "rotor_out_of_range_share"):
            assert r[col] != "", (r["run"], col)
        # the wall time is the compilation (or loading from the cache) and the run, apart
        assert float(r["wall_time_s"]) == pytest.approx(
            float(r["compile_time_s"]) + float(r["run_time_s"]), rel=1e-4)
    cable = next(r for r in rows if r["run"] == "cable-nsmc")
    assert float(cable["min_quad_payload_distance_m"]) > 0.0 and cable["max_tension_n"]
    # the NSMC on P2 asks for a pull (u1 about -6.4 N near 0.5 s) that ideal actuators apply
    assert float(cable["negative_thrust_share"]) > 0.0 and float(cable["min_thrust_n"]) < -5.0
    assert cable["actuators"] == "ideal" and cable["verdict"] == "short"
    paper = next(r for r in rows if r["run"] == "paper-nsmc")
    assert paper["min_quad_payload_distance_m"] == ""    # P1 has no payload


# --- report -------------------------------------------------------------------------------------

def test_claims_table_has_one_row_per_spec_claim(study):
    out, _, _ = study
    md = (out / "report.md").read_text()
    header, rows = _table(md, "## Claims of the paper")
    assert header == ["claim (section 4)", "paper", "ours", "verdict", "reason", "figures"]
    assert len(rows) == len(PAPER_CLAIMS) == 5
    for row, key in zip(rows, PAPER_CLAIMS, strict=True):
        assert key in row[0]
        assert row[3] in VERDICTS
        assert row[4]
    # claim 3 is evaluated from this study's metrics (chatter-smc-known/-unknown are in it)
    peaks = [max(q["peak_abs_u"]["u4"] for q in
                 json.loads((out / r / "metrics.json").read_text())["quads"])
             for r in ("chatter-smc-known", "chatter-smc-unknown")]
    u4 = rows[2]
    assert f"{peaks[0]:.1f}" in u4[2] and f"{peaks[1]:.1f}" in u4[2]
    assert u4[3] == "reproduced"          # 55.5 and 111 N m at t = 0, whatever the horizon
    # claim 4 needs paper-smc-unknown, which this reduced study lacks: said so, not passed
    assert rows[3][3] == "not evaluated" and "paper-smc-unknown" in rows[3][4]


def test_claims_are_computed_from_the_metrics(study):
    """Change a run's metrics and the claim's numbers and verdict follow."""
    out, _, _ = study
    records = {}
    for run in ("chatter-smc-known", "chatter-smc-unknown"):
        ds = xr.load_dataset(out / run / "result.nc")
        records[run] = RunRecord(run, "chatter", run, "", {}, status="completed",
                                 metrics=json.loads((out / run / "metrics.json").read_text()),
                                 scenario_yaml=ds.attrs["scenario"],
                                 extras={"s4_0": [float(v) for v in ds["s"].values[0, :, 3]]})
    before = evaluate_claims(records)[2]
    changed = copy.deepcopy(records)
    for q in changed["chatter-smc-unknown"].metrics["quads"]:
        q["peak_abs_u"]["u4"] *= 2.0
    after = evaluate_claims(changed)[2]
    assert before.verdict == "reproduced"
    assert after.verdict == "partly reproduced"
    assert before.ours != after.ours


def test_html_is_self_contained(study):
    out, _, _ = study
    page = (out / "report.html").read_text()
    assert page.startswith("<!DOCTYPE html>")
    assert "http://" not in page and "https://" not in page
    assert 'src="file' not in page and "<link" not in page and "<script" not in page
    srcs = re.findall(r'src="([^"]*)"', page)
    pngs = [s for s in srcs if s.startswith("data:image/png;base64,")]
    gifs = [s for s in srcs if s.startswith("data:image/gif;base64,")]
    assert pngs and len(gifs) == 1 and len(pngs) + len(gifs) == len(srcs)  # cable-nsmc's GIF
    for s in pngs[:3]:
        assert base64.b64decode(s.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert base64.b64decode(gifs[0].split(",", 1)[1])[:6] == b"GIF89a"
    md = (out / "report.md").read_text()
    linked = re.findall(r"!\[[^\]]*\]\(([^)]+\.(?:png|gif))\)", md)
    assert len(linked) == len(srcs)
    for rel in linked:
        assert (out / rel).is_file()
    for section in ("## Setup", "## Resolutions needed", "## Claims of the paper",
                    "## Summary of the runs", "## Safety", "## Paper-literal variants"):
        assert section in md
    header, rows = _table(md, "## Resolutions needed")
    assert [r[0] for r in rows][:3] == ["R0a", "R0b", "R1"]
    assert {"R7", "R12", "R13", "R14"} <= {r[0] for r in rows}


def test_html_links_resolve_and_figures_are_embedded(study):
    out, _, _ = study
    page = (out / "report.html").read_text(encoding="utf-8")
    parsed = check_self_contained(page)
    headings = re.findall(r"^#{2,3} (.+)$", (out / "report.md").read_text(), re.M)
    assert len(parsed.toc) == len(headings)
    assert {"setup", "claims-of-the-paper", "paper-literal-variants", "figures",
            "claim-u4-peaks"} <= set(parsed.ids)
    assert len(parsed.images) == len(list((out / "figures").glob("*.png"))) + 1   # the GIF
    # every figure links its PDF, every run its viewer, and each link names a file there
    assert {f"{run}/view.html" for run in RUNS} <= set(parsed.files)
    assert sum(link.endswith(".pdf") for link in parsed.files) == len(parsed.images) - 1
    for link in parsed.files:
        assert (out / link).is_file(), link
    markdown_links((out / "report.md").read_text(), out)   # report.md's links go to files


def test_claims_json_gives_the_report_s_verdicts_again(study):
    out, _, _ = study
    stored = judge_stored_claims((out / "claims.json").read_text(encoding="utf-8"))
    _, rows = _table((out / "report.md").read_text(), "## Claims of the paper")
    assert len(stored) == len(rows)
    for claim, row in zip(stored, rows, strict=True):
        cells = [c.replace("\\|", "|") for c in row]
        assert cells[:5] == [claim.claim, claim.paper, claim.ours, claim.verdict, claim.reason]


def test_diverged_run_is_reported_not_fatal(study):
    out, code, stdout = study
    assert code == 0
    row = next(r for r in _summary(out) if r["run"] == DIVERGING)
    assert row["status"] == "diverged"
    assert 0.5 < float(row["status_time_s"]) < T_FINAL
    assert "at t =" in row["status_message"]
    assert re.search(rf"^{DIVERGING}\s+diverged", stdout, re.M)
    md = (out / "report.md").read_text()
    _, summary = _table(md, "## Summary of the runs")
    line = next(r for r in summary if r[0] == DIVERGING)
    assert line[1].startswith("diverged")
    _, literal = _table(md, "## Paper-literal variants")
    lit = next(r for r in literal if r[1] == DIVERGING)
    assert lit[0] == "R14" and "diverged" in lit[4] and "at t =" in lit[4]
    metrics = json.loads((out / DIVERGING / "metrics.json").read_text())
    assert metrics["status"] == "diverged"


def test_rerun_replaces_files_atomically(study, tmp_path):
    src, _, _ = study
    out = tmp_path / "again"
    shutil.copytree(src, out)
    watched = [out / "paper-smc-known" / "result.nc", out / "paper-smc-known" / "metrics.json",
               out / "figures" / "paper-smc-known_inputs.png",
               out / "figures" / "paper-smc-known_inputs.pdf", out / "summary.csv",
               out / "claims.json", out / "report.md", out / "report.html"]
    before = {p: (p.stat().st_mtime_ns, p.stat().st_ino) for p in watched}
    time.sleep(0.02)
    with contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(["reproduce", "--out", str(out), "--t-final", str(T_FINAL), "--only",
                         "paper-smc-known", "--jobs", "1", "--quiet"])
    assert code == 0
    for p in watched:
        mtime, inode = p.stat().st_mtime_ns, p.stat().st_ino
        assert mtime > before[p][0], p
        assert inode != before[p][1], p      # a new file renamed over the old one
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    assert [r["run"] for r in _summary(out)] == ["paper-smc-known"]


def test_a_failing_run_is_reported_with_status_error(tmp_path, monkeypatch):
    """A run that raises (not a divergence) is summarised and reported, the study goes on."""
    import quadpayload.sim.simulation

    def broken(scenario, **kwargs):
        raise RuntimeError("kernel exploded")

    monkeypatch.setattr(quadpayload.sim.simulation, "simulate", broken)
    out = tmp_path / "err"
    with contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(["reproduce", "--out", str(out), "--t-final", "0.5", "--only",
                         "paper-smc-known,paper-nsmc", "--jobs", "1", "--quiet"])
    assert code == 0
    rows = _summary(out)
    assert [r["status"] for r in rows] == ["error", "error"]
    assert "kernel exploded" in rows[0]["status_message"]
    md = (out / "report.md").read_text()
    _, summary = _table(md, "## Summary of the runs")
    assert all(r[1].startswith("error: RuntimeError: kernel exploded") for r in summary)
    _, claims = _table(md, "## Claims of the paper")
    assert len(claims) == 5 and {r[3] for r in claims} == {"not evaluated"}


# --- the numbers of the study against a stored reference ------------------------------------

REFERENCE = Path(__file__).parent / "data"
NOT_COMPARED = {"wall_time_s", "compile_time_s", "run_time_s"}   # machine-dependent


def _same_table(got: list[dict[str, str]], ref: list[dict[str, str]]) -> None:
    """Same columns (the machine-dependent ones aside) and rows; numbers equal to the
    precision summary.csv prints them (6 significant digits, so a relative 1e-5), text
    equal."""
    def compared(row):
        return [k for k in row if k not in NOT_COMPARED]

    assert [compared(r) for r in got] == [compared(r) for r in ref]
    for g, r in zip(got, ref, strict=True):
        for key in r:
            if key in NOT_COMPARED:
                continue
            try:
                a, b = float(g[key]), float(r[key])
            except ValueError:
                assert g[key] == r[key], (r["run"], key)
                continue
            assert a == pytest.approx(b, rel=1e-5, abs=1e-12), (r["run"], key, a, b)


def test_summary_matches_the_stored_reference(study):
    # tests/data/reproduce-reduced-summary.csv: this module's reduced study, written by
    # `quadpayload reproduce --out DIR --t-final 1.5 --literal --only <RUNS> --jobs 1 --quiet`
    out, code, _ = study
    with (REFERENCE / "reproduce-reduced-summary.csv").open() as fh:
        ref = list(csv.DictReader(fh))
    _same_table(_summary(out), ref)


@pytest.mark.slow
def test_full_study_matches_the_stored_reference(tmp_path):
    # tests/data/reproduce-summary.csv: `quadpayload reproduce --out DIR --jobs 1 --quiet`
    out = tmp_path / "full"
    with contextlib.redirect_stdout(io.StringIO()):
        assert cli.main(["reproduce", "--out", str(out), "--jobs", "2", "--quiet"]) == 0
    with (REFERENCE / "reproduce-summary.csv").open() as fh:
        ref = list(csv.DictReader(fh))
    _same_table(_summary(out), ref)
    # the folder stays small (compressed logs, float32 diagnostics, one plotly.js) with every
    # logged sample kept: the 120 s runs log 12001 samples; 7.4 MB a run with 22 runs
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    runs = len(study_runs())
    assert size <= 7.5e6 * runs, f"{size / 1e6:.0f} MB for {runs} runs"
    assert load_result(out / "cable-nsmc").sizes["time"] == 12001


def test_runs_that_compile_one_loop_share_a_signature():
    # the pool runs the first run of each signature and holds the others until it is done
    from quadpayload.config.scenario import load_scenario
    from quadpayload.sim.simulation import compile_signature

    def sig(sid, **over):
        return compile_signature(load_scenario(sid, over))

    assert sig("paper-nsmc") == sig("paper-nsmc", **CHATTER_OVERRIDES) \
        == sig("paper-nsmc", **{"sim.t_final": 2.0})
    assert sig("paper-nsmc") != sig("cable-nsmc")
    assert sig("paper-nsmc") != sig("paper-smc-known")
    assert sig("cable-nsmc") != sig("cable-nsmc", **{"sim.integrator": "rk45"})
