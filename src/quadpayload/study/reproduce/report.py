"""The study's report, assembled as a :class:`~quadpayload.study.document.Document` from the
runs' records and metrics, and the files it is written to: ``summary.csv``, ``claims.json``,
``comparison.csv``, ``report.md`` and a self-contained ``report.html``.

Nothing here is a number typed in by hand: every "ours" is taken from a run's ``metrics.json``
(``metrics.compute_metrics``) or from its resolved scenario, every verdict is given by the
claims' rules (:mod:`quadpayload.study.reproduce.claims`), the key findings at the top are
drawn from those verdicts (:mod:`quadpayload.study.reproduce.findings`), and the errata are
those of :mod:`quadpayload.study.reproduce.errata`, so a change of the model or of the
controllers changes the report.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from quadpayload.sim.metrics import feasibility_text
from quadpayload.sim.store import atomic_write
from quadpayload.study import render
from quadpayload.study.document import (
    BulletList,
    Document,
    Figure,
    Links,
    Paragraph,
    Section,
    Table,
    claims_table,
    toned_table,
    verdict_tone,
)
from quadpayload.study.records import RunRecord, overrides_text
from quadpayload.study.reproduce.beyond import (
    BEYOND_CLAIMS,
    TARGET_VERDICTS,
    beyond_sections,
    comparison_csv_text,
    comparison_rows,
    evaluate_beyond,
)
from quadpayload.study.reproduce.claim_figures import claim_figures
from quadpayload.study.reproduce.claims import CLAIMS, evaluate_claims
from quadpayload.study.reproduce.errata import BY_ID, ERRATA_HEADER, TYPOS, errata_rows
from quadpayload.study.reproduce.findings import key_findings
from quadpayload.study.reproduce.summary import (
    fmt,
    summary_csv_text,
    summary_rows,
    tv_max,
    verdict_text,
    verdict_tone_of_run,
)
from quadpayload.study.verdicts import ClaimResult, claims_json

TITLE = "Reproduction of the neuro-sliding-mode formation study"
PAGE_TITLE = "quadpayload: reproduction of the paper's study"


def _key(s, kind: str, key: str):
    """Key ``key`` of controller ``kind``: the scenario's where it runs that controller, else
    that controller's default."""
    if s.controller.kind == kind:
        return getattr(s.controller, key)
    from quadpayload.config.parts import controller_sections

    return controller_sections()[kind].model_fields[key].default


