"""Every figure kind drawn from a short run: its panels, labels with units, legend, and no text
outside the canvas (the figure's tight bounding box inside the figure).

The 1 s cable-plant NSMC run (conftest) holds every variable; drawn as it is, it has one time
column. Its time axis stretched to 100 s and its scenario set to sampled control give the
transient, whole-run and switching columns without a longer simulation."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from quadpayload.config.scenario import scenario_yaml
from quadpayload.sim.store import load_result
from quadpayload.study.reproduce.claims import CLAIMS
from quadpayload.sweep.summary import SUMMARY_METRICS
from quadpayload.viz import compare, formation, run_figures, sweep_plots, timeaxes
from quadpayload.viz.captions import RUN_CAPTIONS, figure_caption
from quadpayload.viz.presentation import CONTROLLER_LOOKS, paper_marks, scenario_of
from quadpayload.viz.style import inside_canvas

# figure -> rows of time panels (per column); None: a figure without time columns
ROWS = {"position_error": 3, "inputs": 4, "attitude_error": 3, "lumped": 4, "surfaces": 5,
        "lyapunov": 1, "tension": 2, "payload_error": 3, "trajectory": None, "weights": None,
        "formation": None}
SWITCHING = {"inputs", "surfaces"}        # figures with the 0.2 s window of sampled control


@pytest.fixture(scope="module")
def short(cable_nsmc_folder):
    return load_result(cable_nsmc_folder / "result.nc")


@pytest.fixture(scope="module")
def stretched(short):
    """The short run on a 100 s time axis, its scenario with 100 Hz sampled control."""
    ds = short.assign_coords(time=short["time"].values * 100.0)
    s = scenario_of(short)
    sampled = s.model_copy(update={"sim": s.sim.model_copy(
        update={"control": "sampled", "control_rate": 100.0})})
    ds.attrs = dict(short.attrs, scenario=scenario_yaml(sampled))
    return ds


def _texts(fig: Figure) -> list[str]:
    out = [t.get_text() for t in fig.texts]
    for ax in fig.get_axes():
        out += [t.get_text() for t in ax.texts] + [ax.get_title(loc) for loc in
                                                   ("left", "center", "right")]
    return out


def _legend_entries(fig: Figure) -> list[str]:
    legends = fig.legends + [ax.get_legend() for ax in fig.get_axes() if ax.get_legend()]
    return [t.get_text() for lg in legends for t in lg.get_texts()]


def _check(fig: Figure, ds, name: str) -> None:
    assert isinstance(fig, Figure)
    assert ds.attrs["scenario_name"] in fig.texts[0].get_text()            # the title
    axes = fig.get_axes()
    rows = ROWS[name]
    if rows is not None:
        cols = len(timeaxes.time_windows(ds, switching=name in SWITCHING))
        assert len(axes) == rows * cols, name
        grid = np.array(axes).reshape(rows, cols)
        for ax in grid[:, 0]:                                 # units on every y axis
            assert "[" in ax.get_ylabel() and ax.get_ylabel().endswith("]"), (name, ax)
        for ax in grid[-1]:
            assert ax.get_xlabel() == "time [s]", name
        for ax, w in zip(grid[0], timeaxes.time_windows(ds, switching=name in SWITCHING),
                         strict=True):
            assert ax.get_title("left").split(",")[0] == w.title.split(",")[0]
    for ax in axes:                                           # no empty panel
        assert ax.lines or ax.collections or ax.patches, (name, ax.get_ylabel())
        if ax.name == "3d":
            assert ax.get_zlabel() == "z - z_d,leader [m]"   # the leader's frame
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            assert not label or "[" in label, (name, label)
    entries = _legend_entries(fig)
    if name == "payload_error":
        assert "payload" in entries
    elif name != "weights":
        assert {"quad 1 (leader)", "quad 3"} <= set(entries), name
    assert inside_canvas(fig), f"{name}: text outside the canvas"


@pytest.mark.parametrize("name", list(run_figures.RUN_FIGURES))
def test_every_run_figure_is_drawn_inside_its_canvas(short, stretched, name):
    assert name in run_figures.run_figure_names(short)      # NSMC on P2: every figure applies
    assert name in RUN_CAPTIONS
    _check(run_figures.run_figure(short, name), short, name)
    if ROWS[name] is not None or name == "formation":
        _check(run_figures.run_figure(stretched, name), stretched, name)


def test_time_columns_fit_the_run(short, stretched):
    assert [w.kind for w in timeaxes.time_windows(short)] == ["whole"]
    windows = timeaxes.time_windows(stretched, switching=True)
    assert [w.kind for w in windows] == ["transient", "whole", "switching"]
    transient, whole, switching = windows
    assert transient.end in timeaxes.TRANSIENT_CHOICES and whole.zoom_after == transient.end
    assert whole.end == pytest.approx(100.0)
    assert switching.end - switching.start == pytest.approx(timeaxes.SWITCHING_WINDOW)
    assert [w.kind for w in timeaxes.time_windows(stretched)] == ["transient", "whole"]


def test_formation_geometry_by_hand():
    # an equilateral triangle of side 2 m and a fourth quad 0.5 m from the first
    tri = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, math.sqrt(3.0), 0.0],
                    [0.0, 0.5, 0.0]])[None]
    d3 = math.hypot(1.0, math.sqrt(3.0) - 0.5)               # quad 3 to quad 4
    assert formation.nearest_distance(tri)[0] == pytest.approx([0.5, 2.0, d3, 0.5])
    # cables from a payload at the origin: straight up 0 deg, at 45 deg, horizontal 90 deg
    quads = np.array([[[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, -2.0, 0.0]]])
    assert formation.cable_angles(quads, np.zeros((1, 3)))[0] == pytest.approx([0, 45, 90])


def test_formation_view_marks_design_safety_and_closest(short):
    fig = run_figures.run_figure(short, "formation")
    entries = _legend_entries(fig)
    s = scenario_of(short)
    side = 2.0 * s.cable.length * math.sin(s.formation.alpha) * math.sin(math.pi / 3)
    assert f"design {side:.2f} m" in entries                    # eqs. 3-7: 2 L sin(a) sin(pi/N)
    assert any(e.startswith(f"safety 4 l = {4 * s.quadrotor.arm_length:.2f} m") for e in entries)
    assert any(t.startswith("closest ") for t in _texts(fig))


def test_paper_values_on_the_paper_s_runs_only(short):
    known = short.copy()
    known.attrs = dict(short.attrs, controller="smc_known", plant="paper")
    texts = _texts(run_figures.run_figure(known, "position_error"))
    assert "paper: steady x error 0.84-1 m" in texts and "paper: y ≈ 0.5 m (quads 2, 3)" in texts
    assert "the paper's reported value (band or line, labelled)" in \
        _legend_entries(run_figures.run_figure(known, "position_error"))
    assert paper_marks(short, "inputs") == []                   # P2: the paper has no values
    # the default gains: the steady thrust, not the peaks that need the paper's gains (R9)
    assert [m.low for m in paper_marks(known, "inputs")] == [16.0]


def test_paper_values_are_the_claims():
    claimed = {float(v) for c in CLAIMS for v in c.paper_values.values()}
    marks = {v for look in CONTROLLER_LOOKS.values() for m in look.paper_marks
             for v in (m.low, m.high)}
    assert marks <= claimed


def test_titles_name_the_run_s_controller(short):
    other = short.copy()
    other.attrs = dict(short.attrs, controller="smc_known")
    title = run_figures.run_figure(other, "trajectory").texts[0].get_text()
    assert "NSMC" not in title and "Fig." not in title
    assert "Fig. 31" in run_figures.run_figure(short, "trajectory").texts[0].get_text()


def test_lyapunov_floor_is_labelled(short):
    texts = _texts(run_figures.run_figure(short, "lyapunov"))
    assert any(t.startswith("floor ") and "smaller values" in t for t in texts)


def test_comparison_figures_inside_canvas(short, stretched):
    other = short.copy()
    other.attrs = dict(short.attrs, controller="smc_known", scenario_name="other")
    for name in compare.comparison_names({"a": short}):
        fig = compare.comparison_figure({"NSMC": short, "SMC known": other}, name, title="t")
        assert _legend_entries(fig)[:2] == ["NSMC", "SMC known"]
        assert inside_canvas(fig), name
    fig = compare.comparison_figure({"NSMC": stretched}, "inputs")
    assert len(fig.get_axes()) == 4 * 3 and inside_canvas(fig)
    assert "switching" in figure_caption("inputs", sampled=True, comparison=True)


@pytest.fixture(scope="module")
def sweep_table():
    rng = np.random.default_rng(0)
    rows = []
    for controller in ("smc_known", "nsmc"):
        for i in range(12):
            mass = rng.uniform(0.2, 1.4)
            rows.append({"controller": controller, "plant": "paper", "payload.mass": mass,
                         "controller.adaptation_sign": ("paper", "corrected")[i % 2],
                         "status": "diverged" if controller == "nsmc" and i == 3 else
                         "completed", "rms_e_m": mass + 0.1 * i, "steady_e_m": 0.9,
                         "peak_u1": 20.0 + mass, "tv_u2_per_s": 3.0})
    return pd.DataFrame(rows)


def test_sweep_figures_compare_controllers(sweep_table):
    fig = sweep_plots.parameter_figure(sweep_table, "payload.mass")
    axes = fig.get_axes()
    assert len(axes) == len(sweep_plots.PLOT_METRICS) + 1       # a run failed: the rate panel
    assert axes[-1].get_xlabel() == "payload.mass [kg]"
    for ax in axes:
        assert ax.get_ylabel().endswith("]") and "_" not in ax.get_ylabel()
        assert ax.lines, ax.get_ylabel()                         # median lines per controller
    assert len(axes[0].collections) == 2                         # an IQR band per controller
    assert inside_canvas(fig)
    steady = axes[1].lines[0]
    assert steady.get_color() == CONTROLLER_LOOKS["smc_known"].color
    fig = sweep_plots.parameter_figure(sweep_table, "controller.adaptation_sign")
    medians = [ln for ln in fig.get_axes()[1].lines if ln.get_linewidth() == 2.2]
    assert {ln.get_color() for ln in medians} == {CONTROLLER_LOOKS["smc_known"].color,
                                                   CONTROLLER_LOOKS["nsmc"].color}
    assert inside_canvas(fig)
    ok = sweep_table.assign(status="completed")
    assert len(sweep_plots.parameter_figure(ok, "payload.mass").get_axes()) == \
        len(sweep_plots.PLOT_METRICS)                            # no empty failure panel
    fig = sweep_plots.overview_figure(sweep_table)
    assert len(fig.get_axes()) == len(sweep_plots.PLOT_METRICS) + 1 and inside_canvas(fig)
    assert set(sweep_plots.METRIC_LABELS) >= set(SUMMARY_METRICS) | set(sweep_plots.PLOT_METRICS)


# 620.66 px (Agg makes 620), 620 px, 10.2 in x 200 dpi = 2039.9999... px (Agg makes 2040)
@pytest.mark.parametrize(("width_in", "pixels"), [(3.1033, 620), (3.1, 620), (10.2, 2040)])
def test_a_png_keeps_its_rows_aligned_at_any_width(tmp_path, width_in, pixels):
    # a vertical line drawn at 40 % of the width must be at the same column on every row: a
    # wrong stride shears the image, moving it one pixel per row
    from PIL import Image

    from quadpayload.viz.style import new_figure, save_figure

    fig = new_figure((width_in, 2.0))
    fig.add_artist(__import__("matplotlib.lines", fromlist=["Line2D"]).Line2D(
        [0.4, 0.4], [0.0, 1.0], transform=fig.transFigure, color="black", lw=2))
    [path] = save_figure(fig, tmp_path / "line", ("png",))
    image = np.asarray(Image.open(path).convert("L"))
    assert image.shape == (400, pixels)
    dark = [int(np.argmin(row)) for row in image[5:-5]]
    assert max(dark) - min(dark) <= 1
