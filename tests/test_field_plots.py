"""The field study's figures on a constructed runs table (no simulation): the files, the heat
map's annotations against rates counted from the table, NaN measures, skipped axes."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from quadpayload.viz import field_plots
from quadpayload.viz.presentation import CONTROLLER_LOOKS
from quadpayload.viz.style import QUAD_COLORS, inside_canvas

DRAWS = 4
CONTROLLERS = ("nsmc", "nsmc-tilt", "pid", "geometric")
# (axis, condition, level) of every cell; rotor_fault has one level, trajectory none
CELLS = (
    ("nominal", "nominal", np.nan),
    ("payload_mass", "0.2 kg", 0.2), ("payload_mass", "0.8 kg", 0.8),
    ("payload_mass", "1.5 kg", 1.5),
    ("wind", "none", 0.0), ("wind", "light", 1.0), ("wind", "moderate", 2.0),
    ("wind", "severe", 3.0),
    ("rotor_fault", "30 % loss", 0.3),
    ("trajectory", "figure-8", np.nan), ("trajectory", "circle", np.nan),
)
MEASURES = ("payload_rms_m", "payload_steady_m", "formation_rms_m", "min_separation_m",
            "saturation_share", "thrust_impulse_ns", "chattering", "settle_time_s")


def _runs_table(seed: int = 3) -> pd.DataFrame:
    """Rows in a shuffled cell order (the figures must order them); "geometric" diverges in
    every run, "pid" in every run of severe wind (a cell with no completed run), the others
    now and then; success: completed with a payload RMS error below 0.1 m."""
    rng = np.random.default_rng(seed)
    rows, run_id = [], 0
    cells = [CELLS[i] for i in rng.permutation(len(CELLS))]
    for ctrl in CONTROLLERS:
        for axis, condition, level in cells:
            for draw in range(DRAWS):
                if ctrl == "geometric" or (ctrl == "pid" and condition == "severe"):
                    status = "diverged"
                else:
                    status = str(rng.choice(["completed", "completed", "completed", "diverged",
                                             "invalid"]))
                done = status == "completed"
                # payload errors over three decades (the log scale's case)
                values = {m: float(rng.lognormal(np.log(0.05), 1.2)) if done else np.nan
                          for m in MEASURES}
                rows.append({"controller": ctrl, "axis": axis, "condition": condition,
                             "level": level, "draw": draw, "run_id": run_id, "status": status,
                             "success": bool(done and values["payload_rms_m"] < 0.1),
                             **values})
                run_id += 1
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def runs() -> pd.DataFrame:
    return _runs_table()


def _hand_counts(runs: pd.DataFrame) -> dict[tuple[str, str, str], tuple[int, int]]:
    """(successful, all) runs per cell, counted row by row."""
    out: dict[tuple[str, str, str], list[int]] = {}
    for row in runs.itertuples():
        k_n = out.setdefault((row.controller, row.axis, row.condition), [0, 0])
        k_n[0] += int(row.success)
        k_n[1] += 1
    return {key: (k, n) for key, (k, n) in out.items()}


def test_heatmap_annotations_are_the_success_rates(runs):
    fig = field_plots.success_heatmap(runs)
    ax = fig.axes[0]
    expected = _hand_counts(runs)
    cells = [t for t in ax.texts if t.get_gid()]
    assert len(cells) == len(CONTROLLERS) * len(CELLS) == len(expected)
    rows = [t.get_text() for t in ax.get_yticklabels()]
    columns = [t.get_text() for t in ax.get_xticklabels()]
    assert rows == list(CONTROLLERS)
    # the columns grouped by axis in the study's order, each axis by level
    assert columns == ["nominal", "0.2 kg", "0.8 kg", "1.5 kg", "none", "light", "moderate",
                       "severe", "30 % loss"] + columns[-2:]
    assert sorted(columns[-2:]) == ["circle", "figure-8"]
    for t in cells:
        ctrl, axis, condition = t.get_gid().split("|")
        k, n = expected[(ctrl, axis, condition)]
        assert t.get_text() == f"{round(100 * k / n)}%\n{k}/{n}"
        x, y = t.get_position()
        assert rows[int(y)] == ctrl and columns[int(x)] == condition
    # geometric diverged everywhere, pid in severe wind: 0 of 4
    assert all(t.get_text() == f"0%\n0/{DRAWS}" for t in cells
               if t.get_gid().startswith("geometric|"))
    assert next(t.get_text() for t in cells if t.get_gid() == "pid|wind|severe") == "0%\n0/4"
    image = ax.images[0].get_array()
    assert image[0, 0] == pytest.approx(expected[("nsmc", "nominal", "nominal")][0] / DRAWS)
    assert inside_canvas(fig)


def test_heatmap_marks_a_cell_without_runs(runs):
    table = runs[~((runs["controller"] == "pid") & (runs["condition"] == "light"))]
    fig = field_plots.success_heatmap(table)
    ax = fig.axes[0]
    assert next(t.get_text() for t in ax.texts if t.get_gid() == "pid|wind|light") == "no runs"
    assert np.ma.is_masked(ax.images[0].get_array()[2, 5])


def test_degradation_curves_with_nan_measures(runs):
    fig = field_plots.degradation_curves(runs, "wind", "payload_rms_m")
    top, bottom = fig.axes[:2]
    # a success line per controller, geometric's at zero everywhere
    assert len(top.lines) == len(CONTROLLERS)
    np.testing.assert_array_equal(top.lines[3].get_ydata(), np.zeros(4))
    # a median line for the controllers with a completed run: geometric has none
    assert len(bottom.lines) == 3
    pid = bottom.lines[2].get_ydata()
    assert np.isnan(pid[3]) and np.isfinite(pid[:3]).all()     # severe wind: no completed run
    done = runs[(runs["controller"] == "nsmc") & (runs["condition"] == "light")
                & (runs["status"] == "completed")]
    assert bottom.lines[0].get_ydata()[1] == pytest.approx(np.median(done["payload_rms_m"]))
    np.testing.assert_array_equal(bottom.get_xticks(), [0.0, 1.0, 2.0, 3.0])
    assert [t.get_text() for t in bottom.get_xticklabels()] == ["none", "light", "moderate",
                                                                 "severe"]
    assert bottom.get_yscale() == "log"
    assert inside_canvas(fig)


def test_degradation_curves_refuse_a_categorical_axis(runs):
    with pytest.raises(ValueError, match="trajectory"):
        field_plots.degradation_curves(runs, "trajectory", "payload_rms_m")


def test_distributions_of_a_measure(runs):
    fig = field_plots.measure_distributions(runs, "payload_rms_m", by_axis=True)
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 1 + 5                      # all conditions, then each axis
    assert panels[0].get_yscale() == "log"
    # geometric has no completed run: its slot is marked instead of a box
    assert any(t.get_text() == "none" for t in panels[0].texts)
    fig = field_plots.measure_distributions(runs, "saturation_share", log=False)
    assert fig.axes[0].get_yscale() == "linear"


def test_controller_colours():
    styles = field_plots.controller_styles(["nsmc", "nsmc-tilt", "smc-unknown", "pid"])
    colors = [s["color"] for s in styles.values()]
    assert colors[0] == CONTROLLER_LOOKS["nsmc"].color                # one per controller
    assert colors[2] == CONTROLLER_LOOKS["smc_unknown"].color
    assert not set(colors) & set(QUAD_COLORS)                       # never a quad's colour
    assert len(set(colors)) == 4


@pytest.mark.slow   # draws every figure of the field study
def test_write_field_figures(runs, tmp_path):
    written = field_plots.write_field_figures(runs, tmp_path)
    stems = sorted({p.stem for p in written})
    # rotor_fault has one level, trajectory and nominal no numeric level: no curves
    assert stems == sorted(["field-success", "field-dist-payload_rms_m",
                            "field-dist-formation_rms_m", "field-dist-saturation_share",
                            "field-dist-thrust_impulse_ns", "field-degradation-payload_mass",
                            "field-degradation-wind"])
    assert len(written) == 3 * len(stems)
    assert all(p.exists() and p.stat().st_size > 0 for p in written)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in written)


def test_write_field_figures_when_every_run_diverged(tmp_path):
    table = _runs_table(seed=4)
    table["status"] = "diverged"
    table["success"] = False
    for m in MEASURES:
        table[m] = np.nan
    written = field_plots.write_field_figures(table, tmp_path, formats=("png",))
    assert len(written) == 7 and all(p.stat().st_size > 0 for p in written)
    assert field_plots.write_field_figures(table.iloc[:0], tmp_path / "empty") == []