def _setup(records: list[RunRecord], meta: dict[str, Any]) -> Section:
    # the setup is that of the paper's surfaces: a run of a surface controller describes it
    ref = next((r for r in records if r.run_id == "paper-smc-known" and r.scenario_yaml), None)
    ref = ref or next((r for r in records if r.scenario_yaml
                       and hasattr(r.scenario.controller, "pairing")), None)
    if ref is None:
        return Section("Setup", [Paragraph("No run produced a scenario.")])
    s = ref.scenario
    q, f = s.quadrotor, s.formation
    lead = s.leader
    lead_text = (f"ramp from {list(lead.start)} m at {list(lead.velocity)} m/s"
                 if lead.kind == "ramp" else lead.kind)
    from quadpayload.core.controllers.surface_gains import coupled_surface_gains, hover_couplings

    psi = getattr(lead, "yaw", 0.0)
    s_y = -1.0 if s.plant.y_sign == "rotation" else 1.0
    k2, k3 = hover_couplings(q.gravity, psi, s_y, s.controller.pairing)
    lam = s.controller.lambda_
    a2 = coupled_surface_gains(lam, k2)
    a3 = coupled_surface_gains(lam, k3)
    rows = [
        ["quadrotor", f"m = {q.mass} kg, g = {q.gravity} m/s^2, l = {q.arm_length} m, "
                      f"I = ({q.ix}, {q.iy}, {q.iz}) N s^2/rad, J_r = {q.rotor_inertia}, "
                      f"K1..K3 = {list(q.drag_translational)}, K4..K6 = "
                      f"{list(q.drag_rotational)}, b = {q.lift_coefficient}, d = "
                      f"{q.moment_factor}"],
        ["payload and cables", f"m_L = {s.payload.mass} kg, L = {s.cable.length} m; P2: "
                               f"k_c = {s.cable.stiffness} N/m, c_c = {s.cable.damping} N s/m, "
                               f"payload starts on the ground"],
        ["formation", f"N = {f.n}, alpha^d = {f.alpha:.4f} rad, beta_L^d = "
                      f"{f.beta_leader:.4f} rad (R0a, R0b)"],
        ["leader", f"{lead_text}, psi_d = {psi} rad (R1)"],
        ["initial state", f"quads at {s.initial.quad_positions} m, at rest"],
        ["surfaces", f"a11 = a12 = a41 = a42 = 2; R8 with lambda = {lam}: "
                     f"a21..a24 = {', '.join(f'{v:.5g}' for v in a2)}; "
                     f"a31..a34 = {', '.join(f'{v:.5g}' for v in a3)}"],
        ["gains (R9)", "default eta = eps = 5 (paper-*, cable-*); paper-magnitudes eta = eps = "
                       "50 (chatter-*); sat switching, kappa = "
                       f"{_key(s, 'smc_unknown', 'kappa')}"],
        ["network (R12)", f"h = {_key(s, 'nsmc', 'hidden_units')}, gamma = "
                          f"{_key(s, 'nsmc', 'gamma')}, k_n = {_key(s, 'nsmc', 'k_n')}, "
                          f"Theta(0) = 0, seed {s.sim.seed}"],
        ["simulation", f"t_final = {s.sim.t_final} s, {s.sim.integrator.upper()} at dt = "
                       f"{s.sim.dt} s, controller in every stage (continuous) unless sampled; "
                       f"logged every {s.sim.log_interval} s"],
    ]
    runs = [[r.run_id, r.group, r.source, overrides_text(r.overrides) or "-", r.purpose]
            for r in records]
    generated = [f"package version {meta.get('package_version', '?')}",
                 f"command `{meta.get('command', 'quadpayload reproduce')}`",
                 f"{meta.get('jobs', 1)} worker process(es); study wall time "
                 f"{meta.get('wall_time_s', float('nan')):.1f} s"]
    return Section("Setup", [
        Table(("", "value"), rows),
        Paragraph("Runs of this study (each starts from a shipped scenario, "
                  "`quadpayload show <id>` prints it in full):"),
        Table(("run", "group", "scenario", "overrides", "purpose"), runs),
        BulletList(generated)])


def _resolutions() -> Section:
    return Section("Resolutions needed", [
        Paragraph("The printed equations cannot be simulated as they stand; these resolutions "
                  "(docs/errata.md ids) are applied, each with a switch back to the printed form "
                  "where one exists:"),
        Table(ERRATA_HEADER, errata_rows()),
        Paragraph("Further typos fixed without an id:"),
        BulletList(TYPOS)])


def _claims(claims: Sequence[ClaimResult], figures: dict[str, list[str]]) -> Section:
    return Section("Claims of the paper", [
        claims_table(claims, figures=figures),
        Paragraph("Verdicts: **reproduced** when every part of the claim holds within the "
                  "tolerance stated in the reason, **partly reproduced** when some parts hold, "
                  "**differs** when none does. The last column links the figures of the "
                  "numbers each claim reads. `claims.json` holds every row with the numbers "
                  "it was judged from.")])


def _summary(records: list[RunRecord]) -> Section:
    rows = []
    for row in summary_rows(records):
        verdict = verdict_text(row["verdict"], row["verdict_reason"])
        rows.append([row["run"], verdict,
                     fmt(row["steady_ex_m"]), fmt(row["steady_ey_m"]), fmt(row["steady_ez_m"]),
                     fmt(row["rms_ex_m"]), fmt(row["rms_ey_m"]), fmt(row["rms_ez_m"]),
                     fmt(row["peak_u1"], 1), fmt(row["steady_mean_u1"], 2),
                     fmt(row["peak_u4"], 2), fmt(tv_max(row), 1),
                     fmt(row["min_quad_distance_m"], 2),
                     fmt(row["min_quad_payload_distance_m"], 2), feasibility_text(row),
                     fmt(row["compile_time_s"], 2), fmt(row["run_time_s"], 2)])
    header = ["run", "verdict", "|mean e_x| [m]", "|mean e_y| [m]", "|mean e_z| [m]",
              "RMS e_x [m]", "RMS e_y [m]", "RMS e_z [m]", "peak u1 [N]", "mean u1 [N]",
              "peak u4 [N m]", "TV u1..u3 [N/s]", "min quad-quad [m]", "min quad-payload [m]",
              "rotor demand", "compile [s]", "run [s]"]
    return Section("Summary of the runs", [
        toned_table(header, rows, {"verdict": verdict_tone_of_run}),
        Paragraph("Worst quad per column; mean = the signed mean over the last 20 s; TV = "
                  "total variation per second after 20 s (chattering). A run that does not "
                  "settle (a limit cycle, growing errors, quads inside the safety distance) "
                  "has no steady values. Rotor demand: what the commanded inputs ask of the "
                  "rotors through eq. 2 (negative thrust, a rotor force outside [0, f_max]); "
                  "with ideal actuators the plant takes them as asked. Compile = compiling the "
                  "run's kernels or loading them from the cache (nothing when its worker has "
                  "them already), run = the simulation itself. All columns, the mean |u|, the "
                  "high-frequency shares and cable tensions are in `summary.csv`.")])


