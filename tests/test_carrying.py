"""The comparison of the controllers that carry the payload: the team's closest distance per
sample, one line per run in its controller's colour, the safety distance marked, the task the
main job runs, the caption that states the result, and the figure in "Beyond the paper"."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.colors import to_hex
from synthetic_runs import CLOSEST, CLOSEST_AT, synthetic_run

from quadpayload.config.scenario import scenario_yaml
from quadpayload.study.records import RunRecord
from quadpayload.study.reproduce.beyond import CARRYING_FIGURE, CARRYING_RUNS, beyond_sections
from quadpayload.study.reproduce.tasks import compare_task
from quadpayload.viz import compare, style
from quadpayload.viz.captions import (
    COMPARISON_CAPTIONS,
    RUN_CAPTIONS,
    carrying_caption,
    figure_caption,
)
from quadpayload.viz.formation import safety_distance
from quadpayload.viz.presentation import scenario_of


@pytest.fixture(scope="module")
def runs():
    return {"geometric": synthetic_run("g", controller="geometric", t_final=8.0),
            "geometric, integral": synthetic_run("g2", controller="geometric", t_final=8.0,
                                                 scale=2.0),
            "PID": synthetic_run("p", controller="pid", t_final=8.0, scale=0.5)}


def test_the_closest_distance_is_the_team_s_minimum_per_sample():
    # quads 1-2 at 1 m, then quads 2-3 at 0.5 m
    p = np.array([[[0, 0, 0], [1, 0, 0], [3, 0, 0]],
                  [[0, 0, 0], [2, 0, 0], [2.5, 0, 0]]], dtype=float)
    assert compare.closest_distance(p) == pytest.approx([1.0, 0.5])
    assert np.isinf(compare.closest_distance(p[:, :1])).all()        # one quad: no pair


def _row_lines(fig, row: int, col: int = 0):
    grid = np.array(fig.get_axes()).reshape(len(compare.CARRYING_LABELS), -1)
    return [ln for ln in grid[row, col].lines if len(ln.get_xdata()) > 2]


def test_one_line_per_run_in_its_controller_s_colour_with_the_safety_line(runs):
    fig = compare.comparison_figure(runs, "payload", title="carrying")
    grid = np.array(fig.get_axes()).reshape(len(compare.CARRYING_LABELS), -1)
    assert [ax.get_ylabel() for ax in grid[:, 0]] == list(compare.CARRYING_LABELS)
    distance = _row_lines(fig, 1)
    assert len(distance) == 3
    for line in distance:                                  # the squeeze of the synthetic run
        j = int(np.argmin(line.get_ydata()))
        assert line.get_ydata()[j] == pytest.approx(CLOSEST, abs=0.01)
        assert line.get_xdata()[j] == pytest.approx(CLOSEST_AT, abs=0.05)
    colours = [to_hex(ln.get_color()) for ln in distance]
    assert colours[0] == colours[1] == to_hex(style.controller_color("geometric"))
    assert colours[2] == to_hex(style.controller_color("pid"))
    assert distance[0].get_linestyle() != distance[1].get_linestyle()   # two geometric runs
    safety = safety_distance(runs["PID"])
    flat = [ln for ln in grid[1, 0].lines if len(set(ln.get_ydata())) == 1]
    assert any(ln.get_ydata()[0] == pytest.approx(safety) for ln in flat)
    # the same controller, the same colour as in the per-component overlays
    overlay = compare.comparison_figure(runs, "tension")
    legend = {t.get_text(): to_hex(h.get_color()) for lg in overlay.legends
              for h, t in zip(lg.legend_handles, lg.get_texts(), strict=True)}
    assert legend["PID"] == colours[2] and legend["geometric"] == colours[0]
    assert style.inside_canvas(fig)


def test_the_subtitle_names_a_run_closer_than_the_safety_distance(runs):
    close = runs["PID"].copy()
    pos = close["position"].values.copy()
    pos[:, 1] = pos[:, 0] + np.array([0.1, 0.0, 0.0])           # quads 1 and 2 0.1 m apart
    close["position"] = (("time", "quad", "axis"), pos)
    fig = compare.carrying_figure({"tight": close, "geometric": runs["geometric"]})
    text = " ".join(t.get_text().replace("\n", " ") for t in fig.texts)
    assert "closer than the safety distance: tight 0.10 m" in text


def test_the_main_job_s_task_draws_it_from_the_run_folders(runs, tmp_path):
    for rid, ds in zip(("cable-geometric", "cable-pid"), (runs["geometric"], runs["PID"]),
                       strict=True):
        (tmp_path / rid).mkdir()
        ds.to_netcdf(tmp_path / rid / "result.nc")
    (tmp_path / "figures").mkdir()
    res = compare_task("carrying", [("cable-geometric", "geometric"), ("cable-pid", "PID")],
                       "payload", str(tmp_path), ("png",), "carrying")
    assert res["problems"] == [] and res["figures"] == [CARRYING_FIGURE]
    assert (tmp_path / CARRYING_FIGURE).stat().st_size > 10_000


def test_the_caption_states_the_result():
    def metrics(steady, closest, tension):
        return {"payload": {"steady_error_m": {"x": steady, "y": 0.0, "z": 0.0}},
                "min_quad_distance_m": closest, "max_tension_n": tension}

    text = carrying_caption({"A": metrics(0.02, 1.6, 40.0), "B": metrics(0.5, 0.7, 90.0)}, 0.84)
    assert "closest to its design position under A (0.02 m)" in text
    assert "farthest under B (0.5 m)" in text
    assert "closer than the safety distance of 0.84 m under B" in text
    assert "largest cable tension is 90 N, under B" in text


def test_run_captions_state_the_run_s_numbers_and_ask_nothing(cable_metrics):
    text = figure_caption("formation", metrics=cable_metrics)
    assert "within 0.96 m of each other" in text and "1.24 m after the transient" in text
    assert "settles 0.851 m" in figure_caption("payload_error", metrics=cable_metrics)
    assert "+1.67 m in x, quad 3" in figure_caption("position_error", metrics=cable_metrics)
    for table in (RUN_CAPTIONS, COMPARISON_CAPTIONS):
        assert not any("?" in c or c.lower().startswith(("how ", "which ")) for c in
                       table.values())


@pytest.fixture
def cable_metrics():
    """The figures of cable-nsmc's metrics.json that the captions read (a 120 s main job)."""
    return {"windows_used_s": {"steady": [100.0, 120.0]},
            "quads": [{"quad": 3, "steady_error_m": {"x": 1.6712, "y": -0.2, "z": 0.01}}],
            "min_quad_distance_m": 0.9612, "min_quad_distance_after_transient_m": 1.2391,
            "payload": {"steady_error_m": {"x": 0.851, "y": 0.0, "z": 0.0}}}


def test_beyond_the_paper_shows_the_figure_with_its_caption(runs):
    s = scenario_of(runs["PID"])
    records = [RunRecord(run_id=r, group="beyond", label=r, source=r, overrides={},
                         status="completed", scenario_yaml=scenario_yaml(s),
                         metrics=json.loads(json.dumps({"min_quad_distance_m": 1.5 + k,
                                                        "max_tension_n": 10.0 * (k + 1)})))
               for k, r in enumerate(CARRYING_RUNS)]
    [section] = beyond_sections(records)
    figures = [b for b in section.blocks if getattr(b, "kind", "") == "figure"]
    assert [f.path for f in figures] == [CARRYING_FIGURE]
    assert f"under {CARRYING_RUNS[0]} (1.50 m)" in figures[0].caption
    assert beyond_sections(records[:1]) == [] or not any(
        getattr(b, "kind", "") == "figure" for b in beyond_sections(records[:1])[0].blocks)