def _safety(records: list[RunRecord]) -> list[Section]:
    rows = []
    for r in records:
        m = r.metrics
        if not r.has_metrics:
            continue
        s = r.scenario
        l_xy = s.cable.length * math.sin(s.formation.alpha)
        design_qq = 2.0 * l_xy * math.sin(math.pi / s.formation.n)
        qp = m.get("min_quad_payload_distance_m")
        rows.append([r.run_id, fmt(m["min_quad_distance_m"], 2), fmt(design_qq, 2),
                     fmt(qp, 2), fmt(s.cable.length, 2) if qp is not None else "n/a",
                     fmt(m.get("max_tension_n"), 1)])
    if not rows:
        return []
    text = ("The paper never reports how close the vehicles come. Design distances: quad-quad "
            "2 L sin(alpha^d) sin(pi/N), quad-payload L. On P1 there is no payload state.")
    cable = [r for r in records if r.group == "cable" and r.has_metrics]
    if cable:
        worst = min(cable, key=lambda r: r.metrics["min_quad_distance_m"])
        text += (f" On the cable plant the paper's surfaces pull the formation inward: the "
                 f"quads come within {worst.metrics['min_quad_distance_m']:.2f} m of each other "
                 f"({worst.run_id}).")
    return [Section("Safety: smallest distances", [
        Paragraph(text),
        Table(("run", "min quad-quad [m]", "design [m]", "min quad-payload [m]",
               "cable length [m]", "max tension [N]"), rows)])]


def _identifiability(records: list[RunRecord]) -> list[Section]:
    rows = []
    for r in records:
        if r.scenario is None or r.scenario.controller.kind != "nsmc":
            continue
        cells = []
        for k in range(4):
            parts = []
            for key, name in (("", "run"), ("_after_20s", "after 20 s")):
                e = r.extras.get(f"lumped_rms_error{key}")
                t = r.extras.get(f"lumped_rms_true{key}")
                if e is not None and t is not None:
                    parts.append(f"{name}: {e[k]:.3g} / {t[k]:.3g}")
            cells.append("; ".join(parts) or "n/a")
        rows.append([r.run_id] + cells)
    if not rows:
        return []
    return [Section("What the network learns (R12, identifiability)", [
        Paragraph("f_hat4 and f_hat5 share the regressor and the surface s3 (likewise f_hat2, "
                  "f_hat3 with s2), so under (27) with Theta(0) = 0 the network can only learn "
                  "one lumped term per surface, e.g. a31 f4 + a33 f5, not f4 by itself; the "
                  "report compares these lumped terms, never f4 alone. Each cell: RMS of "
                  "(estimate - true) / RMS of the true term, worst quad, over the whole run and "
                  "after 20 s (a ratio near or above 1 after 20 s means the term itself has "
                  "decayed to about zero). The figures `*_lumped` show them over time."),
        Table(("run", "s1: a11 f1", "s2: a21 f2 + a23 f3", "s3: a31 f4 + a33 f5",
               "s4: a41 f6"), rows)])]


def literal_outcome(rec: RunRecord, base: RunRecord | None) -> tuple[str, str]:
    """(what happened, how it compares with the expected outcome) for a paper-literal run."""
    erratum = BY_ID.get(rec.resolution or "")
    diverges = erratum.literal.diverges if erratum and erratum.literal else None
    if rec.status == "error":
        return f"error: {rec.message}", "not evaluated"
    if not rec.completed:
        what = rec.message if "at t =" in rec.message else \
            f"{rec.message} at t = {rec.status_time_s:.2f} s"
        return what, ("as expected" if diverges else "diverges (no divergence expected)")

    def xyz(r: RunRecord, metric: str) -> str:
        return "/".join(f"{r.worst(metric, c):.3f}" for c in ("x", "y", "z"))

    what = f"completed {rec.t_end_s:.0f} s: steady |e| x/y/z {xyz(rec, 'steady_error_m')} m"
    if base is not None and base.has_metrics:
        what += (f" (corrected {base.run_id}: {xyz(base, 'steady_error_m')} m); RMS x/y/z "
                 f"{xyz(rec, 'rms_error_m')} m vs {xyz(base, 'rms_error_m')} m")
    growth = rec.extras.get("error_growth")
    unstable = growth is not None and growth > 2.0
    if unstable:
        what += f"; unstable: the error envelope grows x{growth:.1f} from 20-40 s to the end"
    if diverges:
        return what, ("unstable, as expected" if unstable else
                      "does not diverge here although a divergence was expected (see the numbers)")
    if diverges is False and not unstable:
        return what, "as expected"
    return what, "runs; the numbers show what the printed form changes"


def _literal(records: list[RunRecord], by_id: dict[str, RunRecord]) -> list[Section]:
    literal = [r for r in records if r.group == "literal"]
    if not literal:
        return []
    rows = []
    for r in literal:
        what, against = literal_outcome(r, by_id.get(r.source))
        erratum = BY_ID.get(r.resolution or "")
        says = erratum.literal.expected if erratum and erratum.literal else ""
        rows.append([r.resolution or "-", r.run_id, r.purpose, says, what, against])
    header = ["id", "run", "printed choice", "expected", "what happened", "against the expectation"]
    return [Section("Paper-literal variants", [
        Paragraph("One run per printed choice that docs/errata.md corrects, each the "
                  "corrected scenario named in the table with only that choice switched back "
                  "to the print. They show why each correction is needed."),
        toned_table(header, rows, {"against the expectation": verdict_tone})])]


def _field(records: list[RunRecord]) -> list[Section]:
    field_runs = [r for r in records if r.group == "field"]
    if not field_runs:
        return []
    rows = []
    for r in field_runs:
        sat = [q.get("rotor_saturation_fraction", float("nan"))
               for q in r.metrics.get("quads", [])]
        peak = [q.get("peak_rotor_force_n", float("nan")) for q in r.metrics.get("quads", [])]
        steady = "/".join(f"{r.worst('steady_error_m', c):.2f}" for c in "xyz")
        payload = r.payload_error()
        rows.append([r.run_id, r.label, r.status if r.completed else r.message, steady,
                     "n/a" if payload is None else f"{payload:.3f}",
                     f"{r.metrics.get('min_quad_distance_m', float('nan')):.2f}",
                     f"{max(sat) if sat else float('nan'):.1%}",
                     f"{max(peak) if peak else float('nan'):.2f}"])
    header = ["run", "controller", "status", "worst steady |e| x/y/z [m]",
              "payload steady |e| [m]", "min quad-quad [m]",
              "rotor saturation share (worst quad)", "peak rotor force [N]"]
    return [Section("Field conditions", [
        Paragraph("The paper's controllers on a loop a real team has (the field-* scenarios): "
                  "the cable plant, the generic 1 kg quadrotor (quadrotor.preset: generic-1kg), "
                  "four rotors with force limits (thrust-to-weight 2) and a first-order lag "
                  "(actuators.model: rotors), motion-capture sensing, moderate Dryden "
                  "turbulence over a 2 m/s mean wind (environment.model: wind) and control "
                  "sampled at 200 Hz. The saturation share is the share of logged time any "
                  "rotor of the quad was commanded to a limit."),
        Table(header, rows)])]


def _caption(r: RunRecord | None, name: str, comparison: bool = False,
             group_sampled: bool = False) -> str:
    """The figure's sentence (viz.captions) for the run ``r`` (None: a group's overlay,
    ``group_sampled`` when the group's runs have sampled control)."""
    from quadpayload.viz.captions import figure_caption
    from quadpayload.viz.presentation import paper_marks_for

    s = r.scenario if r is not None else None
    sampled = s is not None and s.sim.control == "sampled"
    marks = s is not None and bool(paper_marks_for(s.controller.kind, s.plant.model,
                                                   getattr(s.controller, "gains", None), name))
    return figure_caption(name, sampled=sampled or group_sampled, paper_values=marks,
                          comparison=comparison, metrics=r.metrics if r is not None else None)


def _views(records: list[RunRecord]) -> list[Section]:
    """The animations (GIFs) and a link to every run's interactive viewer."""
    gifs = [(r, p) for r in records for p in r.views if p.endswith(".gif")]
    pages = [(r, p) for r in records for p in r.views if p.endswith(".html")]
    if not gifs and not pages:
        return []
    blocks: list = [Figure(p, f"{r.run_id}: the formation in the frame that follows the leader, "
                              f"top and side views; cables coloured by tension, dashed while "
                              f"slack (`quadpayload animate DIR/{r.run_id} --out formation.mp4` "
                              f"draws the whole run)") for r, p in gifs]
    if pages:
        blocks.append(Links(tuple((f"{r.run_id}: 3D viewer", p) for r, p in pages),
                            lead="Each run's interactive viewer (one self-contained page: "
                                 "the 3D scene with a time slider and a play button, the "
                                 "errors and thrusts linked to it):"))
    return [Section("Animation and interactive views", blocks)]


def _figures(records: list[RunRecord], meta: dict[str, Any]) -> Section:
    section = Section("Figures")
    sampled = {r.group for r in records
               if r.scenario is not None and r.scenario.sim.control == "sampled"}
    for group, paths in meta.get("comparison_figures", {}).items():
        pngs = [p for p in paths if p.endswith(".png")]
        if pngs:
            section.sections.append(Section(f"{group}: the controllers overlaid", [
                Figure(p, f"{group}: {_caption(None, _stem(p), True, _group(p) in sampled)}")
                for p in pngs]))
    for r in records:
        pngs = [p for p in r.figures if p.endswith(".png")]
        if pngs:
            names = [Path(p).stem[len(r.run_id) + 1:] for p in pngs]
            section.sections.append(Section(r.run_id, [
                Figure(p, f"{r.run_id}: {_caption(r, n)}")
                for p, n in zip(pngs, names, strict=True)]))
    if not section.sections:
        section.blocks.append(Paragraph("No figures were drawn."))
    return section


def _group(path: str) -> str:
    """The group id of a comparison figure ``compare-<group>_<quantity>.png``."""
    return Path(path).stem.split("_", 1)[0].removeprefix("compare-")


def _stem(path: str) -> str:
    return Path(path).stem.split("_", 1)[-1]


def build_report(records: list[RunRecord], meta: dict[str, Any],
                 claims: Sequence[ClaimResult] | None = None) -> Document:
    """The report: the key findings, setup, resolutions, claims, summary, safety,
    identifiability, paper-literal variants (when run), field conditions (when run), beyond the
    paper, animation and viewers, figures. ``claims`` default: evaluated from ``records``."""
    by_id = {r.run_id: r for r in records}
    if claims is None:
        claims = evaluate_claims(by_id)
    figures = claim_figures((*CLAIMS, *BEYOND_CLAIMS), by_id)
    beyond = evaluate_beyond(by_id) if any(r.group == "beyond" for r in records) else []
    findings = key_findings(claims, beyond, figures, tuple(TARGET_VERDICTS.values()))
    intro = Paragraph("Paper: \"Design of a neuro-sliding mode controller for interconnected "
                      "quadrotor UAVs carrying a suspended payload\", section 4, simulated with "
                      "the resolutions of docs/errata.md. Every number below is computed "
                      "from the runs in this folder (`<run>/metrics.json`, `summary.csv`); the "
                      "paper's values are quoted from its text.")
    sections = [_setup(records, meta), _resolutions(), _claims(claims, figures),
                _summary(records),
                *_safety(records), *_identifiability(records), *_literal(records, by_id),
                *_field(records), *beyond_sections(records), *_views(records),
                _figures(records, meta)]
    return Document(TITLE, [intro, findings], sections)


def _write_text(path: Path, text: str) -> Path:
    return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


def write_report(out: Path, records: list[RunRecord], meta: dict[str, Any]) -> dict[str, Path]:
    """``summary.csv``, ``claims.json``, ``report.md`` and ``report.html`` in ``out``, each
    written atomically."""
    claims = evaluate_claims({r.run_id: r for r in records})
    doc = build_report(records, meta, claims)
    return {"summary": _write_text(out / "summary.csv", summary_csv_text(records)),
            "comparison": _write_text(out / "comparison.csv",
                                      comparison_csv_text(comparison_rows(records))),
            "claims": _write_text(out / "claims.json", claims_json(claims)),
            "report_md": _write_text(out / "report.md", render.markdown(doc)),
            "report_html": _write_text(out / "report.html", render.html(doc, out, PAGE_TITLE))}
